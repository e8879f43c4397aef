"""The catalogue's nouns for LG-TAP: every object type, the words the catalogue says it with, and
the generic nouns ("object", "thing") that name any type.

The words are the synthetic generator's own (`vlgrasp.data.synthetic.template.NOUNS`: "cup" for
the mug, "teddy bear", "rubber duck", "lego brick", "jenga block", "ball" for the sphere, and
"object" / "thing" for any type); the episode's containers (`bowl`, `plate`) are said with their
type word.  No word list of LG-TAP's own: a word the generator does not use for a type is not
a name of it here.

`canonical(words)` rewrites a sentence's words so that every catalogue noun becomes its type
word (plural stays plural: "cups" → "mugs", "teddy bears" → "teddies"), so the three DCGs, which
are trained on the type words, read a synonym as the type it names.  `said(words)` gives, for
each type word of the rewritten sentence, the words the person used for it.
"""

from __future__ import annotations

from vlgrasp.data.synthetic.template import NOUNS
from vlgrasp.lgtap.episodes.table import CONTAINER_TYPES
from vlgrasp.lgtap.language.phrasings import plural
from vlgrasp.tabletop.catalog import TYPES as CATALOGUE_TYPES

# Every type a person can name: the catalogue's and the episode's containers.
TYPES = tuple(dict.fromkeys(CATALOGUE_TYPES + CONTAINER_TYPES))
GENERIC = "object"  # the type word a generic noun becomes ("thing" → "object")


def _plural_words(words: tuple[str, ...]) -> tuple[str, ...]:
    """"teddy bear" → "teddy bears": the last word takes the plural."""
    return (*words[:-1], plural(words[-1]))


def _entries() -> dict[tuple[str, ...], tuple[str, bool]]:
    """Word sequence → (type word, plural?) for every noun of every type and the generic."""
    out: dict[tuple[str, ...], tuple[str, bool]] = {}
    for type_ in TYPES:
        for noun in (type_, *NOUNS.get(type_, ())):
            words = tuple(noun.split())
            out[words] = (type_, False)
            out[_plural_words(words)] = (type_, True)
    for noun in NOUNS[None]:
        words = tuple(noun.split())
        out[words] = (GENERIC, False)
        out[_plural_words(words)] = (GENERIC, True)
    return out


ENTRIES = _entries()
_LONGEST = max(len(k) for k in ENTRIES)
# The words `canonical` writes: each type word and its plural, the generic and its plural.
TYPE_WORDS = {t: t for t in (*TYPES, GENERIC)} | {plural(t): t for t in (*TYPES, GENERIC)}
GENERIC_WORDS = frozenset({GENERIC, plural(GENERIC)})


def _spans(words: list[str]):
    """(start, end, type word, plural?) of each catalogue noun in `words`, longest first."""
    i = 0
    while i < len(words):
        for n in range(min(_LONGEST, len(words) - i), 0, -1):
            hit = ENTRIES.get(tuple(words[i:i + n]))
            if hit is not None:
                yield i, i + n, hit[0], hit[1]
                i += n
                break
        else:
            i += 1


def canonical(words: list[str]) -> list[str]:
    """`words` with every catalogue noun as its type word ("the cup" → "the mug")."""
    out, last = [], 0
    for a, b, type_, many in _spans(words):
        out += words[last:a] + [plural(type_) if many else type_]
        last = b
    return out + words[last:]


def said(words: list[str]) -> dict[str, str]:
    """Type word (as `canonical` writes it) → the person's words for it, first use."""
    out: dict[str, str] = {}
    for a, b, type_, many in _spans(words):
        out.setdefault(plural(type_) if many else type_, " ".join(words[a:b]))
    return out
