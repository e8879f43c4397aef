"""Which held-out words cost a trained model its grounding: the test splits scored query by
query in their own (template) sentences and in the held-out grammar, paired referent by
referent, and the loss broken down by the held-out sentence's words.

    python benchmarks/heldout_words.py --ckpt runs/demo/train/checkpoints/last.ckpt
        [--data data/generated/demo] [--run runs/heldout_words] [--min-count 15] [--out FILE]

For every word of the held-out sentences (lower-cased, as `vlgrasp.langgrasp.confidence`
compares words) seen in at least `--min-count` queries: how many queries hold it, their
held-out accuracy, the template accuracy of the same referents, and `lost` = queries right in
the template sentence and wrong in the held-out one.  Words sorted by the accuracy gap
between the two: the first rows say what to fix first.  Queries are also grouped by how many
of their words the checkpoint's training vocabulary lacks (0 … 5+).  Writes
benchmarks/results/heldout_words.json (or --out).  Grounding only (no depth is linked); a run's
time on the demo's test splits is in docs/experiments.md.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path for `demo`)
import torch
from machine import write_result
from text_branch import GROUNDING_ONLY, _phrasing

from demo.__main__ import EVAL_SPLITS
from vlgrasp.data.datamodules import SceneQueryDataset
from vlgrasp.data.synthetic.rephrase import rephrase_dataset
from vlgrasp.langgrasp.confidence import words_of
from vlgrasp.langgrasp.evaluate.metrics import grounding_hit
from vlgrasp.langgrasp.evaluate.refer import _batches
from vlgrasp.langgrasp.predictor import load_module

ROOT = Path(__file__).resolve().parents[1]


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ckpt", type=Path, required=True, help="a train.py checkpoint")
    p.add_argument("--data", type=Path, default=ROOT / "data/generated/demo",
                   help="a template-phrased synthetic dataset root (holds refcoco/)")
    p.add_argument("--run", type=Path, default=ROOT / "runs/heldout_words",
                   help="folder for the rephrased test splits")
    p.add_argument("--min-count", type=int, default=15,
                   help="words in fewer queries are not listed (default 15)")
    p.add_argument("--out", type=Path, help="result file (default results/heldout_words.json)")
    args = p.parse_args(argv)
    if not args.ckpt.is_file():
        p.error(f"--ckpt {args.ckpt}: no such file")
    if not (args.data / "refcoco").is_dir():
        p.error(f"--data {args.data}: no refcoco/ folder (run make demo, or python -m "
                "vlgrasp.data.synthetic)")
    if _phrasing(args.data) != "template":
        p.error(f"--data {args.data}: its sentences are in the {_phrasing(args.data)!r} "
                "grammar; the held-out pairs are rephrased from template sentences")
    if args.min_count < 1:
        p.error("--min-count must be at least 1")
    return args


@torch.no_grad()
def query_hits(module, root: Path, split: str) -> list[tuple[str, str, bool]]:
    """(image path, sentence, grounded right) per query of `split`, in the dataset's order,
    through the query path (`evaluate_batch`)."""
    ds = SceneQueryDataset(root, "synthetic", "unc", split)
    rows = []
    for batch in _batches(ds, 8):
        res = module.evaluate_batch(batch, grasps=False)
        pred, gt = res["box_xywh"].cpu().numpy(), batch["box_xywh"].numpy()
        for i, sentence in enumerate(batch["sentences"]):
            image = batch["image_paths"][int(batch["image_index"][i])]
            rows.append((Path(image).name, sentence, grounding_hit(pred[i], gt[i])))
    return rows


def paired(template: list, heldout: list, split: str) -> list[tuple[str, bool, bool]]:
    """(held-out sentence, template hit, held-out hit) per referent; the two lists must be the
    same queries (the rephrasing keeps images and order)."""
    if len(template) != len(heldout) or any(
            t[0] != h[0] for t, h in zip(template, heldout, strict=True)):
        raise RuntimeError(f"{split}: the held-out queries are not the template ones in order")
    return [(h[1], t[2], h[2]) for t, h in zip(template, heldout, strict=True)]


def _accuracies(n: int, template_hits: int, heldout_hits: int) -> dict:
    return {"n": n, "template_acc": round(template_hits / n, 3),
            "heldout_acc": round(heldout_hits / n, 3)}


def by_word(pairs: list, min_count: int) -> list[dict]:
    """Per held-out word in ≥ `min_count` queries: n, accuracies, `gap` (template − held-out
    accuracy) and lost; the largest gap first (a frequent function word loses many queries
    without being the cause, so the count of lost queries alone would rank it first)."""
    tally = defaultdict(lambda: [0, 0, 0, 0])  # n, template hits, held-out hits, lost
    for sentence, t_hit, h_hit in pairs:
        for w in set(words_of(sentence)):
            c = tally[w]
            c[0] += 1
            c[1] += t_hit
            c[2] += h_hit
            c[3] += t_hit and not h_hit
    rows = [{"word": w, **_accuracies(n, t, h), "gap": round((t - h) / n, 3), "lost": lost}
            for w, (n, t, h, lost) in tally.items() if n >= min_count]
    return sorted(rows, key=lambda r: (-r["gap"], -r["n"], r["word"]))


def by_unknown(pairs: list, vocabulary) -> dict:
    """Held-out and template accuracy by how many words of the held-out sentence the training
    vocabulary lacks (keys "0" … "4", "5+"); empty without a recorded vocabulary."""
    if vocabulary is None:
        return {}
    groups = defaultdict(lambda: [0, 0, 0])
    for sentence, t_hit, h_hit in pairs:
        k = sum(w not in vocabulary for w in words_of(sentence))
        g = groups["5+" if k >= 5 else str(k)]
        g[0], g[1], g[2] = g[0] + 1, g[1] + t_hit, g[2] + h_hit
    return {k: _accuracies(*g) for k, g in sorted(groups.items())}


def main(argv=None) -> int:
    args = parse_args(argv)
    view = args.run / "test_heldout"
    rephrase_dataset(args.data, view, "heldout", linked=GROUNDING_ONLY)
    module = load_module(args.ckpt).eval()
    pairs, splits = [], {}
    for split in EVAL_SPLITS:
        p = paired(query_hits(module, args.data / "refcoco", split),
                   query_hits(module, view / "refcoco", split), split)
        s = splits[split] = _accuracies(len(p), sum(t for _, t, _ in p), sum(h for *_, h in p))
        print(f"[heldout_words] {split}: template {s['template_acc']:.3f}  "
              f"held-out {s['heldout_acc']:.3f}  ({s['n']} queries)", flush=True)
        pairs += p
    words = by_word(pairs, args.min_count)
    for r in words[:15]:
        print(f"[heldout_words] {r['word']:>12s}  n {r['n']:4d}  template {r['template_acc']:.2f}"
              f"  held-out {r['heldout_acc']:.2f}  lost {r['lost']}", flush=True)
    payload = {"settings": {"ckpt": str(args.ckpt), "data": str(args.data),
                            "min_count": args.min_count},
               "splits": splits,
               "by_unknown_words": by_unknown(pairs, module.confidence.vocabulary),
               "by_word": words}
    path = write_result("heldout_words", payload, args.out)
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
