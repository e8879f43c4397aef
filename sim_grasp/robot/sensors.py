"""A seeded model of an imperfect RGB-D camera: depth noise, edge drop-outs, miscalibration.

The renderer's depth is exact and the robot knows its camera exactly; a RealSense-like sensor
on a real cell is neither.  `SensorNoise` corrupts a trial's observation in four ways, each off
at 0:

* `depth_sigma` — Gaussian noise (m, per pixel) on the depth;
* `edge_dropout` — the chance that a pixel on a depth edge (a step over `EDGE_STEP` to a
  4-neighbour, dilated by one pixel) reads as missing (NaN), as stereo depth loses the pixels
  where one camera sees a surface the other does not;
* `pose_jitter_m` / `pose_jitter_deg` — the camera's true pose differs from the calibrated
  `T_world_cam` by a random translation (m, per axis, std) and rotation (deg, per axis, std);
* `intrinsics_error` — the true focal lengths differ from the calibrated `K` by this relative
  std, the principal point by this fraction of the image size.

Miscalibration is modelled the way it happens: the image is rendered from the *true* camera
while the planner and the executor keep the *calibrated* one, so back-projection carries the
error into the grasp.  Every draw comes from `default_rng([seed, crc32(key)])` with the scene id
as the key: the noise of a trial is a pure function of its scene id and `seed`.
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, fields

import numpy as np
from scipy.spatial.transform import Rotation

from vlgrasp.core.world import Camera

EDGE_STEP = 0.01  # m of depth between neighbouring pixels that makes a depth edge


@dataclass(frozen=True)
class SensorNoise:
    """The noise of one run (all zero: the exact sensor); see the module docstring."""

    depth_sigma: float = 0.0  # m
    edge_dropout: float = 0.0  # probability in [0, 1]
    pose_jitter_m: float = 0.0  # m
    pose_jitter_deg: float = 0.0  # deg
    intrinsics_error: float = 0.0  # relative
    seed: int = 0

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "seed":
                if int(value) != value or value < 0:
                    raise ValueError(f"noise seed must be an integer ≥ 0, got {value!r}")
            elif not np.isfinite(value) or value < 0:
                raise ValueError(f"{f.name} must be finite and ≥ 0, got {value!r}")
        if self.edge_dropout > 1:
            raise ValueError(f"edge_dropout is a probability, got {self.edge_dropout!r}")

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) for f in fields(self) if f.name != "seed")

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def rng(self, key: str) -> np.random.Generator:
        return np.random.default_rng([int(self.seed), zlib.crc32(str(key).encode())])

    def true_camera(self, calibrated: Camera, rng: np.random.Generator) -> Camera:
        """The camera the image is really taken with: `calibrated` perturbed."""
        K = calibrated.K_array().copy()
        T_world_cam = calibrated.T_array().copy()
        if self.intrinsics_error:
            e = self.intrinsics_error
            K[0, 0] *= 1.0 + e * rng.standard_normal()
            K[1, 1] *= 1.0 + e * rng.standard_normal()
            K[0, 2] += e * calibrated.width * rng.standard_normal()
            K[1, 2] += e * calibrated.height * rng.standard_normal()
        if self.pose_jitter_m or self.pose_jitter_deg:
            rotvec = np.deg2rad(self.pose_jitter_deg) * rng.standard_normal(3)
            R_cam_true = Rotation.from_rotvec(rotvec).as_matrix()  # about the camera centre
            T_world_cam[:3, :3] = T_world_cam[:3, :3] @ R_cam_true
            T_world_cam[:3, 3] += self.pose_jitter_m * rng.standard_normal(3)
        return Camera(calibrated.width, calibrated.height, K.tolist(), T_world_cam.tolist())

    def corrupt_depth(self, depth: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """A noisy copy of `depth` (H, W) float32 m: Gaussian noise, then edge drop-outs."""
        out = np.asarray(depth, dtype=np.float32).copy()
        if self.depth_sigma:
            out += (self.depth_sigma * rng.standard_normal(out.shape)).astype(np.float32)
        if self.edge_dropout:
            edges = depth_edges(np.asarray(depth, dtype=np.float64))
            out[edges & (rng.random(out.shape) < self.edge_dropout)] = np.nan
        return out


def depth_edges(depth: np.ndarray, step: float = EDGE_STEP) -> np.ndarray:
    """(H, W) bool: pixels within one pixel of a depth step larger than `step` m."""
    d = np.where(np.isfinite(depth), depth, np.inf)
    jump = np.zeros(d.shape, dtype=bool)
    dy = np.abs(np.diff(d, axis=0)) > step  # (H-1, W)
    dx = np.abs(np.diff(d, axis=1)) > step  # (H, W-1)
    jump[:-1] |= dy
    jump[1:] |= dy
    jump[:, :-1] |= dx
    jump[:, 1:] |= dx
    grown = jump.copy()  # one-pixel dilation: the drop-out band is a few pixels wide
    grown[1:] |= jump[:-1]
    grown[:-1] |= jump[1:]
    grown[:, 1:] |= jump[:, :-1]
    grown[:, :-1] |= jump[:, 1:]
    return grown
