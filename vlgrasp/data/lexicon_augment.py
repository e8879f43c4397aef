"""Training sentences in the words WordNet would bring: a catalogue word swapped for a WordNet
lemma that the lexicon places back on the same symbol.

With probability `p` a training sentence has one catalogue word — an object type, colour or
size the lexicon reads as one symbol ("box", "large", "red") — replaced by a lemma of that
symbol's WordNet anchor senses or of their hyponyms ("box" → "chest", "large" → "big") that
`vlgrasp.language.lexicon` reads as that symbol alone.  The lemmas come from WordNet only; a
word of the held-out phrasing grammar (`vlgrasp.data.synthetic.phrasing.HELDOUT`) is never
written, even where WordNet has it, so the held-out evaluation still reads words the model
never saw.  The lexicon's own words are not drawn either: they are the catalogue's, and the
rich grammar already teaches those.

The draw is a pure function of (seed, epoch, sentence index), so a run repeats exactly and
every process of a distributed run writes the same sentence.  `variants` lists every sentence
the swap can write, so the frozen-BERT feature cache can hold them before the fit starts
(`vlgrasp.langgrasp.lit.module.LanguageGraspModule.prefill_text_cache`).
"""

from __future__ import annotations

import functools
import re

import numpy as np

from vlgrasp.data.synthetic.phrasing import HELDOUT, construction_sets
from vlgrasp.language.lexicon import Lexicon, locate, tokenize

CATEGORIES = frozenset({"type", "color", "size"})  # the symbols whose words are swapped
HYPONYM_DEPTH = 2  # levels below an anchor sense whose lemmas are drawn
# Lemmas per symbol: the nearest senses' (synonyms, then direct hyponyms).  All of them for
# "cylinder" are 55 — every variant of every training sentence would be ~15× the sentences
# for the text cache to hold; 6 keeps the variants near 4× (`variants`).
MAX_SUBSTITUTES = 6


def heldout_words() -> frozenset[str]:
    """Every word of the held-out grammar's nouns, places, relations and commands."""
    sets = construction_sets(HELDOUT)
    words = {w for name in ("nouns", "places", "relations") for p in sets[name]
             for w in tokenize(p)}
    words |= {w for c in sets["commands"] for w in tokenize(c.replace("{np}", " "))}
    words |= {w for table in (HELDOUT.sizes, HELDOUT.colors) for ws in table.values()
              for p in ws for w in tokenize(p)}
    return frozenset(words)


class LexiconAugment:
    """`__call__(sentence, epoch, index) → sentence` (see the module docstring).

    Args:
        p: probability that a sentence has one word swapped (0: never; the sentence as is).
        lexicon: reads the words (`vlgrasp.language.lexicon.build_lexicon`, with WordNet).
        seed: the draw's seed.
        max_substitutes: the most lemmas drawn per symbol (nearest senses first); it bounds
            the variants the text cache holds (each sentence × its swappable words × this).
    """

    def __init__(self, p: float, lexicon: Lexicon, seed: int = 0,
                 max_substitutes: int = MAX_SUBSTITUTES):
        if not 0.0 <= p <= 1.0:
            raise ValueError(f"lexicon_augment must be in [0, 1], got {p}")
        if lexicon.wordnet is None:
            raise ValueError("lexicon_augment needs a lexicon with WordNet (build_lexicon())")
        if max_substitutes < 1:
            raise ValueError(f"max_substitutes must be at least 1, got {max_substitutes}")
        self.p, self.lexicon, self.seed = p, lexicon, seed
        self.max_substitutes = max_substitutes
        self._banned = heldout_words()
        self._subs: dict[str, tuple[str, ...]] = {}
        self._spans: dict[str, list[tuple[int, int, tuple[str, ...]]]] = {}

    @property
    def active(self) -> bool:
        return self.p > 0.0

    # -- words -----------------------------------------------------------------------------
    def substitutes(self, symbol: str) -> tuple[str, ...]:
        """The WordNet lemmas that may stand for `symbol`'s words: the anchor senses'
        synonyms, then their hyponyms' lemmas level by level (each level sorted), the first
        `max_substitutes`."""
        if symbol not in self._subs:
            self._subs[symbol] = tuple(self._lemmas_for(symbol)[:self.max_substitutes])
        return self._subs[symbol]

    def _lemmas_for(self, symbol: str) -> list[str]:
        source = self.lexicon.wordnet
        levels = [[source.synset(a) for a in self.lexicon.symbols[symbol].anchors]]
        for _ in range(HYPONYM_DEPTH):
            levels.append([h for s in levels[-1] for h in s.hyponyms()])
        out: dict[str, None] = {}
        for level in levels:
            names = {n.replace("_", " ").lower() for s in level for n in s.lemma_names()}
            out.update(dict.fromkeys(w for w in sorted(names) if self._places_back(w, symbol)))
        return list(out)

    def _places_back(self, word: str, symbol: str) -> bool:
        if not re.fullmatch(r"[a-z]+", word) or word in self.lexicon.words \
                or word in self._banned:
            return False
        return {r.symbol for r in self.lexicon.readings(word)} == {symbol}

    def spans(self, sentence: str) -> list[tuple[int, int, tuple[str, ...]]]:
        """([begin, end) in `sentence`, substitutes) of each swappable catalogue word."""
        if sentence not in self._spans:
            self._spans[sentence] = self._find(sentence)
        return self._spans[sentence]

    def _find(self, sentence: str) -> list[tuple[int, int, tuple[str, ...]]]:
        tokens, _, _ = self.lexicon.normalise(sentence)
        out, cursor = [], 0
        for tok in tokens:
            span = locate(sentence, tok.text, cursor)
            if span is None:
                continue
            cursor = span[1]
            symbols = {r.symbol for r in tok.readings}
            if len(symbols) != 1 or tok.readings[0].source != "lexicon":
                continue
            (symbol,) = symbols
            if symbol.split(":", 1)[0] in CATEGORIES and self.substitutes(symbol):
                out.append((*span, self.substitutes(symbol)))
        return out

    # -- sentences -------------------------------------------------------------------------
    def __call__(self, sentence: str, epoch: int, index: int) -> str:
        """`sentence`, or with probability `p` one swappable word swapped; drawn from a
        generator seeded with (seed, epoch, index)."""
        if self.p <= 0.0:
            return sentence
        rng = np.random.default_rng([self.seed, epoch, index])
        if rng.random() >= self.p:
            return sentence
        spans = self.spans(sentence)
        if not spans:
            return sentence
        begin, end, subs = spans[int(rng.integers(len(spans)))]
        return _put(sentence, begin, end, subs[int(rng.integers(len(subs)))])

    def variants(self, sentences) -> list[str]:
        """Every sentence a swap can write for `sentences` (each once, the inputs not
        included): what the text cache needs before the fit."""
        out: dict[str, None] = {}
        for s in dict.fromkeys(sentences):
            for begin, end, subs in self.spans(s):
                for w in subs:
                    out.setdefault(_put(s, begin, end, w))
        return list(out)


def _put(sentence: str, begin: int, end: int, word: str) -> str:
    """`sentence` with [begin, end) replaced by `word`, capitalised as the replaced text."""
    if sentence[begin:begin + 1].isupper():
        word = word[:1].upper() + word[1:]
    return sentence[:begin] + word + sentence[end:]


@functools.cache
def build_lexicon_augment(p: float, seed: int = 0) -> LexiconAugment | None:
    """The augmentation with the package's lexicon and WordNet (loaded once per process), or
    None for `p` = 0: nothing is loaded and every sentence stays as it is."""
    if p == 0.0:
        return None
    from vlgrasp.language.lexicon import build_lexicon
    return LexiconAugment(p, build_lexicon(), seed)
