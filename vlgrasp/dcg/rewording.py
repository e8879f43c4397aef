"""A sentence as the grounder reads it: its words respelt as known words, in every wording the
lexicon allows.

`wordings(text, vocab)` turns the words a grounder does not know into known words before the
parse, so they get the known word's tag and atoms:

* a misspelling or a colour name of a known word ("bule", "scarlet", "teh") → that word (a
  `presence.Reading` with the misspelling's probability);
* a word or multi-word entry the package lexicon places (`Vocabulary.lexicon_readings`,
  "carton" → "box", "coffee cup" → "mug", a misspelt first word too: "cffee cup", its
  misspelling's probability times the reading's) → the corpus word of each of its readings, a plural
  noun as that word's plural, with the reading's confidence as its probability and its path in
  the wording's `lexicon` report;
* a known word the lexicon lists with other object types too ("block": the corpus' jenga piece,
  the lexicon's cube) → itself, or the known word of each other type.

Inflections and similar words keep their own form (the plural, the NNS tag, matter; the features
read them through the vocabulary).  Several readings of one word give several wordings
(`MAX_WORDINGS` at most, the most confident first): the grounder grounds each and keeps the best
(`pick`).
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field

from vlgrasp.dcg import presence
from vlgrasp.dcg.words import lexicon_words
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import is_known_word, tokenize
from vlgrasp.language.spelling import nearest, reading_probability

MAX_WORDINGS = 6
_NOUNISH = ("type:", "generic:")


@dataclass(frozen=True)
class Option:
    """One way to read a span of words: the words it becomes, the reading (None: as
    written) and the lexicon path ("" when the lexicon was not asked)."""

    words: tuple[str, ...]
    reading: presence.Reading | None = None
    path: str = ""


@dataclass
class Wording:
    """One reading of a sentence: the text to parse, the respellings' readings, and the
    lexicon report {word as written: path} (a word of several readings names the others)."""

    text: str
    readings: list = field(default_factory=list)
    lexicon: dict = field(default_factory=dict)


def wordings(text: str, vocab: Vocabulary) -> list[Wording]:
    """Every wording of `text` (module docstring), the most likely first; never empty."""
    words = tokenize(text)
    slots: list[tuple[str, list[Option]]] = []
    i = 0
    while i < len(words):
        span, options = _options_at(words, i, vocab)
        slots.append((" ".join(words[i:i + span]), options))
        i += span
    out = []
    for combo in itertools.islice(itertools.product(*(o for _, o in slots)), MAX_WORDINGS):
        said = [w for opt in combo for w in opt.words]
        w = Wording(" ".join(said) if said != words else text)
        for (shown, options), opt in zip(slots, combo, strict=True):
            if opt.reading is not None and opt.reading not in w.readings:
                w.readings.append(opt.reading)  # a word said twice is read once
            if opt.path:
                others = [o.path for o in options if o is not opt and o.path]
                w.lexicon[shown] = opt.path + (f" [chosen over: {'; '.join(others)}]"
                                               if others else "")
        out.append(w)
    return out


def _options_at(words: list[str], i: int, vocab: Vocabulary) -> tuple[int, list[Option]]:
    w = words[i]
    as_written = [Option((w,))]
    if vocab.generalise == "off":
        return 1, as_written
    phrase = _phrase_options(words, i, vocab)
    if phrase is not None:
        return phrase
    if w in vocab.known:
        alts = vocab.type_alternatives(w)
        if not alts:
            return 1, as_written
        own = vocab.lexicon.get(w, {}).get("type")
        first = Option((w,), path=f"type:{own} (corpus)" if own else "")
        return 1, [first] + [Option((a.read_as,), presence.Reading(w, a.read_as, "lexicon",
                                                                   a.confidence), a.path)
                             for a in alts]
    if is_known_word(w) and not vocab.lexicon_readings(w):
        return 1, as_written
    r = vocab.resolve(w)
    if r is None:
        return 1, as_written
    if r[1] in ("spelling", "color"):
        return 1, [Option((r[0],), presence.word_reading_of(w, *r))]
    if r[1] == "lexicon":
        return 1, [_placed_option(w, p) for p in vocab.lexicon_readings(w)]
    return 1, as_written


def _phrase_options(words, i, vocab: Vocabulary):
    """(span, options) of a lexicon multi-word entry at `i` with a word the vocabulary does
    not know ("coffee cup"), else None."""
    if i + 1 >= len(words) or all(x in vocab.known for x in words[i:i + 2]):
        return None
    span, entry = lexicon_words.phrase_at(words, i)
    p_typed = 1.0
    if span < 2 and words[i] not in vocab.known:  # "cffee cup": a misspelt first word
        for cand, edits in nearest(words[i], lexicon_words.phrase_heads()):
            span, entry = lexicon_words.phrase_at([cand] + words[i + 1:], 0)
            if span >= 2:
                p_typed = reading_probability(words[i], edits)
                break
    if span < 2 or all(x in vocab.known for x in words[i:i + span]):
        return None
    placed = vocab.lexicon_readings(entry)
    if not placed:
        return None
    shown = " ".join(words[i:i + span])
    plural = words[i + span - 1] != entry.split()[-1]
    return span, [_placed_option(shown, dataclasses.replace(
        p, confidence=round(p.confidence * p_typed, 4)), plural=plural) for p in placed]


def _placed_option(shown: str, p: lexicon_words.Placed, plural: bool | None = None) -> Option:
    word = p.read_as
    if p.symbol.startswith(_NOUNISH) and (_is_plural(shown) if plural is None else plural):
        word = lexicon_words.plural(word)
    return Option((word,), presence.Reading(shown, p.read_as, "lexicon", p.confidence), p.path)


def _is_plural(word: str) -> bool:
    """A noun WordNet reads as the plural of another ("crates" → crate)."""
    wn = lexicon_words.shared_lexicon().wordnet
    return wn is not None and any(pos == "n" and lemma != word and word.endswith("s")
                                  for lemma, pos in wn.base_forms(word))


def pick(results: list) -> int:
    """Index of the best of the groundings of several wordings: the first (most likely
    wording) that is confident and not refused, else the least refused, most confident."""
    for k, g in enumerate(results):
        if g.confident and not g.refusal:
            return k
    return max(range(len(results)), key=lambda k: (not results[k].refusal,
                                                   results[k].confidence, -k))
