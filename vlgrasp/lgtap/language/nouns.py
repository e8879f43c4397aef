"""LG-TAP's nouns, read by the package's one lexicon (`vlgrasp.language.lexicon`).

`TYPES` are the lexicon's ``type:`` symbols that LG-TAP's table-tops can hold (the catalogue's
types and the episode's containers); the words for each are the lexicon's
(`Lexicon.words_for`), and a word outside it is read the lexicon's way — inflection ("cups"),
WordNet ("canister" → cylinder) or spelling ("cylnder").  The generic nouns are the words whose
only reading is ``generic:object`` ("object", "thing", "item"; "one" is a number first).
There is no word list here.

`read(words)` finds every noun of a sentence: its span, the types it may name (all of them: a
word with several readings, "block" for the cube and the jenga piece, keeps both and the scene
decides), whether it is plural, and the lexicon's path and confidence for a word not read
verbatim.  `canonical(words)` rewrites a noun with one reading as its type word (plural stays
plural: "cups" → "mugs", "teddy bears" → "teddies"), so the three DCGs, which are trained on
the type words, read a synonym as the type it names; a noun with several readings is kept as
said, and `types_of` gives its types.  `said(words)` gives, for each type word of the rewritten
sentence, the words the person used for it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

from vlgrasp.language.lexicon import DEFAULT_PATH, Lexicon, Reading, build_lexicon, load_entries
from vlgrasp.lgtap.episodes.table import CONTAINER_TYPES
from vlgrasp.lgtap.language.phrasings import plural
from vlgrasp.tabletop.catalog import TYPES as CATALOGUE_TYPES

GENERIC = "object"  # the type word a generic noun becomes ("thing" → "object")
GENERIC_SYMBOL = "generic:object"


@functools.lru_cache(maxsize=1)
def lexicon() -> Lexicon:
    """The package's lexicon with WordNet, built once per process (seconds; then cached)."""
    return build_lexicon()


def _types() -> tuple[str, ...]:
    """The lexicon's type symbols a table-top of LG-TAP can hold, in the catalogue's order."""
    mine = dict.fromkeys(CATALOGUE_TYPES + CONTAINER_TYPES)
    have = {s.value for s in load_entries(DEFAULT_PATH)[0].values() if s.category == "type"}
    return tuple(t for t in mine if t in have)


TYPES = _types()
# The words `canonical` writes: each type word and its plural (the phrasings' own plural, the
# one the corpora were written with), the generic and its plural.
TYPE_WORDS = {t: t for t in (*TYPES, GENERIC)} | {plural(t): t for t in (*TYPES, GENERIC)}
GENERIC_WORDS = frozenset({GENERIC, plural(GENERIC)})


@dataclass(frozen=True)
class Noun:
    """A noun of a sentence: [start, end) in its words, the types it may name (`GENERIC` for a
    generic noun), plural or not, and how the lexicon read it (`path` None: verbatim)."""

    start: int
    end: int
    types: tuple[str, ...]
    plural: bool
    said: str
    path: str | None = None
    confidence: float = 1.0

    @property
    def word(self) -> str:
        """The word `canonical` writes for it: the type word, or as said when ambiguous."""
        if len(self.types) != 1:
            return self.said
        return plural(self.types[0]) if self.plural else self.types[0]


def _type_of(r: Reading) -> str | None:
    if r.symbol == GENERIC_SYMBOL:
        return GENERIC
    value = r.symbol.split(":", 1)[1]
    return value if r.category == "type" and value in TYPES else None


def _is_plural(text: str, readings, lex: Lexicon) -> bool:
    """The noun is inflected: its last word is not the lexicon's and WordNet takes it back to
    a noun that is ("cups" → cup, "teddy bears" → bear), or it is the type's own plural."""
    if text in lex.words:
        return False
    last = text.split()[-1]
    if any(plural(t) == last for r in readings if (t := _type_of(r))):
        return True
    if lex.wordnet is None:
        return last.endswith("s")
    return any(pos == "n" and lemma != last for lemma, pos in lex.wordnet.base_forms(last))


@functools.lru_cache(maxsize=4096)
def _read(words: tuple[str, ...]) -> tuple[Noun, ...]:
    lex = lexicon()
    tokens, _, _ = lex.normalise(" ".join(words))
    out = []
    for tok in tokens:
        named = [(t, r) for r in tok.readings if (t := _type_of(r)) is not None]
        others = [r for r in tok.readings if r.category not in ("type", "generic")]
        if not named or (others and others[0].confidence >= named[0][1].confidence
                         and tok.text not in TYPE_WORDS):
            continue  # not a noun of a type, or mostly something else ("one" is a number)
        types = tuple(dict.fromkeys(t for t, _ in named))
        best = max(r.confidence for _, r in named)
        verbatim = all(r.source == "lexicon" for _, r in named) or tok.text in TYPE_WORDS
        path = None if verbatim else "; ".join(r.path for _, r in named)
        out.append(Noun(tok.start, tok.end, types, _is_plural(tok.text, tok.readings, lex),
                        tok.text, path, 1.0 if verbatim else best))
    return tuple(out)


def read(words: list[str]) -> tuple[Noun, ...]:
    """Every noun of `words` that names one of `TYPES` or the generic (see the module)."""
    return _read(tuple(words))


def types_of(word: str) -> frozenset[str]:
    """The types a word of a canonical sentence names (a type word, its plural, the generic,
    or an ambiguous noun kept as said); empty for any other word."""
    if word in TYPE_WORDS:
        return frozenset({TYPE_WORDS[word]})
    nouns = read(word.split())
    return frozenset(nouns[0].types) if len(nouns) == 1 and len(nouns[0].types) > 1 \
        else frozenset()


def is_plural(word: str) -> bool:
    """A canonical noun that is plural ("mugs", "objects", "blocks")."""
    if word in TYPE_WORDS:
        return TYPE_WORDS[word] != word
    nouns = read(word.split())
    return bool(nouns) and nouns[0].plural


def canonical(words: list[str]) -> list[str]:
    """`words` with every noun of one type as its type word ("the cup" → "the mug")."""
    out, last = [], 0
    for n in read(words):
        out += words[last:n.start] + [n.word]
        last = n.end
    return out + words[last:]


def said(words: list[str]) -> dict[str, str]:
    """Type word (as `canonical` writes it) → the person's words for it, first use."""
    out: dict[str, str] = {}
    for n in read(words):
        out.setdefault(n.word, n.said)
    return out


def report(words: list[str]) -> tuple[dict[str, str], float]:
    """({word as said: the lexicon's path} for each noun not read verbatim, the least
    confidence of those readings, 1 when there are none)."""
    nouns = [n for n in read(words) if n.path is not None]
    return {n.said: n.path for n in nouns}, min((n.confidence for n in nouns), default=1.0)


def words_for(type_: str) -> tuple[str, ...]:
    """The lexicon's words for a type (`GENERIC`: the generic nouns)."""
    symbol = GENERIC_SYMBOL if type_ == GENERIC else f"type:{type_}"
    return tuple(lexicon().words_for(symbol))


@functools.lru_cache(maxsize=1)
def entries() -> dict[tuple[str, ...], tuple[str, bool]]:
    """Every lexicon noun of a type (or the generic) that reads as it, singular and plural →
    (type, plural?): the lexicon's table seen from LG-TAP, built on first use."""
    out: dict[tuple[str, ...], tuple[str, bool]] = {}
    for type_ in (*TYPES, GENERIC):
        for noun in words_for(type_):
            found = read(noun.split())
            if len(found) == 1 and type_ in found[0].types:
                words = tuple(noun.split())
                out[words] = (type_, False)
                out[(*words[:-1], plural(words[-1]))] = (type_, True)
    return out


def __getattr__(name: str):
    if name == "ENTRIES":  # computed on first use: it reads every noun through WordNet
        return entries()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
