"""`vlgrasp predict [--ckpt C] --rgb a.png [--depth d.png --depth-scale 0.001] --text "…"` → one
JSON object: the referred box [x, y, w, h] px, the grasps (x, y, θ, width px, quality) inside
it, and timing; with `--intrinsics`, each grasp's metric pose in the camera frame and its
gripper clearance (mm, and whether the Panda hand collides) against the table fitted from the
depth and whatever stands on it (`vlgrasp.camera.clearance`).  Without
`--ckpt`: the demo's checkpoint when `make demo` has run, else the shipped weights
(`vlgrasp.weights.resolve`); which ones is said on stderr.

A frame of any resolution is fitted to the model's input and the answer mapped back to the
frame's pixels (`vlgrasp.camera.predict`). Depth is a float TIFF in metres or an
integer image with `--depth-scale` (metres per unit); depth that cannot be metres is refused
(`vlgrasp.camera.depth`). `--workspace-mask` keeps grasps on its set pixels. `--out DIR`
writes `DIR/prediction.json` (what is printed) and `DIR/prediction.png` (the box, the grasps and
their fingers' footprints on the frame: magenta where the hand collides).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from vlgrasp.camera.fit import DEFAULT_SIDE
from vlgrasp.core.precision import add_precision_argument, precision_from_args

PICTURE = "prediction.png"
ANSWER = "prediction.json"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--ckpt", type=Path, default=None,
                   help="checkpoint of train.py (default: runs/demo/train/checkpoints/last.ckpt "
                   "when present, else the shipped weights)")
    p.add_argument("--rgb", required=True, type=Path, help="RGB image (PNG/JPEG), any size")
    p.add_argument("--depth", type=Path, default=None,
                   help="depth image of the same size: float TIFF in metres, or an integer "
                   "PNG with --depth-scale (omit for the box only)")
    p.add_argument("--depth-scale", type=float, default=None, metavar="M",
                   help="metres per depth unit (a RealSense uint16 PNG: 0.001)")
    p.add_argument("--intrinsics", default=None, metavar="FX,FY,CX,CY|FILE.json",
                   help="the camera's intrinsics (px), or a JSON file of fx, fy, cx, cy or K: "
                   "each grasp also as a metric pose in the camera frame, with its gripper "
                   "clearance against the table fitted from the depth")
    p.add_argument("--workspace-mask", type=Path, default=None,
                   help="PNG, non-zero where grasps may lie (others are dropped); its bounding "
                   "box is the part of the frame the model sees unless --crop")
    p.add_argument("--crop", default=None, metavar="X,Y,W,H",
                   help="the part of the frame the model sees (default: the workspace mask's "
                   "bounding box, else the whole frame)")
    p.add_argument("--input-size", type=int, default=DEFAULT_SIDE,
                   help="the model input's longer side, px (the demo model learnt at 224)")
    p.add_argument("--text", required=True, help="the instruction")
    p.add_argument("--top", type=int, default=1, help="how many grasps to list")
    p.add_argument("--out", type=Path, default=None,
                   help=f"folder for {ANSWER} and {PICTURE}")
    add_precision_argument(p)


def _frame(args):
    """The CameraFrame the arguments name (ValueError / FileNotFoundError naming the file)."""
    from vlgrasp.camera.depth import read_metric_depth
    from vlgrasp.camera.intrinsics import parse_intrinsics
    from vlgrasp.camera.predict import CameraFrame
    from vlgrasp.data.datasets.image_io import read_mask, read_rgb

    rgb = read_rgb(args.rgb)
    depth = read_metric_depth(args.depth, args.depth_scale) if args.depth else None
    if depth is None and args.depth_scale is not None:
        raise ValueError("--depth-scale goes with --depth")
    workspace = None
    if args.workspace_mask is not None:
        mask = read_mask(args.workspace_mask)
        workspace = (mask if mask.ndim == 2 else mask.max(axis=2)) > 0
    intrinsics = parse_intrinsics(args.intrinsics) if args.intrinsics else None
    try:
        return CameraFrame(rgb, depth, intrinsics, workspace)
    except ValueError as e:
        raise ValueError(f"{args.rgb}: {e}") from None


def _write(out: Path, frame, result: dict) -> None:
    """`prediction.json` and `prediction.png` under `out` (atomic each)."""
    import cv2

    from vlgrasp.camera.picture import draw_prediction
    from vlgrasp.core.io import atomic_write_bytes, atomic_write_json

    fx = frame.intrinsics.fx if frame.intrinsics is not None else None
    picture = draw_prediction(frame.rgb, result, frame.workspace, fx)
    ok, png = cv2.imencode(".png", cv2.cvtColor(picture, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError(f"{out / PICTURE}: could not encode the picture")
    atomic_write_bytes(out / PICTURE, png.tobytes())
    atomic_write_json(out / ANSWER, result, indent=2)


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    from vlgrasp.camera.fit import parse_crop
    from vlgrasp.camera.predict import predict_frame
    from vlgrasp.langgrasp.predictor import CheckpointError, load_predictor
    from vlgrasp.weights.resolve import resolve_checkpoint, say_weights

    try:
        frame = _frame(args)
        crop = parse_crop(args.crop) if args.crop else None
        ckpt, weights = resolve_checkpoint(args.ckpt)
        say_weights("vlgrasp predict", "weights", weights)
        predictor = load_predictor(ckpt, bf16=precision_from_args(args).bf16)
        result = predict_frame(predictor, frame, args.text, top_n=args.top,
                               side=args.input_size, crop=crop)
        if args.out is not None:
            result["picture"] = str(args.out / PICTURE)
            _write(args.out, frame, result)
    except (CheckpointError, ValueError, FileNotFoundError) as exc:
        print(f"vlgrasp predict: error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(result))
    return 0
