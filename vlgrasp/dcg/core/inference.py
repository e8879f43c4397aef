"""Bottom-up beam search over the factor graph a parse tree instantiates (DCG-UPUP §4.1).

Phrases are visited children first.  For a phrase, every combination of its children's beam
entries (best `beam_width` combinations by joint log-probability) fixes Φ_ci and Γ_ci; the
phrase's factors then give p(φ_ij = True) for each candidate γ_ij, and the `beam_width` most
probable assignments of its φ's (independent binaries: the best thresholds at ½, the next ones
flip the least certain variables) extend that combination.  The phrase keeps the `beam_width`
best extended entries overall.  An entry's log-probability is the sum over every phrase of its
subtree of log p(assignment), so the root's best entry is the most probable grounding of the
whole utterance and exp(log-probability) is its confidence.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from vlgrasp.dcg.core import features as feat
from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.scene import GroundingScene
from vlgrasp.dcg.core.space import Children, SymbolSpace, candidates, summarize
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import Tree

DEFAULT_BEAM = 4
_FLIP_POOL = 4  # k-best assignments are searched among flips of the 4 least certain φ's
_P_MIN = 1e-12
_PRUNE = math.log(1e6)


@dataclass(frozen=True)
class PhraseResult:
    """One phrase's expressed groundings and the probability of its φ assignment."""

    symbols: tuple[Symbol, ...]
    probability: float
    candidates: int


@dataclass(frozen=True)
class Hypothesis:
    """A beam entry: log-probability and the result of every phrase of a subtree."""

    logp: float
    phrases: dict  # phrase index (in tree.phrases() order) → PhraseResult


def factor_inputs(node: Tree, info: feat.PhraseInfo, scene: GroundingScene,
                  space: SymbolSpace, children: Children, context: tuple[Symbol, ...]):
    """(candidates, their grounding atoms) of one phrase under one child configuration."""
    cands = candidates(space, scene, children, context)
    cg = feat.child_geometry(scene, children)
    atoms = [feat.candidate_atoms(s, info, children, cg, scene, context) for s in cands]
    return cands, atoms


def k_best_assignments(p: np.ndarray, k: int) -> list[tuple[float, np.ndarray]]:
    """The k most probable 0/1 assignments of independent variables with P(1) = p."""
    p = np.clip(p, _P_MIN, 1.0 - _P_MIN)
    best = p > 0.5
    base = float(np.sum(np.log(np.where(best, p, 1.0 - p))))
    if k <= 1 or len(p) == 0:
        return [(base, best)]
    cost = np.abs(np.log(p) - np.log1p(-p))  # log-prob lost by flipping each variable
    pool = [int(i) for i in np.argsort(cost)[: min(_FLIP_POOL, len(p))]]
    costs = [float(cost[i]) for i in pool]
    subsets = sorted((sum(costs[j] for j in combo), combo)
                     for r in range(len(pool) + 1)
                     for combo in itertools.combinations(range(len(pool)), r))
    out = []
    for total, combo in subsets[:k]:
        x = best.copy()
        for j in combo:
            x[pool[j]] = not x[pool[j]]
        out.append((base - total, x))
    return out


def infer(tree: Tree, scene: GroundingScene, space: SymbolSpace, model: LogLinearModel,
          vocab: Vocabulary, context: tuple[Symbol, ...] = (),
          beam_width: int = DEFAULT_BEAM) -> list[Hypothesis]:
    """The root's beam, best first."""
    phrases = tree.phrases()
    index = {id(node): i for i, node in enumerate(phrases)}
    beams: dict[int, list[Hypothesis]] = {}
    for i, node in enumerate(phrases):
        kids = [index[id(c)] for c in node.child_phrases()]
        labels = [c.label for c in node.child_phrases()]
        info = feat.phrase_info(node, vocab, node is tree, context)
        factors: dict = {}  # children's expressed symbols → this phrase's k-best assignments
        entries = []
        for combo in _child_combinations([beams[c] for c in kids], beam_width):
            merged = {}
            for h in combo:
                merged.update(h.phrases)
            expressed = tuple(merged[c].symbols for c in kids)
            if expressed not in factors:
                children = summarize(scene, labels, list(expressed))
                cands, atoms = factor_inputs(node, info, scene, space, children, context)
                probs = model.probabilities(info.atoms, atoms)
                factors[expressed] = [
                    (logp, PhraseResult(tuple(c for c, on in zip(cands, x, strict=True) if on),
                                        math.exp(logp), len(cands)))
                    for logp, x in k_best_assignments(probs, beam_width)]
            base = sum(h.logp for h in combo)
            entries += [Hypothesis(base + logp, {**merged, i: result})
                        for logp, result in factors[expressed]]
        beams[i] = _prune(entries, beam_width)
        for c in kids:  # children's beams are folded into this one
            del beams[c]
    return beams[len(phrases) - 1]


def _prune(entries: list[Hypothesis], width: int) -> list[Hypothesis]:
    """The `width` best entries, without those a million times less probable than the best
    (they cannot come back: a factor would have to prefer them by as much)."""
    entries.sort(key=lambda h: -h.logp)
    best = entries[0].logp
    return [h for h in entries[:width] if h.logp >= best - _PRUNE]


def _child_combinations(child_beams: list[list[Hypothesis]], width: int):
    """Up to `width` combinations of one entry per child, most probable first."""
    if not child_beams:
        return [()]
    combos = list(itertools.product(*child_beams))
    combos.sort(key=lambda c: -sum(h.logp for h in c))
    best = sum(h.logp for h in combos[0])
    return [c for c in combos[:width] if sum(h.logp for h in c) >= best - _PRUNE]
