"""Drawing helpers: boxes, grasp rectangles and captions on RGB images, and contact sheets.

Pure functions on numpy images (H, W, 3) uint8 RGB; OpenCV does the drawing.  Grasp rectangles
follow docs/design.md (x, y, θ, w, h); the jaw edges (across the axis) are drawn thicker, as the
grasp literature draws them, so the closing direction is visible.
"""

from __future__ import annotations

import cv2
import numpy as np

from vlgrasp.core.geometry import rects_to_corners

GREEN = (40, 200, 60)
RED = (230, 40, 40)
YELLOW = (250, 220, 30)
WHITE = (255, 255, 255)


def draw_box(rgb: np.ndarray, box_xywh, color=GREEN, thickness: int = 1) -> np.ndarray:
    """A copy of `rgb` with the COCO box drawn."""
    out = rgb.copy()
    x, y, w, h = (int(round(v)) for v in box_xywh)
    cv2.rectangle(out, (x, y), (x + w - 1, y + h - 1), color, thickness)
    return out


def draw_grasps(rgb: np.ndarray, rects, color=RED, jaw_color=YELLOW) -> np.ndarray:
    """A copy of `rgb` with grasp rectangles (N, 5) drawn; the jaws in `jaw_color`."""
    out = rgb.copy()
    for c in rects_to_corners(np.asarray(rects, dtype=float).reshape(-1, 5)):
        p = np.round(c).astype(np.int32)
        cv2.line(out, tuple(p[0]), tuple(p[1]), color, 1, cv2.LINE_AA)
        cv2.line(out, tuple(p[2]), tuple(p[3]), color, 1, cv2.LINE_AA)
        cv2.line(out, tuple(p[1]), tuple(p[2]), jaw_color, 2, cv2.LINE_AA)
        cv2.line(out, tuple(p[3]), tuple(p[0]), jaw_color, 2, cv2.LINE_AA)
    return out


def caption(rgb: np.ndarray, lines: list[str], width: int | None = None) -> np.ndarray:
    """`rgb` above a white band holding `lines` of text (wrapped to the image width)."""
    width = width or rgb.shape[1]
    scale = 0.35
    wrapped: list[str] = []
    for line in lines:
        words, cur = line.split(), ""
        for w in words:
            trial = f"{cur} {w}".strip()
            if cv2.getTextSize(trial, cv2.FONT_HERSHEY_SIMPLEX, scale, 1)[0][0] > width - 6:
                wrapped.append(cur)
                cur = w
            else:
                cur = trial
        wrapped.append(cur)
    band = np.full((12 * len(wrapped) + 4, rgb.shape[1], 3), 255, dtype=np.uint8)
    for i, text in enumerate(wrapped):
        cv2.putText(band, text, (3, 12 * i + 11), cv2.FONT_HERSHEY_SIMPLEX, scale, (0, 0, 0), 1,
                    cv2.LINE_AA)
    return np.concatenate([rgb, band], axis=0)


def contact_sheet(tiles: list[np.ndarray], columns: int = 4, pad: int = 4) -> np.ndarray:
    """Tiles of any heights (same width) in a grid, top-aligned, on white."""
    if not tiles:
        raise ValueError("contact_sheet needs at least one tile")
    w = max(t.shape[1] for t in tiles)
    rows = [tiles[i:i + columns] for i in range(0, len(tiles), columns)]
    out_rows = []
    for row in rows:
        h = max(t.shape[0] for t in row)
        canvas = np.full((h + pad, columns * (w + pad) + pad, 3), 255, dtype=np.uint8)
        for j, t in enumerate(row):
            x = pad + j * (w + pad)
            canvas[:t.shape[0], x:x + t.shape[1]] = t
        out_rows.append(canvas)
    return np.concatenate(out_rows, axis=0)
