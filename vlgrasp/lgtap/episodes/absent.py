"""Sentences that name a catalogue type absent from an episode: what a resolver must refuse.

`absent_type_sentences(truth, rng, n)` writes `n` referring expressions in the expression
grammar's training phrasings (`phrasings.TRAIN`: moved, moved first / last, on / was on a
container or a table half, has) whose head is a type LG-TAP's tables can hold (`nouns.TYPES`,
the lexicon's) that no object of `truth.json` has, said with one of the lexicon's words for it
("cup", "teddy bear", "ball", ...).  A word that also names a type the table has ("block" for
the cube when a jenga piece stands there) is never said: the scene could answer it.  Landmarks
are the episode's own containers, so only the head is missing: a resolver that answers
anything for one of them is wrong.  Types the episode's detectors do not know (the sphere) and
types they know but this table lacks are both drawn.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.lgtap.episodes.table import CONTAINER_TYPES
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.phrasings import TRAIN, realise
from vlgrasp.lgtap.relations import REGIONS
from vlgrasp.tabletop.catalog import COLORS

_RELATIONS = ("moved", "moved_last", "moved_first", "on", "was_on", "has")


def absent_types(truth: dict) -> list[str]:
    """Types of `nouns.TYPES` no object of the episode has, in their order."""
    present = {o["type"] for o in truth["objects"]}
    return [t for t in nouns.TYPES if t not in present]


def absent_words(type_: str, truth: dict) -> list[str]:
    """The lexicon's words for `type_` that name no type the episode has."""
    present = {o["type"] for o in truth["objects"]}
    out = []
    for word in nouns.words_for(type_):
        found = nouns.read(word.split())
        if len(found) == 1 and type_ in found[0].types and not set(found[0].types) & present:
            out.append(word)
    return out


def _meaning(type_: str, noun: str, relation: str, truth: dict, rng: np.random.Generator
             ) -> dict:
    """A meaning whose head is `noun` (a word for the absent `type_`)."""
    head = {"type": noun}
    if rng.random() < 0.5:
        head["color"] = str(rng.choice(list(COLORS)))
    containers = [o for o in truth["objects"] if o["type"] in CONTAINER_TYPES]
    meaning: dict = {"kind": "absent", "head": head, "relation": relation}
    if relation == "has":  # the head is the container that holds the episode's objects
        movers = sorted({o["type"] for o in truth["objects"]} - set(CONTAINER_TYPES))
        meaning["landmark"] = {"type": str(rng.choice(movers)) if movers else "cube",
                               "count": int(rng.integers(1, 4))}
    elif relation in ("on", "was_on"):
        if containers and rng.random() < 0.5:
            c = containers[int(rng.integers(len(containers)))]
            meaning["landmark"] = {"type": c["type"]}
        else:
            meaning["landmark"] = {"region": str(rng.choice(REGIONS))}
    elif relation == "moved" and rng.random() < 0.25:
        meaning["count"] = int(rng.integers(2, 4))
    return meaning


def absent_type_sentences(truth: dict, rng: np.random.Generator, n: int) -> list[dict]:
    """`n` sentences ({"text", "type", "noun"}) naming types absent from `truth` (see the
    module); [] when the episode has every type."""
    types = [t for t in absent_types(truth) if absent_words(t, truth)]
    out = []
    while types and len(out) < n:
        type_ = types[int(rng.integers(len(types)))]
        words = absent_words(type_, truth)
        noun = str(words[int(rng.integers(len(words)))])
        relation = str(rng.choice(_RELATIONS))
        text = realise(_meaning(type_, noun, relation, truth, rng), TRAIN, rng)
        out.append({"text": text, "type": type_, "noun": noun})
    return out
