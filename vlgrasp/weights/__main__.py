"""`python -m vlgrasp.weights`: export a trained run as the package's shipped weights, or
re-score the shipped weights against their record.

    python -m vlgrasp.weights --run runs/weights [--commit SHA]   # export (replaces the folder)
    python -m vlgrasp.weights --check                              # re-score the shipped set

Export reads the run folder of `python -m demo --run RUN`: RUN/train/checkpoints/last.ckpt,
RUN/teaching/appearance.pt and RUN/summary.json (each overridable), writes the trained tensors
(no MiniLM: it comes from its package) as safetensors with record.json — SHA-256 and size of
each file, the model config, the dataset settings and seed, the training commit, the run's
scores and the re-score split's scores with their Wilson 95 % intervals — and replaces the
weights folder whole.  --check regenerates the re-score split from the record, scores the
shipped weights (their SHA-256 checked first) and exits 1 when a score leaves its interval.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

from vlgrasp.core.exported.record import MODEL_FILE, SHIPPED_DIR

DEFAULT_RUN = Path("runs/weights")
TRAIN_CONFIG = Path("configs/demo.yaml")
DATASET_CONFIG = Path("configs/dataset_demo.yaml")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m vlgrasp.weights", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--run", type=Path, default=DEFAULT_RUN,
                   help=f"run folder of `python -m demo --run RUN` (default {DEFAULT_RUN})")
    p.add_argument("--ckpt", type=Path, help="Lightning checkpoint (default "
                   "RUN/train/checkpoints/last.ckpt)")
    p.add_argument("--appearance", type=Path,
                   help="appearance network .pt (default RUN/teaching/appearance.pt)")
    p.add_argument("--summary", type=Path, help="the run's summary.json (default "
                   "RUN/summary.json): the scores the record reports")
    p.add_argument("--commit", help="git commit the run was trained at (default: the one "
                   "summary.json names)")
    p.add_argument("--train-config", type=Path, help="the training YAML (default "
                   f"RUN/demo.rebased.yaml when present, else {TRAIN_CONFIG})")
    p.add_argument("--dataset", type=Path, help="generator settings of the training data: "
                   "its manifest.json or a dataset YAML (default: the manifest of the dataset "
                   f"summary.json names, else {DATASET_CONFIG})")
    p.add_argument("--out", type=Path, default=SHIPPED_DIR,
                   help="weights folder to replace (default: the package's shipped one)")
    p.add_argument("--work", type=Path, help="folder for the re-score split (default: a "
                   "temporary folder)")
    p.add_argument("--check", action="store_true",
                   help="re-score the weights in --out against their record; no export")
    return p


def _source(args):
    from vlgrasp.core.io import read_json
    from vlgrasp.weights.export import ExportError, ExportSource, commit_of

    summary = args.summary or args.run / "summary.json"
    if not summary.is_file():
        raise ExportError(f"{summary}: no such file (the run's summary)")
    data = read_json(summary)
    rebased = args.run / f"{TRAIN_CONFIG.stem}.rebased.yaml"
    train_config = args.train_config or (rebased if rebased.is_file() else TRAIN_CONFIG)
    dataset = args.dataset
    if dataset is None:
        manifest = Path((data.get("dataset") or {}).get("dir", "")) / "manifest.json"
        dataset = manifest if manifest.is_file() else DATASET_CONFIG
    return ExportSource(
        checkpoint=args.ckpt or args.run / "train" / "checkpoints" / "last.ckpt",
        appearance=args.appearance or args.run / "teaching" / "appearance.pt",
        summary=summary, commit=args.commit or commit_of(data) or "",
        train_config=train_config if train_config.is_file() else None,
        dataset=dataset if dataset.is_file() else None)


def _say(text: str) -> None:
    print(f"[weights] {text}", file=sys.stderr, flush=True)


def check(folder: Path, work: Path) -> int:
    """Re-score the weights in `folder` on their recorded split: 0 when every score lies in
    its interval, 1 otherwise."""
    from vlgrasp.weights.rescore import rescore

    scores, bad = rescore(folder / MODEL_FILE, work)
    for name, s in scores.items():
        _say(f"{name:18s} {s['rate']:.4f} ({s['k']}/{s['n']})"
             + (f"  OUTSIDE: {bad[name]}" if name in bad else ""))
    _say("all scores inside their intervals" if not bad else f"{len(bad)} score(s) moved")
    return 1 if bad else 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from vlgrasp.core.exported.record import WeightsError
    from vlgrasp.weights.export import ExportError, export_weights

    with tempfile.TemporaryDirectory(prefix="vlgrasp-rescore-") as tmp:
        work = args.work or Path(tmp) / "split"
        try:
            if args.check:
                return check(args.out, work)
            record = export_weights(_source(args), args.out, work, log=_say)
        except (ExportError, WeightsError, ValueError) as exc:
            print(f"python -m vlgrasp.weights: error: {exc}", file=sys.stderr)
            return 2
    size = sum(f["bytes"] for f in record["files"].values())
    _say(f"wrote {args.out}: {size / 1e6:.2f} MB in "
         + ", ".join(f"{n} {f['bytes'] / 1e6:.2f} MB" for n, f in record["files"].items()))
    for name, s in record["rescore"]["scores"].items():
        lo, hi = record["rescore"]["intervals"][name]
        f32 = record["rescore"]["float32_scores"][name]["rate"]
        _say(f"{name:18s} {s['rate']:.4f} [{lo:.4f}, {hi:.4f}]  float32 {f32:.4f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
