"""Geometric augmentation of grasp samples: RGB, depth and rectangles moved together.

Frames. A transform is a 3×3 homogeneous affine ``T_out_in`` that maps a pixel ``(x, y, 1)`` of
the input image (x = column, y = row, origin top-left, pixel centres at integer coordinates —
OpenCV's and :mod:`vlgrasp.core.geometry`'s convention) to the output image. Compose with ``@``:
``T_c_a = T_c_b @ T_b_a``. Angles are positive ANTICLOCKWISE as seen on screen, the sign of the
grasp angle θ, so rotating a sample by φ turns every rectangle's θ into ``wrap(θ + φ)``.

Rectangles move through their corners (:func:`transform_rects`), so rotation, zoom, crop and flip
share one code path and θ always comes back wrapped to [-π/2, π/2). A crop window is given by
its pixel edges: ``side`` input pixels from ``left`` map onto ``out_side`` output pixels (the
``cv2.resize`` convention), so a crop is exact at any scale.

The augmentations follow the grasp literature: GR-ConvNet / GG-CNN rotate by a random quarter
turn about the crop centre and zoom by a factor in [0.5, 1.0] (a window of ``zoom * side``
stretched to the output); a horizontal flip is optional (default off). Pixels that come from
outside the input are filled with 0 — for depth that is "invalid", which
:func:`vlgrasp.data.transforms.inpaint_depth` fills later.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from vlgrasp.core.geometry import corners_to_rects, rects_to_corners

__all__ = ["translation", "rotation_about", "scale_about", "horizontal_flip", "window_transform",
           "resize_transform", "clamped_window", "grasp_centre", "map_pixels", "transform_rects",
           "warp_image", "augment_sample", "random_transform"]


def translation(dx: float, dy: float) -> np.ndarray:
    """``T`` moving every pixel by ``(dx, dy)``."""
    return np.array([[1.0, 0.0, dx], [0.0, 1.0, dy], [0.0, 0.0, 1.0]])


def rotation_about(centre_xy, angle_rad: float) -> np.ndarray:
    """``T`` turning the image ANTICLOCKWISE on screen by ``angle_rad`` about ``centre_xy``.

    In y-down pixels that is ``x' = c·x + s·y``, ``y' = -s·x + c·y`` about the centre (the
    matrix of ``cv2.getRotationMatrix2D`` with a positive angle).
    """
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    cx, cy = (float(v) for v in centre_xy)
    return translation(cx, cy) @ R @ translation(-cx, -cy)


def scale_about(centre_xy, factor: float) -> np.ndarray:
    """``T`` scaling distances from ``centre_xy`` by ``factor`` (> 1 enlarges)."""
    cx, cy = (float(v) for v in centre_xy)
    S = np.diag([float(factor), float(factor), 1.0])
    return translation(cx, cy) @ S @ translation(-cx, -cy)


def horizontal_flip(width: int) -> np.ndarray:
    """``T`` mirroring an image ``width`` pixels wide left–right: ``x' = width - 1 - x``."""
    return np.array([[-1.0, 0.0, width - 1.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])


def window_transform(left: float, top: float, side: float, out_side: int) -> np.ndarray:
    """``T_out_in`` of the square window ``side`` pixels wide whose first pixel is column
    ``left``, row ``top``, stretched onto ``out_side`` pixels: ``x' = s (x - left + ½) - ½``
    with ``s = out_side / side`` (pixel edges map onto pixel edges)."""
    s = out_side / float(side)
    return translation(-0.5, -0.5) @ np.diag([s, s, 1.0]) @ translation(0.5 - left, 0.5 - top)


def resize_transform(image_hw: tuple[int, int], out_side: int) -> np.ndarray:
    """``T_out_in`` of stretching a whole ``(H, W)`` image onto ``out_side``² (anisotropic when
    H ≠ W; rectangles then come back as the nearest rectangle through their corners)."""
    h, w = image_hw
    sx, sy = out_side / float(w), out_side / float(h)
    return translation(-0.5, -0.5) @ np.diag([sx, sy, 1.0]) @ translation(0.5, 0.5)


def clamped_window(centre_xy, side: int, image_hw: tuple[int, int]) -> tuple[int, int]:
    """``(left, top)`` of a ``side``-pixel window centred on the integer-truncated
    ``centre_xy`` and shifted to lie inside the image where it fits (GR-ConvNet's
    ``_get_crop_attrs``: ``left = max(0, min(cx - side // 2, W - side))``)."""
    h, w = image_hw
    cx, cy = (int(v) for v in centre_xy)
    return max(0, min(cx - side // 2, w - side)), max(0, min(cy - side // 2, h - side))


def grasp_centre(rects) -> np.ndarray:
    """``(x, y)`` mean of all rectangles' corners (= mean of their centres). Needs ≥ 1 rect."""
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 5)
    if not len(r):
        raise ValueError("grasp_centre needs at least one rectangle")
    return r[:, :2].mean(axis=0)


def map_pixels(T_out_in, xy) -> np.ndarray:
    """``(..., 2)`` pixel coordinates of the input → the output's."""
    p = np.asarray(xy, dtype=np.float64)
    T = np.asarray(T_out_in, dtype=np.float64)
    return p @ T[:2, :2].T + T[:2, 2]


def transform_rects(rects, T_out_in) -> np.ndarray:
    """``(N, 5)`` rectangles of the input → the output's (θ wrapped to [-π/2, π/2)).

    The four corners are mapped and read back with :func:`corners_to_rects`, so the first edge
    stays along the grasp axis under any rotation, scale, crop or mirror.
    """
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 5)
    if not len(r):
        return np.zeros((0, 5))
    return corners_to_rects(map_pixels(T_out_in, rects_to_corners(r)))


def warp_image(image: np.ndarray, T_out_in, out_hw: tuple[int, int], nearest: bool = False,
               fill: float = 0.0) -> np.ndarray:
    """``image`` (H, W) or (H, W, C) resampled into an ``out_hw`` output through ``T_out_in``
    (bilinear, or nearest neighbour); pixels from outside the input get ``fill``."""
    flags = cv2.INTER_NEAREST if nearest else cv2.INTER_LINEAR
    M = np.asarray(T_out_in, dtype=np.float64)[:2]
    h, w = out_hw
    return cv2.warpAffine(image, M, (int(w), int(h)), flags=flags,
                          borderMode=cv2.BORDER_CONSTANT, borderValue=fill)


def augment_sample(rgb: np.ndarray | None, depth: np.ndarray | None, rects, T_out_in,
                   out_side: int) -> dict:
    """One sample moved by ``T_out_in`` into an ``out_side``² image.

    Returns ``rgb`` (bilinear; None if not given), ``depth`` (float32 m, nearest neighbour so no
    depth is invented across an object edge; None if not given), ``grasps`` (rects whose centre
    lands inside the output) and ``kept`` (bool mask over the input rects).
    """
    out = (out_side, out_side)
    moved = transform_rects(rects, T_out_in)
    kept = ((moved[:, 0] >= -0.5) & (moved[:, 0] < out_side - 0.5)
            & (moved[:, 1] >= -0.5) & (moved[:, 1] < out_side - 0.5))
    result = {"grasps": moved[kept], "kept": kept, "rgb": None, "depth": None}
    if rgb is not None:
        result["rgb"] = warp_image(rgb, T_out_in, out)
    if depth is not None:
        result["depth"] = warp_image(np.asarray(depth, dtype=np.float32), T_out_in, out,
                                     nearest=True)
    return result


def random_transform(rng: np.random.Generator, centre_xy, side: int, out_side: int,
                     rotation: str = "quarter", zoom: tuple[float, float] = (0.5, 1.0),
                     flip: bool = False) -> tuple[np.ndarray, dict]:
    """A random ``T_out_in`` and its parameters ``{angle, zoom, flip}``.

    The sample is turned by ``angle`` about ``centre_xy`` (``rotation``: ``"quarter"`` = one of
    0, π/2, π, 3π/2 as GR-ConvNet; ``"uniform"`` = any angle in [-π, π); ``"none"``), then a
    window of ``zoom * side`` pixels around the centre (zoom drawn uniformly from ``zoom``) is
    stretched onto ``out_side``, then mirrored left–right with probability ½ when ``flip``.
    """
    if rotation == "quarter":
        angle = float(rng.integers(4)) * math.pi / 2
    elif rotation == "uniform":
        angle = float(rng.uniform(-math.pi, math.pi))
    elif rotation == "none":
        angle = 0.0
    else:
        raise ValueError(f"rotation must be 'quarter', 'uniform' or 'none', got {rotation!r}")
    lo, hi = zoom
    if not 0 < lo <= hi:
        raise ValueError(f"zoom range must satisfy 0 < low <= high, got {zoom}")
    factor = float(rng.uniform(lo, hi))
    mirrored = bool(flip and rng.random() < 0.5)
    cx, cy = (float(v) for v in centre_xy)
    window = factor * side
    T = window_transform(cx + 0.5 - window / 2, cy + 0.5 - window / 2, window, out_side)
    T = T @ rotation_about((cx, cy), angle)
    if mirrored:
        T = horizontal_flip(out_side) @ T
    return T, {"angle": angle, "zoom": factor, "flip": mirrored}
