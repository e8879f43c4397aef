"""Planner symbols → the task and the optimiser's terms (Broad et al. §4.1.2 → §4.2).

A running task is a `TaskSettings`: which object the hand takes, whether it is only picked up
(`goal grasp`) or also placed (`goal place`, with a landmark object and a relation), the part
it is grasped by, a speed factor, the upright constraint and the path's reward / penalty
regions.  `task_from_command` builds it from a command: the corrections DCG's context grounding
decides grasp or place where it has a goal, the command's verb otherwise (move / put / place /
carry: place); the objects are the world's objects whose type words (the lexicon's,
`named_types`) the command names, in order (the first is taken, the last other one is the
place's landmark), and the place relation is the command's last place word ("to the right of
the box": right; "on the plate": on).

`apply_symbols` applies a correction's symbols as `merge` does in the corrections DCG:

| symbol | effect |
| --- | --- |
| `constraint velocity low` / `high` | speed factor `SLOW_FACTOR` / `FAST_FACTOR` (re-timing) |
| `constraint orientation upright` | the held object's up axis within 10° of vertical |
| `constraint stop hold` (STOP) | the arm decelerates to rest at once and holds there |
| `cost reward <obj> <region>` | the path's nearest knot pulled into the region of obj |
| `cost penalty <obj> <region>` | every knot pushed out of that region |
| `cost penalty <obj> around` | keep away: tool and held object ≥ the clearance from obj |
| `goal grasp <obj> <part>` | grasp on that part (top, side, handle, bottom) |
| `goal place <obj> <relation>` | place at that relation (of the landmark) |
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

from sim_grasp.scenes.grasp_parts import PARTS
from vlgrasp.core.world import World
from vlgrasp.language.catalogue_words import type_words, types_of
from vlgrasp.language.lexicon import MAX_PHRASE
from vlgrasp.language.utterance import normalise
from vlgrasp.tabletop.catalog import TYPES

SLOW_FACTOR = 0.5  # "slower": half the speed (twice the remaining duration)
FAST_FACTOR = 1.6  # "faster": 1.6 times, capped at 90 % of each joint's URDF velocity limit
PLACE_VERBS = ("move", "put", "place", "carry", "bring", "set", "take")
PLACE_WORDS = {"left": "left", "right": "right", "front": "front", "behind": "back",
               "back": "back", "on": "on", "onto": "on", "top": "on"}
TYPE_WORDS = type_words(TYPES)  # the lexicon's words of the catalogue's types → their type
REGIONS = ("above", "back", "front", "left", "right", "near", "around", "away")


class TaskError(ValueError):
    """A command that names no task the scene allows (no object of its words, no command)."""


@dataclass(frozen=True)
class TaskSettings:
    """The running task; see the module docstring."""

    object_id: str
    goal: str  # "grasp" | "place"
    landmark_id: str | None = None
    relation: str | None = None
    part: str = "top"
    speed: float = 1.0
    upright: bool = False
    stop: bool = False  # a STOP correction: decelerate to rest and hold
    start_xy: tuple[float, float] | None = None  # where a place without a landmark counts from
    rewards: tuple[tuple[str, str], ...] = field(default_factory=tuple)  # (object, region)
    penalties: tuple[tuple[str, str], ...] = field(default_factory=tuple)

    def to_dict(self) -> dict:
        return {"object": self.object_id, "goal": self.goal, "landmark": self.landmark_id,
                "relation": self.relation, "start_xy": self.start_xy, "part": self.part,
                "speed": self.speed, "stop": self.stop,
                "upright": self.upright, "rewards": [list(r) for r in self.rewards],
                "penalties": [list(p) for p in self.penalties]}


def _words(text: str) -> list[str]:
    return re.findall(r"[a-z]+", normalise(text).lower())


def named_types(words: list[str], world: World) -> list[str]:
    """The object types `words` name, in order: at each word the lexicon's longest entry
    ("jenga block" is one noun); a word naming several types ("block": cube, jenga) takes the
    first the world holds (the scene decides), else the first in the catalogue's order."""
    present = {o.type for o in world.objects}
    out, i = [], 0
    while i < len(words):
        for n in range(min(MAX_PHRASE, len(words) - i), 0, -1):
            types = types_of(" ".join(words[i:i + n]), TYPES)
            if types:
                out.append(next((t for t in types if t in present), types[0]))
                break
        i += n
    return out


def task_from_command(command: str | None, world: World, context_symbols=()) -> TaskSettings:
    """The task of `command` in `world` (module docstring); `TaskError` when there is none."""
    if not command or not command.strip():
        raise TaskError("a correction needs a running command (give --command)")
    words = _words(command)
    named = named_types(words, world)
    ids = []
    for type_ in named:
        match = [o.id for o in world.objects if o.type == type_]
        if not match:
            raise TaskError(f"the command names a {type_} and the scene has none "
                            f"(objects: {', '.join(o.type for o in world.objects)})")
        ids.append(match[0])
    if not ids:
        raise TaskError(f"the command {command!r} names no object of the scene")
    goals = [s for s in context_symbols if s.kind == "goal"]
    if goals:
        goal = goals[-1].type
    else:
        goal = "place" if words and words[0] in PLACE_VERBS else "grasp"
    others = [i for i in ids if i != ids[0]]
    relations = [PLACE_WORDS[w] for w in words if w in PLACE_WORDS]
    relation = (relations[-1] if relations else "on") if goal == "place" else None
    if goal == "place" and not others:  # "move the cup to the left": from where it stands
        if relation == "on":
            raise TaskError(f"the command {command!r} says where to put the object relative "
                            "to no other object of the scene")
        start = world.object(ids[0]).position
        return TaskSettings(ids[0], goal, None, relation,
                            start_xy=(float(start[0]), float(start[1])))
    return TaskSettings(ids[0], goal, others[-1] if goal == "place" else None, relation)


def apply_symbols(task: TaskSettings, symbols) -> TaskSettings:
    """`task` with a correction's planner symbols applied (module docstring's table)."""
    out = task
    for s in symbols:
        if s.kind == "constraint" and s.type == "velocity":
            out = replace(out, speed=SLOW_FACTOR if s.value == "low" else FAST_FACTOR)
        elif s.kind == "constraint" and s.type == "orientation":
            out = replace(out, upright=True)
        elif s.kind == "constraint" and s.type == "stop":
            out = replace(out, stop=True)
        elif s.kind == "cost" and getattr(s, "landmark", None) in REGIONS:
            entry = ((s.object, s.landmark),)
            if s.type == "reward" and entry[0] not in out.rewards:
                out = replace(out, rewards=out.rewards + entry)
            elif s.type == "penalty" and entry[0] not in out.penalties:
                out = replace(out, penalties=out.penalties + entry)
        elif s.kind == "goal" and s.type == "grasp" and getattr(s, "landmark", None) in PARTS:
            out = replace(out, part=s.landmark)
        elif s.kind == "goal" and s.type == "place" and out.goal == "place":
            relation = PLACE_WORDS.get(getattr(s, "landmark", None) or "", out.relation)
            landmark = s.object if s.object not in (None, out.object_id) else out.landmark_id
            out = replace(out, relation=relation, landmark_id=landmark)
    return out
