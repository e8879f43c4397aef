"""The package lexicon (`vlgrasp.language.lexicon`) behind a grounder's corpus-learned words.

A DCG knows the words of its training corpora and what each names (`Vocabulary.lexicon`, e.g.
"box" → {type: box}).  A word outside that list is asked of the one lexicon of the table-top
catalogue: each `Reading` (symbol "type:box", confidence, path) lands on the *corpus word* that
names the symbol, and the grounder reads the word as that corpus word ("carton" → type:box →
"box").  Which corpus word names a symbol (`corpus_word`):

1. a word the corpus learned to name the symbol's value — its learned meaning holds
   property = value ({type: box} for type:box; an `action:` symbol is a `goal`, a
   `superlative:` / `comparative:` of a place or size its `place` / `size`) — the word whose
   meaning has the fewest other properties, then the one spelt like the value, then the
   first in order;
2. else a word of the catalogue for that symbol the corpus knows with some meaning
   (`Lexicon.words_for`): the corrections corpus' "cup" for type:mug, "slow" for
   correction:velocity_low; a generic noun needs none ("object" for "one").

A reading no corpus word names is dropped: the grounder could not use it.  A word with several
readings keeps every one that lands ("block": the cube and the jenga piece); the grounder
scores each against the scene.  Multi-word entries ("coffee cup", "rubber duck") are read as
one token (`phrase_at`), so "coffee" is not a colour there.

The lexicon loads WordNet once per process (seconds), on the first word a vocabulary does not
know; a sentence of corpus words never loads it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from vlgrasp.language.lexicon import Lexicon, build_lexicon

# Lexicon categories → the vocabulary property their values are learned as.
PROPERTY_OF = {"type": "type", "color": "color", "size": "size", "action": "goal"}
# A graded symbol names its base's property ("biggest" → size large, "leftmost" → place left).
GRADED = ("superlative", "comparative")
GRADED_PROPERTY = {"left": "place", "right": "place", "front": "place", "back": "place",
                   "large": "size", "small": "size"}


@dataclass(frozen=True)
class Placed:
    """A word read through the lexicon: the corpus word it stands for, the symbol, how sure
    the lexicon is (`confidence`, in (0, 1]), the lexicon's path for people and its source
    (lexicon | inflection | wordnet | spelling, `lexicon.Reading`)."""

    word: str
    read_as: str
    symbol: str
    confidence: float
    path: str
    source: str = "lexicon"


@functools.lru_cache(maxsize=1)
def shared_lexicon() -> Lexicon:
    """The package lexicon with WordNet, built once per process."""
    return build_lexicon()


@functools.lru_cache(maxsize=1)
def plain_lexicon() -> Lexicon:
    """The package lexicon's own entries without WordNet (milliseconds): for derived tables."""
    return build_lexicon(database=None)


def corpus_word(symbol: str, known_meanings: dict[str, dict[str, str]],
                lexicon: Lexicon) -> str | None:
    """The corpus word that names `symbol` (module docstring), or None.  `known_meanings`:
    every known word → its learned meaning ({} for none)."""
    category, value = symbol.split(":", 1)
    prop = PROPERTY_OF.get(category)
    if category in GRADED:
        prop = GRADED_PROPERTY.get(value)
    if prop is not None:
        named = [w for w, m in known_meanings.items() if m.get(prop) == value and w.isalpha()]
        if named:
            return min(named, key=lambda w: (len(known_meanings[w]), w != value, w))
    if category == "action":
        return None  # a verb is read only as a goal the corpus learned ("go" is a cost there)
    own = [w for w in lexicon.words_for(symbol) if w in known_meanings
           and (known_meanings[w] or category == "generic")]
    return own[0] if own else None


def placements(word: str, known_meanings: dict[str, dict[str, str]],
               lexicon: Lexicon | None = None) -> list[Placed]:
    """Every lexicon reading of `word` that lands on a corpus word, best first; one per
    corpus word (the most confident reading)."""
    lexicon = lexicon or shared_lexicon()
    out: dict[str, Placed] = {}
    for r in lexicon.readings(word):
        target = corpus_word(r.symbol, known_meanings, lexicon)
        if target is None or target == word:
            continue
        if target not in out or r.confidence > out[target].confidence:
            out[target] = Placed(word, target, r.symbol, r.confidence, r.path, r.source)
    return sorted(out.values(), key=lambda p: (-p.confidence, p.symbol))


def phrase_at(words: list[str], i: int, lexicon: Lexicon | None = None) -> tuple[int, str]:
    """(words spanned, entry) of the lexicon's longest multi-word entry at `i` ("coffee cup"),
    else (1, the word)."""
    return (lexicon or shared_lexicon())._phrase_at(words, i)


@functools.lru_cache(maxsize=1)
def phrase_heads() -> tuple[str, ...]:
    """The first words of the lexicon's multi-word entries ("coffee" of "coffee cup")."""
    return tuple(sorted({w.split()[0] for w in plain_lexicon().words if " " in w}))


def type_alternatives(word: str, known_meanings: dict[str, dict[str, str]],
                      lexicon: Lexicon | None = None) -> list[Placed]:
    """For a corpus word the lexicon lists with several object types ("block": cube and jenga
    piece), the corpus words of its other types (its own learned type first is implied)."""
    lexicon = lexicon or plain_lexicon()
    symbols = [s for s in lexicon.words.get(word, ()) if s.startswith("type:")]
    if len(symbols) < 2:
        return []
    own = known_meanings.get(word, {}).get("type")
    out = []
    for s in symbols:
        target = corpus_word(s, known_meanings, lexicon)
        if target is not None and target != word and s != f"type:{own}":
            out.append(Placed(word, target, s, 1.0, f"{s} (lexicon)"))
    return out


def derived_base_forms() -> dict[str, str]:
    """word → base word of the lexicon's generic nouns ("thing" → "object"), its nouns of
    several types (their first type: "block" → "cube") and its graded size words ("biggest"
    → "large"), each with its plural where it is a noun."""
    lex = plain_lexicon()
    out = {}
    for word, symbols in sorted(lex.words.items()):
        if " " in word:
            continue
        for s in symbols:
            category, value = s.split(":", 1)
            if category == "generic" and word != value:
                out.update({word: value, _plural(word): value})
            elif category in GRADED and value in ("large", "small"):
                out[word] = value
        types = [s.split(":", 1)[1] for s in symbols if s.startswith("type:")]
        if len(types) > 1:
            out.update({word: types[0], _plural(word): types[0]})
    return out


def _plural(noun: str) -> str:
    if noun.endswith(("s", "x", "z", "ch", "sh")):
        return noun + "es"
    if noun.endswith("y") and noun[-2:-1] not in "aeiou":
        return noun[:-1] + "ies"
    return noun + "s"


def plural(noun: str) -> str:
    """English plural of a regular noun ("box" → "boxes", "teddy" → "teddies")."""
    return _plural(noun)
