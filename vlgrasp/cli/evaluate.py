"""Evaluate a Language-Grasp checkpoint with the protocols its paper reports (`vlgrasp evaluate` and
`python evaluate.py` are this command).

    python evaluate.py grounding --ckpt C --data-root R --dataset D --split-by unc --split S
    python evaluate.py grounding --ckpt C --config configs/refcoco.yaml --split testA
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

from vlgrasp.core.precision import add_precision_argument, precision_from_args  # noqa: E402


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ckpt", required=True, help="Lightning checkpoint of train.py")
    p.add_argument("--out", type=Path, default=None, help="folder for metrics.json and PNGs")
    add_precision_argument(p)
    p.add_argument("--pictures", type=int, default=6, help="queries to draw (0: none)")
    p.add_argument("--normalise", action=argparse.BooleanOptionalAction, default=True,
                   help="read each sentence into the generator's words first "
                        "(vlgrasp.langgrasp.normalise); --no-normalise: as typed")


def _refer_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--config", type=Path, default=None,
                   help="a train.py YAML: its data section gives data_root, dataset, "
                        "split_by, source, index_root, image_root (flags override it)")
    p.add_argument("--data-root", type=Path, default=None,
                   help="holds <dataset>/refs(<split-by>).p and <dataset>/instances.json "
                        "(flickr30k: Annotations/, Sentences/; pth: the images)")
    p.add_argument("--dataset", default=None,
                   help="synthetic | refcoco | refcoco+ | refcocog | flickr30k "
                        "(default: the config's, else synthetic)")
    p.add_argument("--split-by", default=None, help="unc | umd | google (default: unc)")
    p.add_argument("--source", default=None,
                   help="native (the dataset's files) | pth (TransVG <ds>_<split>.pth)")
    p.add_argument("--index-root", type=Path, default=None, help="folder of the pth indices")
    p.add_argument("--split", required=True, help="e.g. val, testA, testB, novel, test")
    p.add_argument("--iou", type=float, default=0.5, help="IoU threshold of a correct box")
    p.add_argument("--strict", action="store_true",
                   help="correct when IoU > threshold (the Language-Grasp paper's wording) "
                        "instead of ≥")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The subcommands (grounding, refgrasp, grasp) and their arguments, onto `parser`."""
    from vlgrasp.core.arguments import OneLineParser

    sub = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)
    for name, text in (("grounding", "referring-box accuracy (IoU ≥ 0.5) and mean IoU"),
                       ("refgrasp", "grasp on the referred object (J@1 = accuracy)")):
        p = sub.add_parser(name, help=text, description=text)
        _common(p)
        _refer_args(p)
    p = sub.add_parser("grasp", help="rectangle metric J@1 / J@5",
                       description="Rectangle metric (default: angle < 30°, Jaccard > 0.25) "
                       "J@1, J@5 and ms per image. jacquard / cornell: --mode label-free "
                       "(whole image resized; default), center-crop, or gt-center-crop "
                       "(GR-ConvNet-compatible, uses the labels at test time); with "
                       "--split-mode, the test fold only, and the Language-Grasp paper's "
                       "Table VI / VII with published numbers beside ours under --out. "
                       "synthetic: the decoder given each referred object's true box.")
    _common(p)
    p.add_argument("--dataset", required=True, help="jacquard | cornell | synthetic")
    p.add_argument("--root", type=Path, help="dataset root (jacquard / cornell)")
    p.add_argument("--data-root", type=Path, help="RefCOCO-layout root (synthetic)")
    p.add_argument("--split", default="testA", help="split of the synthetic layout")
    p.add_argument("--size", type=int, default=224, help="network input side (px)")
    from vlgrasp.langgrasp.evaluate.grasp_cli import add_benchmark_args

    add_benchmark_args(p)


def build_parser(prog: str = "evaluate.py") -> argparse.ArgumentParser:
    from vlgrasp.core.arguments import OneLineParser

    parser = OneLineParser(prog=prog, description=__doc__,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return parser


def _write(out: Path | None, metrics: dict) -> None:
    from vlgrasp.core.io import atomic_write_json

    if out is not None:
        atomic_write_json(out / "metrics.json", metrics, indent=2)


def _refer(args, module) -> dict:
    from vlgrasp.langgrasp.evaluate.data_config import resolve_data
    from vlgrasp.langgrasp.evaluate.pictures import draw_queries
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer

    data = resolve_data(args)
    args.data_root, args.dataset, args.split_by = data.pop("data_root"), \
        data.pop("dataset"), data.pop("split_by")
    metrics, samples = evaluate_refer(module, args.data_root, args.dataset, args.split_by,
                                      args.split, pictures=args.pictures,
                                      bf16=precision_from_args(args).bf16,
                                      iou_threshold=args.iou, strict=args.strict,
                                      data_options={**data, "cache_images": False})
    # The pictures show the grasp maps, which need depth: RGB-only benchmarks get none.
    samples = [s for s in samples if s["depth_path"] is not None]
    if args.out is not None and samples:
        metrics["pictures"] = str(draw_queries(module, samples, args.out / "queries.png"))
    return metrics


def evaluate(args) -> dict:
    """The metrics of the subcommand `args.command` (also written to `args.out`)."""
    from vlgrasp.langgrasp.predictor import load_module

    module = load_module(args.ckpt, normalise=args.normalise)
    if args.command == "grounding":
        m = _refer(args, module)
        result = {**m["grounding"], "ms_per_query": m["ms_per_query"], "split": args.split,
                  "dataset": args.dataset, "split_by": args.split_by,
                  "normalise": args.normalise,
                  **_breakdowns(m, "grounding")}
        if args.out is not None:
            result["table"] = _grounding_table(args, result)
    elif args.command == "refgrasp":
        m = _refer(args, module)
        if "refgrasp" not in m:
            raise ValueError(f"{args.data_root}: split {args.split!r} has no depth or grasps")
        result = {**m["refgrasp"], "split": args.split, **_breakdowns(m, "refgrasp")}
    else:
        result = _grasp(args, module)
    _write(args.out, result)
    return result


def _breakdowns(metrics: dict, key: str) -> dict:
    """`by_category` / `by_expression` of `evaluate_refer`'s `metrics`, each group reduced to
    the command's own figures (`key`: grounding, grasp or refgrasp); absent groups left out."""
    out = {}
    for name in ("by_category", "by_expression"):
        groups = {g: v[key] for g, v in metrics.get(name, {}).items() if key in v}
        if groups:
            out[name] = groups
    return out


def _grounding_table(args, result: dict) -> str | None:
    """Our accuracy into the Language-Grasp paper's Table II / III (or the synthetic table) under
    --out."""
    from vlgrasp.langgrasp.evaluate.tables import record_result

    paths = record_result(args.out, args.dataset, args.split_by, args.split, result["acc"],
                          str(args.ckpt))
    return None if paths is None else str(paths[0])


def _grasp(args, module) -> dict:
    from vlgrasp.langgrasp.evaluate.grasp_cli import run_benchmark
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer

    if args.dataset == "synthetic":
        if args.data_root is None:
            raise ValueError("--dataset synthetic needs --data-root")
        m, _ = evaluate_refer(module, args.data_root, "synthetic", "unc", args.split,
                              bf16=precision_from_args(args).bf16)
        return {**m["grasp"], "mode": "true box", "split": args.split,
                **_breakdowns(m, "grasp")}
    return run_benchmark(args, module)


def run(args, prog: str = "vlgrasp evaluate") -> int:
    """Evaluate, print the metrics as one JSON line; exit status 2 with a one-line error."""
    try:
        result = evaluate(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"{prog} {args.command}: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0

