"""A pinhole camera's intrinsics, read from the command line, and a planar image grasp as a
metric grasp in the camera frame.

Frames: the camera is OpenCV's (x right, y down, z forward, metres; `vlgrasp.core.geometry`).
A planar grasp `(x, y, θ, w)` px (θ anticlockwise in the image: its axis runs along
`(cos θ, -sin θ)` in y-down pixels) becomes `centre_m` (the back-projected centre at the depth
seen there), `approach` (along the optical axis, +z: the planar grasp's top-down reading),
`axis` (the fingers' closing direction), `R_cam_grasp` (columns: axis, approach × axis,
approach) and `opening_m` (the opening `w` px at that depth).
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

DEPTH_WINDOW = 2  # px: the grasp centre's depth is the median of the valid (2r + 1)² window

__all__ = ["Intrinsics", "depth_at", "metric_grasp", "parse_intrinsics"]


@dataclass(frozen=True)
class Intrinsics:
    """Focal lengths `fx`, `fy` and principal point `cx`, `cy`, px."""

    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self):
        values = (self.fx, self.fy, self.cx, self.cy)
        if not all(math.isfinite(v) for v in values) or self.fx <= 0 or self.fy <= 0:
            raise ValueError(f"intrinsics need finite fx, fy > 0 and cx, cy; got {values}")

    @property
    def K(self) -> np.ndarray:
        """(3, 3) camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    @classmethod
    def from_matrix(cls, K) -> Intrinsics:
        K = np.asarray(K, dtype=np.float64)
        if K.shape != (3, 3):
            raise ValueError(f"a camera matrix is (3, 3), got {K.shape}")
        return cls(float(K[0, 0]), float(K[1, 1]), float(K[0, 2]), float(K[1, 2]))

    def as_dict(self) -> dict:
        return {"fx": self.fx, "fy": self.fy, "cx": self.cx, "cy": self.cy}


def _from_json(path: Path) -> Intrinsics:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: line {e.lineno}: invalid JSON: {e.msg}") from e
    if isinstance(data, dict) and all(k in data for k in ("fx", "fy", "cx", "cy")):
        return Intrinsics(*(float(data[k]) for k in ("fx", "fy", "cx", "cy")))
    for key in ("K", "intrinsic_matrix", "camera_matrix"):
        if isinstance(data, dict) and key in data:
            return Intrinsics.from_matrix(data[key])
    raise ValueError(f"{path}: intrinsics JSON needs fx, fy, cx, cy or a 3x3 K "
                     "(or intrinsic_matrix / camera_matrix)")


def parse_intrinsics(text: str | os.PathLike) -> Intrinsics:
    """`fx,fy,cx,cy` px, or the path of a JSON file holding `fx`, `fy`, `cx`, `cy` or a 3x3
    `K` (`intrinsic_matrix`, `camera_matrix`); ValueError saying which form was expected."""
    path = Path(text)
    if path.suffix.lower() == ".json" or path.is_file():
        if not path.is_file():
            raise ValueError(f"{path}: intrinsics file not found")
        return _from_json(path)
    parts = str(text).split(",")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 4:
        raise ValueError(f"intrinsics {text!r}: give fx,fy,cx,cy (px) or a JSON file")
    return Intrinsics(*values)


def depth_at(depth_m: np.ndarray, x: float, y: float, radius: int = DEPTH_WINDOW
             ) -> float | None:
    """The median valid depth (m) of the (H, W) `depth_m` in the window around pixel
    (x, y); None when the window holds no valid (finite, > 0) pixel or lies off the image."""
    H, W = depth_m.shape
    col, row = int(round(x)), int(round(y))
    if not (0 <= col < W and 0 <= row < H):
        return None
    window = depth_m[max(row - radius, 0):row + radius + 1, max(col - radius, 0):col + radius + 1]
    good = window[np.isfinite(window) & (window > 0)]
    return float(np.median(good)) if good.size else None


def metric_grasp(grasp: dict, depth_m: np.ndarray, intrinsics: Intrinsics) -> dict | None:
    """A planar grasp {x, y, theta, width} (px of `depth_m`, (H, W) metres) → its metric grasp
    in the camera frame (see the module docstring); None when no depth is seen at its
    centre."""
    z = depth_at(depth_m, grasp["x"], grasp["y"])
    if z is None:
        return None
    k = intrinsics
    u, v, t = float(grasp["x"]), float(grasp["y"]), float(grasp["theta"])
    centre = np.array([(u - k.cx) * z / k.fx, (v - k.cy) * z / k.fy, z])  # (3,) camera frame
    # One pixel along the image axis (cos t, -sin t) spans this many metres at depth z.
    step = np.array([math.cos(t) * z / k.fx, -math.sin(t) * z / k.fy, 0.0])  # (3,)
    axis = step / np.linalg.norm(step)
    approach = np.array([0.0, 0.0, 1.0])
    R_cam_grasp = np.column_stack([axis, np.cross(approach, axis), approach])  # (3, 3)
    return {"frame": "camera (OpenCV: x right, y down, z forward; metres)",
            "centre_m": np.round(centre, 5).tolist(), "depth_m": round(z, 5),
            "approach": approach.tolist(), "axis": np.round(axis, 5).tolist(),
            "angle": round(t, 4), "R_cam_grasp": np.round(R_cam_grasp, 5).tolist(),
            "opening_m": round(float(grasp["width"]) * float(np.linalg.norm(step)), 5)}
