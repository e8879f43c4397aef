"""Reference semantics on hand-built worlds: places, ordinals, relations, margins."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.world import Camera, World, WorldObject
from vlgrasp.language.semantics import Ref, clear_referent, denote

CAM = Camera(100, 100, np.eye(3).tolist(), np.eye(4).tolist())


def world(*objs: tuple[str, str, str, float, float]) -> World:
    """Objects (id, type, color, u, v) as 10×10 px boxes centred at (u, v) in a 100² image."""
    objects = [WorldObject(id=i, type=t, color=c, size="small", position=[0.0, 0.0, 0.0],
                           orientation=None, extent=None, bbox=[u - 5, v - 5, 10, 10])
               for i, t, c, u, v in objs]
    return World(time=0.0, camera=CAM, robot_base=None, objects=objects)


ROW = world(("a", "cube", "red", 10, 50), ("b", "cube", "blue", 40, 50),
            ("c", "cube", "red", 70, 50), ("d", "mug", "red", 90, 52))


def test_words_filter_type_colour_and_generic_noun():
    assert denote(Ref(type="cube", color="red"), ROW) == ["a", "c"]
    assert denote(Ref(type="mug"), ROW) == ["d"]
    assert denote(Ref(color="red"), ROW) == ["a", "c", "d"]  # "the red object"


@pytest.mark.parametrize("place,expected", [("left", "a"), ("right", "c"), ("middle", "b")])
def test_places_pick_the_extreme_of_the_matching_objects(place, expected):
    assert denote(Ref(type="cube", place=place), ROW) == [expected]


def test_ordinals_count_from_the_named_side():
    assert denote(Ref(type="cube", ordinal=(2, "left")), ROW) == ["b"]
    assert denote(Ref(type="cube", ordinal=(1, "right")), ROW) == ["c"]
    assert denote(Ref(type="cube", ordinal=(3, "right")), ROW) == ["a"]
    assert denote(Ref(type="cube", ordinal=(4, "left")), ROW) == []


def test_relations_to_a_landmark():
    mug = Ref(type="mug")
    assert denote(Ref(type="cube", relation="left_of", landmarks=(mug,)), ROW) == ["a", "b", "c"]
    assert denote(Ref(type="cube", relation="next_to", landmarks=(mug,)), ROW) == ["c"]
    blue = Ref(color="blue")
    assert denote(Ref(type="cube", relation="right_of", landmarks=(blue,)), ROW) == ["c"]


def test_between_needs_a_point_inside_the_segment():
    w = world(("a", "cube", "red", 10, 50), ("m", "cube", "blue", 50, 54),
              ("z", "cube", "green", 90, 50), ("o", "cube", "blue", 50, 95))
    ref = Ref(type="cube", relation="between",
              landmarks=(Ref(color="red"), Ref(color="green")))
    assert denote(ref, w) == ["m"]


def test_front_and_back_follow_image_rows():
    w = world(("near", "duck", "red", 50, 90), ("far", "duck", "red", 50, 10))
    assert denote(Ref(type="duck", place="front"), w) == ["near"]
    assert denote(Ref(type="duck", place="back"), w) == ["far"]
    assert denote(Ref(type="duck", relation="behind", landmarks=(Ref(type="duck", place="front"),)),
                  w) == ["far"]


def test_an_ambiguous_landmark_denotes_nothing():
    ref = Ref(type="mug", relation="right_of", landmarks=(Ref(type="cube", color="red"),))
    assert denote(ref, ROW) == []


def test_clear_referent_refuses_near_ties():
    tie = world(("a", "cube", "red", 30, 50), ("b", "cube", "red", 32, 20))
    assert denote(Ref(type="cube", place="left"), tie) == ["a"]  # nominally a is leftmost
    assert clear_referent(Ref(type="cube", place="left"), tie) is None  # by 2 px: not clear
    clear = world(("a", "cube", "red", 10, 50), ("b", "cube", "red", 60, 50))
    assert clear_referent(Ref(type="cube", place="left"), clear) == "a"


def test_a_ref_takes_one_spatial_part():
    with pytest.raises(ValueError):
        Ref(type="cube", place="left", ordinal=(1, "left"))
    with pytest.raises(ValueError):
        Ref(type="cube", relation="between", landmarks=(Ref(type="mug"),))
