"""When a temporal resolver refuses, and the one sentence it says (the resolvers' convention:
`object_ids` empty, `confident` false, `confidence` below `THRESHOLD`, `refusal` a sentence).

Three checks, in the order a resolver meets them:

* `before_perception` — the words alone: the sentence names a type the episode's detectors do
  not know ("the ball ...": no `sphere` class), or its head noun is one the lexicon reads as a
  type no LG-TAP table holds ("the banana ...", "the bannana ...": `nouns.lexicon`) or a noun
  of the POS grammar that is no type (`vlgrasp.language.grammar`), or a word nothing reads —
  neither the corpora, the lexicon (with WordNet and spelling) nor the grammar ("the zorble
  ..." → "I do not know 'zorble'");
* `after_perception` — the world: no perceived object is of the head's type and colour (or of
  an object landmark's type): "I do not see a blue mug here";
* `empty_answer` — any other empty answer says what found nothing.
"""

from __future__ import annotations

from vlgrasp.language.grammar import LEXICON as PACKAGE_LEXICON
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.graph import (
    DETERMINERS,
    HEAD,
    LEXICON_WORDS,
    LM,
    head_span,
    normalise,
    tokenize,
)

THRESHOLD = 0.75  # as the world resolvers' (`vlgrasp.dcg.grounder.CONFIDENCE_THRESHOLD`)
REFUSED_CONFIDENCE = 0.0  # nothing is meant, so no answer is held with any confidence
_NOUN_TAGS = ("NN", "NNS")


def _a(words: str, many: bool) -> str:
    """"a banana" / "an apple" / "any balls"."""
    if many:
        return f"any {words}"
    return f"{'an' if words[:1] in 'aeiou' else 'a'} {words}"


def _is_plural_noun(word: str) -> bool:
    tags = PACKAGE_LEXICON.get(word, {})
    return "NNS" in tags or nouns.is_plural(word)


def _other_type(word: str) -> str | None:
    """The word a person would use for a type the lexicon reads `word` as that no LG-TAP
    table holds ("banana"; "bannana" → "banana"), or None."""
    for r in nouns.lexicon().readings(word):
        if r.category == "type" and r.symbol.split(":", 1)[1] not in nouns.TYPES:
            return word if r.source in ("lexicon", "inflection") else r.symbol.split(":", 1)[1]
    return None


def before_perception(text: str, known: frozenset[str], classes) -> str | None:
    """The refusal the words alone decide (see the module), or None.  `known`: the DCGs'
    corpus words; `classes`: the episode's detector classes."""
    raw = tokenize(text)
    for n in nouns.read(raw):
        if nouns.GENERIC not in n.types and not set(n.types) & set(classes):
            return f"I do not see {_a(n.said, n.plural)} here"
    words = nouns.canonical(raw)  # the words `normalise` maps one to one
    fixed = normalise(raw, known)
    start, end = head_span(fixed)
    if any(nouns.types_of(w) for w in fixed[start:end]):
        return None
    # Where the head's noun should be: the word after its modifiers, or a word before them
    # ("banana that was moved": the head found is "that").
    for i in [end, *range(start)]:
        if i >= len(fixed):
            continue
        word, person = fixed[i], words[i]
        other = _other_type(person)
        if other is not None:
            return f"I do not see {_a(other, _is_plural_noun(person))} here"
        if _is_noun(person):
            return f"I do not see {_a(person, _is_plural_noun(person))} here"
        if (word not in known | LEXICON_WORDS and person not in PACKAGE_LEXICON
                and not nouns.lexicon().readings(person)):
            return f"I do not know '{person}'"
    return None


def _is_noun(word: str) -> bool:
    """A noun of the package's lexicon, not mostly something else ("hand" is mostly a verb)."""
    tags = PACKAGE_LEXICON.get(word, {})
    noun = max((tags.get(t, 0.0) for t in _NOUN_TAGS), default=0.0)
    return noun > 0.0 and all(w < noun for t, w in tags.items() if t not in _NOUN_TAGS)


def _fits(h, types: set[str], colors: set[str]) -> bool:
    return h.type in types and (not colors or h.color in colors)


def _noun_phrase(p, said: dict[str, str]) -> str:
    """The phrase as a person would repeat it: their own nouns, no determiner."""
    words = [said.get(w, w) for w in p.words if w not in DETERMINERS]
    text = " ".join(words)
    return text if p.number() is not None else _a(text, p.plural())


def after_perception(text: str, phrases: dict, histories) -> str | None:
    """"I do not see a blue mug here" when no object of `histories` is of the head's type and
    colour, or none of an object landmark's type; None otherwise (also for a generic head)."""
    said = nouns.said(tokenize(text))
    for role in (HEAD, LM):
        p = phrases.get(role)
        if p is None or p.generic() or not p.types():
            continue
        colors = p.colors() if role == HEAD else set()
        if not any(_fits(h, p.types(), colors) for h in histories):
            return f"I do not see {_noun_phrase(p, said)} here"
    return None


def empty_answer(text: str) -> str:
    """The sentence of an empty answer no other check explains."""
    return f"I do not see anything here that is '{text.strip()}'"
