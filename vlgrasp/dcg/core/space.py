"""The grounding space Γ^i of a phrase: which symbols its correspondence variables range over.

Every phrase ranges over the scene's objects, the space's relation types, and the symbols its
children make possible: regions anchored on the objects the child phrases express, and — when
the space has planner symbols — goals, constraints and costs built from the children and the
prior command's context (Broad et al. §4.1).  Building regions from the children's expressed objects
(the beam's child configurations) keeps Γ^i linear in the number of objects instead of
enumerating every relation × object pair.

`Children` summarises what the child phrases express in one beam configuration; the same
summary conditions the features (Φ_ci, Γ_ci in the papers' factors).
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.language.semantics import PLACES

REFERRING_RELATIONS = PLACES
REFERRING_REGIONS = ("left", "right", "front", "back", "near")


@dataclass(frozen=True)
class SymbolSpace:
    """What a phrase may ground to besides objects.

    `relation_types`: spatial relations by type alone; `region_types`: one-anchor regions
    (``between`` is added for two anchors); `goal_types`; `constraints`: (type, value) pairs;
    `costs`: whether reward / penalty costs exist; `hypothetical_types`: None for a perceived
    world only (DCG), else the known types that get a hypothetical object (DCG-UPUP-Away).
    """

    relation_types: tuple[str, ...] = REFERRING_RELATIONS
    region_types: tuple[str, ...] = REFERRING_REGIONS
    goal_types: tuple[str, ...] = ("grasp",)
    constraints: tuple[tuple[str, str], ...] = ()
    costs: bool = False
    goal_landmarks: bool = False


@dataclass(frozen=True)
class Children:
    """What the child phrases of one configuration express."""

    labels: tuple[str, ...]
    symbols: frozenset[Symbol]
    objects: tuple[str, ...]  # object ids, scene order
    relations: tuple[str, ...]  # relation types
    regions: tuple[Symbol, ...]
    planners: tuple[Symbol, ...]

    @property
    def object_set(self) -> frozenset[str]:
        return frozenset(self.objects)


def summarize(scene: GroundingScene, labels, expressed: list) -> Children:
    """`expressed`: the symbol collections of each child phrase (same order as `labels`)."""
    every = frozenset(s for group in expressed for s in group)
    objects = scene.sort_ids(s.object for s in every if s.kind == "object")
    return Children(
        labels=tuple(labels), symbols=every, objects=objects,
        relations=tuple(sorted({s.type for s in every if s.kind == "relation"})),
        regions=tuple(sorted(s for s in every if s.kind == "region")),
        planners=tuple(sorted(s for s in every if s.is_planner)))


NO_CHILDREN = Children((), frozenset(), (), (), (), ())


def candidates(space: SymbolSpace, scene: GroundingScene, children: Children,
               context: tuple[Symbol, ...] = ()) -> list[Symbol]:
    """Γ^i for one child configuration, without duplicates, in a fixed order."""
    out = [sym.obj(o.id) for o in scene.objects]
    out += [sym.relation(t) for t in space.relation_types]
    out += _regions(space, children)
    if space.goal_types:
        out += _goals(space, children, context)
    out += _constraints(space, context)
    if space.costs:
        out += _costs(children)
    out += [s for s in children.planners]
    seen: set = set()
    unique = []
    for s in out:
        if s not in seen:
            seen.add(s)
            unique.append(s)
    return unique


def context_objects(context: tuple[Symbol, ...]) -> tuple[str, ...]:
    """Objects the prior command acts on (its goals' objects)."""
    return tuple(dict.fromkeys(s.object for s in context if s.kind == "goal" and s.object))


def _regions(space: SymbolSpace, ch: Children) -> list[Symbol]:
    out = list(ch.regions)
    if len(ch.objects) == 1:
        out += [sym.region(t, ch.objects) for t in space.region_types]
    elif len(ch.objects) == 2:
        out.append(sym.region("between", ch.objects))
    return out


def _goals(space: SymbolSpace, ch: Children, context) -> list[Symbol]:
    targets = ch.objects + context_objects(context)
    out = []
    for t in space.goal_types:
        for o in targets:
            out.append(sym.goal(t, o))
            if space.goal_landmarks:
                out += [sym.goal(t, o, r) for r in ch.relations]
                out += [sym.goal(t, o, g.type, g.anchors) for g in ch.regions
                        if o not in g.anchors]
    return out


def _constraints(space: SymbolSpace, context) -> list[Symbol]:
    target = next(iter(context_objects(context)), None)
    return [sym.constraint(t, v, target) for t, v in space.constraints]


def _costs(ch: Children) -> list[Symbol]:
    out = []
    for g in ch.regions:
        if len(g.anchors) == 1:
            out += [sym.cost(kind, g.anchors[0], g.type) for kind in ("reward", "penalty")]
    for o in ch.objects:
        out += [sym.cost(kind, o, "around") for kind in ("reward", "penalty")]
    for c in ch.planners:
        if c.kind == "cost":
            flipped = "penalty" if c.type == "reward" else "reward"
            out.append(sym.cost(flipped, c.object, c.landmark))
    return out
