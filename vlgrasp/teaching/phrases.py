"""Object phrases of commands → scene objects, with taught names read from appearance.

"the flurb", "the red flurb", "the flurb left of the mug", "it": the head words are matched
against each object's *taught name* (recognised from its pixels, `Recogniser`) or, for the
catalogue's words (the lexicon's, `catalogue_words`), its perceived type; colour and size
words filter by the world's perceived colour and size; a relation (left of / right of / in
front of / behind / near) picks, among the matches, the one that stands so to the landmark
(image coordinates, docs/design.md).  These are rules; the DCG path (`teaching.taught`) grounds
the same phrases with the trained grounder.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.language.catalogue_words import GENERIC, symbols_of
from vlgrasp.tabletop.catalog import COLORS, SIZES
from vlgrasp.teaching.dialogue import content_words, lemma

_RELATIONS = {"left": "left", "right": "right", "front": "front", "behind": "back",
              "back": "back", "near": "near", "next": "near", "beside": "near"}
PRONOUNS = ("it", "him", "her", "them", "this", "that")


class GroundingError(ValueError):
    """A phrase that names no object of the scene, or several; the message says which."""


def _centre(obj) -> np.ndarray:
    x, y, w, h = obj.bbox
    return np.array([x + w / 2.0, y + h / 2.0])


def _matches(word: str, obj, name: str | None) -> bool:
    """Whether `word` (or its lemma) is the object's taught name, its type, a lexicon word of
    its type ("cup" for a mug, "block" for a cube or a jenga piece), or a generic noun."""
    w = lemma(word)
    if name is not None and (word == name or w == lemma(name)):
        return True
    t = (obj.type or "").lower()
    if t in ("", "unknown"):
        return False
    named = set(symbols_of(word)) | set(symbols_of(w))
    return word == t or w == lemma(t) or bool(named & {f"type:{t}", GENERIC})


def _select(words: list[str], objects, names: dict[str, str | None]):
    colours = [w for w in words if w in COLORS]
    sizes = [w for w in words if w in SIZES]
    heads = [w for w in words if w not in COLORS and w not in SIZES]
    out = []
    for o in objects:
        if heads and not any(_matches(h, o, names.get(o.id)) for h in heads[-1:]):
            continue
        if colours and o.color not in colours:
            continue
        if sizes and o.size not in sizes:
            continue
        out.append(o)
    return out


def object_nouns(phrase: str) -> list[str]:
    """The nouns that say what kind of thing a phrase refers to — the head's and the
    landmark's ("the red flurb left of the mug" → flurb, mug): the last word of each part
    that is no colour, size or relation word.  A phrase without them ("it", "the red one")
    has none."""
    words = content_words(phrase)
    cut = next((i for i, w in enumerate(words) if w in _RELATIONS), None)
    parts = [words] if cut is None else [words[:cut], words[cut + 1:]]
    out = []
    for part in parts:
        heads = [w for w in part if w not in COLORS and w not in SIZES and w not in _RELATIONS]
        if heads:
            out.append(heads[-1])
    return out


def ground_phrase(phrase: str, world, names: dict[str, str | None],
                  previous: str | None = None) -> str:
    """The id of the one object `phrase` refers to; `GroundingError` otherwise."""
    words = content_words(phrase)
    if not words or phrase.strip().lower() in PRONOUNS:
        if previous is None:
            raise GroundingError(f"which object is {phrase!r}?")
        return previous
    objects = [o for o in world.objects if o.bbox is not None]
    cut = next((i for i, w in enumerate(words) if w in _RELATIONS), None)
    head_words = words if cut is None else words[:cut]
    found = _select(head_words, objects, names)
    if not found:
        raise GroundingError(f"I do not see {phrase.strip()} here")
    if cut is not None and len(found) > 1 and words[cut + 1:]:
        landmarks = _select(words[cut + 1:], objects, names)
        if not landmarks:
            raise GroundingError(f"I do not see {' '.join(words[cut + 1:])} here")
        found = _by_relation(found, landmarks[0], _RELATIONS[words[cut]])
    if len(found) > 1:
        raise GroundingError(f"{phrase.strip()!r} fits {len(found)} objects "
                             f"({', '.join(o.id for o in found)}); which one?")
    return found[0].id


def _by_relation(found, landmark, relation: str):
    c = _centre(landmark)
    others = [o for o in found if o.id != landmark.id]
    d = {o.id: _centre(o) - c for o in others}
    if relation == "near":
        return [min(others, key=lambda o: float(np.hypot(*d[o.id])))]
    axis, sign = {"left": (0, -1), "right": (0, 1), "front": (1, 1), "back": (1, -1)}[relation]
    side = [o for o in others if sign * d[o.id][axis] > 0]
    if not side:
        return others
    return [min(side, key=lambda o: float(np.hypot(*d[o.id])))]
