"""The scripted person: which object they move, when, and where to.

`plan_events` decides the whole script up front on the logical state of the table (which slot
or container place each object occupies), so the recorder only has to execute it: one event
per `EVENT_PERIOD` seconds, each starting a little after its period begins, so that events are
spread over the episode and references fall into every event-lag group of LG-TAP (0 to 3 minutes
before the end).  Kinds: ``move`` (slot to free slot), ``put_in`` (into a box or bowl),
``put_on`` (onto a plate), ``take_out`` (from a container to a free slot).  Objects not yet
moved are preferred, so that "the cube that was moved" tends to have one answer.

A carry lifts the object to `LIFT_Z`, travels at `HAND_SPEED` and lowers it: `carry_point`
gives the hand's position at any time of the event.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.lgtap.episodes.table import Item, block_xy, slot_xy, sub_slots

EVENT_PERIOD = 11.0  # s between event starts
HAND_SPEED = 0.25  # m/s along the carry path
LIFT_Z = 0.15  # m above the table while carried
LIFT_S = 0.5  # s to lift and to lower
_KIND_WEIGHTS = {"move": 0.3, "put_in": 0.25, "put_on": 0.2, "take_out": 0.25}


@dataclass
class PlannedEvent:
    """One scripted action; `target_slot` or (`container`, `sub_slot`) says where it ends."""

    t_start: float
    t_end: float
    object: str
    kind: str
    p_from: np.ndarray  # (3,) world, the object's resting centre before
    xy_to: np.ndarray  # (2,) world, where it is put down
    container: str | None  # target container (put_in / put_on) or source (take_out)
    target_slot: tuple[int, int] | None = None
    sub_slot: int | None = None


def resting_xy(item: Item, items_by_id: dict) -> np.ndarray:
    if item.container is not None:
        c = items_by_id[item.container]
        return block_xy(c.slot) + np.asarray(sub_slots(c.type)[item.sub_slot])
    return slot_xy(item.slot)


def plan_events(items: list[Item], duration: float, rng: np.random.Generator,
                footprints: dict[str, float], fits: dict[str, float]) -> list[PlannedEvent]:
    """The script for `duration` seconds (mutates the items' logical places to the end state).

    `footprints`: each object's largest horizontal extent; an object goes into a container of
    type T only if its footprint is under `fits[T]`.  Positions' z are filled by the recorder
    (it knows the bodies' heights).
    """
    by_id = {it.id: it for it in items}
    movable = [it for it in items if not it.is_container]
    containers = [it for it in items if it.is_container]
    used = {it.slot for it in items if it.slot is not None and not it.is_container}
    for c in containers:
        used |= {(c.slot[0] + a, c.slot[1] + b) for a in (0, 1) for b in (0, 1)}
    grid = {(r, c) for r in range(11) for c in range(11)}
    moved: set[str] = set()
    events = []
    n = max(2, int(round(duration / EVENT_PERIOD)))
    period = duration / n
    for i in range(n):
        t0 = i * period + float(rng.uniform(0.3, 1.5))
        kinds = [k for k in _KIND_WEIGHTS if _possible(k, movable, containers, footprints, fits)]
        w = np.asarray([_KIND_WEIGHTS[k] for k in kinds])
        kind = str(rng.choice(kinds, p=w / w.sum()))
        obj, container, sub = _choose(kind, movable, containers, footprints, fits, moved, rng)
        p_from = np.array([*resting_xy(obj, by_id), 0.0])
        free = sorted(grid - used)
        target = None
        if kind in ("move", "take_out"):
            target = free[int(rng.integers(len(free)))]
            xy_to = slot_xy(target)
        else:
            xy_to = block_xy(container.slot) + np.asarray(sub_slots(container.type)[sub])
        dist = float(np.hypot(*(xy_to - p_from[:2]))) + 2 * LIFT_Z
        t1 = t0 + 2 * LIFT_S + dist / HAND_SPEED
        t1 = min(t1, (i + 1) * period - 0.2)
        source = obj.container
        target_container = container.id if container is not None else None
        if obj.slot is not None:
            used.discard(obj.slot)
        obj.slot, obj.container, obj.sub_slot = target, None, None
        if target is not None:
            used.add(target)
        else:
            obj.container, obj.sub_slot = container.id, sub
        moved.add(obj.id)
        events.append(PlannedEvent(t0, t1, obj.id, kind, p_from, xy_to,
                                   source if kind == "take_out" else target_container,
                                   target, sub))
    return events


def _inside(c: Item, movable) -> list[Item]:
    return [m for m in movable if m.container == c.id]


def _has_room(c: Item, movable) -> bool:
    return len(_inside(c, movable)) < len(sub_slots(c.type))


def _rooms(kind, movable, containers) -> list[Item]:
    """The containers an event of `kind` (put_in / put_on) may fill: of its types, not full."""
    want = ("box", "bowl") if kind == "put_in" else ("plate",)
    return [c for c in containers if c.type in want and _has_room(c, movable)]


def _fits(m: Item, c: Item, footprints, fits) -> bool:
    return footprints[m.id] < fits[c.type]


def _possible(kind, movable, containers, footprints, fits) -> bool:
    if kind == "take_out":
        return any(m.container for m in movable)
    if kind == "move":
        return any(m.container is None for m in movable)
    rooms = _rooms(kind, movable, containers)
    return any(m.container is None and _fits(m, c, footprints, fits)
               for m in movable for c in rooms)


def _choose(kind, movable, containers, footprints, fits, moved, rng):
    """(object, target container, its free sub-slot) for an event of `kind`."""
    if kind == "take_out":
        pool = [m for m in movable if m.container]
        return pool[int(rng.integers(len(pool)))], None, None
    pool = [m for m in movable if m.container is None]
    rooms = []
    if kind != "move":
        rooms = _rooms(kind, movable, containers)
        pool = [m for m in pool if any(_fits(m, c, footprints, fits) for c in rooms)]
    fresh = [m for m in pool if m.id not in moved] or pool
    obj = fresh[int(rng.integers(len(fresh)))]
    if kind == "move":
        return obj, None, None
    rooms = [c for c in rooms if _fits(obj, c, footprints, fits)]
    c = rooms[int(rng.integers(len(rooms)))]
    taken = {m.sub_slot for m in _inside(c, movable)}
    sub = min(set(range(len(sub_slots(c.type)))) - taken)
    return obj, c, sub


def carry_point(e: PlannedEvent, t: float, z_to: float) -> np.ndarray:
    """The carried object's centre at time `t` in [t_start, t_end]: up, across, down."""
    p0 = e.p_from
    top0 = np.array([p0[0], p0[1], LIFT_Z])
    top1 = np.array([e.xy_to[0], e.xy_to[1], LIFT_Z])
    p1 = np.array([e.xy_to[0], e.xy_to[1], z_to])
    span = max(e.t_end - e.t_start, 1e-6)
    s = float(np.clip((t - e.t_start) / span, 0.0, 1.0))
    legs = [np.linalg.norm(top0 - p0), np.linalg.norm(top1 - top0), np.linalg.norm(p1 - top1)]
    total = sum(legs) or 1.0
    d = s * total
    for a, b, length in ((p0, top0, legs[0]), (top0, top1, legs[1]), (top1, p1, legs[2])):
        if d <= length or length == legs[2]:
            return a + (b - a) * (d / length if length > 0 else 1.0)
        d -= length
    return p1
