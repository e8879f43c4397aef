"""Ordinals and superlatives: which of the objects a description fits the sentence picks.

"the first banana you moved", "the last one that was used", "the second cup from the left",
"the leftmost mug", "the cup closest to the bowl", "the biggest box" — the word (an ``ordinal:``
or ``superlative:`` reading of the lexicon, so "closest" is read by WordNet as the superlative
of "close") is taken out of the sentence, the rest is grounded as usual (every object that fits
it), and the one picked is computed from the tracks, never looked up:

* an ordinal with a verb of moving and no direction orders the candidates by their first move
  ("first", "second", ...; needs the whole history) or picks the one whose last move ended last
  ("last");
* an ordinal with a direction ("from the left") or a superlative of a place ("leftmost",
  "frontmost") ranks the candidates by where they are now along that direction (left = the
  robot's +y, front = near the robot); an ordinal with neither counts from the left;
* "closest" / "nearest" / "farthest" to a landmark ("to the bowl") rank by the distance from
  the nearest object of the landmark's type now; "biggest" / "smallest" by the volume of the
  extent.

An ordinal after the relation ("the cube that was moved first") is no selection: that is the
`moved_first` relation the corpora teach.  `parse(text)` returns a `Selection` (or None);
`Selection.text` is the rest of the sentence ("the cup" for "the second cup from the left",
"the object" when no noun is left); `Selection.pick(candidates, world)` the chosen history;
`plan(utterance)` and `pick_ids(selection, ids, world)` are what a resolver calls.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.graph import DETERMINERS, REGION_WORDS, tokenize

_AXES = {"left": (1, -1.0), "right": (1, 1.0), "front": (0, 1.0), "back": (0, -1.0)}  # sort key
_PLACE_SUPERLATIVES = tuple(_AXES)
_CONNECTIVES = ("from", "to", "of")


@dataclass(frozen=True)
class Selection:
    """How to pick one of the candidates (see the module).

    `kind`: "order" (by moves), "rank" (along `direction`), "distance" (to `landmark` types,
    `farthest` or not) or "size" (`largest` or not); `k`: 1-based rank, -1 for "last";
    `text`: the sentence without the selection words."""

    kind: str
    k: int
    text: str
    direction: str | None = None
    landmark: tuple[str, ...] = ()
    reverse: bool = False
    word: str = ""  # the selection word as said, its lexicon path and confidence
    path: str = ""
    confidence: float = 1.0

    @property
    def needs_full_history(self) -> bool:
        """Ranking by the first move needs every move since the history began."""
        return self.kind == "order" and self.k != -1

    def ranked(self, candidates, world) -> list:
        """`candidates` (histories) in the selection's order, best first; `world`: every
        history (for a landmark)."""
        if self.kind == "order":
            if self.k == -1:
                moved = [h for h in candidates if rel.last_move_end(h) is not None]
                return sorted(moved, key=lambda h: -rel.last_move_end(h))
            moved = [h for h in candidates if rel.first_move_start(h) is not None]
            return sorted(moved, key=rel.first_move_start)
        if self.kind == "rank":
            axis, sign = _AXES[self.direction or "left"]
            out = sorted(candidates, key=lambda h: sign * float(h.now[axis]))
            return out[::-1] if self.k == -1 else out
        if self.kind == "distance":
            marks = [g for g in world if g.type in self.landmark]
            cands = [h for h in candidates if all(h.id != g.id for g in marks)]
            if not marks:
                return []
            out = sorted(cands, key=lambda h: min(float(np.linalg.norm(h.now[:2] - g.now[:2]))
                                                  for g in marks))
            return out[::-1] if self.reverse else out
        out = sorted(candidates, key=lambda h: -float(np.prod(h.extent)))
        return out[::-1] if self.reverse else out

    def pick(self, candidates, world):
        """The chosen history, or None when there are too few candidates."""
        ranked = self.ranked(candidates, world)
        k = 1 if self.k == -1 else self.k
        return ranked[k - 1] if len(ranked) >= k else None


def plan(utterance: str) -> tuple[str, Selection | None]:
    """(what the DCGs ground, the selection among their answer): the sentence less its
    ordinal or superlative, or the sentence itself (an empty one too: the DCGs say why)."""
    try:
        sel = parse(utterance)
    except ValueError:
        return utterance, None
    return (sel.text, sel) if sel is not None else (utterance, None)


def pick_ids(sel: Selection | None, ids: list[str], histories) -> list[str]:
    """The selection's one object among the grounded `ids` ([] when too few), else `ids`;
    `histories`: the world they were grounded in."""
    if sel is None:
        return ids
    by_id = {h.id: h for h in histories}
    chosen = sel.pick([by_id[i] for i in ids if i in by_id], histories)
    return [] if chosen is None else [chosen.id]


def _ordinal(symbol: str) -> int:
    value = symbol.split(":", 1)[1]
    return -1 if value == "last" else int(value)


def _first_noun(words: list[str]) -> int | None:
    found = nouns.read(words)
    return found[0].start if found else None


def _moves(words: list[str]) -> bool:
    """The sentence says a move ("you moved", "that was used"): a relation:moved reading."""
    lex = nouns.lexicon()
    return any(r.symbol == "relation:moved" for w in words for r in lex.readings(w))


def _direction_after(words: list[str], i: int) -> tuple[str | None, int]:
    """("left", end) for "from the left" at `i`, else (None, i)."""
    if i < len(words) and words[i] == "from":
        j = i + 1
        while j < len(words) and words[j] in DETERMINERS:
            j += 1
        if j < len(words) and words[j] in REGION_WORDS:
            return REGION_WORDS[words[j]], j + 1
    return None, i


def _landmark_after(words: list[str], i: int) -> tuple[tuple[str, ...], int]:
    """(types, end) of "to the bowl" at `i` (the connective optional), else ((), i)."""
    j = i + 1 if i < len(words) and words[i] in _CONNECTIVES else i
    found = [n for n in nouns.read(words[j:]) if n.start == 0 or all(
        w in DETERMINERS for w in words[j:j + n.start])]
    if not found:
        return (), i
    n = found[0]
    return tuple(t for t in n.types if t != nouns.GENERIC), j + n.end


def _after_noun(words: list[str], default: int) -> int:
    found = nouns.read(words)
    return found[0].end if found else default


def parse(text: str) -> Selection | None:
    """The sentence's selection (see the module), or None when it has none."""
    words = tokenize(text)
    lex = nouns.lexicon()
    noun_at = _first_noun(words)
    for i, w in enumerate(words):
        readings = [r for r in lex.readings(w) if r.category in ("ordinal", "superlative")]
        if not readings:
            continue
        r = readings[0]
        if r.category == "ordinal" and noun_at is not None and i > noun_at:
            continue  # "moved first": the relation, not a selection
        rest = words[:i] + words[i + 1:]
        value = r.symbol.split(":", 1)[1]
        said = {"word": w, "path": r.path, "confidence": r.confidence}
        if r.category == "ordinal":
            after = _after_noun(rest, i)
            direction, end = _direction_after(rest, after)
            if direction is not None:
                rest = rest[:after] + rest[end:]
            kind = "rank" if direction is not None or not _moves(words) else "order"
            return Selection(kind, _ordinal(r.symbol), _with_noun(rest), direction, **said)
        if value in _PLACE_SUPERLATIVES:
            return Selection("rank", 1, _with_noun(rest), value, **said)
        if value in ("near", "far"):
            at = i if rest[i:i + 1] and rest[i] in _CONNECTIVES else _after_noun(rest, i)
            types, end = _landmark_after(rest, at)
            if types:
                return Selection("distance", 1, _with_noun(rest[:at] + rest[end:]),
                                 landmark=types, reverse=value == "far", **said)
            continue
        if value in ("large", "small"):
            return Selection("size", 1, _with_noun(rest), reverse=value == "small", **said)
    return None


def _with_noun(words: list[str]) -> str:
    """The words, with the generic noun after the determiners where the head has no noun
    left: at the end or before a function word ("the closest to the bowl" → "the object to
    the bowl" less its landmark; "the last one you moved" → "the object you moved").  Any
    other word there is the head's noun, known or not ("the first blicket ...")."""
    lex = nouns.lexicon()
    i = 0
    while i < len(words) and words[i] in DETERMINERS:
        i += 1
    if i < len(words) and any(r.symbol == nouns.GENERIC_SYMBOL for r in lex.readings(words[i])):
        return " ".join([*words[:i], nouns.GENERIC, *words[i + 1:]])
    if i == len(words) or words[i] in lex.function_words:
        return " ".join([*words[:i], nouns.GENERIC, *words[i:]])
    return " ".join(words)
