"""2-D detections + depth + camera → 3-D object observations (the perception's costly part).

For each detection of an engaged class: the depth pixels inside its box are back-projected
with `K` and `T_world_cam` into world points; points on the table (z below `TABLE_CUT`, or
below `FLOOR_CUT` for an object that may stand in a container) are dropped; what remains is
the object's point set, whose box centre in x, y (the middle of the points' 5-95 % extent,
robust to the ragged edges of a jittered box) and heights give `p_world`, and whose extent gives the
object's size.  A detection with too few points (a false positive on bare table, an object
hidden but for a sliver) yields no observation.  Cost is linear in the box's pixels, which is
why perceiving fewer classes (LGP) perceives more frames per second.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.lgtap.relations import CONTAINERS

SCORE_MIN = 0.5  # detections below are not perceived
TABLE_CUT = 0.003  # m: a container's own points start above the table
FLOOR_CUT = 0.010  # m: an object's points start above any container floor
MIN_POINTS = 4
AIRBORNE_Z = 0.05  # m: no point below this height, the object is off the table (carried)


@dataclass(frozen=True)
class Observation3D:
    """One perceived object in one frame (world frame, metres)."""

    type: str
    color: str | None
    p_world: np.ndarray  # (3,) box centre
    extent: np.ndarray  # (3,)
    bbox: tuple[float, float, float, float]
    score: float


def trimmed_range(p: np.ndarray, share: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Per-axis `share` and 1 - `share` quantiles of points (N, 3) by partial sort (the
    perception's inner loop: `np.percentile` costs several times more)."""
    n = len(p)
    i, j = int(share * (n - 1)), int(round((1.0 - share) * (n - 1)))
    part = np.partition(p, (i, j), axis=0)
    return part[i], part[j]


class DepthPerception:
    """Back-projection for one camera; `rays` are precomputed once per episode."""

    def __init__(self, K: np.ndarray, T_world_cam: np.ndarray, width: int, height: int):
        self.K = np.asarray(K, dtype=np.float64)
        self.T_world_cam = np.asarray(T_world_cam, dtype=np.float64)
        v, u = np.indices((height, width), dtype=np.float64)
        pix = np.stack([u, v, np.ones_like(u)], axis=-1)
        rays_cam = pix @ np.linalg.inv(self.K).T  # (H, W, 3), z = 1
        self.rays_world = rays_cam @ self.T_world_cam[:3, :3].T  # (H, W, 3) directions
        self.origin_world = self.T_world_cam[:3, 3]
        self.width, self.height = width, height

    def observe(self, depth: np.ndarray, detections: list[dict], classes=None
                ) -> list[Observation3D]:
        """Observations of the detections whose type is in `classes` (None: all)."""
        out = []
        for d in detections:
            if d["score"] < SCORE_MIN or (classes is not None and d["type"] not in classes):
                continue
            obs = self.observe_one(depth, d)
            if obs is not None:
                out.append(obs)
        return out

    def observe_one(self, depth: np.ndarray, d: dict) -> Observation3D | None:
        x, y, w, h = d["bbox"]
        c0, r0 = max(int(np.floor(x)), 0), max(int(np.floor(y)), 0)
        c1 = min(int(np.ceil(x + w)), self.width)
        r1 = min(int(np.ceil(y + h)), self.height)
        if c1 <= c0 or r1 <= r0:
            return None
        z = depth[r0:r1, c0:c1].astype(np.float64)[..., None]  # (h, w, 1) camera z
        p = self.origin_world + self.rays_world[r0:r1, c0:c1] * z  # (h, w, 3) world
        p = p.reshape(-1, 3)
        cut = TABLE_CUT if d["type"] in CONTAINERS else FLOOR_CUT
        p = p[p[:, 2] > cut]
        if len(p) < MIN_POINTS:
            return None
        lo, hi = trimmed_range(p)
        top = float(hi[2])
        # A resting object's bottom is its support (z ~ 0, unseen from above); a carried one
        # shows its sides down to its bottom, so its centre is the middle of its points.
        z = top / 2 if lo[2] < AIRBORNE_Z else float(lo[2] + hi[2]) / 2
        centre = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, z])
        extent = np.array([hi[0] - lo[0], hi[1] - lo[1], top])
        return Observation3D(d["type"], d.get("color"), centre, extent,
                             tuple(d["bbox"]), float(d["score"]))
