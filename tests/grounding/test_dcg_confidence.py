"""Honest confidence: length-independent, no fall-back to a child's objects, empty worlds."""

from __future__ import annotations

import pytest

from vlgrasp.core.world import WorldObject
from vlgrasp.dcg.build import build_corrections_grounder, build_dcg_grounder
from vlgrasp.dcg.corpora.corrections import build_worlds
from vlgrasp.dcg.corpora.worlds import default_camera, table_world

pytestmark = pytest.mark.usefixtures("dcg_cache")
CAM = default_camera()


def obj(i, t, c, x, y, size="small"):
    return WorldObject(i, t, c, size, [x, y, 0.02], None, [0.04] * 3, None)


FOUR_CUBES = table_world([obj(f"obj{i}", "cube", c, 0.5, -0.2 + 0.13 * i)
                          for i, c in enumerate(["red", "green", "blue", "yellow"])]
                         + [obj("obj9", "mug", "blue", 0.62, 0.0)], CAM)


@pytest.fixture(scope="module")
def dcg():
    return build_dcg_grounder()


@pytest.fixture(scope="module")
def corrections():
    return build_corrections_grounder()


@pytest.mark.parametrize("text", ["slower", "please go slower", "go slower please"])
def test_a_longer_correction_is_as_confident_as_a_short_one(corrections, text):
    c = corrections.correct("pick up the cup", text, build_worlds()["cup_grasp"])
    assert c.confident, (text, c.confidence)
    assert [(s.kind, s.type, s.value) for s in c.symbols] == [("constraint", "velocity", "low")]


def test_confidence_is_the_least_probable_phrase(dcg):
    g = dcg.ground("pick up the red cube to the right of the blue mug", FOUR_CUBES)
    assert g.confidence == pytest.approx(min(p["probability"] for p in g.phrases), abs=1e-4)
    assert len(g.phrases) >= 4 and g.confident and g.object_ids == ["obj0"]


def test_a_phrase_that_grounds_to_nothing_does_not_fall_back_to_its_child(dcg):
    g = dcg.ground("the third cube from the left", FOUR_CUBES)
    assert g.object_ids != ["obj0", "obj1", "obj2", "obj3"]
    if not g.confident:
        assert g.object_ids == [] and "no object" in g.message


def test_an_empty_world_is_not_confident(dcg):
    g = dcg.ground("the red cube", table_world([], CAM))
    assert not g.confident and g.object_ids == [] and "no objects" in g.message
