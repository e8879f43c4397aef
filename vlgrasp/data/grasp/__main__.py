"""`python -m vlgrasp.data.grasp --dataset cornell|jacquard --root R --mode image|object
[--kind kfold|holdout] [--folds K] [--test-fraction F] [--seed S] [--object-map Z] [--no-shuffle]
--out FILE`: write a seeded grasp-benchmark split as a JSON index file (`splits.make_split`)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from vlgrasp.core.arguments import OneLineParser
from vlgrasp.data.grasp.splits import (
    DATASETS,
    MODES,
    add_split_options,
    make_split,
    write_split,
)


def build_parser() -> argparse.ArgumentParser:
    p = OneLineParser(
        prog="python -m vlgrasp.data.grasp",
        description="Write a seeded train/test split of a Cornell or Jacquard root as a JSON "
                    "index file (schema vlgrasp.grasp_split/1), so that a training or "
                    "evaluation run can be repeated exactly. Folds never split a group: an "
                    "image (--mode image) or an object (--mode object; Cornell reads "
                    "processedData/z.txt, Jacquard uses the object folder).",
        epilog="example: python -m vlgrasp.data.grasp --dataset cornell --root R "
               "--mode object --folds 5 --seed 0 --out splits/cornell_object.json")
    p.add_argument("--dataset", required=True, choices=DATASETS)
    p.add_argument("--root", required=True, type=Path, help="the dataset's root folder")
    p.add_argument("--mode", required=True, choices=MODES,
                   help="image-wise or object-wise folds")
    add_split_options(p, kind_flag="--kind")
    p.add_argument("--no-shuffle", action="store_true",
                   help="keep sorted order (GR-ConvNet's unshuffled split: the last groups "
                        "are the holdout test set)")
    p.add_argument("--out", required=True, type=Path, help="index file to write (JSON)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        split = make_split(args.dataset, args.root, args.mode, args.kind, args.folds,
                           args.seed, args.test_fraction, not args.no_shuffle, args.object_map)
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    write_split(args.out, split)
    sizes = "/".join(str(len(f)) for f in split["folds"])
    print(f"{args.out}: {split['dataset']} {split['mode']}-wise {split['kind']}, "
          f"{split['n_samples']} images in {split['n_groups']} groups, test fold sizes {sizes}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
