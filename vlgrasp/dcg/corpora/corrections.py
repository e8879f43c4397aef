"""The corrections paper's corpus: corrective utterances along the four dimensions of its
Table 1, each with the prior command as context and the planner symbols it means.

The scenes follow Table 1's video pairs (banana / baseball moved right to left at a speed; cup
and wine glass moved with or without spilling; apple / baseball passing a box above or behind
it; the cup grasped by or opposite its handle; the teabox grasped from the side or the top),
the utterances are written by hand in the spirit of the AMT responses, in both directions where
Table 1 has a star.  Every example's phrases are labelled by `Annotator` and kept only when its
root's planner symbols equal the ones written here (`CorrectionSpec.expected`); a mismatch is
an error in this file, raised at build time.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.corpus import Corpus, Example, annotations_from_tree
from vlgrasp.dcg.core.scene import build_scene
from vlgrasp.dcg.corpora.annotate import Annotator, Lexicon
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, table_world
from vlgrasp.language.catalogue_words import type_words
from vlgrasp.language.parser import parse

# The worlds' object types, here and in `corrections_people`; the paper's "cup" is the
# lexicon's mug, so every word of the mug names "cup" ("ball": the baseball, "block": the cube).
TYPES = ("banana", "baseball", "apple", "cup", "glass", "box", "teabox", "cube")
LEXICON = Lexicon(nouns=type_words(TYPES))

# world name → [(id, type, colour, (x, y) on the table, extent)]
_RIGHT, _MIDDLE = (0.5, -0.14), (0.5, 0.0)
WORLDS = {
    "banana": [("obj0", "banana", "yellow", _RIGHT, (0.05, 0.18, 0.04))],
    "baseball": [("obj0", "baseball", "white", _RIGHT, (0.07, 0.07, 0.07))],
    "cup": [("obj0", "cup", "white", _RIGHT, (0.08, 0.11, 0.10))],
    "glass": [("obj0", "glass", "white", _RIGHT, (0.07, 0.07, 0.18))],
    "apple_box": [("obj0", "apple", "red", _RIGHT, (0.07, 0.07, 0.07)),
                  ("obj1", "box", "brown", _MIDDLE, (0.12, 0.12, 0.10))],
    "baseball_box": [("obj0", "baseball", "white", _RIGHT, (0.07, 0.07, 0.07)),
                     ("obj1", "box", "brown", _MIDDLE, (0.12, 0.12, 0.10))],
    "cup_grasp": [("obj0", "cup", "white", _MIDDLE, (0.08, 0.11, 0.10))],
    "teabox": [("obj0", "teabox", "green", _MIDDLE, (0.06, 0.12, 0.08))],
}
CONTEXTS = {"banana": "move the banana to the left", "baseball": "move the baseball to the left",
            "cup": "move the cup to the left", "glass": "move the wine glass to the left",
            "apple_box": "move the apple to the left",
            "baseball_box": "move the baseball to the left",
            "cup_grasp": "pick up the cup", "teabox": "pick up the teabox"}


@dataclass(frozen=True)
class CorrectionSpec:
    """world, correction text, Table 1 dimension, expected planner symbols (short form)."""

    world: str
    text: str
    dimension: str
    expected: tuple[str, ...]


def _c(world, dimension, expected, *texts):
    return [CorrectionSpec(world, t, dimension, tuple(expected.split())) for t in texts]


# Short forms: velocity:high | orientation:upright | stop:hold | reward:obj1:above |
# penalty:obj1:around | grasp:handle
SPECS = (
    _c("banana", "speed_up", "velocity:high", "go faster", "speed up", "move faster please",
       "faster", "move more quickly")
    + _c("baseball", "speed_up", "velocity:high", "quicker please", "go quickly",
         "move it faster")
    + _c("banana", "slow_down", "velocity:low", "slow down", "go slower", "move more slowly",
         "please slow down")
    + _c("baseball", "slow_down", "velocity:low", "slower please", "move it slowly",
         "go slowly")
    + _c("cup", "orientation", "orientation:upright", "do not spill it", "keep it upright",
         "hold the cup level", "don't spill the cup")
    + _c("glass", "orientation", "orientation:upright", "keep the glass upright",
         "do not spill the wine", "keep it level", "hold it straight")
    + _c("apple_box", "behind", "reward:obj1:back", "go behind the box",
         "move behind the box", "pass behind the box")
    + _c("baseball_box", "behind", "reward:obj1:back", "go behind the box",
         "stay behind the box")
    + _c("apple_box", "above", "reward:obj1:above", "go over the box", "move above the box",
         "pass over the box")
    + _c("baseball_box", "above", "reward:obj1:above", "go over the box", "go above the box")
    + _c("apple_box", "not_above", "penalty:obj1:above", "do not go over the box",
         "don't go above the box")
    + _c("baseball_box", "not_behind", "penalty:obj1:back", "do not go behind the box")
    + _c("cup_grasp", "handle", "grasp:handle", "by the handle", "grab it by the handle",
         "use the handle", "pick it up by the handle", "grasp the handle")
    + _c("cup_grasp", "opposite_handle", "grasp:opposite_handle",
         "grab it from the side opposite the handle",
         "from the side opposite the handle", "grasp it opposite the handle")
    + _c("teabox", "top", "grasp:top", "from the top", "grab it from the top",
         "pick it up from the top", "grasp the top")
    + _c("teabox", "side", "grasp:side", "from the side", "grab it from the side",
         "grasp the side", "pick it up by the side")
)


def expected_symbols(short: tuple[str, ...], context_goal: sym.Symbol) -> tuple:
    """Short forms → planner symbols; the correction acts on the context goal's object."""
    target = context_goal.object
    out = []
    for s in short:
        head, *rest = s.split(":")
        if head in ("velocity", "orientation", "stop"):
            out.append(sym.constraint(head, rest[0], target))
        elif head in ("reward", "penalty"):
            out.append(sym.cost(head, rest[0], rest[1]))
        else:
            out.append(sym.goal(head, target, rest[0]))
    return tuple(sorted(out))


def build_worlds(spec: dict | None = None):
    """`vlgrasp.world/1` worlds of `spec` (name → objects; default `WORLDS`)."""
    camera = default_camera()
    return {name: table_world([place_object(i, t, c, None, xy, ext, camera)
                               for i, t, c, xy, ext in objs], camera)
            for name, objs in (WORLDS if spec is None else spec).items()}


def generate_corrections() -> Corpus:
    """The corpus; `ValueError` names the spec whose annotation disagrees with it."""
    desc = ("Natural-language corrections after the corrections paper's Table 1 (speed, "
            "orientation, position over / behind a box, grasp point by / opposite the handle, "
            "from the top / side), hand-written, with the prior command as context. Rebuild: "
            "python -m vlgrasp.dcg.corpora --out data/corpora")
    return build_corpus("corrections_dimensions", SPECS, "cor", desc)


def build_corpus(name: str, specs, prefix: str, desc: str, worlds_spec=None,
                 contexts=None, annotator=Annotator) -> Corpus:
    """A corrections corpus of `specs` in the corrections paper's worlds and prior commands (see
    the module), or in `worlds_spec` (name → objects, as `WORLDS`) with `contexts` (name →
    command); `annotator` (an `Annotator` class) labels the corrections' phrases."""
    contexts = CONTEXTS if contexts is None else contexts
    worlds = build_worlds(worlds_spec)
    examples = []
    for n, spec in enumerate(specs):
        world = worlds[spec.world]
        scene = build_scene(world)
        ctree = parse(contexts[spec.world])
        cgold = Annotator(LEXICON, scene).annotate(ctree)
        context = tuple(s for s in cgold[id(ctree)] if s.is_planner)
        tree = parse(spec.text)
        gold = annotator(LEXICON, scene, context).annotate(tree)
        got = tuple(sorted(s for s in gold[id(tree)] if s.is_planner))
        want = expected_symbols(spec.expected, context[0])
        if got != want:
            raise ValueError(f"correction {spec.text!r}: annotated {[str(s) for s in got]}, "
                             f"expected {[str(s) for s in want]}; tree {tree}")
        examples.append(Example(
            f"{prefix}-{n:02d}", spec.text, spec.world, annotations_from_tree(tree, gold),
            {"symbols": [s.to_dict() for s in want]},
            {"utterance": contexts[spec.world], "phrases": annotations_from_tree(ctree, cgold)},
            {"dimension": spec.dimension}))
    return Corpus(name, worlds, examples, frozenset(), desc)
