"""Sentences in the generator's words, before the text branch reads them.

The model was trained on the synthetic generator's words ("the large box left of the mug"); a
person says "the giant carton".  `SentenceNormaliser` reads a sentence with the one lexicon
(`vlgrasp.language.lexicon`) and rewrites each word the lexicon places — by inflection, WordNet
or spelling, on exactly one symbol — to the word the generator writes for that symbol
(`generator_words`): "carton" → "box", "giant" → "large", "cueb" → "cube", "closest" →
"nearest" (a symbol the generator never says keeps the lexicon's own word for it).  Left as
written: the lexicon's own words (they are the catalogue's), a word with several readings (the
scene decides, not the normaliser), a function word.  Everything else of the sentence — case,
punctuation, spacing — is kept, so a sentence of catalogue words reaches the model unchanged.

A WordNet path is trusted for the object's own words (type, colour, size and their graded
forms), where WordNet's noun and adjective hierarchies are the catalogue's; for places,
relations, ordinals and the generic noun only inflections and misspellings are rewritten:
WordNet's hypernyms reach those symbols through senses no one means ("see" → seat → middle).

A word nothing knows — no lexicon word, not a misspelling of one, not a word of the POS grammar
(`Lexicon.normalise`'s unknown words) and not in WordNet either ("blicket") — is reported in
`Normalised.unknown`; the grounding confidence (`vlgrasp.langgrasp.confidence`) then lowers the
answer's trust below its threshold and names the word in the refusal.  A word WordNet has but
does not place on a symbol ("thanks", "plush") is English the catalogue has no symbol for: it
stays, and the confidence's known-word share weighs it as before.

`build_normaliser()` loads the lexicon and WordNet once per process (seconds); a sentence is
then dictionary look-ups, and each sentence's result is kept.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

from vlgrasp.data.synthetic.phrasing import RICH
from vlgrasp.data.synthetic.template import (
    COLORS_WORDS,
    COMMANDS,
    NOUNS,
    ORDINALS,
    PLACE_WORDS,
    RELATION_WORDS,
)
from vlgrasp.language.lexicon import Lexicon, build_lexicon, locate, tokenize
from vlgrasp.tabletop.catalog import SIZES

# Symbols a WordNet path may rewrite to (see the module docstring); the other categories of
# the referring generator take inflections and misspellings only.
WORDNET_CATEGORIES = frozenset({"type", "color", "size", "superlative", "comparative"})
SPELLING_CATEGORIES = WORDNET_CATEGORIES | {"generic", "place", "relation", "ordinal"}
# A reading below this confidence is left as written (a far misspelling, a long WordNet path).
MIN_CONFIDENCE = 0.6
MAX_KEPT = 100_000  # sentences whose result is kept (a long-running planner meets many)


@dataclass(frozen=True)
class Normalised:
    """One sentence read by the normaliser: `text` what the model reads, `lexicon` {word as
    typed: the lexicon's path} for each rewritten word, `unknown` the words nothing places."""

    text: str
    lexicon: dict[str, str] = field(default_factory=dict)
    unknown: tuple[str, ...] = ()


def generator_words() -> list[str]:
    """The synthetic generator's training words and phrases, in its order of preference: the
    template grammar's, then the rich grammar's (never the held-out grammar's)."""
    out: list[str] = []
    for nouns in (NOUNS, RICH.nouns):
        out += [w for ws in nouns.values() for w in ws]
    out += list(SIZES) + [w for ws in RICH.sizes.values() for w in ws]
    out += list(COLORS_WORDS) + [w for ws in RICH.colors.values() for w in ws]
    for table in (PLACE_WORDS, RICH.places, RELATION_WORDS, RICH.relations):
        out += [w for ws in table.values() for w in ws]
    out += list(ORDINALS) + [w for c in COMMANDS + RICH.commands for w in tokenize(c)]
    return list(dict.fromkeys(out))


def symbol_words(lexicon: Lexicon, words: list[str]) -> dict[str, str]:
    """symbol → the word a rewrite writes for it: the first of `words` that the lexicon reads
    as that symbol alone (one word, or a phrase for an object type), else the lexicon's first
    one-word name that reads as it alone."""
    out: dict[str, str] = {}
    single = [w for w in words if " " not in w]
    phrases = [w for w in words if " " in w]
    for w in single + phrases:
        names = lexicon.words.get(w, ())
        if len(names) == 1 and (" " not in w or names[0].startswith("type:")):
            out.setdefault(names[0], w)
    for name in lexicon.symbols:
        if name not in out:
            own = [w for w in lexicon.words_for(name) if " " not in w
                   and lexicon.words[w] == (name,)]
            if own:
                out[name] = own[0]
    return out


class SentenceNormaliser:
    """`__call__(sentence) → Normalised` (see the module docstring).

    Args:
        lexicon: the lexicon that reads the words (`build_lexicon`).
        targets: symbol → the word written for it (`symbol_words`).
        min_confidence: readings below it are left as written.
    """

    def __init__(self, lexicon: Lexicon, targets: dict[str, str],
                 min_confidence: float = MIN_CONFIDENCE):
        self.lexicon, self.targets, self.min_confidence = lexicon, targets, min_confidence
        self._kept: dict[str, Normalised] = {}

    def __call__(self, sentence: str) -> Normalised:
        if sentence not in self._kept:
            if len(self._kept) >= MAX_KEPT:
                self._kept.clear()
            self._kept[sentence] = self._read(sentence)
        return self._kept[sentence]

    def rewrite_of(self, token) -> str | None:
        """The word written for a `lexicon.Token`, or None to leave it as typed."""
        readings = token.readings
        if not readings or readings[0].source == "lexicon":
            return None
        if len({r.symbol for r in readings}) != 1:
            return None  # several readings: the scene decides
        r = readings[0]
        allowed = WORDNET_CATEGORIES if r.source == "wordnet" else SPELLING_CATEGORIES
        if r.category not in allowed or r.confidence < self.min_confidence:
            return None
        return self.targets.get(r.symbol)

    def _read(self, sentence: str) -> Normalised:
        tokens, unknown, report = self.lexicon.normalise(sentence)
        text, cursor, rewritten, shift = sentence, 0, {}, 0
        for tok in tokens:
            span = locate(sentence, tok.text, cursor)
            if span is None:
                continue  # a contraction tokenize() expanded: never rewritten
            cursor = span[1]
            word = self.rewrite_of(tok)
            if word is None or word == tok.text:
                continue
            said = sentence[span[0]:span[1]]
            if said[:1].isupper():
                word = word[:1].upper() + word[1:]
            text = text[:span[0] + shift] + word + text[span[1] + shift:]
            shift += len(word) - (span[1] - span[0])
            rewritten[tok.text] = report.get(tok.text, "")
        return Normalised(text, rewritten, tuple(dict.fromkeys(
            w for w in unknown if not self._in_wordnet(w))))

    def _in_wordnet(self, word: str) -> bool:
        source = self.lexicon.wordnet
        return source is not None and source.has(word)


@functools.cache
def build_normaliser(min_confidence: float = MIN_CONFIDENCE) -> SentenceNormaliser:
    """The normaliser of the package's lexicon with WordNet, onto the generator's words
    (built once per process: WordNet loads in seconds)."""
    lexicon = build_lexicon()
    return SentenceNormaliser(lexicon, symbol_words(lexicon, generator_words()),
                              min_confidence)
