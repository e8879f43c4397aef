"""The DCGs read words their corpora lack through the package lexicon, and compute orders."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.dcg import ordering
from vlgrasp.dcg.build import build_corrections_grounder, build_dcg_grounder, build_upup_grounder
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, table_world
from vlgrasp.dcg.words import lexicon_words
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.semantics import image_position

pytestmark = [pytest.mark.usefixtures("dcg_cache"), pytest.mark.slow]
CAM = default_camera()


def world(*objs):
    """objs: (id, type, colour, size, (x, y) on the table, extent)."""
    return table_world([place_object(i, t, c, s, xy, ext, CAM) for i, t, c, s, xy, ext in objs],
                       CAM)


BOX_AND_CUBE = world(("obj0", "box", "yellow", "large", (0.45, 0.05), (0.04, 0.075, 0.045)),
                     ("obj1", "cube", "red", "small", (0.55, -0.08), (0.035,) * 3))
JENGA_NO_CUBE = world(("obj0", "jenga", "yellow", "small", (0.45, 0.08), (0.075, 0.025, 0.015)),
                      ("obj1", "mug", "blue", "small", (0.55, -0.1), (0.06, 0.06, 0.08)))
CUBE_NO_JENGA = world(("obj0", "cube", "green", "small", (0.45, 0.08), (0.035,) * 3),
                      ("obj1", "mug", "blue", "small", (0.55, -0.1), (0.06, 0.06, 0.08)))
# four objects of four types spread across the table, and a mug apart
ROW = world(*[(f"obj{k}", t, c, "small", (0.5 + 0.03 * (k % 2), -0.18 + 0.12 * k),
               (0.04,) * 3)
              for k, (t, c) in enumerate((("cube", "red"), ("sphere", "blue"),
                                          ("cylinder", "green"), ("box", "yellow")))])
THREE_CUBES_AND_MUG = world(
    ("obj0", "cube", "red", "small", (0.42, -0.15), (0.035,) * 3),
    ("obj1", "cube", "green", "large", (0.55, 0.0), (0.06,) * 3),
    ("obj2", "cube", "blue", "small", (0.48, 0.16), (0.035,) * 3),
    ("obj3", "mug", "white", "small", (0.6, 0.2), (0.06, 0.06, 0.08)))


@pytest.fixture(scope="module")
def dcg(dcg_cache):
    return build_dcg_grounder()


def left_to_right(w, ids=None) -> list[str]:
    objs = [o for o in w.objects if ids is None or o.id in ids]
    return [o.id for o in sorted(objs, key=lambda o: image_position(o, w)[0])]


def test_carton_grounds_to_the_box_with_its_wordnet_path(dcg):
    g = dcg.ground("pick up the carton", BOX_AND_CUBE)
    reading = lexicon_words.shared_lexicon().readings("carton")[0]
    assert reading.symbol == "type:box" and reading.source == "wordnet"
    assert g.object_ids == ["obj0"] and g.confident
    assert g.to_dict()["lexicon"] == {"carton": reading.path}
    assert "carton" in reading.path and "box" in reading.path
    # the reading's confidence bounds the answer's, as a misspelling's does
    assert g.confidence <= reading.confidence
    assert {"word": "carton", "read_as": "box", "how": "lexicon",
            "p": reading.confidence} in g.to_dict()["readings"]


@pytest.mark.parametrize("scene, want, symbol", [(JENGA_NO_CUBE, "obj0", "type:jenga"),
                                                 (CUBE_NO_JENGA, "obj0", "type:cube")])
def test_block_is_read_as_the_type_the_scene_holds(dcg, scene, want, symbol):
    assert scene.objects[0].type == symbol.split(":")[1]
    g = dcg.ground("pick up the block", scene)
    assert g.object_ids == [want] and g.confident and not g.refusal
    report = g.to_dict()["lexicon"]["block"]
    assert report.startswith(symbol) and "chosen over" in report


def test_the_third_from_the_left_is_computed_from_positions(dcg):
    order = left_to_right(ROW)
    assert len(set(order)) == 4
    g = dcg.ground("the third from the left", ROW)
    assert g.object_ids == [order[2]] and g.confident
    g = dcg.ground("pick up the second object from the right", ROW)
    assert g.object_ids == [order[-2]]


def test_ordinals_superlatives_and_distance_among_the_named_objects(dcg):
    w = THREE_CUBES_AND_MUG
    cubes = left_to_right(w, {"obj0", "obj1", "obj2"})
    assert dcg.ground("the second cube", w).object_ids == [cubes[1]]
    assert dcg.ground("grab the cube that is third from the left", w).object_ids == [cubes[2]]
    assert dcg.ground("the biggest cube", w).object_ids == ["obj1"]
    mug = np.asarray(image_position(w.objects[3], w))
    dist = {o.id: float(np.linalg.norm(image_position(o, w) - mug)) for o in w.objects[:3]}
    g = dcg.ground("the one closest to the mug", w)
    assert g.object_ids == [min(dist, key=dist.get)] and g.extras["order"]["landmark"] == "obj3"
    assert dcg.ground("the cube furthest from the mug", w).object_ids == \
        [max(dist, key=dist.get)]


def test_an_order_the_scene_does_not_decide_is_no_pick():
    order = ordering.parse_order("the fifth cube from the left")
    assert (order.kind, order.rank, order.direction, order.base) == \
        ("ordinal", 5, "left", "the cube")
    last = ordering.parse_order("the last cube from the left")
    assert (last.rank, last.direction) == (1, "right")
    assert ordering.parse_order("pick up the red cube") is None


@pytest.mark.parametrize("text, word", [("the blicket", "blicket"),
                                        ("pick up the zorble", "zorble")])
def test_an_invented_noun_stays_unknown_and_is_refused(dcg, text, word):
    assert lexicon_words.shared_lexicon().readings(word) == []
    g = dcg.ground(text, BOX_AND_CUBE)
    assert g.object_ids == [] and not g.confident and g.refusal == f"I do not know {word!r}"
    upup = build_upup_grounder().ground(text, BOX_AND_CUBE)
    assert (upup.object_ids, upup.kind, upup.action) == ([], "unknown_hypothetical", "explore")


def test_a_word_a_corpus_declares_unknown_is_never_placed():
    v = Vocabulary(frozenset({"box", "the"}), {"box": {"type": "box"}}, "forms",
                   unknown=frozenset({"mailbox"}))
    assert lexicon_words.shared_lexicon().readings("mailbox")  # WordNet would place it
    assert v.resolve("mailbox") is None and v.lexicon_readings("mailbox") == []
    assert v.resolve("carton") == ("box", "lexicon")
    assert Vocabulary.from_dict(v.to_dict(), "forms").unknown == frozenset({"mailbox"})


def test_the_corrections_grounder_reads_a_wordnet_noun_of_its_command():
    cg = build_corrections_grounder()
    g = cg.dcg.ground("pick up the carton", BOX_AND_CUBE)
    assert g.extras.get("lexicon", {}).get("carton", "").startswith("type:box")

