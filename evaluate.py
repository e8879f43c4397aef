"""Evaluate a Language-Grasp checkpoint with the protocols 002 reports.

    python evaluate.py grounding --ckpt C --data-root R --dataset D --split-by unc --split S
    python evaluate.py grasp --ckpt C --dataset jacquard|cornell --root R
    python evaluate.py refgrasp --ckpt C --data-root R --dataset D --split S

Each prints one JSON object as its last output, writes `metrics.json` and pictures to `--out`.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("TRANSFORMERS_OFFLINE", "1")


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ckpt", required=True, help="Lightning checkpoint of train.py")
    p.add_argument("--out", type=Path, default=None, help="folder for metrics.json and PNGs")
    p.add_argument("--bf16", action="store_true", help="bf16 autocast (faster on AMX CPUs)")
    p.add_argument("--pictures", type=int, default=6, help="queries to draw (0: none)")


def _refer_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--data-root", required=True, type=Path,
                   help="holds <dataset>/refs(<split-by>).p and <dataset>/instances.json")
    p.add_argument("--dataset", default="synthetic",
                   help="synthetic | refcoco | refcoco+ | refcocog")
    p.add_argument("--split-by", default="unc", help="unc | umd | google")
    p.add_argument("--split", required=True, help="e.g. val, testA, testB, novel, test")
    p.add_argument("--iou", type=float, default=0.5, help="IoU threshold of a correct box")
    p.add_argument("--strict", action="store_true",
                   help="correct when IoU > threshold (002's wording) instead of ≥")


def build_parser() -> argparse.ArgumentParser:
    from vlgrasp.cli import OneLineParser

    parser = OneLineParser(prog="evaluate.py", description=__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for name, text in (("grounding", "referring-box accuracy (IoU ≥ 0.5) and mean IoU"),
                       ("refgrasp", "grasp on the referred object (J@1 = accuracy)")):
        p = sub.add_parser(name, help=text, description=text)
        _common(p)
        _refer_args(p)
    p = sub.add_parser("grasp", help="rectangle metric J@1 / J@5",
                       description="Rectangle metric (angle < 30°, Jaccard > 0.25) J@1 and J@5. "
                       "jacquard / cornell: label-free (whole image, resized); synthetic: the "
                       "decoder given each referred object's true box.")
    _common(p)
    p.add_argument("--dataset", required=True, help="jacquard | cornell | synthetic")
    p.add_argument("--root", type=Path, help="dataset root (jacquard / cornell)")
    p.add_argument("--data-root", type=Path, help="RefCOCO-layout root (synthetic)")
    p.add_argument("--split", default="testA", help="split of the synthetic layout")
    p.add_argument("--size", type=int, default=224, help="network input side (px)")
    return parser


def _write(out: Path | None, metrics: dict) -> None:
    from vlgrasp.io import atomic_write_json

    if out is not None:
        atomic_write_json(out / "metrics.json", metrics, indent=2)


def _refer(args, module) -> dict:
    from vlgrasp.evaluation import evaluate_refer
    from vlgrasp.pictures import draw_queries

    metrics, samples = evaluate_refer(module, args.data_root, args.dataset, args.split_by,
                                      args.split, pictures=args.pictures, bf16=args.bf16,
                                      iou_threshold=args.iou, strict=args.strict)
    if args.out is not None and samples:
        metrics["pictures"] = str(draw_queries(module, samples, args.out / "queries.png"))
    return metrics


def run(args) -> dict:
    from vlgrasp.inference import load_module

    module = load_module(args.ckpt)
    if args.command == "grounding":
        m = _refer(args, module)
        result = {**m["grounding"], "ms_per_query": m["ms_per_query"], "split": args.split}
    elif args.command == "refgrasp":
        m = _refer(args, module)
        if "refgrasp" not in m:
            raise ValueError(f"{args.data_root}: split {args.split!r} has no depth or grasps")
        result = {**m["refgrasp"], "split": args.split}
    else:
        result = _grasp(args, module)
    _write(args.out, result)
    return result


def _grasp(args, module) -> dict:
    from vlgrasp.evaluation import evaluate_grasp_images, evaluate_refer

    if args.dataset == "synthetic":
        if args.data_root is None:
            raise ValueError("--dataset synthetic needs --data-root")
        m, _ = evaluate_refer(module, args.data_root, "synthetic", "unc", args.split,
                              bf16=args.bf16)
        return {**m["grasp"], "mode": "true box", "split": args.split}
    if args.root is None:
        raise ValueError(f"--dataset {args.dataset} needs --root")
    if args.dataset == "jacquard":
        from vlgrasp.data.jacquard import JacquardDataset as D
    elif args.dataset == "cornell":
        from vlgrasp.data.cornell import CornellDataset as D
    else:
        raise ValueError(f"unknown grasp dataset {args.dataset!r}: jacquard, cornell, synthetic")
    result = evaluate_grasp_images(module, D(args.root), size=args.size, bf16=args.bf16)
    return {**result, "mode": "label-free (whole image)", "dataset": args.dataset}


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        result = run(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"evaluate.py {args.command}: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
