"""Referring expressions for a target object: chosen to be clear-cut, then put into words.

`candidate_refs` lists every description of the target that `clear_referent` accepts, grouped
by strategy (words only, absolute place, ordinal, relation to landmarks); `choose_expressions`
picks a few of different strategies and phrasings.  `realize` turns a `Ref` into text and
`parse` reads that text back — the round trip the tests use to show that what is written
denotes exactly its target.  The template grammar's words (`NOUNS`, `COMMANDS`, ...) and
`realize` / `command_text` live in `template`, which `phrasing` builds on too; they are
re-exported here.
"""

from __future__ import annotations

import itertools
import re

import numpy as np

from vlgrasp.core.world import World, WorldObject
from vlgrasp.data.synthetic.phrasing import grammar, phrase
from vlgrasp.data.synthetic.template import (
    COLORS_WORDS,
    COMMANDS,
    NOUNS,
    ORDINALS,
    PLACE_WORDS,
    RELATION_WORDS,
)
from vlgrasp.data.synthetic.template import command_text as command_text
from vlgrasp.data.synthetic.template import realize as realize
from vlgrasp.language.semantics import (
    DIRECTIONS,
    MIDDLE_RADIUS,
    PLACES,
    UNKNOWN_TYPE,
    Ref,
    clear_referent,
    image_position,
    matches_words,
)
from vlgrasp.tabletop.catalog import SIZES, TYPES


# -- choosing descriptions ---------------------------------------------------------------
def word_refs(obj: WorldObject, generic: bool = False) -> list[Ref]:
    """Word-only descriptions of `obj`, least specific first; `generic` names any object with
    the generic noun ("the red object"), as an unknown one always is."""
    noun = None if generic or obj.type == UNKNOWN_TYPE or obj.type not in TYPES else obj.type
    out = [Ref(type=noun)] if noun is not None else []
    out += [Ref(type=noun, color=obj.color), Ref(type=noun, size=obj.size),
            Ref(type=noun, size=obj.size, color=obj.color)]
    return out


def candidate_refs(world: World, target: WorldObject,
                   generic: bool = False) -> dict[str, list[Ref]]:
    """Every clear-cut description of `target`, by strategy, in a deterministic order
    (`generic`: with the generic noun, see `word_refs`, landmarks too)."""
    words = word_refs(target, generic)
    unique_words = [r for r in words if clear_referent(r, world) == target.id]
    ambiguous = [r for r in words if r not in unique_words]
    found: dict[str, list[Ref]] = {"words": unique_words[:2], "place": [], "ordinal": [],
                                   "relation": []}
    for r in (ambiguous or words[:1]):
        found["place"] += _place_refs(r, world, target)
        found["ordinal"] += _ordinal_refs(r, world, target)
    for r in (ambiguous or words[:2]):
        found["relation"] += _relation_refs(r, world, target, generic)
    return found


def _accept(ref: Ref, world: World, target: WorldObject) -> bool:
    return clear_referent(ref, world) == target.id


def _place_refs(base: Ref, world: World, target: WorldObject) -> list[Ref]:
    out = []
    for place in PLACES:
        ref = Ref(type=base.type, color=base.color, size=base.size, place=place)
        if _accept(ref, world, target) and _place_is_apt(place, world, target, base):
            out.append(ref)
    return out


def _place_is_apt(place: str, world: World, target: WorldObject, base: Ref) -> bool:
    """A place word for a lone candidate must also hold in the image: no "the cube on the left"
    for the only cube when it sits on the right."""
    alone = sum(1 for _ in _matching(world, base)) == 1
    if not alone:
        return True
    u, v = image_position(target, world)
    return {"left": u < 0.4, "right": u > 0.6, "back": v < 0.4, "front": v > 0.6,
            "middle": np.hypot(u - 0.5, v - 0.5) < MIDDLE_RADIUS}[place]


def _matching(world: World, ref: Ref):
    return (o for o in world.objects if matches_words(ref, o))


def _ordinal_refs(base: Ref, world: World, target: WorldObject) -> list[Ref]:
    n = sum(1 for _ in _matching(world, base))
    if n < 2:
        return []
    out = []
    for k, direction in itertools.product(range(1, min(n, 3) + 1), DIRECTIONS):
        ref = Ref(type=base.type, color=base.color, size=base.size, ordinal=(k, direction))
        if _accept(ref, world, target):
            out.append(ref)
    return out


def _relation_refs(base: Ref, world: World, target: WorldObject,
                   generic: bool = False) -> list[Ref]:
    landmarks = []
    for obj in world.objects:
        if obj.id == target.id:
            continue
        names = [r for r in word_refs(obj, generic) if clear_referent(r, world) == obj.id]
        if names:
            landmarks.append(names[0])
    out = []
    kw = dict(type=base.type, color=base.color, size=base.size)
    for lm in landmarks:
        for rel in RELATION_WORDS:
            ref = Ref(**kw, relation=rel, landmarks=(lm,))
            if _accept(ref, world, target):
                out.append(ref)
    for a, b in itertools.combinations(landmarks, 2):
        ref = Ref(**kw, relation="between", landmarks=(a, b))
        if _accept(ref, world, target):
            out.append(ref)
    return out


def choose_expressions(world: World, target: WorldObject, rng: np.random.Generator,
                       count: int = 3, generic: bool = False,
                       phrasing: str = "template") -> list[tuple[Ref, str, str]]:
    """Up to `count` (ref, sent, raw) triples of different strategies where possible
    (`generic`: described with the generic noun, see `word_refs`), put into words by the
    grammar `phrasing` (`vlgrasp.data.synthetic.phrasing`; `template`: this module's).

    `sent` is the lower-case, punctuation-free form RefCOCO stores; `raw` the sentence as
    typed.
    """
    g = grammar(phrasing)
    found = {k: list(v) for k, v in candidate_refs(world, target, generic).items() if v}
    for refs in found.values():
        rng.shuffle(refs)
    order = list(found)
    rng.shuffle(order)
    picked: list[Ref] = []
    while len(picked) < count and any(found[k] for k in order):
        for k in order:
            if found[k] and len(picked) < count:
                picked.append(found[k].pop())
    out = []
    for ref in picked:
        raw = phrase(g, ref, rng, world)
        out.append((ref, normalize(raw), raw))
    return out


# -- words -------------------------------------------------------------------------------
def normalize(raw: str) -> str:
    """RefCOCO's `sent`: lower case, punctuation dropped, single spaces."""
    return " ".join(re.sub(r"[^a-z0-9 ]+", " ", raw.lower()).split())


# -- reading back ------------------------------------------------------------------------
_NOUN_LOOKUP = {w: t for t, ws in NOUNS.items() for w in ws}
_PLACE_LOOKUP = {w: p for p, ws in PLACE_WORDS.items() for w in ws}
_REL_LOOKUP = {w: r for r, ws in RELATION_WORDS.items() for w in ws}
_PREFIXES = sorted({c.split("{np}")[0] for c in COMMANDS}, key=len, reverse=True)
_SUFFIXES = sorted({c.split("{np}")[1] for c in COMMANDS}, key=len, reverse=True)


def parse(sent: str) -> Ref:
    """Read a `normalize`d sentence written by this module back into its `Ref`.

    Only the generator's grammar is understood; anything else raises ValueError naming the
    sentence.  (The DCG parser of the grounding package reads free language.)
    """
    text = normalize(sent)
    for p in _PREFIXES:
        if p and text.startswith(p):
            text = text[len(p):]
            break
    for s in _SUFFIXES:
        if s and text.endswith(s):
            text = text[: -len(s)]
            break
    ref, rest = _parse_np(text.strip(), sent)
    if rest:
        raise ValueError(f"cannot read {sent!r}: unexpected {rest!r}")
    return ref


# `expression_groups`' names: the description's strategy, then the target's own words.
STRATEGIES = ("words", "place", "ordinal", "relation")
WORD_GROUPS = ("size", "color", "generic")


def expression_groups(sent: str) -> tuple[str, ...]:
    """The groups of a sentence of this grammar, for per-expression metrics: its strategy
    (one of `STRATEGIES`: words only, absolute place, ordinal, relation to landmarks) and each
    of `WORD_GROUPS` the target's own phrase uses (a size word, a colour word, the generic
    noun "object"/"thing"); landmarks' words do not count.  A sentence the grammar cannot
    read (a RefCOCO one, say): ()."""
    try:
        ref = parse(sent)
    except ValueError:
        return ()
    strategy = ("place" if ref.place is not None else "ordinal" if ref.ordinal is not None
                else "relation" if ref.relation is not None else "words")
    flags = {"size": ref.size is not None, "color": ref.color is not None,
             "generic": ref.type is None}
    return (strategy, *(g for g in WORD_GROUPS if flags[g]))


def _parse_np(text: str, sent: str) -> tuple[Ref, str]:
    if not text.startswith("the "):
        raise ValueError(f"cannot read {sent!r}: expected 'the' at {text!r}")
    text = text[4:]
    ordinal_k = None
    first = text.split(" ", 1)[0]
    if first in ORDINALS:
        ordinal_k = ORDINALS.index(first) + 1
        text = text[len(first) + 1:]
    size = color = None
    word = text.split(" ", 1)[0]
    if word in SIZES:
        size, text = word, text[len(word) + 1:]
    word = text.split(" ", 1)[0]
    if word in COLORS_WORDS:
        color, text = word, text[len(word) + 1:]
    noun = _longest_prefix(text, _NOUN_LOOKUP, sent)
    type_, text = _NOUN_LOOKUP[noun], text[len(noun):].strip()
    base = dict(type=type_, color=color, size=size)
    if ordinal_k is not None:
        m = re.match(r"from the (left|right|front|back)\b ?", text)
        if m is None:
            raise ValueError(f"cannot read {sent!r}: ordinal without 'from the …'")
        return Ref(**base, ordinal=(ordinal_k, m.group(1))), text[m.end():]
    for words, place in sorted(_PLACE_LOOKUP.items(), key=lambda kv: -len(kv[0])):
        if text == words or text.startswith(words + " "):
            return Ref(**base, place=place), text[len(words):].strip()
    if text.startswith("between "):
        a, rest = _parse_np(text[8:], sent)
        if not rest.startswith("and "):
            raise ValueError(f"cannot read {sent!r}: 'between' without 'and'")
        b, rest = _parse_np(rest[4:], sent)
        return Ref(**base, relation="between", landmarks=(a, b)), rest
    for words, rel in sorted(_REL_LOOKUP.items(), key=lambda kv: -len(kv[0])):
        if text.startswith(words + " "):
            lm, rest = _parse_landmark(text[len(words) + 1:], sent)
            return Ref(**base, relation=rel, landmarks=(lm,)), rest
    return Ref(**base), text


def _parse_landmark(text: str, sent: str) -> tuple[Ref, str]:
    """A landmark is a words-only noun phrase (the generator never nests places in it)."""
    ref, rest = _parse_np(text, sent)
    if ref.place or ref.ordinal or ref.relation:
        raise ValueError(f"cannot read {sent!r}: nested landmark description")
    return ref, rest


def _longest_prefix(text: str, table: dict, sent: str) -> str:
    for w in sorted(table, key=len, reverse=True):
        if w and (text == w or text.startswith(w + " ")):
            return w
    raise ValueError(f"cannot read {sent!r}: no noun at {text!r}")
