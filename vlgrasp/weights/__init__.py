"""The trained weights that ship with the package, and which weights a command loads.

`vlgrasp/weights/shipped/` holds the Language-Grasp model's trained tensors and the teaching
appearance network as safetensors, with `record.json` (`record`: SHA-256 and size of each file,
configs, commit, scores, re-score intervals).  `export` writes the folder from a trained run
(`python -m vlgrasp.weights`), `load` rebuilds the networks from it, `resolve` is the one
rule for what a command loads without ``--ckpt`` / ``--appearance``, and `score_split`,
`score` and `rescore` check that the shipped weights still score what the record says.
"""
