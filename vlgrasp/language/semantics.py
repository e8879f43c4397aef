"""Reference semantics of the table-top vocabulary: what a description denotes in a world.

A `Ref` is a referring description — type, colour and size words, and at most one of an
absolute place ("on the left"), an ordinal ("the second … from the left") or a relation to
landmarks ("left of the red mug", "between the duck and the cube").  `denote` returns the ids of
the objects it picks out; the dataset generator writes only descriptions that pick out exactly
their target *with a margin* (`clear_referent`), so a resolver judged on them is judged on
language, not on pixel-level ties.

Spatial words are read in the camera image as a person looking at it says them (docs/design.md):
left = smaller column, front = larger row.  Positions are bbox centres in image-normalised
coordinates (u/W, v/H), so the thresholds below do not depend on the image size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vlgrasp.core.geometry import project_points
from vlgrasp.core.world import World, WorldObject

PLACES = ("left", "right", "front", "back", "middle")
DIRECTIONS = ("left", "right", "front", "back")
RELATIONS = ("left_of", "right_of", "in_front_of", "behind", "next_to", "between")
UNKNOWN_TYPE = "unknown"

MIN_OFFSET = 0.045  # a directional relation needs this much offset (≈10 px at 224)
NEAR_RADIUS = 0.27  # "next to": centres closer than this
MARGIN = 0.035  # the generator's clear-cut margin (≈8 px at 224)
MIDDLE_RADIUS = 0.18  # a lone object is "in the middle" only this close to the image centre


@dataclass(frozen=True)
class Ref:
    """A referring description. `type` None means any object ("the red object")."""

    type: str | None = None
    color: str | None = None
    size: str | None = None
    place: str | None = None
    ordinal: tuple[int, str] | None = None  # (k ≥ 1, direction)
    relation: str | None = None
    landmarks: tuple[Ref, ...] = ()

    def __post_init__(self):
        chosen = [self.place is not None, self.ordinal is not None, self.relation is not None]
        if sum(chosen) > 1:
            raise ValueError("a Ref takes at most one of place, ordinal and relation")
        want = 2 if self.relation == "between" else 1 if self.relation else 0
        if len(self.landmarks) != want:
            raise ValueError(f"relation {self.relation!r} takes {want} landmark(s)")


def image_position(obj: WorldObject, world: World) -> np.ndarray:
    """(u/W, v/H) of the object's bbox centre, or of its projected position without a bbox."""
    cam = world.camera
    if cam is None:
        raise ValueError(f"object {obj.id!r}: spatial words need the world's camera")
    if obj.bbox is not None:
        x, y, w, h = obj.bbox
        u, v = x + w / 2.0, y + h / 2.0
    else:
        uv, _ = project_points(cam.K_array(), cam.T_array(), np.asarray([obj.position]))
        u, v = uv[0]
    return np.array([u / cam.width, v / cam.height])


def matches_words(ref: Ref, obj: WorldObject) -> bool:
    """Type, colour and size agreement. A generic noun matches any type, `unknown` included."""
    if ref.type is not None and obj.type != ref.type:
        return False
    if ref.color is not None and obj.color != ref.color:
        return False
    return ref.size is None or obj.size == ref.size


def scores(ref: Ref, world: World) -> dict[str, float]:
    """Signed fit of each word-matching object: > 0 means the description holds for it.

    Objects failing the words are absent.  The score's size says how clear-cut the answer is:
    for a place it is the gap to the runner-up, for a relation the slack to its threshold.
    Landmarks that do not denote exactly one object make every score -inf.
    """
    cands = [o for o in world.objects if matches_words(ref, o)]
    if ref.relation is not None:
        return _relation_scores(ref, world, cands)
    if not cands:
        return {}
    pos = {o.id: image_position(o, world) for o in cands}
    if ref.place is not None:
        return _extreme_scores({i: _place_key(ref.place, p) for i, p in pos.items()})
    if ref.ordinal is not None:
        k, direction = ref.ordinal
        return _ordinal_scores({i: _place_key(direction, p) for i, p in pos.items()}, k)
    return {o.id: math.inf for o in cands}


def denote(ref: Ref, world: World) -> list[str]:
    """The ids of the objects `ref` refers to, in world order (empty when none or undefined)."""
    s = scores(ref, world)
    return [o.id for o in world.objects if s.get(o.id, -math.inf) > 0]


def clear_referent(ref: Ref, world: World, margin: float = MARGIN) -> str | None:
    """The one object `ref` picks out with `margin` to spare, else None.

    Clear-cut means: the referent scores ≥ margin (landmarks recursively clear-cut too) and every
    other word-matching object scores ≤ -margin.
    """
    for lm in ref.landmarks:
        if clear_referent(lm, world, margin) is None:
            return None
    s = scores(ref, world)
    winners = [i for i, v in s.items() if v >= margin]
    close = [i for i, v in s.items() if -margin < v < margin]
    return winners[0] if len(winners) == 1 and not close else None


# -- places and ordinals -----------------------------------------------------------------
def _place_key(place: str, p: np.ndarray) -> float:
    """Smaller key = more the place: left → u, right → -u, back → v, front → -v, middle."""
    u, v = p
    return {"left": u, "right": -u, "back": v, "front": -v,
            "middle": float(np.hypot(u - 0.5, v - 0.5))}[place]


def _extreme_scores(key: dict[str, float]) -> dict[str, float]:
    """Score of being the unique minimum of `key`: the gap to the nearest rival (+ for it)."""
    out = {}
    for i, k in key.items():
        rivals = [kj for j, kj in key.items() if j != i]
        out[i] = min(rivals) - k if rivals else math.inf
    return out


def _ordinal_scores(key: dict[str, float], k: int) -> dict[str, float]:
    """Score of being the k-th smallest: the k-th gets its smaller gap, the rest its negative."""
    order = sorted(key, key=key.get)
    if k < 1 or k > len(order):
        return {i: -math.inf for i in key}
    vals = [key[i] for i in order]
    gaps = [vals[k - 1] - vals[k - 2]] if k >= 2 else []
    gaps += [vals[k] - vals[k - 1]] if k < len(vals) else []
    gap = min(gaps) if gaps else math.inf
    return {i: (gap if n == k - 1 else -gap) for n, i in enumerate(order)}


# -- relations ---------------------------------------------------------------------------
def _relation_scores(ref: Ref, world: World, cands: list[WorldObject]) -> dict[str, float]:
    marks = [denote(lm, world) for lm in ref.landmarks]
    if any(len(m) != 1 for m in marks):
        return {o.id: -math.inf for o in cands}
    ids = [m[0] for m in marks]
    anchors = [image_position(world.object(i), world) for i in ids]
    return {o.id: relation_score(ref.relation, image_position(o, world), anchors)
            for o in cands if o.id not in ids}


def relation_score(relation: str, p: np.ndarray, anchors: list[np.ndarray]) -> float:
    """Signed fit of `relation` for a point `p` against its landmark positions (normalised)."""
    if relation == "between":
        a, b = anchors
        ab = b - a
        length = float(np.hypot(*ab))
        if length < 1e-9:
            return -math.inf
        d = p - a
        t = float(np.dot(d, ab)) / length**2
        off = abs(float(ab[0] * d[1] - ab[1] * d[0])) / length  # |2-D cross product|
        return min((t - 0.1) * length, (0.9 - t) * length, 0.35 * length - off)
    du, dv = p - anchors[0]
    if relation == "next_to":
        return NEAR_RADIUS - float(np.hypot(du, dv))
    along, across = {"left_of": (-du, dv), "right_of": (du, dv),
                     "in_front_of": (dv, du), "behind": (-dv, du)}[relation]
    return float(min(along - MIN_OFFSET, along - abs(across)))


# -- public names for the grounders (additive: the DCG's geometric features reuse these) -----
def place_key(place: str, p: np.ndarray) -> float:
    """How much `p` (normalised image position) is at `place`: smaller = more (see scores)."""
    return _place_key(place, p)


def extreme_scores(key: dict[str, float]) -> dict[str, float]:
    """Per id, the signed gap by which its `key` is the unique minimum (> 0 for the extreme)."""
    return _extreme_scores(key)


def ordinal_scores(key: dict[str, float], k: int) -> dict[str, float]:
    """Per id, the signed fit of being the k-th smallest `key` (> 0 for the k-th only)."""
    return _ordinal_scores(key, k)
