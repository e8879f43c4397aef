"""Negation, quantity and superlatives around the DCG's groundings of referring expressions.

The factor graph grounds what a phrase *is*; these operators say what the sentence does with
it, by grounding rewritten sentences and combining their object sets:

* negation — "the cube which is not red", "the cube that isn't next to the mug": the objects
  of the description without the negated clause ("the cube") minus those of the description
  with it asserted ("the cube which is red");
* quantity — "the two cubes": the answer must hold exactly that many objects, else it is not
  confident and says how many it found;
* superlatives — "the biggest cube": one object, or not confident ("cannot tell which").

Corrections negate costs instead (`negated_costs`): "avoid going over the box" is a penalty
for going over it, whatever reward the words "going over the box" ground to.
"""

from __future__ import annotations

import dataclasses
import re

from vlgrasp.grounding.dcg.symbols import Symbol

NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "both": 2}
SUPERLATIVES = frozenset({"biggest", "largest", "smallest", "tiniest", "bigger", "larger",
                          "smaller", "tinier", "leftmost", "rightmost", "frontmost",
                          "backmost", "nearest", "closest", "farthest", "furthest"})
_NEGATED_CLAUSE = re.compile(r"^(?P<base>.+?)\s+(?P<wh>which|that|who)\s+(?P<be>is|are)\s+"
                             r"not\s+(?P<rest>.+)$")
_NEGATED_PHRASE = re.compile(r"^(?P<base>.+?\b(?:cube|box|ball|mug|cup|object|thing|one|"
                             r"\w+s))\s+not\s+(?P<rest>.+)$")
_PREPOSITIONS = frozenset({"of", "to", "on", "in", "at", "near", "behind", "between", "by",
                           "under", "over", "above", "beside", "from", "left", "right"})
_NEGATION_CUE = re.compile(r"\b(?:not|never|avoid\w*|don't|dont|do\s+not|stay\s+away|"
                           r"keep\s+(?:away|clear)|without)\b")


def expand_not(text: str) -> str:
    """'isn't' → 'is not' (the parser does this too; the operators read the text first)."""
    return re.sub(r"n't\b", " not", text.replace("\u2019", "'"))


def negation_split(text: str) -> tuple[str, str] | None:
    """(base, asserted) descriptions of a negated referring expression, or None."""
    t = expand_not(text).strip()
    m = _NEGATED_CLAUSE.match(t) or _NEGATED_PHRASE.match(t)
    if m is None:
        return None
    return m["base"], asserted(m["base"], m["rest"])


def asserted(base: str, rest: str) -> str:
    """`base` with the negated words asserted, in the corpora's word order: a noun replaces the
    head ("the red thing" + "a cube" → "the red cube"), adjectives precede it ("the cube" +
    "red" → "the red cube"), a relation follows ("the cube next to the mug")."""
    words, extra = base.split(), rest.split()
    if extra[0] in ("a", "an", "the") and len(extra) == 2:
        return " ".join(words[:-1] + extra[1:])
    if len(extra) <= 2 and not set(extra) & _PREPOSITIONS:
        return " ".join(words[:-1] + extra + words[-1:])
    return f"{base} {rest}"


def requested_count(words: list[str]) -> int | None:
    """The number of objects a description asks for ("the two cubes" → 2), or None."""
    for i, w in enumerate(words):
        if w.isdigit() and 0 < int(w) < 100:
            return int(w)
        if w in NUMBERS and w != "one":
            return NUMBERS[w]
        if w == "one" and i + 1 < len(words) and words[i + 1].endswith("s"):
            return 1
    return None


def superlative_in(words: list[str]) -> str | None:
    return next((w for w in words if w in SUPERLATIVES), None)


def has_negation(text: str) -> bool:
    return bool(_NEGATION_CUE.search(expand_not(text.lower())))


def negated_costs(symbols: list[Symbol]) -> list[Symbol]:
    """Reward costs turned into penalties (the sentence negates going there)."""
    out = []
    for s in symbols:
        if s.kind == "cost" and s.type == "reward":
            s = dataclasses.replace(s, type="penalty")
        out.append(s)
    return out
