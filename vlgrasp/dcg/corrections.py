"""The corrections DCG: a correction is grounded in the context of the prior command.

`CorrectionsGrounder.correct(context, text, world)` first grounds the prior command ("pick up
the cup" → goal(grasp, cup)); its planner symbols become the context Γ_ctx of every factor of
the correction (the `X:` phrase atoms, the goal / constraint candidates built on the context
object, the "same object as the context" atoms).  The correction's root then expresses planner
symbols — `constraint {type: velocity | orientation, value}`, `cost {type: reward | penalty,
object, landmark}`, `goal {type: grasp | place, object, landmark}` — and `merge` applies them to
the context's (Broad et al. §4.1: "merged with that of the prior context"): a goal of the same type
replaces the old one, a constraint replaces one of its type, costs accumulate.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from vlgrasp.core.world import World
from vlgrasp.dcg import operators as ops
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.grounder import (
    CONFIDENCE_THRESHOLD,
    DCGGrounder,
    confidence_of,
    phrase_table,
)
from vlgrasp.language.semantics import PLACES
from vlgrasp.language.utterance import normalise, sentences

PARTS = ("top", "side", "handle", "bottom", "opposite_handle")
CORRECTION_SPACE = SymbolSpace(
    relation_types=PLACES + PARTS,
    region_types=("left", "right", "front", "back", "near", "above", "around"),
    goal_types=("grasp", "place"),
    constraints=(("velocity", "low"), ("velocity", "high"), ("orientation", "upright")),
    costs=True, goal_landmarks=True)


@dataclass
class Correction:
    """What `vlgrasp correct` prints."""

    symbols: list[Symbol]
    context: list[Symbol]
    merged: list[Symbol]
    confidence: float
    confident: bool
    phrases: list[dict] = field(default_factory=list)
    tree: str = ""
    ms: float = 0.0
    message: str = ""

    def to_dict(self) -> dict:
        out = {"symbols": [s.to_dict() for s in self.symbols],
               "context": [s.to_dict() for s in self.context],
               "merged": [s.to_dict() for s in self.merged],
               "confidence": round(self.confidence, 4), "confident": self.confident}
        if self.message:
            out["message"] = self.message
        out.update({"phrases": self.phrases, "tree": self.tree, "ms": round(self.ms, 3)})
        return out


class CorrectionsGrounder:
    """A DCG over `CORRECTION_SPACE` (its `dcg` is trained on commands and corrections)."""

    def __init__(self, dcg: DCGGrounder, threshold: float = CONFIDENCE_THRESHOLD):
        self.dcg = dcg
        self.threshold = threshold

    def context_symbols(self, command: str, world: World) -> tuple[Symbol, ...]:
        """The planner symbols of the prior command's most probable grounding; when that has no
        goal (a wording the corpus lacks: "grab the mug", "move the cup to the right"), the
        goal its verb and noun say (`fallback_goal`)."""
        tree = self.dcg.parse(command)
        best = self.dcg.infer(tree, self.dcg.scene(world))[0]
        out = tuple(s for s in best.phrases[len(tree.phrases()) - 1].symbols if s.is_planner)
        named = named_objects(tree, world, self.dcg.vocab)
        goals = [s for s in out if s.kind == "goal"]
        # a goal on an object of another type than the command names (the corpus' cups are
        # white: "the mug" can ground to a white box) gives way to the named object's goal
        if goals and (not named or all(s.object in named for s in goals)):
            return out
        goal = fallback_goal(tree, named)
        return tuple(s for s in out if s.kind != "goal") + ((goal,) if goal is not None else ())

    def correct(self, context: str | None, text: str, world: World) -> Correction:
        """Ground `text` after the prior command `context` (None: no context).

        Each sentence of the correction ("By the handle. Slowly.") is normalised and grounded
        in the same context; their symbols are merged, the least confident decides."""
        t0 = time.perf_counter()
        ctx = self.context_symbols(normalise(context), world) if context else ()
        scene = self.dcg.scene(world)
        planners, said, unsaid, phrases, trees = [], [], [], [], []
        for k, sentence in enumerate(sentences(text)):
            tree = self.dcg.parse(normalise(sentence))
            best = self.dcg.infer(tree, scene, ctx)[0]
            root = best.phrases[len(tree.phrases()) - 1].symbols
            found = [s for s in root if s.is_planner]
            if ops.has_negation(sentence):  # "avoid going over the box": a penalty
                found = ops.negated_costs(found)
                found = ops.negated_speed(found, [x.word for x in tree.leaves()])  # "not so fast"
            # a sentence that says nothing ("Thanks.") does not count against the others
            (said if found else unsaid).append(confidence_of(best))
            planners += [s for s in found if s not in planners]
            phrases += [{**p, "sentence": k} for p in phrase_table(tree, best)]
            trees.append(str(tree))
        confidence = min(said or unsaid)
        planners = sorted(planners)
        out = Correction(symbols=planners, context=list(ctx), merged=merge(ctx, planners),
                         confidence=confidence, confident=confidence >= self.threshold,
                         phrases=phrases, tree=" ".join(trees))
        if not out.confident:
            out.message = (f"not confident: p = {confidence:.2f} < {self.threshold:.2f}; "
                           f"the prior command stands")
            out.symbols, out.merged = [], list(ctx)
        elif not planners:
            out.message = "the correction grounds to no planner symbol"
        out.ms = (time.perf_counter() - t0) * 1000.0
        return out

    def __call__(self, utterance: str, observation) -> dict:
        """Resolver interface; `observation.context` holds the prior command."""
        return self.correct(getattr(observation, "context", None), utterance,
                            observation.world).to_dict()


def named_objects(tree, world: World, vocab) -> list[str]:
    """Ids of the world's objects of a type the tree's words name: through the lexicon, or a
    word that is itself the name of a type there (a catalogue's "mug", which the corpus only
    knows as its worlds' "cup")."""
    world_types = {o.type for o in world.objects}
    types = set()
    for leaf in tree.leaves():
        resolved = vocab.resolve(leaf.word)
        if resolved is not None:
            types |= {m for p, m in vocab.lexicon.get(resolved[0], {}).items() if p == "type"}
        if leaf.word in world_types:
            types.add(leaf.word)
    return [o.id for o in world.objects if o.type in types]


def fallback_goal(tree, objs: list[str]) -> Symbol | None:
    """grasp (a plain verb) or place (a verb of motion, `grammar`'s VBM) of the one object the
    command's words name (`objs`, from `named_objects`), with the place word it ends on ("to
    the right"); None when they name no object or several."""
    leaves = [(leaf.word, leaf.label) for leaf in tree.leaves()]
    if len(objs) != 1:
        return None
    if any(tag == "VBM" for _, tag in leaves):
        place = next((w for w, _ in reversed(leaves) if w in PLACES), None)
        return Symbol("goal", type="place", object=objs[0], landmark=place)
    return Symbol("goal", type="grasp", object=objs[0])


def merge(context, correction) -> list[Symbol]:
    """The context's planner symbols with the correction applied (see the module docstring)."""
    out = list(context)
    for s in correction:
        if s.kind == "goal":
            out = [c for c in out if not (c.kind == "goal" and c.type == s.type)]
        elif s.kind == "constraint":
            out = [c for c in out if not (c.kind == "constraint" and c.type == s.type)]
        elif s in out:
            continue
        out.append(s)
    return out
