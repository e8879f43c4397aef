"""The template grammar's words: the generator's original nouns, places, relations, ordinals,
colours and commands, and `realize` / `command_text` that put a `Ref` into them.

`expressions` (what to say, and `parse`, which reads these sentences back) and `phrasing` (the
other grammars, which build on these words) both import them from here; `expressions`
re-exports them, so ``expressions.NOUNS`` and ``expressions.realize`` keep working.  Which type a
noun names and which words a colour has are the lexicon's (`vlgrasp/language/lexicon.yaml`).
"""

from __future__ import annotations

import numpy as np

from vlgrasp.language.catalogue_words import nouns_by_type, words_of
from vlgrasp.language.semantics import Ref
from vlgrasp.tabletop.catalog import COLORS, TYPES

# The nouns this grammar says, in the order it draws them; what each names is the lexicon's
# (`catalogue_words`).  It says no word that names two of the catalogue's types ("block").
NOUN_WORDS = ("cube", "box", "cylinder", "ball", "sphere", "mug", "cup", "duck", "rubber duck",
              "teddy bear", "teddy", "lego brick", "lego", "jenga block", "domino", "object",
              "thing")
NOUNS: dict[str | None, tuple[str, ...]] = nouns_by_type(NOUN_WORDS, TYPES)  # type → nouns
PLACE_WORDS = {"left": ("on the left",), "right": ("on the right",),
               "front": ("in the front", "at the front"), "back": ("at the back", "in the back"),
               "middle": ("in the middle", "in the center")}
RELATION_WORDS = {"left_of": ("to the left of", "left of"),
                  "right_of": ("to the right of", "right of"),
                  "in_front_of": ("in front of",), "behind": ("behind",),
                  "next_to": ("next to", "beside")}
ORDINALS = ("first", "second", "third")
COMMANDS = ("{np}", "pick up {np}", "grasp {np}", "hand me {np}", "could you get {np}",
            "pick {np} up", "please grasp {np}")
# each catalogue colour by the lexicon's first word for it, in the catalogue's order
COLORS_WORDS = tuple(words_of(f"color:{c}")[0] for c in COLORS)


def realize(ref: Ref, rng: np.random.Generator) -> str:
    """The noun phrase of `ref`, e.g. "the small red cube to the left of the duck"."""
    def pick(options):
        return options[int(rng.integers(len(options)))]

    core = " ".join(w for w in (ref.size, ref.color, pick(NOUNS[ref.type])) if w)
    if ref.ordinal is not None:
        k, direction = ref.ordinal
        return f"the {ORDINALS[k - 1]} {core} from the {direction}"
    text = f"the {core}"
    if ref.place is not None:
        text += " " + pick(PLACE_WORDS[ref.place])
    elif ref.relation == "between":
        a, b = (realize(lm, rng) for lm in ref.landmarks)
        text += f" between {a} and {b}"
    elif ref.relation is not None:
        text += f" {pick(RELATION_WORDS[ref.relation])} {realize(ref.landmarks[0], rng)}"
    return text


def command_text(np_text: str, rng: np.random.Generator) -> str:
    """Wrap a noun phrase in a command, capitalised and punctuated as a person types it."""
    template = COMMANDS[int(rng.integers(len(COMMANDS)))]
    text = template.format(np=np_text)
    end = "?" if text.startswith("could") else "." if rng.random() < 0.5 else ""
    return text[0].upper() + text[1:] + end
