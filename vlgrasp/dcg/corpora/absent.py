"""Sentences that name an object the world does not hold: what a grounder must refuse.

`absent_object_sentences(worlds, rng)` gives, for each world, sentences naming catalogue types
(`tabletop.catalog.TYPES`) that no object of that world has — with the synthetic generator's
own nouns for them (`data.synthetic.expressions.NOUNS`: "rubber duck", "teddy bear", "ball"),
bare or with a colour or size word, singular or plural, alone or inside a command.  Every
sentence's right answer is a refusal ("I do not see a duck here"); the refusal benchmark
(`benchmarks/refusals.py`) counts how often a resolver gives one.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.core.world import World
from vlgrasp.data.synthetic.expressions import NOUNS
from vlgrasp.tabletop.catalog import COLORS, SIZES, TYPES

TEMPLATES = ("the {np}", "pick up the {np}", "grab the {np}", "give me the {np}",
             "can you pick up the {np}", "the {np} please")
PLURAL_TEMPLATES = ("the {np}", "pick up the {np}", "all the {np}")


def plural(noun: str) -> str:
    """"teddy bear" → "teddy bears", "box" → "boxes", "domino" → "dominoes"."""
    *head, last = noun.split()
    last = last + "es" if last.endswith(("s", "x", "ch", "sh", "o")) else last + "s"
    return " ".join([*head, last])


def absent_types(world: World) -> list[str]:
    """The catalogue types no object of `world` has, in catalogue order."""
    present = {o.type for o in world.objects}
    return [t for t in TYPES if t not in present]


def absent_object_sentences(worlds, rng: np.random.Generator,
                            per_world: int = 2) -> list[tuple[World, str]]:
    """(world, sentence) pairs: up to `per_world` sentences per world, each naming a different
    catalogue type that world lacks (see the module docstring).  A pure function of the
    worlds' order and `rng`'s state."""
    out = []
    for world in worlds:
        types = absent_types(world)
        picks = rng.choice(len(types), size=min(per_world, len(types)), replace=False) \
            if types else []
        out += [(world, sentence_for(types[int(i)], rng)) for i in picks]
    return out


def sentence_for(type_: str, rng: np.random.Generator) -> str:
    """One sentence naming `type_`: a noun of it, maybe a colour or size, maybe plural."""
    nouns = NOUNS[type_]
    noun = nouns[int(rng.integers(len(nouns)))]
    modifier = int(rng.integers(3))
    words = [str(rng.choice(list(COLORS)))] if modifier == 1 else \
        [str(rng.choice(SIZES))] if modifier == 2 else []
    if rng.random() < 0.3:
        template = PLURAL_TEMPLATES[int(rng.integers(len(PLURAL_TEMPLATES)))]
        noun = plural(noun)
    else:
        template = TEMPLATES[int(rng.integers(len(TEMPLATES)))]
    return template.format(np=" ".join([*words, noun]))
