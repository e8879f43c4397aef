"""The Cornell / Jacquard part of ``evaluate.py grasp``: arguments, test-fold selection, metric
options, and the Language-Grasp paper's results tables (VI and VII).

    python evaluate.py grasp --dataset cornell --root R --split-mode object --fold 0 --ckpt C
    python evaluate.py grasp --dataset jacquard --root R --split-mode object --ckpt C

Without ``--split-mode`` every image of the root is scored (no table: a table needs held-out
images). With it, the split is read from ``--split-file`` (checked against the root) or made
from ``--folds`` / ``--split-kind`` / ``--seed`` exactly as ``python -m
vlgrasp.data.grasp`` makes it, and saved to ``<out>/split.json``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from vlgrasp.core.precision import precision_from_args
from vlgrasp.data.datasets.cornell import DEPTH_SOURCES
from vlgrasp.data.datasets.jacquard import DEPTH_KINDS as JACQUARD_DEPTHS
from vlgrasp.data.grasp.splits import (
    MODES,
    add_split_options,
    check_split,
    fold_keys,
    load_split,
    make_split,
    sample_key,
    write_split,
)
from vlgrasp.langgrasp.evaluate.grasp_benchmark import INPUT_MODES, evaluate_grasp_benchmark

__all__ = ["add_benchmark_args", "metric_options", "select_split", "run_benchmark"]


def add_benchmark_args(p: argparse.ArgumentParser) -> None:
    """The input-mode, split and metric options of the grasp subcommand."""
    g = p.add_argument_group("input mode (cornell / jacquard)")
    g.add_argument("--mode", choices=INPUT_MODES, default="label-free",
                   help="label-free: whole image resized to --size (default); center-crop: a "
                        "--crop square at the image centre (label-free); gt-center-crop: "
                        "GR-ConvNet-compatible crop centred on the ground-truth grasps — it "
                        "USES THE LABELS AT TEST TIME (the output JSON says so)")
    g.add_argument("--crop", type=int, default=None,
                   help="crop side in image pixels (default --size; clipped to the image)")
    g.add_argument("--cornell-depth", choices=DEPTH_SOURCES, default="tiff",
                   help="cornell depth: tiff = d.tiff, each point's range as GR-ConvNet "
                        "derives it, holes inpainted (default; falls back to the point "
                        "cloud); pcd = the same from the point cloud; pcd-planar = each "
                        "point's camera z through the synthetic export's fixed camera pose "
                        "(vlgrasp.data.datasets.cornell_frames.SYNTHETIC_T_ROBOT_CAM; Cornell's "
                        "points are robot-frame and its camera pose is not published, so "
                        "this is for the synthetic export only)")
    g.add_argument("--jacquard-depth", choices=tuple(JACQUARD_DEPTHS), default="perfect",
                   help="jacquard depth: perfect = the rendered depth (default, GR-ConvNet's); "
                        "stereo = the simulated stereo camera's (unmatched pixels inpainted)")
    s = p.add_argument_group("test fold (cornell / jacquard)")
    s.add_argument("--split-mode", choices=MODES, default=None,
                   help="score the test fold of an image-wise or object-wise split "
                        "(default: every image, no split)")
    s.add_argument("--fold", type=int, default=0, help="test fold index (default 0)")
    s.add_argument("--split-file", type=Path, default=None,
                   help="index file of python -m vlgrasp.data.grasp (checked against "
                        "--root); default: make the split from the options below")
    add_split_options(s, kind_flag="--split-kind")
    m = p.add_argument_group("rectangle metric")
    m.add_argument("--angle-threshold", type=float, default=30.0,
                   help="degrees; correct when the angle difference is below it (default 30)")
    m.add_argument("--iou-threshold", type=float, default=0.25,
                   help="correct when the rectangle IoU exceeds it (default 0.25)")
    m.add_argument("--angle-inclusive", action="store_true",
                   help="count an angle difference equal to the threshold as correct (≤)")
    m.add_argument("--iou-inclusive", action="store_true",
                   help="count an IoU equal to the threshold as correct (≥)")


def metric_options(args) -> dict:
    """Keyword arguments of :func:`vlgrasp.langgrasp.evaluate.metrics.rectangle_match` from the
    parsed flags."""
    return {"angle_threshold_deg": args.angle_threshold, "iou_threshold": args.iou_threshold,
            "angle_strict": not args.angle_inclusive, "iou_strict": not args.iou_inclusive}


def _dataset(name: str, root: Path, cornell_depth: str = "tiff",
             jacquard_depth: str = "perfect"):
    if name == "jacquard":
        from vlgrasp.data.datasets.jacquard import JacquardDataset

        return JacquardDataset(root, depth=jacquard_depth)
    if name == "cornell":
        from vlgrasp.data.datasets.cornell import CornellDataset
        from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_T_ROBOT_CAM

        planar = cornell_depth == "pcd-planar"
        return CornellDataset(root, depth=cornell_depth,
                              T_robot_cam=SYNTHETIC_T_ROBOT_CAM if planar else None)
    raise ValueError(f"unknown grasp dataset {name!r}: jacquard, cornell, synthetic")


def select_split(args) -> tuple[dict, list[str]]:
    """``(split, test keys)`` for the parsed arguments. Raises ValueError for a fold beyond the
    split, an index file made for another root, dataset or mode; FileNotFoundError for a
    missing root file or z.txt."""
    if args.split_file is not None:
        split = load_split(args.split_file)
        check_split(split, args.dataset, args.root, args.split_mode, args.object_map,
                    name=f"index file {args.split_file}")
    else:
        split = make_split(args.dataset, args.root, args.split_mode, args.split_kind,
                           args.folds, args.seed, args.test_fraction,
                           object_map=args.object_map)
    return split, fold_keys(split, args.fold)[1]


def _split_desc(split: dict, fold: int) -> str:
    seed = split.get("seed", "?")
    if split["kind"] == "holdout":
        share = round(100 * (1 - (split.get("test_fraction") or 0.1)))
        return f"{split['mode']}-wise {share}/{100 - share} holdout, seed {seed}"
    return f"{split['mode']}-wise fold {fold} of {split['k']}, seed {seed}"


def _write_table(args, split: dict, result: dict) -> list[str]:
    from vlgrasp.langgrasp.evaluate.tables import cornell_table, jacquard_table, write_table

    desc = _split_desc(split, args.fold)
    if args.dataset == "cornell":
        table, stem = cornell_table(result, split["mode"], desc), "table_vi_cornell"
    else:
        table, stem = jacquard_table(result, desc), "table_vii_jacquard"
    return [str(p) for p in write_table(table, args.out, stem, digits=2)]


def run_benchmark(args, module) -> dict:
    """Score the checkpoint's grasp decoder on ``--root`` (all images, or the test fold).

    Returns the metrics dict of :func:`evaluate_grasp_benchmark` plus ``dataset``,
    ``thresholds``, ``rule`` (the rectangle rule scored, beside GR-ConvNet's), the depth kind
    read and, with a split, ``split`` (mode, kind, fold, k, seed, n_test, file) and ``tables``
    (paths written under ``--out``).
    """
    if args.root is None:
        raise ValueError(f"--dataset {args.dataset} needs --root")
    data = _dataset(args.dataset, args.root, args.cornell_depth, args.jacquard_depth)
    split = None
    indices = None
    if args.split_mode is None and args.split_file is None and args.fold != 0:
        raise ValueError(f"--fold {args.fold} needs --split-mode or --split-file")
    if args.split_mode is not None or args.split_file is not None:
        split, test = select_split(args)
        where = {sample_key(args.dataset, s): i for i, s in enumerate(data.samples)}
        indices = [where[k] for k in test]
    options = metric_options(args)
    result = evaluate_grasp_benchmark(module, data, indices, mode=args.mode, size=args.size,
                                      crop=args.crop,
                                      bf16=precision_from_args(args).bf16, **options)
    from vlgrasp.langgrasp.evaluate.tables import metric_note

    result.update(dataset=args.dataset, thresholds=options, rule=metric_note(options))
    if args.dataset == "cornell":
        result["cornell_depth"] = args.cornell_depth
    if args.dataset == "jacquard":
        result["jacquard_depth"] = args.jacquard_depth
    if split is None:
        return result
    result["split"] = {"mode": split["mode"], "kind": split["kind"], "fold": args.fold,
                       "k": split["k"], "seed": split.get("seed"), "n_test": len(indices),
                       "file": str(args.split_file) if args.split_file else None}
    if args.out is not None:
        if args.split_file is None:
            result["split"]["file"] = str(write_split(args.out / "split.json", split))
        result["tables"] = _write_table(args, split, result)
    return result
