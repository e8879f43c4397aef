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

Words are normalised before anything reads them, by the package's one lexicon
(`vlgrasp.language.lexicon`, through `nouns`): every noun of a type becomes its type word
(`nouns.canonical`: "cup" → "mug", "teddy bears" → "teddies", "canister" → "cylinder"; "object"
/ "thing" name any type; "block", which names two types, stays as said and names both), and a
word outside `known` (the corpus words) that the lexicon reads as a symbol LG-TAP speaks of
becomes the known word of that symbol ("containing" → "contains"); else an inflection or a
misspelling of a known word becomes that word (WordNet's morphology, the lexicon's spelling).
`lexicon_report` says, for people, which words were read that way and with what confidence.
The colour, size, region, number and negation words are the lexicon's too ("violet" is
purple, "rear" the back).  A negation in the relation phrase ("that was not moved",
"wasn't") is taken out of its words and kept as the phrase's `negated` flag: the relation's
meaning is the same, its answer the complement (`spaces.NLUSpace`).  A phrase with a past
form of a verb ("was", "had been", "got": WordNet's morphology) says so in its atoms
(`T:past`), so a tense the corpora never used still reads as the past.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass

from vlgrasp.language.lexicon import DEFAULT_PATH, load_entries
from vlgrasp.language.spelling import nearest
from vlgrasp.lgtap.episodes.recorder import CLASSES
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.relations import REGIONS, RELATIONS
from vlgrasp.tabletop.catalog import COLORS, SIZES

DETERMINERS = frozenset({"the", "a", "an", "your", "my", "this", "that", "those", "these"})


def _lexicon_words(category: str, values) -> dict[str, str]:
    """One-word lexicon entries naming `category:value` for one of `values` → the value (the
    lexicon's file, no WordNet: milliseconds)."""
    _, words = load_entries(DEFAULT_PATH)
    out = {}
    for word, names in words.items():
        hits = [n.split(":", 1)[1] for n in names if n.split(":", 1)[0] == category
                and n.split(":", 1)[1] in values]
        if hits and " " not in word:
            out[word] = hits[0]
    return out


_COUNTS = {str(k) for k in range(1, 10)}
NUMBERS = {w: int(k) for w, k in _lexicon_words("count", _COUNTS).items()}
TYPE_WORDS = nouns.TYPE_WORDS  # every type (and the generic) and its plural
NEGATIONS = frozenset(w for w, names in load_entries(DEFAULT_PATH)[1].items()
                      if set(names) == {"negation:not"} and " " not in w)
REGION_WORDS = {r: r for r in REGIONS} | _lexicon_words("place", REGIONS)
COLOR_WORDS = {c: c for c in COLORS} | _lexicon_words("color", COLORS)
SIZE_WORDS = {s: s for s in SIZES} | _lexicon_words("size", SIZES)
LEXICON_WORDS = frozenset(TYPE_WORDS) | frozenset(REGION_WORDS) | frozenset(COLOR_WORDS) \
    | frozenset(NUMBERS) | frozenset(SIZE_WORDS) | DETERMINERS | NEGATIONS
# The irregular present forms of English's auxiliaries (every other form of a verb that is
# not its base, its -s form or its -ing form is a past one: "was", "had", "been", "moved").
PRESENT_FORMS = frozenset({"am", "is", "are", "has"})
PAST = "T:past"
HEAD, REL, LM = "HEAD", "REL", "LM"
ROLES = (LM, REL, HEAD)  # children first


@dataclass(frozen=True)
class Phrase:
    """One linguistic constituent: its role, its (normalised) words, for a relation phrase
    whether it was negated (its negation words are not among `words`), and whether it says a
    verb in the past (`is_past`)."""

    role: str
    words: tuple[str, ...]
    negated: bool = False
    past: bool = False

    @property
    def text(self) -> str:
        return " ".join(self.words)

    def _named(self) -> set[str]:
        return {t for w in self.words for t in nouns.types_of(w)}

    def types(self) -> set[str]:
        """The types the phrase names; a generic noun ("object") names every class."""
        named = self._named()
        if nouns.GENERIC in named:
            named = (named - {nouns.GENERIC}) | set(CLASSES)
        return named

    def generic(self) -> bool:
        """Its only nouns are generic ones ("the object", "things")."""
        return self._named() == {nouns.GENERIC}

    def colors(self) -> set[str]:
        return {COLOR_WORDS[w] for w in self.words if w in COLOR_WORDS}

    def regions(self) -> set[str]:
        return {REGION_WORDS[w] for w in self.words if w in REGION_WORDS}

    def number(self) -> int | None:
        nums = [NUMBERS[w] for w in self.words if w in NUMBERS]
        return nums[0] if nums else None

    def plural(self) -> bool:
        return any(nouns.is_plural(w) for w in self.words if nouns.types_of(w))


def tokenize(text: str) -> list[str]:
    if not isinstance(text, str) or not text.strip():
        raise ValueError("the utterance is empty")
    words = re.findall(r"[a-z0-9]+", text.lower().replace("n't", " not").replace("'s", ""))
    if not words:
        raise ValueError(f"the utterance {text!r} has no words")
    return words


@functools.lru_cache(maxsize=8192)
def is_past(word: str) -> bool:
    """`word` is a past form of a verb by WordNet's morphology ("was", "been", "had", "got",
    "moved"): a verb form other than the base, the -s form, the -ing form or an irregular
    present (`PRESENT_FORMS`), and no noun, colour, place ... of the lexicon ("left")."""
    lex = nouns.lexicon()
    if lex.wordnet is None or word in PRESENT_FORMS or word.endswith("ing"):
        return False
    if any(r.category not in ("action", "relation") for r in lex.readings(word)):
        return False
    for lemma, pos in lex.wordnet.base_forms(word):
        if pos == "v" and lemma != word and word not in (
                lemma + "s", lemma + "es", lemma[:-1] + "ies"):
            return True
    return False


def _spoken(symbol: str) -> bool:
    """A symbol LG-TAP's phrases speak of: a type, a colour, a size, a table half, a number, a
    negation, an ordinal, or one of its relations (`relations.RELATIONS`)."""
    category, value = symbol.split(":", 1)
    if category == "place":
        return value in REGIONS
    if category == "relation":
        return value in RELATIONS
    return category in ("type", "generic", "color", "size", "count", "negation", "ordinal")


@functools.lru_cache(maxsize=8)
def _known_symbols(known: frozenset[str]) -> dict[str, tuple[str, ...]]:
    """Symbol → the known words (corpus and lexicon words of LG-TAP) that read as it."""
    lex = nouns.lexicon()
    out: dict[str, list[str]] = {}
    for w in sorted(known | LEXICON_WORDS):
        for r in lex.readings(w):
            if _spoken(r.symbol):
                out.setdefault(r.symbol, []).append(w)
    return {s: tuple(ws) for s, ws in out.items()}


def _base(word: str) -> set[str]:
    lex = nouns.lexicon()
    return {lemma for lemma, _ in lex.wordnet.base_forms(word)} if lex.wordnet else {word}


@functools.lru_cache(maxsize=8192)
def _rewrite(w: str, known: frozenset[str]) -> tuple[str, str | None, float]:
    """(the word LG-TAP reads for `w`, the lexicon's path or None, its confidence)."""
    vocab = known | LEXICON_WORDS
    by_symbol = _known_symbols(known)
    for r in nouns.lexicon().readings(w):
        choices = by_symbol.get(r.symbol, ())
        if choices:  # the known word of the same symbol, one of the same base first
            same = [c for c in choices if _base(c) & _base(w)]
            return (same or list(choices))[0], r.path, r.confidence
    lemma = next((b for b in sorted(_base(w)) if b in vocab and b != w), None)
    if lemma is not None:
        return lemma, None, 1.0
    hits = nearest(w, sorted(vocab))
    if len(hits) == 1:
        return hits[0][0], None, 1.0
    return w, None, 1.0


def normalise(words: list[str], known: frozenset[str]) -> list[str]:
    """Nouns as their type words; each other unknown word as the known word of the symbol the
    lexicon reads it as, else the known word it inflects or misspells, else itself."""
    vocab = known | LEXICON_WORDS
    return [w if w in vocab or nouns.types_of(w) else _rewrite(w, known)[0]
            for w in nouns.canonical(words)]


@functools.lru_cache(maxsize=4096)
def lexicon_report(text: str, known: frozenset[str] = frozenset()) -> tuple[dict, float]:
    """({word as said: the lexicon's path} for every word of `text` read through WordNet,
    an inflection or a misspelling, the least confidence of those readings; 1 when none)."""
    raw = tokenize(text)
    out, confidence = nouns.report(raw)
    vocab = known | LEXICON_WORDS
    for w in nouns.canonical(raw):
        if w in vocab or nouns.types_of(w):
            continue
        _, path, conf = _rewrite(w, known)
        if path is not None and "(lexicon)" not in path:
            out[w] = path
            confidence = min(confidence, conf)
    return out, confidence


def _noun(w: str) -> bool:
    return bool(nouns.types_of(w))


def _modifier(w: str) -> bool:
    return w in DETERMINERS or w in NUMBERS or w in COLOR_WORDS or w in SIZE_WORDS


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
        out[REL] = Phrase(REL, kept or tuple(rest), negated=len(kept) < len(rest),
                          past=any(is_past(w) for w in rest))
    return out


def phrase_atoms(p: Phrase, children: tuple[str, ...]) -> tuple[str, ...]:
    """The phrase-side atoms of a factor (DCG-UPUP §4.1): label, words, label × word, children."""
    atoms = [f"L:{p.role}"]
    for w in p.words:
        atoms += [f"W:{w}", f"LW:{p.role}:{w}"]
    if p.past:
        atoms += [PAST, f"LW:{p.role}:{PAST}"]
    atoms += [f"C:{c}" for c in children] or ["LEAF"]
    return tuple(dict.fromkeys(atoms))


def match(tag: str, value, named: set) -> str:
    """Lexicon match atom: the words name nothing (0), this value (+), or another one (-)."""
    if not named:
        return f"{tag}0"
    return f"{tag}+" if value in named else f"{tag}-"
