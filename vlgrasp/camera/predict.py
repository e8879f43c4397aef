"""One real camera frame through the predictor: fitted to the model's input, answered, and the
answer given back in the frame's pixels and, with intrinsics, as metric grasps.

`predict_frame(predictor, frame, text)` fits the frame (`vlgrasp.camera.fit`: the given
crop, else the workspace mask's bounding box, else the whole frame), asks
`Predictor.predict` for grasps inside the referred box and the workspace (never in the
padding), maps the box and grasps back to frame pixels, keeps only grasps whose frame pixel is
inside the box and the workspace mask (a nearest-pixel resize can move a mask's edge by a
pixel), and adds each grasp's metric pose in the camera frame (`vlgrasp.camera.intrinsics`)
and, with depth and intrinsics, its gripper clearance against the fitted table and whatever
stands on it (`vlgrasp.camera.clearance`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.camera.clearance import frame_clearance
from vlgrasp.camera.fit import DEFAULT_SIDE, fit_frame, mask_bbox
from vlgrasp.camera.intrinsics import Intrinsics, metric_grasp

__all__ = ["CameraFrame", "predict_frame"]


@dataclass(frozen=True)
class CameraFrame:
    """A camera's observation: `rgb` (H, W, 3) uint8, `depth` (H, W) float32 metres or None,
    `intrinsics` or None, `workspace` (H, W) bool or None (grasps outside it are dropped)."""

    rgb: np.ndarray
    depth: np.ndarray | None = None
    intrinsics: Intrinsics | None = None
    workspace: np.ndarray | None = None

    def __post_init__(self):
        H, W = self.rgb.shape[:2]
        for name, image in (("depth", self.depth), ("workspace mask", self.workspace)):
            if image is not None and image.shape[:2] != (H, W):
                raise ValueError(f"image is {W}x{H} but {name} is {image.shape[1]}x"
                                 f"{image.shape[0]}: they must match")
        if self.workspace is not None and not self.workspace.any():
            raise ValueError("the workspace mask has no pixel set")


def _inside(box_xywh: list[float], x: float, y: float) -> bool:
    bx, by, bw, bh = box_xywh
    return bx <= x <= bx + bw and by <= y <= by + bh


def _in_mask(mask: np.ndarray | None, x: float, y: float) -> bool:
    if mask is None:
        return True
    H, W = mask.shape
    col, row = int(round(x)), int(round(y))
    return 0 <= col < W and 0 <= row < H and bool(mask[row, col])


def _rounded(grasp: dict) -> dict:
    out = {k: round(grasp[k], 2) for k in ("x", "y", "width")}
    return {**grasp, **out, "theta": round(grasp["theta"], 4),
            "quality": round(grasp["quality"], 4)}


def predict_frame(predictor, frame: CameraFrame, text: str, top_n: int = 1,
                  side: int = DEFAULT_SIDE, crop: tuple[int, int, int, int] | None = None
                  ) -> dict:
    """`Predictor.predict` on `frame` fitted to a `side` px input; returns its answer in frame
    px: `box` [x, y, w, h], `grasps` (at most `top_n`, best first, each inside `box` and the
    workspace, with `pose` (the metric grasp, or None without intrinsics or depth there),
    `clearance` (`frame_clearance`'s, or None without both) and `input` (the grasp in the
    model's input px)), `grasp` (the first or None), `no_grasp`
    (None, or why there is no grasp), `dropped_outside_workspace`, `fit`
    (`FrameFit.as_dict`), `input_box`, and the predictor's confidence keys."""
    H, W = frame.rgb.shape[:2]
    if crop is None and frame.workspace is not None:
        crop = mask_bbox(frame.workspace)
    fit = fit_frame(W, H, side, crop)
    rgb = fit.apply(frame.rgb)
    depth = fit.apply(frame.depth, nearest=True) if frame.depth is not None else None
    region = fit.valid()  # (H_in, W_in) bool
    if frame.workspace is not None:
        region &= fit.apply(frame.workspace.astype(np.uint8), nearest=True) > 0
    res = predictor.predict(rgb, depth, text, top_n=top_n, region=region, digits=None)
    box = fit.box_to_frame(res["box"])
    grasps, dropped = [], 0
    for g in res["grasps"]:
        mapped = fit.grasp_to_frame(g)
        if not _inside(box, mapped["x"], mapped["y"]):
            continue  # cannot happen by construction (`FrameFit`), kept as the contract
        if not _in_mask(frame.workspace, mapped["x"], mapped["y"]):
            dropped += 1
            continue
        pose = (metric_grasp(mapped, frame.depth, frame.intrinsics)
                if frame.intrinsics is not None and frame.depth is not None else None)
        grasps.append({**_rounded(mapped), "pose": pose, "input": _rounded(g)})
    checks = (frame_clearance(frame.depth, frame.intrinsics, grasps)
              if frame.intrinsics is not None and frame.depth is not None else [None] * len(grasps))
    for g, check in zip(grasps, checks, strict=True):
        g["clearance"] = check
    no_grasp = res["no_grasp"]
    if frame.depth is not None and not grasps:
        where = " and the workspace mask" if frame.workspace is not None else ""
        no_grasp = f"no grasp found inside the box {[round(v, 2) for v in box]}{where}"
    return {**res, "box": [round(v, 2) for v in box],
            "input_box": [round(v, 2) for v in res["box"]], "grasps": grasps,
            "grasp": grasps[0] if grasps else None, "no_grasp": no_grasp,
            "dropped_outside_workspace": dropped, "fit": fit.as_dict()}
