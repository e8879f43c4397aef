"""Planar antipodal grasp labels for the Panda gripper, from a rendered scene's point cloud.

The object's visible points, back-projected to the world and dropped onto the table plane, give
its silhouette seen from above.  Each candidate grasp is an axis angle and an offset across it:
the jaw band (the points within half a jaw of the axis line) fixes the two contacts.  A
candidate is kept when

* its opening (chord + clearance on both sides) fits the stroke (≤ 0.08 m),
* both contact edges are near-perpendicular to the axis (surface normal inside the friction
  cone — the planar antipodal condition), measured as the slope of the band's ends, and
* neither finger, at the pre-grasp opening, would land on a neighbouring object.

Rejected candidates are the negative rectangles of the Cornell export.  Rectangles are returned
in the image convention of docs/design.md: (x, y, θ, w, h) px, θ anticlockwise-positive.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.core.geometry import angle_diff, project_points, wrap_half_pi
from vlgrasp.core.world import Camera


@dataclass(frozen=True)
class GripperSpec:
    """Franka Hand geometry (metres) and the friction cone used for the antipodal test."""

    max_opening: float = 0.08
    clearance: float = 0.008  # free space beyond each contact before the fingers close
    jaw: float = 0.02  # finger pad width across the grasp axis (the rectangle's h)
    finger_thickness: float = 0.012
    friction_deg: float = 25.0  # half-angle of the friction cone (mu ≈ 0.47)
    min_height: float = 0.004  # points lower than this above the table are table


@dataclass
class GraspLabels:
    """Positive and negative rectangles (N, 5) / (M, 5) and the positives' openings (N,) m."""

    positive: np.ndarray
    negative: np.ndarray
    opening_m: np.ndarray


N_ANGLES = 12  # axis angles every 15°
OFFSET_STEP = 0.005  # m between candidate axis lines across the object
MAX_POSITIVE = 16
MAX_NEGATIVE = 8
MAX_OWN_POINTS = 3000  # a 1024² render sees ~10⁵ object pixels; a regular subset is enough
MAX_OTHER_POINTS = 20000


def sample_grasps(points_world: np.ndarray, labels: np.ndarray, index: int, camera: Camera,
                  rng: np.random.Generator, gripper: GripperSpec = GripperSpec()) -> GraspLabels:
    """Grasp rectangles of object `index` in the image of `camera`.

    `points_world` (H, W, 3) are the rendered pixels back-projected to the world frame, `labels`
    (H, W) the object index per pixel (-1 table).  Deterministic for a given `rng` state.
    """
    pts = points_world.reshape(-1, 3)
    lab = labels.reshape(-1)
    above = pts[:, 2] > gripper.min_height
    own = _thin(pts[(lab == index) & above], MAX_OWN_POINTS)
    others = _thin(pts[(lab != index) & (lab >= 0) & above], MAX_OTHER_POINTS)
    good, bad = [], []
    if len(own) >= 8:
        for angle in np.arange(N_ANGLES) * np.pi / N_ANGLES:
            _candidates_at_angle(own, others, angle, gripper, good, bad)
    positive = _suppress(sorted(good, key=lambda g: g[0]), MAX_POSITIVE)
    negative = _suppress([bad[i] for i in rng.permutation(len(bad))], MAX_NEGATIVE)
    return GraspLabels(
        positive=_to_image(positive, camera, gripper),
        negative=_to_image(negative, camera, gripper),
        opening_m=np.array([g[4] for g in positive], dtype=np.float64),
    )


def _thin(points: np.ndarray, limit: int) -> np.ndarray:
    """Every k-th point so that at most `limit` remain (deterministic)."""
    step = -(-len(points) // limit) if len(points) > limit else 1
    return points[::step]


def _candidates_at_angle(own, others, angle, gripper, good, bad) -> None:
    """Append (score, x, y, z_top, opening, world_angle) tuples to `good` or `bad`."""
    d = np.array([np.cos(angle), np.sin(angle)])  # grasp axis (world xy)
    e = np.array([-d[1], d[0]])  # across the axis
    s, t = own[:, :2] @ d, own[:, :2] @ e
    o_s, o_t = others[:, :2] @ d, others[:, :2] @ e
    half_jaw = gripper.jaw / 2.0
    t_mid = 0.5 * (t.min() + t.max())
    for t0 in _offsets(t.min(), t.max(), t_mid):
        band = np.abs(t - t0) <= half_jaw
        if band.sum() < 5:
            continue
        s_lo, s_hi = s[band].min(), s[band].max()
        opening = s_hi - s_lo + 2.0 * gripper.clearance
        centre_xy = 0.5 * (s_lo + s_hi) * d + t0 * e
        record = (0.0, centre_xy[0], centre_xy[1], own[band, 2].max(), opening, angle)
        # Cheap tests first: most candidates fail on width or on a neighbour.
        ok = (opening <= gripper.max_opening
              and not _fingers_collide(o_s, o_t, s_lo, s_hi, t0, gripper))
        deviation = _edge_deviation(s[band], t[band] - t0, half_jaw) if ok else 0.0
        if ok and deviation <= np.deg2rad(gripper.friction_deg):
            # Prefer axis lines through the middle and squarely-faced contacts.
            score = abs(t0 - t_mid) / max(gripper.jaw, 1e-6) + deviation
            good.append((score, *record[1:]))
        else:
            bad.append(record)


def _offsets(t_min: float, t_max: float, t_mid: float) -> np.ndarray:
    """Axis-line offsets across the object, symmetric about its middle."""
    half = 0.5 * (t_max - t_min)
    k = int(half // OFFSET_STEP)
    return t_mid + OFFSET_STEP * np.arange(-k, k + 1)


def _edge_deviation(s: np.ndarray, t: np.ndarray, half_jaw: float) -> float:
    """Largest angle (rad) between a contact edge's normal and the grasp axis.

    The band is cut into three strips across the axis; between neighbouring strips, the change
    of each end (min s, max s) over the change of strip position is the tangent of the edge's
    tilt there.  Neighbour-to-neighbour slopes (not one fitted line) also catch a corner, whose
    two sides tilt opposite ways.  Fewer than two occupied strips (a thin object): 0.
    """
    strip = np.clip(((t + half_jaw) / (2 * half_jaw) * 3).astype(int), 0, 2)
    counts = np.bincount(strip, minlength=3)
    used = np.nonzero(counts >= 2)[0]
    if len(used) < 2:
        return 0.0
    centres = np.bincount(strip, weights=t, minlength=3)[used] / counts[used]
    lo = np.full(3, np.inf)
    hi = np.full(3, -np.inf)
    np.minimum.at(lo, strip, s)
    np.maximum.at(hi, strip, s)
    dt = np.maximum(np.diff(centres), 1e-9)
    slopes = np.concatenate([np.diff(lo[used]) / dt, np.diff(hi[used]) / dt])
    return float(np.arctan(np.abs(slopes).max()))


def _fingers_collide(o_s, o_t, s_lo, s_hi, t0, gripper) -> bool:
    """True when a neighbour's point lies under either finger at the pre-grasp opening."""
    if len(o_s) == 0:
        return False
    margin = 0.003
    across = np.abs(o_t - t0) <= gripper.jaw / 2.0 + margin
    reach = gripper.clearance + gripper.finger_thickness + margin
    near_lo = (o_s <= s_lo) & (o_s >= s_lo - reach)
    near_hi = (o_s >= s_hi) & (o_s <= s_hi + reach)
    return bool(np.any(across & (near_lo | near_hi)))


def _suppress(records: list[tuple], limit: int) -> list[tuple]:
    """Greedy non-maximum suppression: drop a grasp within 6 mm and 15° of a kept one."""
    kept: list[tuple] = []
    for r in records:
        if all(np.hypot(r[1] - k[1], r[2] - k[2]) > 0.006 or angle_diff(r[5], k[5]) > np.pi / 12
               for k in kept):
            kept.append(r)
        if len(kept) == limit:
            break
    return kept


def _to_image(records: list[tuple], camera: Camera, gripper: GripperSpec) -> np.ndarray:
    """World-frame grasps → image rectangles (N, 5): centre at the grasp's top point."""
    if not records:
        return np.zeros((0, 5))
    r = np.asarray([rec[1:] for rec in records], dtype=np.float64)  # (N, 5) x y z open angle
    K, T = camera.K_array(), camera.T_array()
    centre = r[:, :3]
    tip = centre + 0.02 * np.column_stack([np.cos(r[:, 4]), np.sin(r[:, 4]), np.zeros(len(r))])
    uv, depth = project_points(K, T, centre)
    uv_tip, _ = project_points(K, T, tip)
    theta = wrap_half_pi(np.arctan2(-(uv_tip[:, 1] - uv[:, 1]), uv_tip[:, 0] - uv[:, 0]))
    w_px = r[:, 3] * K[0, 0] / depth
    h_px = gripper.jaw * K[0, 0] / depth
    return np.column_stack([uv, np.atleast_1d(theta), w_px, h_px])
