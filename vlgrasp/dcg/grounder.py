"""The DCG grounder: utterance + world → the referred objects, with a probability.

`DCGGrounder.ground` parses the text, builds the scene's groundings, runs the beam search and
reads the answer off the root phrase: the objects of the goals it expresses ("pick up the red
cube" → grasp(obj3)), else the objects it expresses ("the red cube"), else those of the
highest phrase below it that expresses objects — but never below a noun phrase that grounds to
nothing: "the third cube from the left" with three cubes is no answer, not the child "cube"'s
objects (the message names the phrase that did not ground).

The answer's confidence is the *least* probable phrase assignment of the inferred grounding (each
phrase's p(Φ_i | ...) of DCG-UPUP §4.2, minimum over phrases).  DCG-UPUP thresholds the product over
all phrases, which falls with every phrase a sentence has ("a bit slower" loses to "slower" with the
same symbol); the minimum does not grow or shrink with sentence length, and one doubtful phrase
still sinks the whole answer.  It is also at most the probability that the sentence's words
were read right (`presence`: a misspelt word lowers it; the readings are listed in the answer's
`readings`).  Below `threshold` (0.75, as DCG-UPUP) the grounder says so — `object_ids` is
empty, `confident` false and `best_guess` holds what it would otherwise have answered.  A world
without objects is never a confident answer.

A noun phrase whose head names a type no perceived object has, or a word the grounder does not
know, is refused (`presence`; the resolvers' convention): `object_ids` empty, `confident`
false, `confidence` 0 and `refusal` "I do not see a banana here" / "I do not know 'zorble'".
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

from vlgrasp.core.world import World
from vlgrasp.dcg import operators as ops
from vlgrasp.dcg import ordering, presence, rewording
from vlgrasp.dcg.core.inference import DEFAULT_BEAM, Hypothesis, infer
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.scene import UNKNOWN_PERCEIVED, GroundingScene, build_scene
from vlgrasp.dcg.core.space import SymbolSpace
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import Tree, parse, tokenize
from vlgrasp.language.utterance import normalise, sentences

CONFIDENCE_THRESHOLD = 0.75


@dataclass
class Grounding:
    """A grounder's answer (the JSON `vlgrasp ground` prints)."""

    object_ids: list[str]
    kind: str | None
    confidence: float
    action: str = "none"
    phrases: list[dict] = field(default_factory=list)
    symbols: list[Symbol] = field(default_factory=list)
    ms: float = 0.0
    confident: bool = True
    best_guess: list[str] = field(default_factory=list)
    tree: str = ""
    message: str = ""
    refusal: str = ""  # one sentence for people when the grounder refuses ("I do not see ...")
    extras: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        out = {"object_ids": self.object_ids, "kind": self.kind,
               "confidence": round(self.confidence, 4), "action": self.action,
               "confident": self.confident}
        if not self.confident:
            out["best_guess"] = self.best_guess
        if self.message:
            out["message"] = self.message
        if self.refusal:
            out["refusal"] = self.refusal
        out["symbols"] = [s.to_dict() for s in self.symbols]
        out["phrases"] = self.phrases
        out["tree"] = self.tree
        out.update(self.extras)
        out["ms"] = round(self.ms, 3)
        return out


class DCGGrounder:
    """A trained DCG over a symbol space.

    `hypothetical_types`: None for the perceived world only (DCG); a tuple of known types adds
    their hypothetical objects (DCG-UPUP-Away, see `upup`).  `relabel` names learned types of
    unknown objects (the UPUP memory's classifier).
    """

    def __init__(self, model: LogLinearModel, vocab: Vocabulary, space: SymbolSpace, *,
                 threshold: float = CONFIDENCE_THRESHOLD, beam_width: int = DEFAULT_BEAM,
                 hypothetical_types: tuple[str, ...] | None = None, relabel=None,
                 name: str = "dcg"):
        self.model = model
        self.vocab = vocab
        self.space = space
        self.threshold = threshold
        self.beam_width = beam_width
        self.hypothetical_types = hypothetical_types
        self.relabel = relabel
        self.name = name

    def scene(self, world: World) -> GroundingScene:
        return build_scene(world, self.hypothetical_types, self.relabel)

    def infer(self, tree: Tree, scene: GroundingScene,
              context: tuple[Symbol, ...] = ()) -> list[Hypothesis]:
        return infer(tree, scene, self.space, self.model, self.vocab, context, self.beam_width)

    def ground(self, text: str, world: World, context: tuple[Symbol, ...] = ()) -> Grounding:
        """Ground `text` in `world`; `ParseError` (a ValueError) for text that cannot be read.

        Each sentence of `text` is normalised (`utterance`) and grounded alone; several are
        merged by `merge_sentences`."""
        t0 = time.perf_counter()
        parts = [normalise(s) for s in sentences(text)]
        results = [self.ground_described(p, world, context) for p in parts]
        result = results[0] if len(results) == 1 else merge_sentences(results, self.threshold)
        result.ms = (time.perf_counter() - t0) * 1000.0
        return result

    def ground_described(self, text: str, world: World,
                         context: tuple[Symbol, ...] = ()) -> Grounding:
        """One sentence with the `operators` applied: negation, coordination, quantity,
        superlatives."""
        parts = ops.negation_parts(text)
        if parts is not None:
            g = self._negated(parts[0], parts[1], world, context)
        elif (conj := ops.conjuncts(text)) is not None:
            g = self._coordinated(conj, world, context)
        else:
            g = self.ordered(text, world, context) or self.ground_sentence(text, world, context)
        return _checked_count(g, tokenize(text))

    def ordered(self, text: str, world: World, context=()) -> Grounding | None:
        """An ordinal / superlative sentence's object computed from the scene's order
        (`ordering`), or None when there is no order word or it does not decide."""
        order = ordering.parse_order(text) if self.vocab.generalise != "off" else None
        if order is None:
            return None
        return ordering.ground_ordered(order, text, world, self.scene(world),
                                       lambda t: self.ground_sentence(t, world, context),
                                       self.threshold)

    def _coordinated(self, texts: list[str], world: World, context) -> Grounding:
        """The union of the conjuncts' objects; the least confident conjunct decides."""
        gs = [self.ground_described(t, world, context) for t in texts]
        out = gs[0]
        ids = list(dict.fromkeys(i for g in gs for i in (g.object_ids or g.best_guess)))
        out.confidence = min(g.confidence for g in gs)
        out.confident = all(g.confident for g in gs) and bool(ids)
        out.symbols = list(dict.fromkeys(s for g in gs for s in g.symbols))
        out.phrases = [{**p, "conjunct": k} for k, g in enumerate(gs) for p in g.phrases]
        out.tree = " ".join(g.tree for g in gs)
        out.extras["conjuncts"] = texts
        _merge_lexicon(out, gs)
        out.object_ids, out.best_guess = (ids, []) if out.confident else ([], ids)
        out.message = "; ".join(g.message for g in gs if g.message)
        out.refusal = next((g.refusal for g in gs if g.refusal), "")
        return out

    def _negated(self, base: str, asserted, world: World, context) -> Grounding:
        """The objects of `base` that no `asserted` description (a string or a list of them)
        picks out."""
        asserted = [asserted] if isinstance(asserted, str) else list(asserted)
        b = self.ground_sentence(base, world, context)
        if b.refusal:
            return b
        gs = [self.ground_sentence(a, world, context) for a in asserted]
        excluded = {i for a in gs for i in (a.object_ids or a.best_guess)}
        ids = [i for i in (b.object_ids or b.best_guess) if i not in excluded]
        b.extras["negation"] = {"base": base, "excluded": sorted(excluded)}
        _merge_lexicon(b, gs)
        if excluded:
            b.confidence = min([b.confidence] + [a.confidence for a in gs])
        b.confident = bool(ids) and b.confidence >= self.threshold
        b.object_ids, b.best_guess = (ids, []) if b.confident else ([], ids)
        b.kind = b.kind if ids else None
        b.message = "" if b.confident else (
            f"not confident: nothing is {base!r} without being {' or '.join(asserted)!r}"
            if not ids
            else f"not confident: p = {b.confidence:.2f} < {self.threshold:.2f}")
        return b

    def ground_sentence(self, text: str, world: World,
                        context: tuple[Symbol, ...] = ()) -> Grounding:
        """Ground one sentence as written (no splitting, no normalisation): each of its
        wordings (`rewording`: a word of several lexicon readings gives several), the best
        kept (`rewording.pick`).  The answer's ``lexicon`` maps each word read through the
        lexicon to its path ("carton": "type:box (hypernym: carton → box)")."""
        t0 = time.perf_counter()
        scene = self.scene(world)
        results = []
        for wording in rewording.wordings(text, self.vocab):
            tree = parse(wording.text)
            best = self.infer(tree, scene, context)[0]
            g = self.answer(tree, scene, best, wording.readings)
            if wording.lexicon:
                g.extras["lexicon"] = dict(wording.lexicon)
            results.append(g)
        result = results[rewording.pick(results)]
        result.ms = (time.perf_counter() - t0) * 1000.0
        return result

    def parse(self, text: str) -> Tree:
        """The parse of `text` after respelling (see `read`)."""
        return self.read(text)[0]

    def read(self, text: str) -> tuple[Tree, list[presence.Reading]]:
        """(parse, readings of the respelt words) of the most likely wording of `text`
        (`rewording`): a word the POS lexicon does not know that the vocabulary reads as a
        misspelling, a colour name or a lexicon reading of a known word ("bule", "scarlet",
        "carton") is parsed as that word, so it gets the known word's tag (an adjective, not
        the noun an unknown word's suffix suggests).  Inflections and similar words keep their
        own form (the plural, the NNS tag, matter).  The tree shows the respelt words; the
        readings say what was respelt and how surely."""
        wording = rewording.wordings(text, self.vocab)[0]
        return parse(wording.text), wording.readings

    def answer(self, tree: Tree, scene: GroundingScene, best: Hypothesis,
               readings=()) -> Grounding:
        """The answer `best` gives (see the module docstring); `readings` are the parse's
        respellings (`read`), the tree's own are added here."""
        ids, symbols, ungrounded = answer_with_failures(tree, best)
        heads = presence.head_nouns(tree, self.vocab)
        readings = list(readings) + presence.tree_readings(tree, self.vocab, heads)
        read_p = presence.readings_probability(readings)
        confidence = min(confidence_of(best), read_p)
        kinds = [scene.by_id[i].kind for i in ids if i in scene.by_id]
        g = Grounding(object_ids=ids, kind=kinds[0] if kinds else None, confidence=confidence,
                      phrases=phrase_table(tree, best), symbols=symbols, tree=str(tree))
        if readings:
            g.extras["readings"] = [r.to_dict() for r in readings]
        # DCG-UPUP grounding an unknown phrase to an unknown perceived object is its learning
        learning = self.hypothetical_types is not None and g.kind == UNKNOWN_PERCEIVED
        sentence = "" if learning else presence.refusal(heads, scene)
        if sentence:
            return _refused(g, scene, sentence)
        problem = None
        if not scene.objects:
            problem = "the world has no objects"
        elif ungrounded and not ids and not symbols:
            problem = f"{ungrounded!r} grounds to no object"
        elif confidence < self.threshold:
            problem = f"p = {confidence:.2f} < {self.threshold:.2f}"
            if read_p < self.threshold:
                problem += f" ({presence.describe(readings)})"
        if problem:
            g.confident, g.best_guess, g.object_ids = False, ids, []
            g.message = f"not confident: {problem}; no object is given"
        return g

    def __call__(self, utterance: str, observation) -> dict:
        """The resolver interface: (utterance, observation with `.world`) → grounding dict."""
        return self.ground(utterance, observation.world).to_dict()


def _refused(g: Grounding, scene: GroundingScene, sentence: str) -> Grounding:
    """`g` as a refusal: no object, confidence 0.  Only hypothetical objects (DCG-UPUP: look
    further for one) stay as the best guess, with the planner symbols on them."""
    hypothetical = [i for i in g.object_ids if i in scene.by_id and scene.by_id[i].hypothetical]
    g.object_ids, g.best_guess, g.confident = [], hypothetical, False
    g.confidence = presence.REFUSED_CONFIDENCE
    g.kind = scene.by_id[hypothetical[0]].kind if hypothetical else None
    g.symbols = [s for s in g.symbols if s.objects() and set(s.objects()) <= set(hypothetical)]
    g.refusal = sentence
    empty = not any(not o.hypothetical for o in scene.objects)
    g.message = f"refused: {sentence}" + ("; the world has no objects" if empty else "")
    return g


def _checked_count(g: Grounding, words: list[str]) -> Grounding:
    """Not confident when the words ask for a number of objects ("the two cubes"), one
    superlative or ordinal referent ("the biggest cube"), or one object by a definite singular
    noun phrase ("the red cube" with two red cubes, or an unseen word left out), and the
    answer does not have it."""
    n = ops.requested_count(words)
    sup = ops.superlative_in(words)
    one = n is None and not sup and ops.definite_singular(words, g.tree)
    want = n if n is not None else (1 if sup or one else None)
    got = g.object_ids or g.best_guess
    if want is None or not g.confident or len(got) == want:
        return g
    what = (f"{want} object(s)" if n is not None else f"which one is the {sup}" if sup
            else "one object")
    g.confident, g.best_guess, g.object_ids = False, list(got), []
    g.message = f"not confident: the words ask for {what}, the scene gives {len(got)}"
    return g


def merge_sentences(results: list[Grounding], threshold: float) -> Grounding:
    """One answer of several sentences: the objects of the first sentence that names any, the
    planner symbols of all, the least confidence of the sentences that say something (a
    sentence that grounds to nothing, "Thanks.", is listed in the message, not counted)."""
    said = [g for g in results
            if g.object_ids or g.best_guess or g.symbols or g.refusal] or results
    first = next((g for g in said if g.object_ids or g.best_guess), said[0])
    symbols = list(dict.fromkeys(s for g in said for s in g.symbols))
    confidence = min(g.confidence for g in said)
    confident = all(g.confident for g in said)
    phrases = [{**p, "sentence": k} for k, g in enumerate(results) for p in g.phrases]
    out = Grounding(object_ids=list(first.object_ids), kind=first.kind, confidence=confidence,
                    phrases=phrases, symbols=symbols, confident=confident,
                    best_guess=list(first.best_guess or first.object_ids),
                    tree=" ".join(g.tree for g in results))
    notes = [g.message for g in said if g.message]
    notes += [f"sentence {k + 1} grounds to nothing" for k, g in enumerate(results)
              if g not in said]
    if not confident:
        out.object_ids = []
    out.message = "; ".join(notes)
    out.refusal = next((g.refusal for g in said if g.refusal), "")
    _merge_lexicon(out, results)
    return out


def _merge_lexicon(out: Grounding, parts) -> None:
    """`out`'s ``lexicon`` report with those of the groundings it was made of."""
    merged = {}
    for g in [out, *parts]:
        merged.update(g.extras.get("lexicon", {}))
    if merged:
        out.extras["lexicon"] = merged


def confidence_of(h: Hypothesis) -> float:
    """The least probable phrase assignment of `h` (length-independent; see the module)."""
    return min((r.probability for r in h.phrases.values()), default=0.0)


def answer_of(tree: Tree, h: Hypothesis) -> tuple[list[str], list[Symbol]]:
    """(object ids, planner symbols) the root expresses (see `answer_with_failures`)."""
    ids, planners, _ = answer_with_failures(tree, h)
    return ids, planners


def answer_with_failures(tree: Tree, h: Hypothesis) -> tuple[list[str], list[Symbol], str]:
    """(object ids, planner symbols, text of the first noun phrase that grounded to nothing).

    Breadth-first from the root to the first phrase with goal objects or objects; a noun
    phrase without any is a failed reference and its children are not searched."""
    phrases = tree.phrases()
    index = {id(n): i for i, n in enumerate(phrases)}
    root_syms = h.phrases[index[id(tree)]].symbols
    planners = [s for s in root_syms if s.is_planner]
    queue, failed = [tree], ""
    while queue:
        node = queue.pop(0)
        syms = h.phrases[index[id(node)]].symbols
        goals = [s.object for s in syms if s.kind == "goal" and s.object]
        objects = goals or [s.object for s in syms if s.kind == "object"]
        if objects:
            return list(dict.fromkeys(objects)), planners, failed
        if node.label == "NP" and not any(s.is_planner for s in syms):
            failed = failed or node.text()
            continue
        queue += node.child_phrases()
    return [], planners, failed


def phrase_table(tree: Tree, h: Hypothesis) -> list[dict]:
    """Each phrase's span, label, text, expressed groundings and assignment probability."""
    out = []
    for i, node in enumerate(tree.phrases()):
        r = h.phrases[i]
        out.append({"span": [node.start, node.end], "label": node.label, "text": node.text(),
                    "groundings": [s.to_dict() for s in r.symbols],
                    "probability": round(r.probability, 4)})
    return out
