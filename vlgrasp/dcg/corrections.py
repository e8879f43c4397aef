"""The corrections DCG: a correction is grounded in the context of the prior command.

`CorrectionsGrounder.correct(context, text, world)` first grounds the prior command ("pick up
the cup" → goal(grasp, cup)); its planner symbols become the context Γ_ctx of every factor of
the correction (the `X:` phrase atoms, the goal / constraint candidates built on the context
object, the "same object as the context" atoms).  The correction's root then expresses planner
symbols — `constraint {type: velocity | orientation, value}`, the safety symbol STOP
(`constraint {type: stop, value: hold}`: "stop!", "halt now", "hold on"), `cost {type: reward |
penalty, object, landmark}` (a penalty `around` an object is a keep-away: "avoid the box"),
`goal {type: grasp | place, object, landmark}` — and `merge` applies them to the context's
(Broad et al. §4.1: "merged with that of the prior context"): a goal of the same type replaces
the old one, a constraint replaces one of its type, costs accumulate.

A correction is `confident` only when it grounds to a planner symbol with a probability at
least the threshold: one that grounds to none ("thanks", or a word the model never learnt)
was not understood as a change to the motion, and says so.  A command or correction that
names an object the scene does not hold is refused (the resolvers' convention: `object_ids`
empty, `confident` false, `confidence` 0, `refusal` "I do not see a giraffe here").
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from vlgrasp.core.world import World
from vlgrasp.dcg import operators as ops
from vlgrasp.dcg import presence
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.grounder import (
    CONFIDENCE_THRESHOLD,
    DCGGrounder,
    confidence_of,
    phrase_table,
)
from vlgrasp.language.catalogue_words import type_symbol
from vlgrasp.language.grammar import LEXICON as PACKAGE_LEXICON
from vlgrasp.language.parser import Tree
from vlgrasp.language.semantics import PLACES
from vlgrasp.language.utterance import normalise, sentences
from vlgrasp.tabletop.catalog import TYPES

PARTS = ("top", "side", "handle", "bottom", "opposite_handle")
CORRECTION_SPACE = SymbolSpace(
    relation_types=PLACES + PARTS,
    region_types=("left", "right", "front", "back", "near", "above", "around"),
    goal_types=("grasp", "place"),
    constraints=(("velocity", "low"), ("velocity", "high"), ("orientation", "upright"),
                 ("stop", "hold")),
    costs=True, goal_landmarks=True)
STOP = Symbol("constraint", type="stop", value="hold")  # its `object` is the context's
REFUSED_CONFIDENCE = 0.0  # no object of the scene is meant: no grounding holds any probability
_DEFINITE = frozenset({"the", "this", "that"})


def is_stop(s: Symbol) -> bool:
    """Whether `s` is the STOP constraint (on whichever object)."""
    return s.kind == "constraint" and s.type == STOP.type and s.value == STOP.value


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
    refusal: str = ""  # "I do not see a giraffe here": nothing of the correction applies

    def to_dict(self) -> dict:
        out = {"symbols": [s.to_dict() for s in self.symbols],
               "context": [s.to_dict() for s in self.context],
               "merged": [s.to_dict() for s in self.merged],
               "confidence": round(self.confidence, 4), "confident": self.confident}
        if self.refusal:
            out.update(object_ids=[], refusal=self.refusal)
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

    def refusal(self, text: str, world: World) -> str:
        """"I do not see a giraffe here" when `text` names an object `world` does not hold;
        "" otherwise (see `absent_object`)."""
        scene = self.dcg.scene(world)
        for sentence in sentences(text):
            tree = self.dcg.parse(normalise(sentence))
            head = (self._absent_head(tree, scene, world)
                    or absent_object(tree, world, self.dcg.vocab))
            if head:
                return f"I do not see {'an' if head[0] in 'aeiou' else 'a'} {head} here"
        return ""

    def _absent_head(self, tree: Tree, scene, world: World) -> str:
        """The referring DCG's reading of the head nouns (`presence`: plurals, the package's
        nouns), less those the corpus' type aliases find in `world` (its "cup" is a mug)."""
        for head in presence.head_nouns(tree, self.dcg.vocab):
            if head.status == presence.UNKNOWN_WORD or presence.is_present(head, scene):
                continue  # an unknown word is the model's to weigh; `absent_object` asks
            types = object_types(head.name, world, self.dcg.vocab) or {head.type}
            if not any(o.type in types for o in world.objects):
                return head.name
        return ""

    def correct(self, context: str | None, text: str, world: World) -> Correction:
        """Ground `text` after the prior command `context` (None: no context).

        Each sentence of the correction ("By the handle. Slowly.") is normalised and grounded
        in the same context; their symbols are merged, the least confident decides.  A command
        or correction naming an absent object is refused (`refusal`)."""
        t0 = time.perf_counter()
        refused = (self.refusal(context, world) if context else "") or self.refusal(text, world)
        if refused:
            return Correction([], [], [], REFUSED_CONFIDENCE, False, refusal=refused,
                              message=f"{refused}; the prior command stands",
                              ms=(time.perf_counter() - t0) * 1000.0)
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
        confidence = min(said) if said else unactionable_confidence(min(unsaid))
        planners = sorted(planners)
        out = Correction(symbols=planners, context=list(ctx), merged=merge(ctx, planners),
                         confidence=confidence,
                         confident=bool(planners) and confidence >= self.threshold,
                         phrases=phrases, tree=" ".join(trees))
        if not planners:
            out.message = (f"I did not understand {text.strip()!r} as a change to the motion: "
                           f"it grounds to no planner symbol (p = {confidence:.2f}); the prior "
                           f"command stands")
            out.merged = list(ctx)
        elif not out.confident:
            out.message = (f"not confident: p = {confidence:.2f} < {self.threshold:.2f}; "
                           f"the prior command stands")
            out.symbols, out.merged = [], list(ctx)
        out.ms = (time.perf_counter() - t0) * 1000.0
        return out

    def __call__(self, utterance: str, observation) -> dict:
        """Resolver interface; `observation.context` holds the prior command."""
        return self.correct(getattr(observation, "context", None), utterance,
                            observation.world).to_dict()


def unactionable_confidence(p_nothing: float) -> float:
    """Confidence that a correction whose best grounding holds no planner symbol (with
    probability `p_nothing`) means a change to the motion: at most the probability of the other
    readings, 1 − p, and no more than the grounding's own certainty p — never above ½, so it
    stays below any threshold over ½."""
    return min(p_nothing, 1.0 - p_nothing)


def object_types(word: str, world: World, vocab) -> set[str] | None:
    """The object types `word` names (with the world's type names of the same lexicon symbol:
    the corrections worlds' "cup" is the catalogue's "mug"), or None when it names no object
    type: a word of the vocabulary that means something else ("speed", "handle", "moment"),
    or a word nobody told the grounder names an object and that is no catalogue type."""
    if word in {o.type for o in world.objects} or word in TYPES:
        types = {word}
    else:
        resolved = vocab.resolve(word)
        if resolved is None:
            return None
        meaning = vocab.lexicon.get(resolved[0], {})
        if "type" not in meaning:
            return None
        types = {meaning["type"]}
    return types | same_type_names(types, {o.type for o in world.objects} | set(TYPES))


def same_type_names(types: set[str], names: set[str]) -> set[str]:
    """The type names among `names` whose lexicon type symbol is one of `types`'s."""
    def symbol(name: str) -> str | None:
        try:
            return type_symbol(name)
        except ValueError:  # a name the lexicon does not type (a taught or unknown kind)
            return None
    wanted = {symbol(t) for t in types} - {None}
    return {n for n in names if symbol(n) in wanted}


def absent_object(tree: Tree, world: World, vocab) -> str:
    """The head noun of a noun phrase of `tree` that names an object `world` does not hold;
    "" when every one is there.  A head names an object when it is a type word
    (`object_types`) or, in a definite noun phrase ("the giraffe"), a word neither the
    vocabulary nor the package's lexicon knows as anything else."""
    for node in tree.phrases():
        if node.label != "NP" or any(c.label == "NP" for c in node.child_phrases()):
            continue
        leaves = node.leaves()
        nouns = [x.word for x in leaves if x.label in ("NN", "NNS", "NNP")]
        if not nouns:
            continue
        head = nouns[-1]
        types = object_types(head, world, vocab)
        if types is None:
            unknown = vocab.resolve(head) is None and head not in PACKAGE_LEXICON
            if not (unknown and _DEFINITE & {x.word for x in leaves}):
                continue
            types = {head}
        if not any(o.type in types for o in world.objects):
            return head
    return ""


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
