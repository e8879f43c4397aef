"""From annotated corpora to a trained DCG: parse, align, collect factors, fit.

Training conditions every phrase on the *annotated* groundings of its children (the factor
graph is fully observed in a corpus), so each phrase contributes one factor whose candidates
are built exactly as at inference.  Annotated symbols that the candidate builder cannot
produce are counted (`unreachable`) rather than silently trained on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from vlgrasp.dcg.core import geometry as geo
from vlgrasp.dcg.core.corpus import Corpus, Example, align
from vlgrasp.dcg.core.features import named_group, phrase_info
from vlgrasp.dcg.core.inference import factor_inputs
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.scene import GroundingScene, build_scene
from vlgrasp.dcg.core.space import SymbolSpace, summarize
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.core.training import DEFAULT_L2, DEFAULT_MAX_ITER, Factor, fit
from vlgrasp.dcg.words.vocabulary import Vocabulary, estimate_lexicon
from vlgrasp.language.parser import Tree, parse, tokenize


@dataclass
class Prepared:
    """An example parsed and aligned: its tree, node → annotated symbols, its scene."""

    example: Example
    tree: Tree
    gold: dict
    scene: GroundingScene
    context: tuple[Symbol, ...] = ()
    context_tree: Tree | None = None
    context_gold: dict | None = None
    unaligned: int = 0


def prepare(corpus: Corpus, hypothetical_types=None, relabel=None) -> list[Prepared]:
    """Parse and align every example (and its context command) of `corpus`."""
    out = []
    for ex in corpus.examples:
        tree = parse(ex.utterance)
        gold, missing = align(tree, ex.phrases)
        scene = build_scene(corpus.world(ex), hypothetical_types, relabel)
        item = Prepared(ex, tree, gold, scene, unaligned=missing)
        if ex.context is not None:
            ctree = parse(ex.context["utterance"])
            cgold, cmissing = align(ctree, ex.context["phrases"])
            item.context_tree, item.context_gold = ctree, cgold
            item.context = root_planners(ctree, cgold)
            item.unaligned += cmissing
        out.append(item)
    return out


def root_planners(tree: Tree, gold: dict) -> tuple[Symbol, ...]:
    """The planner symbols the root of an annotated tree expresses (a command's context)."""
    return tuple(s for s in gold.get(id(tree), ()) if s.is_planner)


def build_vocabulary(prepared: list[Prepared], unknown_words=frozenset()) -> Vocabulary:
    """Known words = corpus words − declared unknown words; the lexicon from the annotations."""
    words = set()
    for p in prepared:
        words.update(tokenize(p.example.utterance))
        if p.context_tree is not None:
            words.update(leaf.word for leaf in p.context_tree.leaves())
    known = frozenset(words - set(unknown_words))
    first = Vocabulary(known, estimate_lexicon(_phrase_values(prepared, None), known))
    return Vocabulary(known, estimate_lexicon(_phrase_values(prepared, first), known),
                      unknown=frozenset(unknown_words) - known)


def _phrase_values(prepared: list[Prepared], vocab: Vocabulary | None) -> list:
    """(own words, property → value sets) of every annotated phrase; places need the first
    pass's lexicon (which group a phrase's words name)."""
    out = []
    for p in prepared:
        for tree, gold in _trees(p):
            for node in tree.phrases():
                if id(node) not in gold:
                    continue
                words = [w for w, _ in node.own_words()]
                leaf_np = node.label == "NP" and not node.child_phrases()
                group = None if vocab is None or not leaf_np else named_group(
                    vocab.meanings(words))
                out.append((words, _values(p.scene, gold[id(node)], leaf_np, group)))
    return out


def _values(scene: GroundingScene, symbols, leaf_np: bool, group: str | None) -> dict:
    """Property → value sets of the annotated symbols (object properties for leaf NPs only)."""
    out: dict[str, list] = {}
    for s in symbols:
        if s.kind == "object":
            o = scene.by_id.get(s.object)
            if leaf_np and o is not None:
                for prop, v in (("type", None if o.unknown else o.type), ("color", o.color),
                                ("size", o.size)):
                    out.setdefault(prop, []).append({v})
                places = geo.strict_extreme_places(scene, o, group) if group else set()
                if places:  # a lone object of its group says nothing about place words
                    out.setdefault("place", []).append(places)
        else:
            value = f"{s.type}:{s.value}" if s.kind == "constraint" else s.type
            out.setdefault(s.kind, []).append({value})
    return out


def _trees(p: Prepared):
    yield p.tree, p.gold
    if p.context_tree is not None:
        yield p.context_tree, p.context_gold


def tree_factors(tree: Tree, gold: dict, scene: GroundingScene, space: SymbolSpace,
                 vocab: Vocabulary, context=()) -> tuple[list[Factor], int]:
    """One factor per annotated phrase; returns (factors, unreachable annotated symbols)."""
    factors, unreachable = [], 0
    for node in tree.phrases():
        if id(node) not in gold:
            continue
        kids = node.child_phrases()
        children = summarize(scene, [c.label for c in kids], [gold.get(id(c), ()) for c in kids])
        info = phrase_info(node, vocab, node is tree, context)
        cands, atoms = factor_inputs(node, info, scene, space, children, context)
        wanted = set(gold[id(node)])
        unreachable += len(wanted - set(cands))
        factors.append(Factor(info.atoms, tuple(tuple(a) for a in atoms),
                              tuple(c in wanted for c in cands)))
    return factors, unreachable


def corpus_factors(prepared: list[Prepared], space: SymbolSpace,
                   vocab: Vocabulary) -> tuple[list[Factor], int]:
    factors, unreachable = [], 0
    for p in prepared:
        f, u = tree_factors(p.tree, p.gold, p.scene, space, vocab, p.context)
        factors += f
        unreachable += u
        if p.context_tree is not None:
            f, u = tree_factors(p.context_tree, p.context_gold, p.scene, space, vocab)
            factors += f
            unreachable += u
    return factors, unreachable


@dataclass(frozen=True)
class LearnReport:
    """What training did: corpus size, factors, atoms, objective, timing."""

    examples: int
    factors: int
    unreachable: int
    unaligned: int
    nll_start: float
    nll_end: float
    iterations: int
    features: int
    train_seconds: float
    total_seconds: float

    def to_dict(self) -> dict:
        return dict(self.__dict__)


def train(prepared: list[Prepared], space: SymbolSpace, vocab: Vocabulary,
          model: LogLinearModel | None = None, l2: float = DEFAULT_L2,
          max_iter: int = DEFAULT_MAX_ITER) -> tuple[LogLinearModel, LearnReport]:
    """Fit the factors of `prepared` (warm-started from `model` when given)."""
    t0 = time.perf_counter()
    factors, unreachable = corpus_factors(prepared, space, vocab)
    trained, rep = fit(factors, model, l2=l2, max_iter=max_iter)
    report = LearnReport(
        examples=len(prepared), factors=len(factors), unreachable=unreachable,
        unaligned=sum(p.unaligned for p in prepared), nll_start=rep.nll_start,
        nll_end=rep.nll_end, iterations=rep.iterations, features=rep.features,
        train_seconds=rep.seconds, total_seconds=time.perf_counter() - t0)
    return trained, report
