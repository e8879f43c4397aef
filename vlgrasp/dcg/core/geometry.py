"""Geometric feature functions of the DCG, computed from a `GroundingScene`.

Each is the binary test a factor feature asks of one object (or the set a test picks out),
built on `semantics` — `place_key`, `extreme_scores`, `ordinal_scores`, `relation_score` — so
that "leftmost", "second from the right", "left of the duck", "between the duck and the cube"
and "next to" mean exactly what the synthetic dataset's expressions were generated to mean.

Region types are the DCG's relation names; `SEMANTIC_RELATION` maps them to the semantics'.
Results are memoised in `scene.cache` (one inference evaluates the same region many times).
"""

from __future__ import annotations

import math

from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.language.semantics import (
    DIRECTIONS,
    PLACES,
    extreme_scores,
    ordinal_scores,
    place_key,
    relation_score,
)

SEMANTIC_RELATION = {"left": "left_of", "right": "right_of", "front": "in_front_of",
                     "back": "behind", "near": "next_to", "between": "between"}
GROUPS = ("all", "type", "color", "type_color")
MAX_RANK = 4


def extreme_among(scene: GroundingScene, ids, place: str) -> frozenset[str]:
    """The object of `ids` that is most at `place` (a lone object is its own extreme)."""
    if place not in PLACES:
        return frozenset()
    key = ("extreme", place, scene.sort_ids(ids))
    if key not in scene.cache:
        every = place_keys(scene, place)
        keys = {i: every[i] for i in ids if i in every}
        scene.cache[key] = frozenset(i for i, s in extreme_scores(keys).items() if s > 0)
    return scene.cache[key]


def group_extremes(scene: GroundingScene, place: str, group: str) -> frozenset[str]:
    """Objects that are the extreme at `place` of their own group: with group ``type`` this is
    "leftmost of its type"; ``color`` of its colour; ``all`` of the whole scene."""
    key = ("group_extremes", place, group)
    if key not in scene.cache:
        keys = place_keys(scene, place)
        groups: dict = {}
        for o in scene.positioned():
            groups.setdefault(_group_key(o, group), {})[o.id] = keys[o.id]
        # a lone member is its own extreme (extreme_scores gives it +inf): skip the call
        scene.cache[key] = frozenset(i for g in groups.values() for i, s in
                                     (extreme_scores(g) if len(g) > 1 else
                                      {k: math.inf for k in g}).items() if s > 0)
    return scene.cache[key]


def strict_extreme_places(scene: GroundingScene, o, group: str) -> set[str]:
    """Places where `o` is the extreme of its group, its group having other members (a lone
    object is trivially extreme everywhere and says nothing about a place word)."""
    key = ("group_size", group)
    if key not in scene.cache:
        sizes: dict = {}
        for x in scene.positioned():
            sizes[_group_key(x, group)] = sizes.get(_group_key(x, group), 0) + 1
        scene.cache[key] = sizes
    if o.position is None or scene.cache[key].get(_group_key(o, group), 0) < 2:
        return set()
    return {p for p in PLACES if o.id in group_extremes(scene, p, group)}


def place_keys(scene: GroundingScene, place: str) -> dict[str, float]:
    """`semantics.place_key` of every positioned object (memoised per scene)."""
    key = ("place_keys", place)
    if key not in scene.cache:
        scene.cache[key] = {o.id: place_key(place, o.position) for o in scene.positioned()}
    return scene.cache[key]


def _group_key(o, group: str):
    return {"all": None, "type": o.type, "color": o.color,
            "type_color": (o.type, o.color)}[group]


def ordinal_rank(scene: GroundingScene, ids, direction: str) -> dict[str, int]:
    """k (1…MAX_RANK) for each object of `ids` that is clearly the k-th from `direction`."""
    if direction not in DIRECTIONS:
        return {}
    key = ("rank", direction, scene.sort_ids(ids))
    if key not in scene.cache:
        every = place_keys(scene, direction)
        keys = {i: every[i] for i in ids if i in every}
        ranks = {}
        for k in range(1, min(MAX_RANK, len(keys)) + 1):
            for i, s in ordinal_scores(keys, k).items():
                if s > 0:
                    ranks[i] = k
        scene.cache[key] = ranks
    return scene.cache[key]


def region_scores(scene: GroundingScene, type_: str, anchors) -> dict[str, float]:
    """Signed fit of every positioned non-anchor object to the region (> 0: inside).

    ``between`` takes two anchors, the others one; anything else gives an empty dict.
    """
    relation = SEMANTIC_RELATION.get(type_)
    anchors = tuple(anchors)
    want = 2 if type_ == "between" else 1
    if relation is None or len(anchors) != want:
        return {}
    key = ("region", type_, anchors)
    if key not in scene.cache:
        marks = [scene.by_id.get(a) for a in anchors]
        if any(m is None or m.position is None for m in marks):
            scene.cache[key] = {}
        else:
            points = [m.position for m in marks]
            scene.cache[key] = {o.id: relation_score(relation, o.position, points)
                                for o in scene.positioned() if o.id not in anchors}
    return scene.cache[key]


def in_region(scene: GroundingScene, object_id: str, type_: str, anchors) -> bool:
    """Relative position to landmark(s): is the object left of / between / next to them?"""
    return region_scores(scene, type_, anchors).get(object_id, -math.inf) > 0


def best_in_region(scene: GroundingScene, ids, type_: str, anchors) -> str | None:
    """Of `ids`, the object that fits the region best (even when none fits it clearly)."""
    scores = region_scores(scene, type_, anchors)
    fits = [(scores[i], i) for i in ids if i in scores and scores[i] > -math.inf]
    return max(fits)[1] if fits else None


def next_to(scene: GroundingScene, object_id: str, anchor: str) -> bool:
    return in_region(scene, object_id, "near", (anchor,))


def between(scene: GroundingScene, object_id: str, a: str, b: str) -> bool:
    return in_region(scene, object_id, "between", (a, b))
