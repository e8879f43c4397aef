"""Measured properties of an executed path (from the per-step log), and whether a correction
was satisfied.

`measure(arrays, window, ...)` over a slice of the log: the tool's peak and mean speed (m/s,
finite differences of the logged tool positions over the steps that move), the held object's
largest tilt (deg, its resting up axis against world up, over the steps it is carried), the
tool path's smallest clearance to each other object's box (m), and the side of each other
object the path passed: `above` when the tool crossed over its footprint higher than its top,
else the side (world model words: left +y, right −y, front −x, back +x) on which it went past
the object — across the travel, where the path is level with the object along the direction
it travels (from the path's first to its last point).  A path that never comes level with it
(it turns back, or ends short of it) is given the direction to its point nearest the object.
Going past, not the nearest point, decides: a carry that starts or ends beside the object is
nearest it at that end, whichever side it passed on.

Safety corrections: `standstill_s` is the time from a stop word to the step from which every
measured joint velocity stays below `STANDSTILL_SPEED` (the target is `STOP_TARGET_S`); the
keep-away clearance is `min_clearance` of the tool path after the correction (target
`KEEP_AWAY_TARGET` m from the object's box).
"""

from __future__ import annotations

import numpy as np

from vlgrasp.core.geometry import quat_to_matrix

MOVING = ("reach", "descend", "lift", "carry", "lower", "retreat")
CARRIED = ("lift", "carry", "lower")
FOOTPRINT_MARGIN = 0.01  # m around an object's footprint that still counts as over it
STANDSTILL_SPEED = 0.005  # rad/s: every joint slower than this counts as at rest
STOP_TARGET_S = 0.5  # s from the stop word to standstill
KEEP_AWAY_TARGET = 0.05  # m between the tool path and an object to keep away from


def standstill_s(t: np.ndarray, qd: np.ndarray, t_word: float,
                 speed: float = STANDSTILL_SPEED) -> float | None:
    """Seconds from `t_word` to the first logged step (t (N,), measured joint velocities qd
    (N, 7)) after it from which every joint stays below `speed` to the log's end; None when
    the arm is still moving at the end."""
    after = np.asarray(t) >= t_word
    moving = np.abs(np.asarray(qd)).max(axis=1) >= speed  # (N,)
    idx = np.flatnonzero(after)
    if len(idx) == 0 or moving[-1]:
        return None
    last_moving = np.flatnonzero(moving & after)
    k = idx[0] if len(last_moving) == 0 else last_moving[-1] + 1
    return float(t[k] - t_word)


def box_distance(p: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """Distance (N,) from points (N, 3) to an axis-aligned box (0 inside)."""
    d = np.maximum(np.maximum(lo - p, p - hi), 0.0)
    return np.linalg.norm(d, axis=1)


def side_passed(path: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> str:
    """Which side of the box (lo, hi) the path (N, 3) passed (module docstring)."""
    over = ((path[:, 0] >= lo[0] - FOOTPRINT_MARGIN) & (path[:, 0] <= hi[0] + FOOTPRINT_MARGIN)
            & (path[:, 1] >= lo[1] - FOOTPRINT_MARGIN)
            & (path[:, 1] <= hi[1] + FOOTPRINT_MARGIN))
    if np.any(over & (path[:, 2] > hi[2])):
        return "above"
    centre = 0.5 * (lo + hi)
    travel = np.abs(path[-1, :2] - path[0, :2])
    a = int(travel[1] > travel[0])  # the axis it travels along; `b` is across it
    b = 1 - a
    level = (path[:, a] >= lo[a]) & (path[:, a] <= hi[a])
    if level.any():
        offset = float(np.median(path[level, b] - centre[b]))
        return _side(b, offset)
    k = int(np.argmin(np.linalg.norm(path[:, :2] - centre[:2], axis=1)))
    d = path[k, :2] - centre[:2]
    # the offset beyond the box's half-size on each axis decides the side
    excess = np.abs(d) - 0.5 * (hi - lo)[:2]
    return _side(0, d[0]) if excess[0] >= excess[1] else _side(1, d[1])


def _side(axis: int, offset: float) -> str:
    """The side word for an offset (m) from an object's centre along world x (0) or y (1)."""
    if axis == 0:
        return "back" if offset > 0 else "front"
    return "left" if offset > 0 else "right"


def tool_clearance(arrays: dict, window: slice, lo: np.ndarray, hi: np.ndarray,
                   phases: tuple[str, ...] | None = None) -> float | None:
    """Smallest distance (m) from the logged tool positions in `window` (only the steps of
    `phases`, when given) to the box (lo, hi); None when no step is left."""
    p = arrays["ee_pose"][window, :3]
    if phases is not None:
        p = p[np.isin(arrays["phase"][window], phases)]
    return round(float(box_distance(p, lo, hi).min()), 4) if len(p) else None


def tilt_deg(object_pose: np.ndarray, R_world_obj_rest: np.ndarray) -> np.ndarray:
    """(N,) angle (deg) between each pose's resting up axis and world up."""
    up_rest = R_world_obj_rest.T @ np.array([0.0, 0.0, 1.0])  # world up in the object frame
    ups = np.array([quat_to_matrix(q) @ up_rest for q in object_pose[:, 3:]])
    return np.rad2deg(np.arccos(np.clip(ups[:, 2], -1.0, 1.0)))


def measure(arrays: dict, window: slice, boxes: dict[str, tuple[np.ndarray, np.ndarray]],
            held_id: str | None, path_phases: tuple[str, ...]) -> dict:
    """Properties of the log's steps in `window`; `boxes` maps each object id to its world AABB
    at the start (the held object's is skipped for clearance and sides)."""
    t = arrays["t"][window]
    if len(t) < 2:
        return {"steps": int(len(t))}
    phase = arrays["phase"][window]
    p = arrays["ee_pose"][window, :3]
    dt = np.diff(arrays["t"][window])
    speed = np.linalg.norm(np.diff(p, axis=0), axis=1) / np.maximum(dt, 1e-9)
    moving = np.isin(phase[1:], MOVING)
    carried = np.isin(phase, CARRIED)
    R_rest = quat_to_matrix(arrays["object_pose"][0, 3:])
    on_path = np.isin(phase, path_phases)
    out = {"steps": int(len(t)), "t": [round(float(t[0]), 3), round(float(t[-1]), 3)],
           "peak_speed": round(float(speed[moving].max()), 4) if moving.any() else 0.0,
           "mean_speed": round(float(speed[moving].mean()), 4) if moving.any() else 0.0,
           "max_tilt_deg": (round(float(tilt_deg(arrays["object_pose"][window][carried],
                                                 R_rest).max()), 2) if carried.any() else None),
           "min_clearance": {}, "sides": {}}
    for oid, (lo, hi) in boxes.items():
        if oid == held_id:
            continue
        out["min_clearance"][oid] = round(float(box_distance(p, lo, hi).min()), 4)
        if on_path.sum() >= 2:
            out["sides"][oid] = side_passed(p[on_path], lo, hi)
    return out


def satisfied(kind: str, symbols: list[dict], corrected: dict, baseline: dict,
              grasp: dict) -> bool | None:
    """Whether the corrected run's measured property moved as the correction asked, against
    the uncorrected run over the same window; None when the correction asks nothing measured.

    speed: peak ≤ 0.7 × (slower) or ≥ 1.2 × (faster) the uncorrected; upright: largest tilt
    ≤ 10°; stop: at rest within `STOP_TARGET_S` of the word (`corrected["standstill_s"]`); a
    reward region: the path passed on that side of the landmark ("around": beside it, not
    above); keep away (a penalty around the object): the tool path at least
    `KEEP_AWAY_TARGET` from it; a grasp part: the grasp closed on that part."""
    verdicts = []
    for s in symbols:
        if s["symbol"] == "constraint" and s["type"] == "stop":
            stop = corrected.get("standstill_s")
            verdicts.append(stop is not None and stop <= STOP_TARGET_S)
        elif s["symbol"] == "cost" and s["type"] == "penalty" and s.get("landmark") == "around":
            gap = corrected["min_clearance"].get(s["object"])
            verdicts.append(gap is not None and gap >= KEEP_AWAY_TARGET)
        elif s["symbol"] == "constraint" and s["type"] == "velocity":
            ratio = corrected["peak_speed"] / max(baseline["peak_speed"], 1e-9)
            verdicts.append(ratio <= 0.7 if s["value"] == "low" else ratio >= 1.2)
        elif s["symbol"] == "constraint" and s["type"] == "orientation":
            tilt = corrected.get("max_tilt_deg")
            verdicts.append(tilt is not None and tilt <= 10.0)
        elif s["symbol"] == "cost" and s["type"] == "reward":
            side = corrected["sides"].get(s["object"])
            want = s["landmark"]
            verdicts.append(side in ("left", "right", "front", "back") if want == "around"
                            else side == want)
        elif s["symbol"] == "goal" and s["type"] == "grasp" and s.get("landmark"):
            verdicts.append(grasp.get("part") == s["landmark"])
    return all(verdicts) if verdicts else None
