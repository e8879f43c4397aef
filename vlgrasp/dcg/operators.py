"""Negation, quantity and superlatives around the DCG's groundings of referring expressions.

The factor graph grounds what a phrase *is*; these operators say what the sentence does with
it, by grounding rewritten sentences and combining their object sets:

* negation — "the cube which is not red", "the cube that isn't next to the mug": the objects
  of the description without the negated clause ("the cube") minus those of the description
  with it asserted ("the cube which is red");
* quantity — "the two cubes": the answer must hold exactly that many objects, else it is not
  confident and says how many it found;
* superlatives and ordinals — "the biggest cube", "the second cube from the left": one
  object, or not confident ("cannot tell which");
* "neither … nor" and "…, not the X one" — "the cube that is neither red nor blue": the
  objects of "the cube" minus those of "the red cube" and of "the blue cube";
* coordination — "the red cube and the blue ball": the union of each conjunct's objects
  (the factor graph grounds one referent per noun phrase).

Corrections negate costs instead (`negated_costs`): "avoid going over the box" is a penalty
for going over it, whatever reward the words "going over the box" ground to.
"""

from __future__ import annotations

import dataclasses
import re

from vlgrasp.dcg.core.symbols import Symbol

NUMBERS = {"one": 1, "two": 2, "three": 3, "four": 4, "five": 5, "both": 2}
SUPERLATIVES = frozenset({"biggest", "largest", "smallest", "tiniest", "bigger", "larger",
                          "smaller", "tinier", "leftmost", "rightmost", "frontmost",
                          "backmost", "nearest", "closest", "farthest", "furthest"})
_NEGATED_CLAUSE = re.compile(r"^(?P<base>.+?)\s+(?P<wh>which|that|who)\s+(?P<be>is|are)\s+"
                             r"not\s+(?P<rest>.+)$")
_NEGATED_PHRASE = re.compile(r"^(?P<base>.+?\b(?:cube|box|ball|mug|cup|object|thing|one|"
                             r"\w+s))\s+not\s+(?P<rest>.+)$")
ORDINALS = frozenset({"first", "second", "third", "fourth", "fifth", "last"})
_NEITHER = re.compile(r"^(?P<base>.+?)\s+(?:(?:which|that|who)\s+(?:is|are)\s+)?neither\s+"
                      r"(?P<a>.+?)\s+nor\s+(?P<b>.+)$")
_NOT_THE_ONE = re.compile(r"^(?P<base>.+?)\s*,?\s+(?:but\s+|and\s+)?not\s+the\s+"
                          r"(?P<rest>[^\W\d_]+(?:\s+[^\W\d_]+)?)\s+ones?$")
# "the A and the B", not inside "between the A and the B"
_CONJUNCTS = re.compile(r"^(?P<head>(?:.*\s)?)(?P<a>(?:the|a|an)\s.+?)\s+and\s+"
                        r"(?P<b>(?:the|a|an)\s.+)$")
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


def negation_parts(text: str) -> tuple[str, list[str]] | None:
    """(base, asserted descriptions) of a negated referring expression, or None: one asserted
    description for "not", one per alternative for "neither … nor" and "…, not the X one"."""
    t = expand_not(text).strip()
    m = _NEITHER.match(t)
    if m is not None:
        return m["base"], [asserted(m["base"], m["a"]), asserted(m["base"], m["b"])]
    m = _NOT_THE_ONE.match(t)
    if m is not None:
        return m["base"], [asserted(m["base"], m["rest"])]
    split = negation_split(t)
    return None if split is None else (split[0], [split[1]])


def conjuncts(text: str) -> list[str] | None:
    """["pick up the red cube", "pick up the blue ball"] of "pick up the red cube and the blue
    ball" (the words before the first conjunct go with each), or None when the text is not a
    coordination of noun phrases (a "between" takes its two landmarks itself)."""
    m = _CONJUNCTS.match(text.strip())
    if m is None or re.search(r"\bbetween\s*$", m["head"]) or " between " in f" {m['a']} ":
        return None
    return [f"{m['head']}{m['a']}", f"{m['head']}{m['b']}"]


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


_PLURAL_CUES = frozenset({"all", "every", "each", "both", "them", "these", "those", "and",
                          "or", "any", "some", "objects", "things", "ones"})
# Words these operators read, whatever tag the parser guesses for them ("both", "nor").
OPERATOR_WORDS = (frozenset(NUMBERS) | SUPERLATIVES | ORDINALS | _PLURAL_CUES
                  | {"neither", "nor", "not", "no"})


def definite_singular(words: list[str], tree: str = "") -> bool:
    """Whether the words refer to one object by a definite singular noun phrase ("the red
    cube", "that mug"): a definite article, and no number, plural noun (the parse's NNS),
    coordination or quantifier."""
    if not {"the", "this", "that"} & set(words) or _PLURAL_CUES & set(words):
        return False
    return "(NNS " not in tree and requested_count(words) is None


def superlative_in(words: list[str]) -> str | None:
    """The first superlative or ordinal word (each asks for one object), or None."""
    return next((w for w in words if w in SUPERLATIVES or w in ORDINALS), None)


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


_OPPOSITE_SPEED = {"high": "low", "low": "high"}


def negated_speed(symbols: list[Symbol], words: list[str]) -> list[Symbol]:
    """"not so fast", "don't go faster": a velocity constraint the sentence negates becomes
    the opposite one.  Only when the negation governs a speed word of its own sentence: "do
    not spill it" keeps its orientation constraint, "avoid the box" has no speed."""
    if not _negates_speed(words):
        return symbols
    return [dataclasses.replace(s, value=_OPPOSITE_SPEED[s.value])
            if s.kind == "constraint" and s.type == "velocity" and s.value in _OPPOSITE_SPEED
            else s for s in symbols]


_SPEED_WORD = re.compile(r"^(?:fast|faster|quick|quicker|quickly|rapid\w*|slow|slower|"
                         r"slowly|speed\w*|hurry|rush\w*)$")


def _negates_speed(words: list[str]) -> bool:
    """A "not" / "never" / "no" directly before a speed word or "so" / "too" / "that" / "go" /
    "move" + a speed word."""
    for i, w in enumerate(words):
        if w not in ("not", "never", "no"):
            continue
        rest = [x for x in words[i + 1:i + 4] if x not in ("so", "too", "that", "go", "move",
                                                           "be", "this", "as")]
        if rest and _SPEED_WORD.match(rest[0]):
            return True
    return False
