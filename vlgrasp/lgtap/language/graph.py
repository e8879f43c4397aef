"""An utterance as the three LG-TAP DCGs see it: words, a lexicon, and a three-phrase graph.

A referring expression about a dynamic table-top is a head noun phrase, optionally restricted
by a relation whose landmark is an object noun phrase or a table region:

    "show me [the two red mugs]HEAD [that were used]REL"
    "[the box]HEAD [that has]REL [three cubes]LM"
    "[the cube]HEAD [that was on]REL [your left]LM"

`phrases(text)` finds them without a word list of relations, so unseen phrasings keep their
structure: the head ends at its first object noun (after the determiners, numbers and
adjectives before it); the landmark is the last object or region noun after the head, with
the determiner, number and adjectives before it; every other word after the head is the
relation phrase.  The factor graph is LM → REL → HEAD (a phrase is conditioned on the
groundings of its children, as in DCG-UPUP's grounder).

Words are normalised before anything reads them: every catalogue noun becomes its type word
(`nouns.canonical`: "cup" → "mug", "teddy bears" → "teddies"; "object" / "thing" name any type),
and a word outside `known` (the corpus words and the lexicon) that is an inflection or a
misspelling of a known one becomes that word ("containing" → "contain", "cbue" → "cube", the
core's `wordmatch`).  A negation in the relation phrase ("that was not moved", "wasn't") is
taken out of its words and kept as the phrase's `negated` flag: the relation's meaning is the
same, its answer the complement (`spaces.NLUSpace`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from vlgrasp.dcg.wordmatch import lemma_candidates, spelling_match
from vlgrasp.lgtap.episodes.recorder import CLASSES
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.phrasings import NUMBER_WORDS
from vlgrasp.lgtap.relations import REGIONS
from vlgrasp.tabletop.catalog import COLORS, SIZES

DETERMINERS = frozenset({"the", "a", "an", "your", "my", "this", "that", "those", "these"})
NUMBERS = {w: n for n, w in NUMBER_WORDS.items()} | {"both": 2}
TYPE_WORDS = nouns.TYPE_WORDS  # every catalogue type (and the generic) and its plural
NEGATIONS = frozenset({"not", "never"})
REGION_WORDS = {r: r for r in REGIONS} | {"near": "front", "far": "back"}
COLOR_WORDS = {c: c for c in COLORS}
LEXICON_WORDS = frozenset(TYPE_WORDS) | frozenset(REGION_WORDS) | frozenset(COLOR_WORDS) \
    | frozenset(NUMBERS) | frozenset(SIZES) | DETERMINERS | NEGATIONS
HEAD, REL, LM = "HEAD", "REL", "LM"
ROLES = (LM, REL, HEAD)  # children first


@dataclass(frozen=True)
class Phrase:
    """One linguistic constituent: its role, its (normalised) words, and for a relation
    phrase whether it was negated (its negation words are not among `words`)."""

    role: str
    words: tuple[str, ...]
    negated: bool = False

    @property
    def text(self) -> str:
        return " ".join(self.words)

    def types(self) -> set[str]:
        """The types the phrase names; a generic noun ("object") names every class."""
        named = {TYPE_WORDS[w] for w in self.words if w in TYPE_WORDS}
        if nouns.GENERIC in named:
            named = (named - {nouns.GENERIC}) | set(CLASSES)
        return named

    def generic(self) -> bool:
        """Its only nouns are generic ones ("the object", "things")."""
        named = {TYPE_WORDS[w] for w in self.words if w in TYPE_WORDS}
        return named == {nouns.GENERIC}

    def colors(self) -> set[str]:
        return {w for w in self.words if w in COLOR_WORDS}

    def regions(self) -> set[str]:
        return {REGION_WORDS[w] for w in self.words if w in REGION_WORDS}

    def number(self) -> int | None:
        nums = [NUMBERS[w] for w in self.words if w in NUMBERS]
        return nums[0] if nums else None

    def plural(self) -> bool:
        return any(w in TYPE_WORDS and TYPE_WORDS[w] != w for w in self.words)


def tokenize(text: str) -> list[str]:
    if not isinstance(text, str) or not text.strip():
        raise ValueError("the utterance is empty")
    words = re.findall(r"[a-z0-9]+", text.lower().replace("n't", " not").replace("'s", ""))
    if not words:
        raise ValueError(f"the utterance {text!r} has no words")
    return words


def normalise(words: list[str], known: frozenset[str]) -> list[str]:
    """Catalogue nouns as their type words; each other unknown word as the known word it
    inflects or misspells, else itself."""
    vocab = known | LEXICON_WORDS
    out = []
    for w in nouns.canonical(words):
        if w in vocab:
            out.append(w)
            continue
        lemma = next((c for c in lemma_candidates(w) if c in vocab), None)
        out.append(lemma or spelling_match(w, vocab) or w)
    return out


def _noun(w: str) -> bool:
    return w in TYPE_WORDS


def _modifier(w: str) -> bool:
    return w in DETERMINERS or w in NUMBERS or w in COLOR_WORDS or w in SIZES


def head_span(words: list[str]) -> tuple[int, int]:
    """[start, end) of the head phrase in normalised `words`: from its first modifier or noun
    to its first object noun, or, with no noun, over its modifiers (at least one word)."""
    start = next((i for i, w in enumerate(words) if _modifier(w) or _noun(w)), 0)
    end = next((i + 1 for i in range(start, len(words)) if _noun(words[i])), None)
    if end is None:  # no object noun: the head is its modifiers
        end = start
        while end < len(words) and _modifier(words[end]):
            end += 1
        end = max(end, start + 1)
    return start, end


def phrases(text: str, known: frozenset[str] = frozenset()) -> dict[str, Phrase]:
    """The HEAD, REL and LM phrases of `text` (REL and LM only when present)."""
    words = normalise(tokenize(text), known)
    start, end = head_span(words)
    out = {HEAD: Phrase(HEAD, tuple(words[start:end]))}
    rest = words[end:]
    nouns = [i for i, w in enumerate(rest) if _noun(w) or w in REGION_WORDS]
    if nouns:
        j = nouns[-1]
        i = j
        while i > 0 and _modifier(rest[i - 1]):
            i -= 1
        out[LM] = Phrase(LM, tuple(rest[i:j + 1]))
        rest = rest[:i] + rest[j + 1:]
    if rest:
        kept = tuple(w for w in rest if w not in NEGATIONS)
        out[REL] = Phrase(REL, kept or tuple(rest), negated=len(kept) < len(rest))
    return out


def phrase_atoms(p: Phrase, children: tuple[str, ...]) -> tuple[str, ...]:
    """The phrase-side atoms of a factor (DCG-UPUP §4.1): label, words, label × word, children."""
    atoms = [f"L:{p.role}"]
    for w in p.words:
        atoms += [f"W:{w}", f"LW:{p.role}:{w}"]
    atoms += [f"C:{c}" for c in children] or ["LEAF"]
    return tuple(dict.fromkeys(atoms))


def match(tag: str, value, named: set) -> str:
    """Lexicon match atom: the words name nothing (0), this value (+), or another one (-)."""
    if not named:
        return f"{tag}0"
    return f"{tag}+" if value in named else f"{tag}-"
