"""A DCG over the three-phrase graph of `language`, on the package's DCG core.

The factor of phrase λ_i and candidate γ_ij is the core's log-linear model
(`vlgrasp.dcg.core.model.LogLinearModel`: p(φ_ij = True) = σ(Σ W[a, b]) over the phrase's
atoms a and the candidate's atoms b), trained by the core's L-BFGS
(`vlgrasp.dcg.core.training.fit`) on a corpus whose phrases are annotated with their true
groundings; training conditions each phrase on its children's *annotated* groundings, as the
core's `learn` does.  Inference goes children first (LM → REL → HEAD); each φ_ij is set by
p > ½ (the most probable assignment of independent binaries, the core's beam of one), and the
phrase's probability is that assignment's.  Confidence is the least probable phrase, as the
core's grounder.

`PhraseDCG(space, model, known_words)`; `train_dcg(space_name, examples, worlds)` builds one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from vlgrasp.dcg.core.model import LogLinearModel
from vlgrasp.dcg.core.training import Factor, TrainReport, fit, row_accuracy
from vlgrasp.lgtap.language.graph import HEAD, LM, REL, ROLES, phrase_atoms, phrases
from vlgrasp.lgtap.language.spaces import SPACES, Context

_P_MIN = 1e-12
CHILDREN = {LM: (), REL: (LM,), HEAD: (REL, LM)}


@dataclass
class DCGResult:
    """Each phrase's expressed symbols and assignment probability, and the phrases' text."""

    symbols: dict  # role → tuple of symbol strings
    probability: dict  # role → float
    phrases: dict  # role → text

    @property
    def confidence(self) -> float:
        return min(self.probability.values(), default=0.0)


def children_of(role: str, phs: dict, groundings: dict) -> dict:
    """What a phrase's factor is conditioned on: its children's groundings (and the LM's
    number word, which a ``has`` relation counts with, and whether the REL child is negated,
    which turns the relation's answer into its complement)."""
    kids = {c: groundings.get(c, ()) for c in CHILDREN[role] if c in phs}
    if LM in phs and role != LM:
        kids["lm_number"] = phs[LM].number()
    if role == HEAD and REL in phs and phs[REL].negated:
        kids["negated"] = True
    return kids


class PhraseDCG:
    """One trained DCG (NLU, LGP or GCI)."""

    def __init__(self, space, model: LogLinearModel, known_words: frozenset[str]):
        self.space = space
        self.model = model
        self.known_words = known_words

    def phrases(self, text: str) -> dict:
        return phrases(text, self.known_words)

    def infer(self, text_or_phrases, ctx: Context | None = None) -> DCGResult:
        phs = self.phrases(text_or_phrases) if isinstance(text_or_phrases, str) \
            else text_or_phrases
        ctx = ctx if ctx is not None else Context()
        groundings, probs = {}, {}
        for role in ROLES:
            if role not in phs:
                continue
            p = phs[role]
            kids = children_of(role, phs, groundings)
            key = ("phrase_atoms", role, p.words, tuple(c for c in CHILDREN[role] if c in phs))
            pa = ctx.cache.get(key) if ctx.cache is not None else None
            if pa is None:
                pa = phrase_atoms(p, key[3])
                if ctx.cache is not None:
                    ctx.cache[key] = pa
            cands = self.space.candidates(p, kids, ctx)
            prob = self.model.probabilities(pa, [a for _, a in cands]) if cands else \
                np.zeros(0)
            on = prob > 0.5
            groundings[role] = tuple(s for (s, _), x in zip(cands, on, strict=True) if x)
            q = np.clip(np.where(on, prob, 1.0 - prob), _P_MIN, 1.0)
            probs[role] = math.exp(float(np.sum(np.log(q))))
        return DCGResult(groundings, probs, {r: phs[r].text for r in phs})


def factors_of(space, phs: dict, gold: dict, ctx: Context) -> list[Factor]:
    """One training factor per phrase, conditioned on the children's annotated groundings."""
    out = []
    for role in ROLES:
        if role not in phs:
            continue
        kids = children_of(role, phs, gold)
        cands = space.candidates(phs[role], kids, ctx)
        want = set(gold.get(role, ()))
        out.append(Factor(phrase_atoms(phs[role], tuple(c for c in CHILDREN[role] if c in phs)),
                          tuple(a for _, a in cands), tuple(s in want for s, _ in cands)))
    return out


def corpus_words(utterances) -> frozenset[str]:
    from vlgrasp.lgtap.language.graph import tokenize
    return frozenset(w for u in utterances for w in tokenize(u))


def train_dcg(space_name: str, examples: list[dict], contexts: dict, l2: float = 0.1
              ) -> tuple[PhraseDCG, TrainReport, float]:
    """Train one DCG on `examples` ({"utterance", "world", "phrases": {role: symbols}});
    `contexts` maps world ids to their `Context`.  Returns (dcg, L-BFGS report, training
    row accuracy)."""
    space = SPACES[space_name]()
    known = corpus_words(e["utterance"] for e in examples)
    factors = []
    for e in examples:
        phs = phrases(e["utterance"], known)
        ctx = contexts.get(e.get("world"), Context())
        factors += factors_of(space, phs, e["phrases"], ctx)
    model, report = fit(factors, l2=l2)
    return PhraseDCG(space, model, known), report, row_accuracy(factors, model)
