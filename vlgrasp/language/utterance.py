"""What people type → the sentences the grounders parse: split, contractions, fillers.

`sentences(text)` splits a message into its sentences ("Grab it by the handle. Slowly." → two)
and `normalise(sentence)` rewrites one of them into the register the grammar and the corpora
speak:

* contractions keep their meaning: "that's" → "that is", "let's" → "let us", a possessive
  "the cup's handle" → "the handle of the cup" (the parser alone would drop the "'s"); "n't"
  is already read as "not" by `parser.tokenize`;
* politeness and fillers that carry no grounding are dropped: "could you (please)", "can
  you", "I would like you to", "please", "thanks", "um", "okay", and hedges before a
  comparative ("a bit slower", "a little faster" → "slower", "faster");
* constructions outside the grammar's word order are rewritten by `constructions.rephrase`
  ("the cube that is largest" → "the largest cube", "there is the mug" → "the mug").

A sentence that would be left with no words is kept as it was, so `parser.parse` can say what
is wrong with it.  Nothing here depends on a trained model: the same text gives the same
sentences everywhere (training corpora are parsed as written).
"""

from __future__ import annotations

import re
import unicodedata

from vlgrasp.language.constructions import rephrase

# Sentence ends: . ! ? ; followed by space or the end ("3.5" and "e.g." stay whole enough:
# a break needs the next sentence to start after whitespace).
_SENTENCE_END = re.compile(r"(?<=[.!?;])\s+|[.!?;]+$")
_CONTRACTIONS = (
    (r"\b(that|it|there|here|what|where|which|who)'s\b", r"\1 is"),
    (r"\blet's\b", "let us"),
    (r"\bi'm\b", "i am"),
    (r"\b(i|you|we|they)'d like\b", r"\1 would like"),
    (r"\b(i|you|we|they)'ve\b", r"\1 have"),
)
# "the (small red) cup's handle" → "the handle of the (small red) cup"
_POSSESSIVE = re.compile(r"\b(the|a|that|this)\s+((?:[^\W\d_]+\s+){0,3}?)([^\W\d_]+)'s\s+"
                         r"([^\W\d_]+)")
_LEADING = re.compile(
    r"^(?:(?:hey|hi|ok|okay|so|well|um+|uh+|erm|now|right|alright|robot|please|kindly)"
    r"\b[\s,]*)*"
    r"(?:(?:could|can|would|will)\s+you\s+(?:please\s+|kindly\s+)?"
    r"|(?:i\s+would|i\s+d|i)\s+(?:like|want|need)\s+you\s+to\s+"
    r"|i\s+(?:would\s+like|want|need)\s+(?=(?:the|a|an|that|this)\b)"
    r"|(?:please\s+)?(?:try\s+to|make\s+sure\s+(?:you|to))\s+)?")
_TRAILING = re.compile(r"(?:[\s,]+(?:please|thanks|thank\s+you|now|ok|okay))+\s*$")
_ANYWHERE = re.compile(r"\b(?:please|kindly|um+|uh+|erm)\b\s*")
_HEDGE = re.compile(r"\b(?:a\s+(?:little\s+)?bit|a\s+little|slightly|somewhat|just)\s+"
                    r"(?=(?:\w+er|more|less|slowly|quickly|faster|slower)\b)")


_FILLER_WORDS = frozenset({"please", "thanks", "thank", "you", "ok", "okay", "yes", "no", "so",
                           "well", "hey", "hi", "hello", "robot", "um", "uh", "erm", "now",
                           "great", "good", "right", "alright", "cheers", "sorry"})


def sentences(text: str) -> list[str]:
    """The sentences of `text`, each stripped; one sentence when there is no break.  A
    sentence of fillers alone ("Thanks!", "Okay.") is left out when another says something."""
    if not isinstance(text, str):
        return [text]
    parts = [p.strip() for p in _SENTENCE_END.split(text)]
    parts = [p for p in parts if p and re.search(r"[^\W_]", p)]
    said = [p for p in parts if not is_filler(p)]
    return said or parts or [text]


def is_filler(sentence: str) -> bool:
    """Whether every word of `sentence` is politeness or filler."""
    words = re.findall(r"[^\W_]+", sentence.lower())
    return bool(words) and all(w in _FILLER_WORDS for w in words)


def normalise(sentence: str) -> str:
    """`sentence` in the grammar's register (see the module); unchanged when nothing is left."""
    if not isinstance(sentence, str):
        return sentence
    s = unicodedata.normalize("NFKC", sentence).lower().replace("\u2019", "'").strip()
    for pattern, repl in _CONTRACTIONS:
        s = re.sub(pattern, repl, s)
    s = _POSSESSIVE.sub(lambda m: f"the {m[4]} of {m[1]} {m[2]}{m[3]}", s)
    s = _LEADING.sub("", s, count=1)
    s = _TRAILING.sub("", s)
    s = _ANYWHERE.sub("", s)
    s = _HEDGE.sub("", s)
    s = rephrase(re.sub(r"\s+", " ", s).strip(" ,"))
    return s if re.search(r"[^\W_]", s) else sentence
