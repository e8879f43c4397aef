"""A correction's prior command in words the corpus lacks, and symbols that sort."""

from __future__ import annotations

import pytest

from vlgrasp.dcg.build import build_corrections_grounder
from vlgrasp.dcg.core.symbols import Symbol
from vlgrasp.dcg.corpora.corrections import build_worlds

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def corrections():
    return build_corrections_grounder()


@pytest.mark.parametrize("command, want", [
    ("grab the cup", ("grasp", None)),
    ("could you pick up the mug", ("grasp", None)),
    ("move the cup to the right", ("place", "right")),
])
def test_the_prior_command_grounds_in_other_words(corrections, command, want):
    goals = [s for s in corrections.context_symbols(command, build_worlds()["cup_grasp"])
             if s.kind == "goal"]
    assert [(s.type, s.object, s.landmark) for s in goals] == [(*want[:1], "obj0", want[1])]


def test_a_correction_after_an_unseen_command(corrections):
    c = corrections.correct("grab the cup", "by the handle", build_worlds()["cup_grasp"])
    assert c.confident and [(s.type, s.object, s.landmark) for s in c.symbols] == [
        ("grasp", "obj0", "handle")]


def test_symbols_with_and_without_a_field_sort():
    a = Symbol("goal", type="grasp", object="obj0")
    b = Symbol("goal", type="grasp", object="obj0", landmark="handle")
    assert sorted([b, a]) == [a, b]


# the simulator's seed scene in the catalogue's words: a "mug" (the corrections corpus only has
# "cup" objects, all white) beside a white box and a white cube
CATALOGUE_SCENE = {"seed": [
    ("obj0", "mug", "orange", (0.5, 0.16), (0.08, 0.11, 0.10)),
    ("obj1", "box", "white", (0.5, 0.0), (0.12, 0.12, 0.10)),
    ("obj2", "cube", "white", (0.42, -0.16), (0.05, 0.05, 0.05))]}


def test_a_catalogue_mug_among_white_objects_is_the_prior_commands_object(corrections):
    world = build_worlds(CATALOGUE_SCENE)["seed"]
    goals = [s for s in corrections.context_symbols("pick up the mug", world)
             if s.kind == "goal"]
    assert [(s.type, s.object) for s in goals] == [("grasp", "obj0")]
    for text, part in (("by the handle", "handle"), ("from the side", "side")):
        c = corrections.correct("pick up the mug", text, world)
        assert [(s.type, s.object, s.landmark) for s in c.symbols] == [("grasp", "obj0", part)]
