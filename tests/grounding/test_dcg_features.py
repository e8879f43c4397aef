"""Geometric and lexical feature functions of the DCG on hand-built worlds."""

from __future__ import annotations

import numpy as np

from vlgrasp.core.world import Camera, World, WorldObject
from vlgrasp.dcg.core import geometry as geo
from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.core.features import candidate_atoms, child_geometry, phrase_info
from vlgrasp.dcg.core.scene import build_scene, is_unknown_object
from vlgrasp.dcg.core.space import NO_CHILDREN, SymbolSpace, candidates, summarize
from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.parser import parse

CAM = Camera(100, 100, np.eye(3).tolist(), np.eye(4).tolist())


def world(*objs) -> World:
    """(id, type, color, u, v): 10×10 px boxes centred at (u, v) in a 100² image."""
    return World(time=0.0, camera=CAM, robot_base=None, objects=[
        WorldObject(id=i, type=t, color=c, size="small", position=[0.0, 0.0, 0.0],
                    orientation=None, extent=None, bbox=[u - 5, v - 5, 10, 10])
        for i, t, c, u, v in objs])


ROW = build_scene(world(("a", "cube", "red", 10, 50), ("b", "cube", "blue", 40, 50),
                        ("c", "cube", "red", 70, 50), ("d", "mug", "red", 90, 52),
                        ("e", "mug", "green", 20, 90)))


def test_leftmost_of_type_and_kin():
    assert geo.group_extremes(ROW, "left", "type") == {"a", "e"}  # leftmost cube, leftmost mug
    assert geo.group_extremes(ROW, "right", "type") == {"c", "d"}
    assert geo.group_extremes(ROW, "left", "all") == {"a"}
    assert geo.group_extremes(ROW, "front", "type") == {"e"}  # the cubes tie: none is
    assert geo.extreme_among(ROW, ["a", "b", "c"], "middle") == {"b"}
    assert geo.extreme_among(ROW, ["b"], "left") == {"b"}  # a lone object is its own extreme


def test_strict_extreme_places_ignore_lone_objects():
    assert geo.strict_extreme_places(ROW, ROW.by_id["a"], "type_color") >= {"left"}
    assert geo.strict_extreme_places(ROW, ROW.by_id["b"], "type_color") == set()


def test_ordinal_rank_counts_from_the_named_side():
    cubes = ["a", "b", "c"]
    assert geo.ordinal_rank(ROW, cubes, "left") == {"a": 1, "b": 2, "c": 3}
    assert geo.ordinal_rank(ROW, cubes, "right") == {"c": 1, "b": 2, "a": 3}


def test_relative_position_to_a_landmark_between_and_next_to():
    assert geo.in_region(ROW, "a", "left", ("b",))
    assert not geo.in_region(ROW, "c", "left", ("b",))
    assert geo.between(ROW, "b", "a", "c")
    assert not geo.between(ROW, "d", "a", "c")
    assert geo.next_to(ROW, "c", "d") and not geo.next_to(ROW, "a", "d")
    assert geo.best_in_region(ROW, ["a", "c"], "right", ("b",)) == "c"
    assert geo.region_scores(ROW, "between", ("a",)) == {}  # between needs two anchors


def test_unknown_objects_and_hypothetical_ones():
    w = world(("u", "unknown", "red", 50, 50), ("k", "cube", "red", 20, 20))
    w.objects[1].class_scores = {"cube": 0.4, "sphere": 0.35, "cylinder": 0.25}
    assert is_unknown_object(w.objects[0]) and is_unknown_object(w.objects[1])
    scene = build_scene(w, hypothetical_types=("cube", "sphere"))
    kinds = {o.id: o.kind for o in scene.objects}
    assert kinds == {"u": "unknown_perceived", "k": "unknown_perceived",
                     "hyp:cube": "known_hypothetical", "hyp:sphere": "known_hypothetical",
                     "hyp:unknown": "unknown_hypothetical"}


VOCAB = Vocabulary(frozenset({"the", "cube", "red", "left", "of", "rightmost", "mug"}),
                   {"cube": {"type": "cube"}, "red": {"color": "red"},
                    "rightmost": {"place": "right"}, "mug": {"type": "mug"}})


def test_property_matches_read_the_lexicon():
    tree = parse("the red cube")
    info = phrase_info(tree, VOCAB, True)
    assert "W:cube" in info.atoms and "LEAF" in info.atoms and "ROOT" in info.atoms
    cg = child_geometry(ROW, NO_CHILDREN)
    atoms = {o: candidate_atoms(sym.obj(o), info, NO_CHILDREN, cg, ROW, ()) for o in "abd"}
    assert {"lt+", "lc+"} <= set(atoms["a"])
    assert {"lt+", "lc-"} <= set(atoms["b"])
    assert {"lt-", "lc+"} <= set(atoms["d"])
    sup = phrase_info(parse("the rightmost cube"), VOCAB, True)
    assert "lp+" in candidate_atoms(sym.obj("c"), sup, NO_CHILDREN, cg, ROW, ())
    assert "lp-" in candidate_atoms(sym.obj("a"), sup, NO_CHILDREN, cg, ROW, ())


def test_child_grounding_features_combine_membership_and_geometry():
    tree = parse("the cube left of the mug")
    outer = tree if tree.label == "NP" else tree.child_phrases()[0]
    cubes = (sym.obj("a"), sym.obj("b"), sym.obj("c"))
    left_of_d = (sym.region("left", ["d"]),)
    ch = summarize(ROW, ["NP", "PP"], [cubes, left_of_d])
    cg = child_geometry(ROW, ch)
    info = phrase_info(outer, VOCAB, True)
    a = candidate_atoms(sym.obj("a"), info, ch, cg, ROW, ())
    e = candidate_atoms(sym.obj("e"), info, ch, cg, ROW, ())
    assert "in&rh" in a and "in" in a
    assert "out" in e and "in&rh" not in e
    assert "anc" in candidate_atoms(sym.obj("d"), info, ch, cg, ROW, ())


def test_candidates_build_regions_from_the_child_objects():
    space = SymbolSpace()
    one = summarize(ROW, ["NP"], [(sym.obj("d"),)])
    regions = [s for s in candidates(space, ROW, one) if s.kind == "region"]
    assert {s.type for s in regions} == {"left", "right", "front", "back", "near"}
    two = summarize(ROW, ["NP", "NP"], [(sym.obj("a"),), (sym.obj("c"),)])
    assert sym.region("between", ["a", "c"]) in candidates(space, ROW, two)
    goals = [s for s in candidates(space, ROW, one) if s.kind == "goal"]
    assert goals == [sym.goal("grasp", "d")]
