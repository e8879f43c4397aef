"""What people type: several sentences, contractions and possessives, politeness, hedges."""

from __future__ import annotations

import pytest

from vlgrasp.core.world import WorldObject
from vlgrasp.dcg.build import build_corrections_grounder, build_dcg_grounder
from vlgrasp.dcg.corpora.corrections import build_worlds
from vlgrasp.dcg.corpora.worlds import default_camera, table_world
from vlgrasp.language.utterance import normalise, sentences

pytestmark = pytest.mark.usefixtures("dcg_cache")


def obj(i, t, c, x, y, size="small"):
    return WorldObject(i, t, c, size, [x, y, 0.02], None, [0.04] * 3, None)


TABLE = table_world([obj("obj0", "cube", "red", 0.5, 0.1), obj("obj1", "cube", "green", 0.5, -0.1),
                     obj("obj2", "mug", "blue", 0.6, 0.0)], default_camera())


@pytest.mark.parametrize("text, want", [
    ("Grab it by the handle. Slowly.", ["grab it by the handle.", "slowly"]),
    ("Could you please pick up the red cube?", ["pick up the red cube"]),
    ("I'd like you to grab the cup's handle", ["grab the handle of the cup"]),
    ("that's the one", ["that is the one"]),
    ("go a bit slower, please", ["go slower"]),
    ("pick up the little cube", ["pick up the little cube"]),
    ("Please.", ["Please"]),
])
def test_sentences_and_normalise(text, want):
    assert [normalise(s) for s in sentences(text)] == want


@pytest.fixture(scope="module")
def corrections():
    return build_corrections_grounder()


def test_two_sentences_give_both_symbols(corrections):
    c = corrections.correct("pick up the cup", "Grab it by the handle. Slowly.",
                            build_worlds()["cup_grasp"])
    got = {(s.kind, s.type, s.value, s.landmark) for s in c.symbols}
    assert got == {("goal", "grasp", None, "handle"), ("constraint", "velocity", "low", None)}
    assert c.confident


@pytest.mark.parametrize("text", ["a bit slower", "could you go a little slower please",
                                  "Thanks. Go slower."])
def test_hedges_and_politeness_do_not_sink_a_correction(corrections, text):
    c = corrections.correct("pick up the cup", text, build_worlds()["cup_grasp"])
    assert c.confident and [(s.type, s.value) for s in c.symbols] == [("velocity", "low")]


@pytest.mark.parametrize("text", ["could you please pick up the red cube",
                                  "I would like the red cube, please",
                                  "um, okay, grab the red cube now"])
def test_politeness_around_a_referring_command(text):
    g = build_dcg_grounder().ground(text, TABLE)
    assert g.confident and g.object_ids == ["obj0"], g.to_dict()


def test_a_filler_sentence_is_left_out():
    assert sentences("Grab the red cup. Please.") == ["Grab the red cup."]
    assert sentences("Okay. Pick up the cube.") == ["Pick up the cube"]
    assert sentences("Thanks!") == ["Thanks"]
