"""Constructions people use for the same meanings the grammar writes another way.

`rephrase(sentence)` rewrites one lower-cased sentence (after `utterance.normalise` has dropped
politeness) so that a construction outside the grammar's word order reaches the parser in the
order it knows.  Each rewrite keeps the meaning; none names an object, a colour or a type:

* presentational and identifying frames carry no grounding: "there is the red cube", "I see
  …", "the next one is …", "go ahead and take …", "and the cube" → the rest; "would you mind
  grabbing …" → "grab …"; "… this time", "… again" are dropped;
* post-nominal modifiers move before the noun: "the cube that is largest" → "the largest
  cube", "the cube (that is) second from the left" → "the second cube from the left";
* locative participles and intensifiers are dropped before a preposition: "the mug sitting
  (just) left of the box" → "the mug to the left of the box";
* degree phrases of a place become the place: "furthest to the left", "on the far left" →
  "on the left"; "furthest back" → "at the back"; "nearest the front" → "at the front";
* quantity words: "the pair of cubes" → "the two cubes", "all three cubes" → "the three cubes".

Words are recognised by their grammar tags (`grammar.LEXICON`) where the rewrite depends on a
word class (adjective, ordinal), so a taught word of that class is rewritten too.
"""

from __future__ import annotations

import re

from vlgrasp.language import grammar

_DIRECTION = r"(?:left|right|front|back)"
_PREP = (r"(?:to|on|in|at|behind|left|right|near|next|beside|between|by|close|under|over|"
         r"above|below|across|towards?|from)")
_FRAMES = re.compile(
    r"^(?:(?:and|then|next|also)\s+)?"
    r"(?:(?:and|then|also)(?=\s+(?:the|a|an|this|that)\b)|there\s+(?:is|are)|"
    r"here\s+(?:is|are)|i\s+(?:can\s+)?see|look\s+at|"
    r"go\s+ahead\s+and|(?:go|come)\s+and(?=\s+[^\W\d_]+\s+(?:the|a|an|me|it)\b)|"
    r"be\s+a\s+dear\s+and|why\s+not|(?:would\s+you\s+)?mind|if\s+you\s+could,?|"
    r"(?:may|can|could)\s+i\s+(?:have|get)|i\s+(?:would\s+)?(?:need|want)|"
    r"(?:the\s+)?(?:next\s+one|one\s+i\s+(?:want|mean)|thing\s+i\s+want|target)\s+is)\s+")
_GERUND = re.compile(r"^([^\W\d_]+ing)\b")  # "(would you mind) grabbing the cup"
_TRAILING = re.compile(r"(?:\s+(?:this\s+time|again|too|as\s+well|instead|for\s+me))+$")
_PARTICIPLE = re.compile(
    r"\b(?:that\s+is\s+|which\s+is\s+)?(?:standing|sitting|lying|placed|located|positioned|"
    r"situated|resting|set|found|kept)\s+(?:just\s+|directly\s+|immediately\s+)?"
    rf"(?={_PREP}\b)")
_INTENSIFIER = re.compile(rf"\b(?:just|directly|immediately)\s+(?={_PREP}\b)")
_BARE_SIDE = re.compile(r"(?<!\bthe )(?<!\bto )(?<!\bon )\b(left|right)\s+of\b")
_FAR = re.compile(rf"\b(?:on|at|in)\s+the\s+(?:far|very|extreme)\s+(?={_DIRECTION}\b)")
_DEGREE_TO = re.compile(rf"\b(?:furthest|farthest|most)\s+(?:to|towards|on)\s+the\s+"
                        rf"({_DIRECTION})\b")
_DEGREE_BARE = re.compile(r"\b(?:furthest|farthest)\s+(back|forward|front|left|right)\b")
_NEAREST_SIDE = re.compile(r"\b(?:nearest|closest)\s+(?:to\s+)?the\s+(front|back)\b")
_PAIR = re.compile(r"\b(?:the|a)\s+pair\s+of\s+")
_ALL_N = re.compile(r"\ball\s+(two|three|four|five|\d+)\s+(?:of\s+the\s+)?")
_POST_ORDINAL = re.compile(r"\bthe\s+((?:[^\W\d_]+\s+){0,3}?[^\W\d_]+)\s+(?:(?:that|which)\s+"
                           r"(?:is|are)\s+)?(first|second|third|fourth|fifth|last)\s+"
                           r"(from\s+the\s+\w+)")
_POST_ADJ = re.compile(r"\bthe\s+((?:[^\W\d_]+\s+){0,3}?[^\W\d_]+)\s+(?:that|which)\s+"
                       r"(?:is|are)\s+([^\W\d_]+)$")
_PLACE_OF = {"back": "at the back", "forward": "at the front", "front": "at the front",
             "left": "on the left", "right": "on the right"}


def rephrase(sentence: str) -> str:
    """`sentence` with the constructions of the module docstring rewritten."""
    s, end = re.match(r"^(.*?)([^\w]*)$", sentence, re.S).groups()  # "…smallest?"
    for _ in range(2):  # "and there is …": two frames in a row
        s = _FRAMES.sub("", s, count=1)
    s = _GERUND.sub(lambda m: _verb_of(m[1]), s)
    s = _TRAILING.sub("", s)
    s = _PARTICIPLE.sub("", s)
    s = _INTENSIFIER.sub("", s)
    s = _FAR.sub(lambda m: m[0].split()[0] + " the ", s)
    s = _DEGREE_TO.sub(lambda m: _PLACE_OF[m[1]], s)
    s = _DEGREE_BARE.sub(lambda m: _PLACE_OF[m[1]], s)
    s = _NEAREST_SIDE.sub(lambda m: _PLACE_OF[m[1]], s)
    s = _BARE_SIDE.sub(r"to the \1 of", s)
    s = _PAIR.sub("the two ", s)
    s = _ALL_N.sub(r"the \1 ", s)
    s = _POST_ORDINAL.sub(r"the \2 \1 \3", s)
    s = _POST_ADJ.sub(_prenominal, s)
    return re.sub(r"\s+", " ", s).strip(" ,") + end.strip()


def _verb_of(gerund: str) -> str:
    """"grabbing" → "grab", "taking" → "take", "moving" → "move" (the lexicon decides); a
    gerund the lexicon does not know as a verb stays."""
    stem = gerund[:-3]
    for verb in (stem, stem[:-1] if len(stem) > 2 and stem[-1] == stem[-2] else "", stem + "e"):
        if verb and any(t.startswith("VB") for t in grammar.LEXICON.get(verb, ())):
            return verb
    return gerund


def _prenominal(m: re.Match) -> str:
    """"the cube that is largest" → "the largest cube" when the word is an adjective."""
    word = m[2]
    if word == "not" or not _is_adjective(word):
        return m[0]
    return f"the {word} {m[1]}"


def _is_adjective(word: str) -> bool:
    tags = grammar.LEXICON.get(word)
    if tags is None:
        return word.endswith("est")
    best = max(tags, key=tags.get)
    return best in ("JJ", "JJS")
