"""Negation, quantity, plurals, superlatives and generic nouns in what people say."""

from __future__ import annotations

import pytest

from vlgrasp.core.world import WorldObject
from vlgrasp.dcg.build import build_corrections_grounder, build_dcg_grounder
from vlgrasp.dcg.corpora.corrections import build_worlds
from vlgrasp.dcg.corpora.worlds import default_camera, table_world
from vlgrasp.dcg.operators import asserted, negation_split, requested_count

pytestmark = pytest.mark.usefixtures("dcg_cache")


def obj(i, t, c, x, y, size="small"):
    return WorldObject(i, t, c, size, [x, y, 0.02], None, [0.04] * 3, None)


TABLE = table_world([obj("obj0", "cube", "red", 0.5, 0.12),
                     obj("obj1", "cube", "green", 0.5, -0.12, "large"),
                     obj("obj2", "mug", "blue", 0.62, 0.0),
                     obj("obj3", "sphere", "red", 0.4, 0.0)], default_camera())


@pytest.fixture(scope="module")
def dcg():
    return build_dcg_grounder()


def test_operator_rewrites():
    assert negation_split("the cube which isn't red") == ("the cube", "the red cube")
    assert asserted("the red thing", "a cube") == "the red cube"
    assert asserted("the cube", "next to the mug") == "the cube next to the mug"
    assert requested_count("the two cubes".split()) == 2
    assert requested_count("the green one".split()) is None


@pytest.mark.parametrize("text, want", [
    ("the cube which is not red", ["obj1"]),
    ("the cube that isn't green", ["obj0"]),
    ("the red thing that is not a cube", ["obj3"]),
    ("the two cubes", ["obj0", "obj1"]),
    ("the biggest cube", ["obj1"]),
    ("the smaller cube", ["obj0"]),
    ("the green one", ["obj1"]),
])
def test_what_the_words_do_with_the_objects(dcg, text, want):
    g = dcg.ground(text, TABLE)
    assert g.confident and g.object_ids == want, g.to_dict()


def test_a_count_the_scene_cannot_meet_is_not_confident(dcg):
    g = dcg.ground("the three cubes", TABLE)
    assert not g.confident and g.object_ids == [] and "3 object" in g.message


@pytest.mark.parametrize("text, want", [
    ("go over the box", "reward"),
    ("avoid going over the box", "penalty"),
    ("don't go behind the box", "penalty"),
])
def test_negation_turns_a_reward_into_a_penalty(text, want):
    c = build_corrections_grounder().correct("move the apple to the left", text,
                                             build_worlds()["apple_box"])
    costs = [s for s in c.symbols if s.kind == "cost"]
    assert c.confident and [s.type for s in costs] == [want]
