"""The world as the grounder sees it: object symbols with their kind and image position.

`build_scene(world, hypothetical_types=...)` turns a `vlgrasp.world/1` model into the object
groundings Γ^O of DCG-UPUP: every perceived object is *known* or *unknown* perceived (type
``unknown``, or class scores too flat to trust); with `hypothetical_types` (DCG-UPUP-Away,
§3.3) one *known hypothetical* object per known type and one *unknown hypothetical* object are
added — objects that may lie outside the view, with no position, colour or size.

Positions are `semantics.image_position` (bbox centre, or the projected position), so every
spatial feature reads the image exactly as the reference semantics does.  A world without a
camera gets no positions and hence no spatial features (word features still work).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from vlgrasp.core.world import World, WorldObject
from vlgrasp.language.semantics import UNKNOWN_TYPE, image_position

KNOWN_PERCEIVED = "known_perceived"
UNKNOWN_PERCEIVED = "unknown_perceived"
KNOWN_HYPOTHETICAL = "known_hypothetical"
UNKNOWN_HYPOTHETICAL = "unknown_hypothetical"
OBJECT_KINDS = (KNOWN_PERCEIVED, UNKNOWN_PERCEIVED, KNOWN_HYPOTHETICAL, UNKNOWN_HYPOTHETICAL)
HYPOTHETICAL_PREFIX = "hyp:"
FLAT_SCORE = 0.5  # class scores whose best is below this are "uninformed" (DCG-UPUP §3.1)


@dataclass(frozen=True)
class SceneObject:
    """One object grounding: world id (or ``hyp:<type>``), words, kind, image position."""

    id: str
    type: str
    color: str | None
    size: str | None
    kind: str
    position: np.ndarray | None = field(default=None, compare=False)

    @property
    def hypothetical(self) -> bool:
        return self.kind in (KNOWN_HYPOTHETICAL, UNKNOWN_HYPOTHETICAL)

    @property
    def unknown(self) -> bool:
        return self.kind in (UNKNOWN_PERCEIVED, UNKNOWN_HYPOTHETICAL)


class GroundingScene:
    """Object groundings in world order (hypothetical ones last) and a per-scene cache."""

    def __init__(self, objects: list[SceneObject]):
        self.objects = list(objects)
        self.by_id = {o.id: o for o in self.objects}
        if len(self.by_id) != len(self.objects):
            raise ValueError("scene object ids must be unique")
        self.order = {o.id: i for i, o in enumerate(self.objects)}
        self.cache: dict = {}  # geometry results, keyed by the feature functions

    def __len__(self) -> int:
        return len(self.objects)

    def positioned(self, ids=None) -> list[SceneObject]:
        """The objects (all, or those with `ids`) that have an image position."""
        objs = self.objects if ids is None else [self.by_id[i] for i in ids if i in self.by_id]
        return [o for o in objs if o.position is not None]

    def sort_ids(self, ids) -> tuple[str, ...]:
        return tuple(sorted(set(ids), key=lambda i: self.order.get(i, len(self.order))))

    def has_kind(self, kind: str) -> bool:
        return any(o.kind == kind for o in self.objects)

    def has_perceived_type(self, type_: str) -> bool:
        return any(o.type == type_ and not o.hypothetical for o in self.objects)


def is_unknown_object(obj: WorldObject) -> bool:
    """An object perception could not classify: type ``unknown`` or flat class scores."""
    if obj.type == UNKNOWN_TYPE:
        return True
    scores = obj.class_scores
    if scores:
        total = sum(max(s, 0.0) for s in scores.values()) or 1.0
        return max(scores.values()) / total < FLAT_SCORE
    return False


def build_scene(world: World, hypothetical_types: tuple[str, ...] | None = None,
                relabel=None) -> GroundingScene:
    """The object groundings of `world` (see the module docstring).

    `relabel(obj) -> str | None` may name a learned type for an unknown object (the memory's
    classifier of DCG-UPUP); such an object becomes known perceived with that type.
    """
    objects = []
    for obj in world.objects:
        type_, kind = obj.type, KNOWN_PERCEIVED
        if is_unknown_object(obj):
            learned = relabel(obj) if relabel is not None else None
            type_, kind = (learned, KNOWN_PERCEIVED) if learned else (UNKNOWN_TYPE,
                                                                       UNKNOWN_PERCEIVED)
        objects.append(SceneObject(obj.id, type_, obj.color, obj.size, kind,
                                   _position(obj, world)))
    if hypothetical_types is not None:
        objects += hypothetical_objects(hypothetical_types)
    return GroundingScene(objects)


def hypothetical_objects(types: tuple[str, ...]) -> list[SceneObject]:
    """One known hypothetical object per type, then the unknown hypothetical one (DCG-UPUP §3.3)."""
    out = [SceneObject(HYPOTHETICAL_PREFIX + t, t, None, None, KNOWN_HYPOTHETICAL)
           for t in sorted(set(types) - {UNKNOWN_TYPE})]
    out.append(SceneObject(HYPOTHETICAL_PREFIX + UNKNOWN_TYPE, UNKNOWN_TYPE, None, None,
                           UNKNOWN_HYPOTHETICAL))
    return out


def _position(obj: WorldObject, world: World) -> np.ndarray | None:
    if world.camera is None:
        return None
    return image_position(obj, world)
