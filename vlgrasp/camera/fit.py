"""A camera frame of any resolution fitted to the model's input, and the answers mapped back.

The model learnt from 224 px table-top images. A frame (e.g. 1280×720) is cropped to the part
of interest — a given rectangle, else the workspace mask's bounding box, else the whole frame —
scaled so that its longer side is `side` px (aspect kept: a stretched image would bend grasp
angles), and padded on the right and bottom to a multiple of `multiple` px by repeating its
edge. `FrameFit` keeps the crop and the two scale factors, maps images into the input and
points, lengths, angles and boxes back to frame pixels; its `valid` mask says which input
pixels came from the frame (grasps are looked for there only, never in the padding).

Pixel centres sit at integer coordinates (`vlgrasp.core.geometry`), so input pixel `i` maps to
frame coordinate `x0 + (i + 0.5) / s - 0.5` (OpenCV's resize grid); boxes map the same way, so a
point inside a box stays inside it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

DEFAULT_SIDE = 224  # the demo model's training images
DEFAULT_MULTIPLE = 32  # every network's stride divides it

__all__ = ["DEFAULT_SIDE", "FrameFit", "fit_frame", "mask_bbox", "parse_crop"]


def mask_bbox(mask: np.ndarray) -> tuple[int, int, int, int] | None:
    """(x, y, w, h) px of the non-zero pixels of an (H, W) mask; None when it has none."""
    rows, cols = np.nonzero(mask)
    if not rows.size:
        return None
    return int(cols.min()), int(rows.min()), int(cols.max() - cols.min() + 1), \
        int(rows.max() - rows.min() + 1)


def parse_crop(text: str) -> tuple[int, int, int, int]:
    """`x,y,w,h` frame px → a crop tuple; ValueError saying the expected form."""
    try:
        x, y, w, h = (int(v) for v in text.split(","))
    except ValueError:
        raise ValueError(f"crop {text!r}: give x,y,w,h in whole frame pixels") from None
    return x, y, w, h


@dataclass(frozen=True)
class FrameFit:
    """The crop `crop` (x0, y0, w, h) frame px, scaled by `sx`, `sy` (input px per frame px)
    into `resized` (W, H) px, padded to `size` (W, H) px: the model's input."""

    frame: tuple[int, int]  # (W, H) of the frame
    crop: tuple[int, int, int, int]
    resized: tuple[int, int]
    size: tuple[int, int]

    @property
    def sx(self) -> float:
        return self.resized[0] / self.crop[2]

    @property
    def sy(self) -> float:
        return self.resized[1] / self.crop[3]

    def apply(self, image: np.ndarray, nearest: bool = False) -> np.ndarray:
        """An (H, W[, C]) frame-sized image → the (H_in, W_in[, C]) input image: cropped,
        resized (nearest for depth and masks, so invalid pixels stay invalid; area or linear
        for colour) and edge-padded."""
        if image.shape[:2] != (self.frame[1], self.frame[0]):
            raise ValueError(f"image is {image.shape[1]}x{image.shape[0]} but the frame is "
                             f"{self.frame[0]}x{self.frame[1]}: they must match")
        x0, y0, w, h = self.crop
        part = np.ascontiguousarray(image[y0:y0 + h, x0:x0 + w])
        shrink = self.sx < 1
        mode = cv2.INTER_NEAREST if nearest else (cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)
        out = cv2.resize(part, self.resized, interpolation=mode)
        pad_x, pad_y = self.size[0] - self.resized[0], self.size[1] - self.resized[1]
        return cv2.copyMakeBorder(out, 0, pad_y, 0, pad_x, cv2.BORDER_REPLICATE)

    def valid(self) -> np.ndarray:
        """(H_in, W_in) bool: the input pixels that come from the frame (not padding)."""
        out = np.zeros((self.size[1], self.size[0]), dtype=bool)
        out[:self.resized[1], :self.resized[0]] = True
        return out

    def to_frame(self, x: float, y: float) -> tuple[float, float]:
        """Input pixel coordinates → frame pixel coordinates."""
        return (self.crop[0] + (x + 0.5) / self.sx - 0.5,
                self.crop[1] + (y + 0.5) / self.sy - 0.5)

    def box_to_frame(self, box_xywh) -> list[float]:
        """An input [x, y, w, h] px box → the frame's, clipped to the crop's edges (half a
        pixel beyond its outer pixel centres, where every mapped input pixel lies)."""
        x, y, w, h = (float(v) for v in box_xywh)
        (x0, y0), (x1, y1) = self.to_frame(x, y), self.to_frame(x + w, y + h)
        lo_x, lo_y = self.crop[0] - 0.5, self.crop[1] - 0.5
        hi_x, hi_y = lo_x + self.crop[2], lo_y + self.crop[3]
        x0, x1 = min(max(x0, lo_x), hi_x), min(max(x1, lo_x), hi_x)
        y0, y1 = min(max(y0, lo_y), hi_y), min(max(y1, lo_y), hi_y)
        return [x0, y0, x1 - x0, y1 - y0]

    def grasp_to_frame(self, grasp: dict) -> dict:
        """A grasp {x, y, theta, width, …} in input px → the same grasp in frame px: its
        centre mapped, its axis (cos θ, -sin θ) and opening scaled by 1 / (sx, sy)."""
        x, y = self.to_frame(grasp["x"], grasp["y"])
        t = float(grasp["theta"])
        dx, dy = math.cos(t) / self.sx, -math.sin(t) / self.sy  # one input px along the axis
        theta = math.atan2(-dy, dx)
        theta = (theta + math.pi / 2) % math.pi - math.pi / 2  # [-π/2, π/2)
        return {**grasp, "x": x, "y": y, "theta": theta,
                "width": float(grasp["width"]) * math.hypot(dx, dy)}

    def as_dict(self) -> dict:
        return {"frame": list(self.frame), "crop": list(self.crop), "input": list(self.size),
                "scale": [round(self.sx, 6), round(self.sy, 6)]}


def fit_frame(width: int, height: int, side: int = DEFAULT_SIDE,
              crop: tuple[int, int, int, int] | None = None,
              multiple: int = DEFAULT_MULTIPLE) -> FrameFit:
    """How a `width` × `height` frame becomes the model's input: `crop` (x, y, w, h) frame px
    (None: the whole frame) scaled so its longer side is `side` px, then padded to a multiple
    of `multiple`. ValueError naming the crop when it leaves the frame or is empty."""
    if side < multiple:
        raise ValueError(f"the input side must be at least {multiple} px, got {side}")
    x0, y0, w, h = crop if crop is not None else (0, 0, width, height)
    if w < 1 or h < 1 or x0 < 0 or y0 < 0 or x0 + w > width or y0 + h > height:
        raise ValueError(f"crop {x0},{y0},{w},{h} must be a non-empty rectangle inside the "
                         f"{width}x{height} frame")
    s = side / max(w, h)
    resized = (max(1, round(w * s)), max(1, round(h * s)))
    size = tuple(-(-v // multiple) * multiple for v in resized)
    return FrameFit((width, height), (x0, y0, w, h), resized, size)
