"""The teaching session end to end: teach → recognise in a new layout → answer; the
"I do not know this" path; categories; which-is-a; the missing object; bad input."""

from __future__ import annotations

import json

import pytest
from teaching_helpers import scene_of

# the tiny appearance network is trained once for these (about 30 s)
pytestmark = pytest.mark.slow


def _say(s, text, point=None):
    return s.say(text, point)


def test_teach_then_recognise_in_new_layout(session_factory, two_layouts):
    _, (first, second) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    r = _say(s, "this is a flurb", first[3][0])
    assert r["learned"] == ["name:flurb"] and r["object_ids"] == [first[3][0]]
    s.set_scene(scene_of(second))  # new positions and yaws: only the appearance can tell
    assert _say(s, "what is this?", second[3][0])["reply"].startswith("a flurb")
    assert _say(s, "what is this?", second[3][1])["reply"] == "I do not know this"
    r = _say(s, "which one is the flurb?")
    assert r["object_ids"] == [second[3][0]]


def test_not_from_the_world_type(session_factory, two_layouts):
    """Swapping the world's type fields changes nothing: recognition reads pixels."""
    _, (first, second) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    _say(s, "this is a flurb", first[3][0])
    rgb, depth, world, ids = second
    d = world.to_dict()
    for o in d["objects"]:
        o["type"] = "cube"
    from vlgrasp.core.world import World
    s.set_scene(scene_of((rgb, depth, World.from_dict(d), ids)))
    assert _say(s, "what is this?", ids[0])["reply"].startswith("a flurb")
    assert _say(s, "what is this?", ids[2])["reply"] == "I do not know this"


def test_i_do_not_know_then_one_explanation(session_factory, two_layouts):
    _, (first, second) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    assert _say(s, "what is this?", first[3][2])["reply"] == "I do not know this"
    _say(s, "it is a dax", first[3][2])
    s.set_scene(scene_of(second))
    assert _say(s, "what is this?", second[3][2])["reply"].startswith("a dax")


def test_categories(session_factory, two_layouts):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    _say(s, "this is a swan", first[3][0])
    assert _say(s, "a swan is a bird")["learned"] == ["category:swan→bird"]
    assert _say(s, "is the swan a bird?")["reply"].startswith("yes")
    assert _say(s, "what kind of thing is a swan?")["reply"] == "a swan is a bird"
    r = _say(s, "which is a bird, the swan or the cube?")
    assert r["reply"] == "the swan" and r["object_ids"] == [first[3][0]]
    assert _say(s, "what kind of thing is a wug?")["reply"].startswith("I do not know")


def test_missing_object_said_and_perceived(session_factory, two_layouts):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    r = _say(s, "there are a swan, a cube and a mug; you see only the cube and the mug; "
                "which is missing?")
    assert r["reply"] == "the swan"
    _say(s, "this is a flurb", first[3][0])
    _say(s, "this is a dax", first[3][1])
    # the blick was never shown; the flurb, the dax and the cube are seen in the scene
    r = _say(s, "there are a flurb, a dax, a cube and a blick; which one is missing?")
    assert r["reply"] == "the blick"


def test_pointing_at_nothing_or_two(session_factory, two_layouts, tmp_path):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    assert "nothing" in _say(s, "this is a flurb", [0, 0])["reply"]
    assert "4 objects" in _say(s, "this is a flurb", [0, 0, 224, 224])["reply"]
    assert "no object 'obj9'" in _say(s, "this is a flurb", "obj9")["reply"]
    assert "which one" in _say(s, "this is a flurb")["reply"]
    assert not (tmp_path / "memory.json").exists()  # nothing was learnt


def test_name_taught_twice_newest_wins(session_factory, two_layouts, tmp_path):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    _say(s, "this is a flurb", first[3][0])
    r = _say(s, "this is a flurb", first[3][1])
    assert "looked different" in r["reply"]
    assert _say(s, "what is this?", first[3][1])["reply"].startswith("a flurb")
    assert _say(s, "what is this?", first[3][0])["reply"] == "I do not know this"
    r = _say(s, "that one is called a dax", first[3][1])
    assert "it was the flurb" in r["reply"]
    assert set(json.loads((tmp_path / "memory.json").read_text())["names"]) == {"dax"}


def test_empty_line_and_unknown_action(session_factory, two_layouts):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    assert "empty line" in _say(s, "   ")["reply"]
    assert _say(s, "make tea")["reply"] == "I do not know how to make tea"
    r = _say(s, "to stash the cube: step 1 pick up the cube, step 3 put it in the box")
    assert "step 2 is missing" in r["reply"] and r["learned"] == []


def test_taught_word_in_a_command_plan_and_after_restart(session_factory, two_layouts,
                                                         tmp_path):
    _, (first, second) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    _say(s, "this is a flurb", first[3][0])
    _say(s, "to clear the sphere: step 1 pick up the sphere, step 2 put it on the cube")
    restarted = session_factory()  # a new process reads the same memory file
    restarted.set_scene(scene_of(second))
    r = _say(restarted, "clear the flurb")
    assert [p["primitive"] for p in r["plan"]] == ["pick_up", "put_on"]
    assert r["plan"][0]["object_id"] == second[3][0]
    assert r["plan"][1]["target_id"] == second[3][3]


def test_same_inputs_same_replies(session_factory, two_layouts, tmp_path):
    _, (first, _) = two_layouts
    replies = []
    for k in range(2):
        s = session_factory(tmp_path / f"m{k}.json")
        s.set_scene(scene_of(first))
        replies.append([_say(s, t, p)["reply"] for t, p in (
            ("this is a flurb", first[3][0]), ("what is this?", first[3][1]),
            ("a flurb is a tool", None), ("which is a tool, the flurb or the dax?", None))])
    assert replies[0] == replies[1]
    assert (tmp_path / "m0.json").read_bytes() == (tmp_path / "m1.json").read_bytes()


def test_forget_a_name(session_factory, two_layouts):
    _, (first, _) = two_layouts
    s = session_factory()
    s.set_scene(scene_of(first))
    _say(s, "this is a flurb", first[3][0])
    r = _say(s, "forget the flurb")
    assert r["learned"] == ["forgot:name:flurb"]
    assert _say(s, "what is this?", first[3][0])["reply"] == "I do not know this"
    assert _say(s, "forget the flurb")["reply"].startswith("I knew nothing")
