"""The factor-graph core of every DCG: grounding symbols, the scene and grounding spaces, binary
features and their geometry, the log-linear factor, L-BFGS training, beam-search inference,
annotated corpora and learning from them."""
