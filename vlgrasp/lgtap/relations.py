"""Spatial-temporal relations over object histories: the meaning of what LG-TAP grounds.

One set of pure functions serves three readers — the expression writer (over `truth.json`), the
corpus generator (over synthetic histories) and the NLU's world-dependent features (over the
perceived tracks) — so that "was on the plate" means exactly the same thing to each.

A `History` is one object's state over time in the world frame (x forward, y to the robot's
left, z up): sample times `times` (T,) and positions `p_world` (T, 3), ascending in time.
Relations are evaluated on the samples a history holds: a perceived history only holds the
frames the perception has processed, which is how a short window limits what can be grounded.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

CONTAINERS = ("box", "bowl", "plate")
# Table halves as the robot sees them (LG-TAP's "your left" is the robot's +y).  The workspace
# centre is x = 0.5 m; a point within `REGION_MARGIN` of a border is in neither half.
REGION_CENTRE = (0.5, 0.0)
REGION_MARGIN = 0.0
REGIONS = ("left", "right", "front", "back")
STEP_MOVE = 0.03  # m between two samples: the object was being carried
NET_MOVE = 0.06  # m between a move's start and end: it went somewhere
# m: a centre this far above a container's rim is carried over it, not in or on it (every
# catalogue object's half height is under 5 cm; the person carries at 15 cm)
ABOVE_RIM = 0.07
RELATIONS = ("on", "was_on", "moved", "has", "moved_last", "moved_first")


@dataclass
class History:
    """One object's identity, class and sampled positions (see the module docstring)."""

    id: str
    type: str
    color: str | None
    extent: np.ndarray  # (3,) m
    times: np.ndarray  # (T,) s, ascending
    p_world: np.ndarray  # (T, 3) m
    extras: dict = field(default_factory=dict)

    def at(self, t: float) -> np.ndarray:
        """Position at time `t`: the last sample at or before `t` (the first when earlier)."""
        i = int(np.searchsorted(self.times, t + 1e-9, side="right")) - 1
        return self.p_world[max(i, 0)]

    @property
    def now(self) -> np.ndarray:
        return self.p_world[-1]

    @classmethod
    def from_samples(cls, id_: str, type_: str, color, extent, samples) -> History:
        """From `[[t, x, y, z], ...]` rows (truth tracks, corpus worlds, perceived tracks)."""
        s = np.asarray(samples, dtype=float)
        return cls(id_, type_, color, np.asarray(extent, dtype=float), s[:, 0], s[:, 1:4])


def footprint_radius(h: History) -> float:
    """Radius of a container's or support's interior in the horizontal plane."""
    return 0.5 * float(min(h.extent[0], h.extent[1]))


def on_at(o: History, c: History, t: float, margin: float = 0.0) -> bool:
    """`o` is in or on container / support `c` at `t`: over its interior (by `margin` / 3
    inside its rim), low enough to rest there (not carried over it: `ABOVE_RIM`), and not the
    thing itself."""
    if o.id == c.id or c.type not in CONTAINERS:
        return False
    p, q = o.at(t), c.at(t)
    rim = q[2] + 0.5 * float(c.extent[2])
    d = np.hypot(*(p[:2] - q[:2]))
    return bool(d < footprint_radius(c) - margin / 3.0 and p[2] - rim < ABOVE_RIM)


def in_region(p_world: np.ndarray, region: str, margin: float = REGION_MARGIN) -> bool:
    """Is a world point in the named table half (robot's view; left = +y, front = near)?"""
    x, y = float(p_world[0]) - REGION_CENTRE[0], float(p_world[1]) - REGION_CENTRE[1]
    value = {"left": y, "right": -y, "front": -x, "back": x}[region]
    return value > margin


def moves(h: History) -> list[tuple[float, float, np.ndarray, np.ndarray]]:
    """The moves of `h`: (t_start, t_end, from, to) for each run of carried samples whose end
    is `NET_MOVE` from its start.  A run starts at the last still sample before the motion."""
    out = []
    if len(h.times) < 2:
        return out
    step = np.linalg.norm(np.diff(h.p_world, axis=0), axis=1)  # (T-1,)
    moving = step > STEP_MOVE
    i = 0
    while i < len(moving):
        if not moving[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(moving) and moving[j + 1]:
            j += 1
        a, b = h.p_world[i], h.p_world[j + 1]
        if np.linalg.norm(a - b) > NET_MOVE:
            out.append((float(h.times[i]), float(h.times[j + 1]), a, b))
        i = j + 1
    return out


def moved(h: History) -> bool:
    return bool(moves(h))


def was_on(o: History, c: History, margin: float = 0.0) -> bool:
    """`o` was in / on `c` at some sampled time and is not now."""
    now = float(o.times[-1])
    if on_at(o, c, now, -margin):
        return False
    return any(on_at(o, c, float(t), margin) for t in o.times[:-1])


def was_in_region(h: History, region: str, margin: float = REGION_MARGIN) -> bool:
    """`h` was in the table half at some sampled time and is not now."""
    if in_region(h.now, region, -margin):
        return False
    return any(in_region(p, region, margin) for p in h.p_world[:-1])


def contents(c: History, others, type_: str | None = None) -> list[str]:
    """Ids of the objects (of `type_`, when given) in / on `c` now."""
    t = float(c.times[-1])
    return [o.id for o in others
            if (type_ is None or o.type == type_) and on_at(o, c, t)]


def last_move_end(h: History) -> float | None:
    m = moves(h)
    return m[-1][1] if m else None


def first_move_start(h: History) -> float | None:
    m = moves(h)
    return m[0][0] if m else None


def holds(relation: str, o: History, landmarks, regions, group, count: int | None,
          margin: float = REGION_MARGIN) -> bool:
    """Does `o` satisfy `relation` to the landmark objects / regions?

    `group`: the objects of `o`'s own description (for moved_last / moved_first, which compare
    `o` with them); `count`: the number a ``has`` relation asks for (None: at least one);
    `margin`: how clearly inside a region or container the states must be (m).
    """
    if relation == "on":
        return (any(on_at(o, c, float(o.times[-1]), margin) for c in landmarks)
                or any(in_region(o.now, r, margin) for r in regions))
    if relation == "was_on":
        return (any(was_on(o, c, margin) for c in landmarks)
                or any(was_in_region(o, r, margin) for r in regions))
    if relation == "moved":
        return moved(o)
    if relation == "has":
        n = len(contents(o, landmarks))
        return n >= 1 if count is None else n == count
    if relation in ("moved_last", "moved_first"):
        key = last_move_end if relation == "moved_last" else first_move_start
        mine = key(o)
        if mine is None:
            return False
        times = [key(g) for g in group if g.id != o.id]
        times = [t for t in times if t is not None]
        return all(mine > t for t in times) if relation == "moved_last" else all(
            mine < t for t in times)
    raise ValueError(f"unknown relation {relation!r}; expected one of {RELATIONS}")
