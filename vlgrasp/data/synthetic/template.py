"""The template grammar's words: the generator's original nouns, places, relations, ordinals,
colours and commands, and `realize` / `command_text` that put a `Ref` into them.

`expressions` (what to say, and `parse`, which reads these sentences back) and `phrasing` (the
other grammars, which build on these words) both import them from here; `expressions`
re-exports them, so ``expressions.NOUNS`` and ``expressions.realize`` keep working.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.language.semantics import Ref

NOUNS: dict[str | None, tuple[str, ...]] = {
    "cube": ("cube",), "box": ("box",), "cylinder": ("cylinder",), "sphere": ("ball", "sphere"),
    "mug": ("mug", "cup"), "duck": ("duck", "rubber duck"), "teddy": ("teddy bear", "teddy"),
    "lego": ("lego brick", "lego"), "jenga": ("jenga block",), "domino": ("domino",),
    None: ("object", "thing"),
}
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
COLORS_WORDS = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")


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
