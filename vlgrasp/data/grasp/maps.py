"""Ground-truth grasp heatmaps (Q, cos 2θ, sin 2θ, W) drawn the way GR-ConvNet draws them.

Each ground-truth rectangle ``(x, y, theta, w, h)`` (docs/design.md conventions) paints its *centre
region* — the same rectangle shrunk along the grasp axis to ``w / shrink`` with the full jaw size
``h`` — into four maps:

* ``quality`` 1 inside, 0 elsewhere;
* ``cos2`` / ``sin2`` ``cos 2θ`` / ``sin 2θ`` inside, 0 elsewhere (the doubled angle makes the
  π-periodic grasp angle continuous; the post-processor recovers ``θ = atan2(sin2, cos2) / 2``);
* ``width`` ``w / width_scale`` inside, clipped to [0, 1], 0 elsewhere.

Pixels are filled when cv2's polygon rasteriser covers them (sub-pixel corners, boundary pixels
included). Where rectangles overlap, the LATER rectangle in the input wins all four maps — every
pixel describes exactly one grasp, never a blend of two angles.
"""

from __future__ import annotations

import cv2
import numpy as np

from vlgrasp.core.geometry import corners_to_rects, rects_to_corners

__all__ = ["draw_grasp_maps", "resize_rects", "MAP_KEYS"]

MAP_KEYS = ("quality", "cos2", "sin2", "width")
_SHIFT = 4  # cv2 fixed-point fraction bits: corners keep 1/16-px precision


def _as_rects(rects) -> np.ndarray:
    r = np.asarray(rects, dtype=np.float64)
    if r.size == 0:
        return np.zeros((0, 5))
    if r.ndim == 1:
        r = r[None]
    if r.ndim != 2 or r.shape[1] != 5:
        raise ValueError(f"grasp rectangles must be (N, 5) (x, y, theta, w, h), got {r.shape}")
    if not np.isfinite(r).all():
        raise ValueError("grasp rectangles contain NaN or inf; drop them at the file boundary")
    return r


def _label_map(rects: np.ndarray, shape: tuple[int, int], shrink: float) -> np.ndarray:
    """``(H, W)`` int32: index + 1 of the last rectangle covering each pixel, 0 for none."""
    labels = np.zeros(shape, dtype=np.int32)  # (H, W)
    centre = rects.copy()
    centre[:, 3] /= shrink
    corners = rects_to_corners(centre)  # (N, 4, 2)
    fixed = np.round(corners * (1 << _SHIFT)).astype(np.int32)  # (N, 4, 2)
    for i, poly in enumerate(fixed):
        # A zero-area polygon would rasterise as a line; a grasp of no size paints nothing.
        if rects[i, 3] <= 0 or rects[i, 4] <= 0:
            continue
        cv2.fillPoly(labels, [poly], int(i + 1), lineType=cv2.LINE_8, shift=_SHIFT)
    return labels


def draw_grasp_maps(rects, shape: tuple[int, int], width_scale: float = 150.0,
                    shrink: float = 3.0) -> dict[str, np.ndarray]:
    """Training targets for the grasp decoder.

    Args:
        rects: ``(N, 5)`` grasp rectangles ``(x, y, theta, w, h)``, px and rad; ``N`` may be 0.
            Rectangles with ``w <= 0`` or ``h <= 0`` paint nothing; NaN/inf raise ``ValueError``.
        shape: ``(H, W)`` of the maps.
        width_scale: opening (px) that maps to ``width == 1`` (150 px in Language-Grasp).
        shrink: the centre region's length along the grasp axis is ``w / shrink`` (GR-ConvNet: 3).

    Returns:
        ``{"quality", "cos2", "sin2", "width"}``, each float32 ``(H, W)``; overlaps: later wins.
    """
    if shrink <= 0 or width_scale <= 0:
        raise ValueError(f"shrink and width_scale must be > 0, got {shrink}, {width_scale}")
    height, width = (int(s) for s in shape)
    r = _as_rects(rects)
    labels = _label_map(r, (height, width), shrink)  # (H, W)
    # Look-up tables indexed by label: entry 0 is the background.
    quality = np.concatenate([[0.0], np.ones(len(r))])
    cos2 = np.concatenate([[0.0], np.cos(2 * r[:, 2])])
    sin2 = np.concatenate([[0.0], np.sin(2 * r[:, 2])])
    opening = np.concatenate([[0.0], np.clip(r[:, 3] / width_scale, 0.0, 1.0)])
    tables = dict(zip(MAP_KEYS, (quality, cos2, sin2, opening), strict=True))
    return {k: t.astype(np.float32)[labels] for k, t in tables.items()}  # each (H, W)


def resize_rects(rects, sx: float, sy: float, half_pixel: bool = False) -> np.ndarray:
    """Rectangles of an image resized by ``sx`` (columns) and ``sy`` (rows) → ``(N, 5)``.

    The corners are scaled and refitted with :func:`vlgrasp.core.geometry.corners_to_rects`, so an
    anisotropic scale turns θ correctly (e.g. 45° under ``sx = 2, sy = 1`` becomes
    ``atan(1/2)``); ``w`` is the scaled grasp-axis edge and ``h`` the scaled jaw edge's length
    (the scaled shape is a parallelogram; its edges are kept, not its height).

    ``half_pixel=False`` scales coordinates plainly, ``x' = sx * x`` (GR-ConvNet's habit).
    ``half_pixel=True`` uses ``x' = sx * (x + 0.5) - 0.5``, the exact match of ``cv2.resize``
    when pixel centres sit at integer coordinates (docs/design.md).
    """
    if not (sx > 0 and sy > 0):
        raise ValueError(f"resize_rects: scale factors must be > 0, got sx={sx}, sy={sy}")
    r = _as_rects(rects)
    if len(r) == 0:
        return np.zeros((0, 5))
    scale = np.array([sx, sy], dtype=np.float64)
    offset = 0.5 * (scale - 1.0) if half_pixel else np.zeros(2)
    corners = rects_to_corners(r) * scale + offset  # (N, 4, 2)
    return corners_to_rects(corners)
