"""`vlgrasp predict --ckpt C --rgb a.png --depth a.tiff --text "…"` → one JSON object:
the referred box [x, y, w, h] px, the grasp (x, y, θ, width px, quality) and timing."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from vlgrasp.core.precision import add_precision_argument, precision_from_args


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ckpt", required=True, type=Path, help="checkpoint of train.py")
    p.add_argument("--rgb", required=True, type=Path, help="RGB image (PNG/JPEG)")
    p.add_argument("--depth", type=Path, default=None,
                   help="depth image, float32 TIFF in metres (omit for the box only)")
    p.add_argument("--text", required=True, help="the instruction")
    p.add_argument("--top", type=int, default=1, help="how many grasps to list")
    add_precision_argument(p)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from vlgrasp.data.datasets.image_io import read_depth, read_rgb
    from vlgrasp.langgrasp.predictor import CheckpointError, load_predictor

    try:
        predictor = load_predictor(args.ckpt, bf16=precision_from_args(args).bf16)
        rgb = read_rgb(args.rgb)
        depth = read_depth(args.depth) if args.depth else None
        result = predictor.predict(rgb, depth, args.text, top_n=args.top)
    except (CheckpointError, ValueError, FileNotFoundError) as exc:
        print(f"vlgrasp predict: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0
