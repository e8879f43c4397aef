"""Image and depth preparation shared by training, evaluation and inference.

RGB → normalised (3, H, W) float (ImageNet statistics, as DETR's backbone expects).
Depth → (1, H, W) float: invalid pixels (NaN, ±inf, ≤ 0) are inpainted the way the grasp
literature does (OpenCV Telea on the valid neighbourhood) and counted, then the depth is
taken relative to the supporting plane (`vlgrasp.data.support_plane`: the table, fitted in
inverse depth, so a tilted camera's table is flat too) and scaled, so the decoder sees heights
above the table, whatever the camera's distance and tilt.
"""

from __future__ import annotations

import cv2
import numpy as np
import torch

from vlgrasp.data.support_plane import height_above_plane

MEAN = np.array([0.485, 0.456, 0.406], dtype=np.float32)
STD = np.array([0.229, 0.224, 0.225], dtype=np.float32)
DEPTH_SCALE = 0.05  # m per unit: objects a few cm tall map to about -1
DEPTH_CLIP = 4.0


def rgb_to_tensor(rgb: np.ndarray) -> torch.Tensor:
    """(H, W, 3) uint8 RGB → (3, H, W) float32, normalised."""
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an (H, W, 3) uint8 RGB image, got {rgb.shape} {rgb.dtype}")
    x = (rgb.astype(np.float32) / 255.0 - MEAN) / STD
    return torch.from_numpy(x.transpose(2, 0, 1).copy())


def inpaint_depth(depth: np.ndarray) -> tuple[np.ndarray, int]:
    """(H, W) metres with invalid pixels filled from their neighbours; and how many were filled.

    Raises ValueError when no pixel is valid (nothing to fill from).
    """
    depth = np.asarray(depth, dtype=np.float32)
    bad = ~np.isfinite(depth) | (depth <= 0)
    n_bad = int(bad.sum())
    if n_bad == 0:
        return depth, 0
    if n_bad == depth.size:
        raise ValueError("depth image has no valid pixel (all NaN, inf or ≤ 0)")
    good = depth[~bad]
    lo, hi = float(good.min()), float(good.max())
    span = max(hi - lo, 1e-6)
    scaled = np.where(bad, 0.0, (depth - lo) / span).astype(np.float32)
    filled = cv2.inpaint(scaled, bad.astype(np.uint8), 3, cv2.INPAINT_TELEA)
    # Telea on float images can overshoot (below 0 near flying pixels of stereo depth): a
    # filled pixel stays within the valid pixels' range, so every depth stays > 0.
    filled = np.clip(filled, 0.0, 1.0)
    out = np.where(bad, filled * span + lo, depth).astype(np.float32)
    return out, n_bad


def depth_to_tensor(depth: np.ndarray) -> tuple[torch.Tensor, int]:
    """(H, W) metres → ((1, H, W) normalised float32, number of inpainted pixels)."""
    depth, n_bad = inpaint_depth(depth)
    # Negative above the table (nearer the camera), 0 on it, as the decoder was trained.
    centred = -height_above_plane(depth) / DEPTH_SCALE
    x = np.clip(centred, -DEPTH_CLIP, DEPTH_CLIP).astype(np.float32)
    return torch.from_numpy(x)[None], n_bad


def check_pair(rgb: np.ndarray, depth: np.ndarray) -> None:
    """An RGB image and its depth must have the same size."""
    if rgb.shape[:2] != depth.shape[:2]:
        raise ValueError(f"image is {rgb.shape[1]}x{rgb.shape[0]} but depth is "
                         f"{depth.shape[1]}x{depth.shape[0]}: they must match")
