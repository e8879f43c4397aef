"""A second phrasing grammar, held out from training: 002 Table I's "new language commands".

The dataset's sentences come from `expressions.realize` / `command_text` (templates such as
"pick up {np}", adjectives before the noun, "the second cube from the left").  This grammar says
the same `Ref` — the same referent, chosen by the same clear-cut test — in words no training
sentence uses: other verbs (grab, fetch, lift, …), other word orders (the object first, then the
verb; relative clauses: "the cube that is red"), fillers ("um", "okay", "for me"), and synonyms
for nouns, sizes, places and relations.  Colour words are the catalogue's: they are the only
words for the colours.

Nothing here is shared with `expressions`: `tests/data/test_heldout_phrasing.py` checks that
the template, verb, place and relation phrase sets are disjoint from the training grammar's and
that the training grammar's own reader (`expressions.parse`) cannot read any sentence made
here.  The grammar is for evaluation only; training never sees it.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.grounding.semantics import Ref

# Nouns: a synonym half of the time, the catalogue's own noun otherwise (a person mixes both).
NOUN_SYNONYMS: dict[str | None, tuple[str, ...]] = {
    "cube": ("block",), "box": ("carton",), "cylinder": ("tube", "can"),
    "sphere": ("globe", "round ball"), "mug": ("coffee mug",), "duck": ("toy duck",),
    "teddy": ("stuffed bear", "plush bear"), "lego": ("lego piece",),
    "jenga": ("wooden jenga piece",), "domino": ("domino tile",), None: ("item",),
}
CATALOGUE_NOUNS: dict[str | None, str] = {
    "cube": "cube", "box": "box", "cylinder": "cylinder", "sphere": "ball", "mug": "mug",
    "duck": "duck", "teddy": "teddy bear", "lego": "lego", "jenga": "jenga block",
    "domino": "domino", None: "object",
}
SIZE_WORDS = {"small": ("little", "tiny"), "large": ("big",)}
PLACE_PHRASES = {
    "left": ("over on the left side", "on the left-hand side"),
    "right": ("over on the right side", "on the right-hand side"),
    # front = nearer the robot (a larger image row): "you" is the robot being spoken to.
    "front": ("nearest to you", "towards the front"),
    "back": ("furthest from you", "towards the back"),
    "middle": ("right in the centre", "in the very middle"),
}
RELATION_PHRASES = {
    "left_of": ("on the left side of", "to the left-hand side of"),
    "right_of": ("on the right side of", "to the right-hand side of"),
    "in_front_of": ("just in front of", "directly in front of"),
    "behind": ("just behind", "directly behind"),
    "next_to": ("right next to", "close to"),
}
BETWEEN_PHRASES = ("in between {a} and {b}", "sitting between {a} and {b}")
ORDINAL_WORDS = ("first", "second", "third")
# "{ord}", "{dir}" and "{np}" (the noun phrase without its article).
ORDINAL_PHRASES = ("the {ord} {np} counting from the {dir}",
                   "the {np} in {ord} position from the {dir}")
# The attribute constructions: a relative clause or a prepositional colour, never the
# training grammar's adjective string alone.
ATTRIBUTE_FORMS = ("relative", "colour_in")
VERBS = ("grab", "fetch", "take", "lift", "bring", "retrieve", "collect")
COMMAND_TEMPLATES = (
    "grab {np}", "fetch {np} for me", "{np}, take it", "lift {np} off the table",
    "would you bring me {np}", "go and retrieve {np}", "um, collect {np}",
    "okay, take hold of {np} now", "{np} - lift it up", "can you grab {np} for me",
)


def _pick(options, rng: np.random.Generator):
    return options[int(rng.integers(len(options)))]


def _noun(ref: Ref, rng: np.random.Generator) -> str:
    if rng.random() < 0.5:
        return _pick(NOUN_SYNONYMS[ref.type], rng)
    return CATALOGUE_NOUNS[ref.type]


def _core(ref: Ref, rng: np.random.Generator, simple: bool = False) -> str:
    """The target's own words without the article: "block that is tiny and red",
    "little block in red"; `simple` (landmarks): adjectives before the noun, synonyms only."""
    noun = _noun(ref, rng)
    size = _pick(SIZE_WORDS[ref.size], rng) if ref.size else None
    if simple or (ref.size is None and ref.color is None):
        return " ".join(w for w in (size, ref.color, noun) if w)
    form = _pick(ATTRIBUTE_FORMS, rng) if ref.color else "relative"
    if form == "colour_in":
        return " ".join(w for w in (size, noun) if w) + f" in {ref.color}"
    attrs = " and ".join(w for w in (size, ref.color) if w)
    return f"{noun} that is {attrs}"


def heldout_np(ref: Ref, rng: np.random.Generator) -> str:
    """The noun phrase of `ref` in the held-out grammar."""
    if ref.ordinal is not None:
        k, direction = ref.ordinal
        return _pick(ORDINAL_PHRASES, rng).format(ord=ORDINAL_WORDS[k - 1], dir=direction,
                                                  np=_core(ref, rng, simple=True))
    text = f"the {_core(ref, rng)}"
    if ref.place is not None:
        text += " " + _pick(PLACE_PHRASES[ref.place], rng)
    elif ref.relation == "between":
        a, b = (f"the {_core(lm, rng, simple=True)}" for lm in ref.landmarks)
        text += " " + _pick(BETWEEN_PHRASES, rng).format(a=a, b=b)
    elif ref.relation is not None:
        landmark = f"the {_core(ref.landmarks[0], rng, simple=True)}"
        text += f" {_pick(RELATION_PHRASES[ref.relation], rng)} {landmark}"
    return text


def heldout_command(ref: Ref, rng: np.random.Generator) -> str:
    """A command for `ref` as a person types it: a held-out template around `heldout_np`."""
    text = _pick(COMMAND_TEMPLATES, rng).format(np=heldout_np(ref, rng))
    end = "?" if text.startswith(("would", "can")) else "." if rng.random() < 0.5 else ""
    return text[0].upper() + text[1:] + end
