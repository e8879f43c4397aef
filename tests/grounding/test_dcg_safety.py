"""Safety corrections in the corrections DCG: stop words ground to the STOP symbol, keep-away
phrasings to a penalty around the object, an ungrounded correction is never confident, and an
absent object is refused."""

from __future__ import annotations

import json

import pytest

from vlgrasp.cli.main import main
from vlgrasp.core.world import World, save_world
from vlgrasp.dcg.build import CORRECTIONS, build_corrections_grounder
from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.scene import build_scene
from vlgrasp.dcg.corpora.corrections import LEXICON, build_worlds
from vlgrasp.dcg.corpora.corrections_people import PEOPLE_WORLDS
from vlgrasp.dcg.corpora.safety import SafetyAnnotator
from vlgrasp.dcg.corrections import CORRECTION_SPACE, STOP, is_stop
from vlgrasp.language.parser import parse

pytestmark = pytest.mark.usefixtures("dcg_cache")
WORLDS = build_worlds(PEOPLE_WORLDS)
MOVE_APPLE = "move the apple to the left"


@pytest.fixture(scope="module")
def grounder(dcg_cache):
    return build_corrections_grounder()


def mug_box_cube() -> World:
    """The simulator's seeded layout as a world model: a mug, a box and a cube."""
    return build_worlds({"sim": [
        ("obj0", "mug", "red", (0.47, 0.17), (0.08, 0.11, 0.10)),
        ("obj1", "box", "brown", (0.52, 0.0), (0.05, 0.06, 0.035)),
        ("obj2", "cube", "green", (0.36, -0.2), (0.035, 0.035, 0.035))]})["sim"]


def test_stop_is_a_symbol_of_the_corrections_space():
    assert (STOP.type, STOP.value) in CORRECTION_SPACE.constraints


@pytest.mark.parametrize("text", ["stop", "stop!", "halt!", "halt now", "wait a second",
                                  "hold on", "freeze", "wait!", "please halt"])
def test_stop_words_ground_to_stop_confidently(grounder, text):
    for world, context in ((WORLDS["apple_box"], MOVE_APPLE),
                           (mug_box_cube(), "move the mug to the right of the box")):
        out = grounder.correct(context, text, world)
        assert out.confident, out.to_dict()
        assert [s for s in out.symbols if is_stop(s)] == out.symbols != []
        assert out.confidence >= grounder.threshold


def test_stop_is_learnt_from_the_corpus_not_a_keyword(dcg_cache):
    # trained on the paper's corpus alone (no stop examples), the same grounder has no STOP
    paper_only = build_corrections_grounder(corpus_paths=(CORRECTIONS,))
    out = paper_only.correct(MOVE_APPLE, "stop", WORLDS["apple_box"])
    assert not any(is_stop(s) for s in out.symbols)
    assert not out.confident


@pytest.mark.parametrize("text", ["avoid the box", "stay away from the box",
                                  "don't touch the box", "keep clear of the box"])
def test_keep_away_grounds_to_a_penalty_around_the_object(grounder, text):
    out = grounder.correct(MOVE_APPLE, text, WORLDS["apple_box"])
    assert out.confident, out.to_dict()
    assert out.symbols == [sym.cost("penalty", "obj1", "around")]


def test_keep_away_in_the_simulators_scene(grounder):
    out = grounder.correct("move the mug to the right of the box", "stay away from the cube",
                           mug_box_cube())
    assert out.confident and out.symbols == [sym.cost("penalty", "obj2", "around")]


@pytest.mark.parametrize("text", ["thanks", "zorp blick frumious", "avoid the mug",
                                  "stay away from the mug"])
def test_a_correction_without_a_planner_symbol_is_never_confident(grounder, text):
    # the mug is the object being moved: keeping away from it is no change the planner has
    out = grounder.correct("move the mug to the right of the box", text, mug_box_cube())
    if out.confident:
        assert out.symbols, out.to_dict()
    else:
        assert out.symbols == [] and out.confidence < grounder.threshold
        assert out.to_dict()["confident"] is False and out.message
    if text in ("thanks", "zorp blick frumious"):
        assert not out.confident and "did not understand" in out.message


@pytest.mark.parametrize("context,text", [
    ("move the giraffe to the right of the box", "slower"),
    (MOVE_APPLE, "avoid the giraffe"),
    ("move the banana to the left", "slower"),  # a known type the scene does not hold
])
def test_an_absent_object_is_refused(grounder, context, text):
    out = grounder.correct(context, text, WORLDS["apple_box"]).to_dict()
    assert out["object_ids"] == [] and out["confident"] is False
    assert out["confidence"] < grounder.threshold and out["symbols"] == []
    noun = "banana" if "banana" in context else "giraffe"
    assert out["refusal"] == f"I do not see a {noun} here"


def test_present_objects_are_not_refused(grounder):
    out = grounder.correct("move the mug to the right of the box", "go over the box",
                           mug_box_cube())
    assert "refusal" not in out.to_dict() and out.confident


def test_safety_annotator_tells_hold_on_from_hold_it_level():
    world = WORLDS["cup"]
    ctx = (sym.goal("place", "obj0", "left"),)
    for text, want in (("hold on", sym.constraint("stop", "hold", "obj0")),
                       ("hold it level", sym.constraint("orientation", "upright", "obj0"))):
        tree = parse(text)
        gold = SafetyAnnotator(LEXICON, build_scene(world), ctx).annotate(tree)
        assert [s for s in gold[id(tree)] if s.is_planner] == [want]


def test_vlgrasp_correct_stop_is_confident_with_the_stop_symbol(tmp_path, capsys):
    world = save_world(tmp_path / "w.json", mug_box_cube())
    rc = main(["correct", "--context", "move the mug to the right of the box", "--text", "stop",
               "--world", str(world)])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["confident"] is True
    assert [(s["type"], s["value"]) for s in out["symbols"]] == [("stop", "hold")]
