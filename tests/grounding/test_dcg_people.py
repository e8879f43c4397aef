"""What people say, through the shipped referring DCG: cases that failed before the
constructions, colour names, "neither … nor", coordination and the one-referent check."""

from __future__ import annotations

import pytest

from vlgrasp.core.world import WorldObject
from vlgrasp.dcg.build import build_dcg_grounder
from vlgrasp.dcg.corpora.worlds import default_camera, table_world
from vlgrasp.dcg.operators import conjuncts, definite_singular, negation_parts

pytestmark = pytest.mark.usefixtures("dcg_cache")


def obj(i, t, c, x, y, size="small"):
    return WorldObject(i, t, c, size, [x, y, 0.02], None, [0.04] * 3, None)


# three cubes from left (y > 0) to right, a mug and a ball
TABLE = table_world([obj("obj0", "cube", "red", 0.5, 0.15),
                     obj("obj1", "cube", "green", 0.5, 0.0, "large"),
                     obj("obj2", "cube", "blue", 0.5, -0.15),
                     obj("obj3", "mug", "white", 0.65, 0.05),
                     obj("obj4", "sphere", "yellow", 0.36, -0.05)], default_camera())


@pytest.fixture(scope="module")
def dcg():
    return build_dcg_grounder()


def test_operator_parts():
    assert negation_parts("the cube that is neither red nor blue") == (
        "the cube", ["the red cube", "the blue cube"])
    assert negation_parts("the cube, not the red one") == ("the cube", ["the red cube"])
    assert conjuncts("pick up the red cube and the mug") == ["pick up the red cube",
                                                            "pick up the mug"]
    assert conjuncts("the ball between the red cube and the mug") is None
    assert definite_singular("the red cube".split())
    assert not definite_singular("the two cubes".split())
    assert not definite_singular("the cubes".split(), "(NP (DT the) (NNS cubes))")


@pytest.mark.parametrize("text, want", [
    ("the cube that is neither red nor blue", ["obj1"]),
    ("grab the red cube and the white mug", ["obj0", "obj3"]),
    ("grab the cube that is second from the left", ["obj1"]),
    ("the cube that is largest", ["obj1"]),
    ("There is the white mug. Pick it up.", ["obj3"]),
    ("go ahead and take the scarlet cube", ["obj0"]),
    ("the cube furthest to the right", ["obj2"]),
])
def test_people_phrasings(dcg, text, want):
    g = dcg.ground(text, TABLE)
    assert g.confident, g.message
    assert g.object_ids == want


def test_a_singular_reference_to_several_objects_is_not_confident(dcg):
    g = dcg.ground("pick up the cube", TABLE)
    assert not g.confident and g.object_ids == []
    assert sorted(g.best_guess) == ["obj0", "obj1", "obj2"]
    assert "one object" in g.message
    assert dcg.ground("pick up the three cubes", TABLE).object_ids == ["obj0", "obj1", "obj2"]
