"""Training-time text augmentation: word dropout and synonym swaps within the training
vocabulary, so the grounding does not lean on one wording of each description.

Synonyms come from the training grammar's own word lists (`vlgrasp.data.synthetic.phrasing`:
the rich grammar's nouns per type and size words, never the held-out grammar's), so
augmentation only re-mixes words the training data already uses; a noun that two types share
is left out of every group.  Left / right and the other spatial words are never touched (a swap
there would change the referent).
"""

from __future__ import annotations

import re

import numpy as np

from vlgrasp.data.synthetic.phrasing import RICH


def synonym_groups() -> list[tuple[str, ...]]:
    """Groups of interchangeable phrases: each type's nouns (less shared ones) and each
    size's words, longest phrase first within a group."""
    counts: dict[str, int] = {}
    for words in RICH.nouns.values():
        for w in words:
            counts[w] = counts.get(w, 0) + 1
    groups = [tuple(w for w in words if counts[w] == 1) for t, words in RICH.nouns.items()
              if t is not None]
    groups += [tuple(words) for words in RICH.sizes.values()]
    return [tuple(sorted(g, key=len, reverse=True)) for g in groups if len(g) > 1]


class TextAugment:
    """`__call__(sentence, rng)` → the sentence with each synonym phrase swapped for another
    of its group with probability `synonym_prob`, then each word dropped with probability
    `word_dropout` (at least one word is kept).  Both 0: the sentence unchanged."""

    def __init__(self, word_dropout: float = 0.0, synonym_prob: float = 0.0):
        for name, p in (("word_dropout", word_dropout), ("synonym_prob", synonym_prob)):
            if not 0.0 <= p < 1.0:
                raise ValueError(f"{name} must lie in [0, 1), got {p}")
        self.word_dropout = word_dropout
        self.synonym_prob = synonym_prob
        self.groups = synonym_groups()
        phrases = sorted({w for g in self.groups for w in g}, key=len, reverse=True)
        self._group_of = {w: g for g in self.groups for w in g}
        self._pattern = re.compile(r"\b(" + "|".join(re.escape(w) for w in phrases) + r")\b")

    @property
    def active(self) -> bool:
        return self.word_dropout > 0 or self.synonym_prob > 0

    def __call__(self, sentence: str, rng: np.random.Generator) -> str:
        if self.synonym_prob > 0:
            sentence = self._pattern.sub(lambda m: self._swap(m.group(1), rng), sentence)
        if self.word_dropout > 0:
            words = sentence.split()
            kept = [w for w in words if rng.random() >= self.word_dropout]
            sentence = " ".join(kept or words[:1])
        return sentence

    def _swap(self, phrase: str, rng: np.random.Generator) -> str:
        if rng.random() >= self.synonym_prob:
            return phrase
        others = [w for w in self._group_of[phrase] if w != phrase]
        return others[int(rng.integers(len(others)))]
