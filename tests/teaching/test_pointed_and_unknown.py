"""Questions about a pointed object ("is this a flurb?") get yes or no; a word never taught
is "I do not know 'zorble'", and a command with one runs nothing; "put it down" in a
definition — in the session and through `vlgrasp teach --batch` (its default resolver)."""

from __future__ import annotations

import json

import pytest
from teaching_helpers import scene_of

from vlgrasp.cli.main import main

# the tiny appearance network is trained once for these (about 30 s)
pytestmark = pytest.mark.slow


def test_is_this_a_taught_name_answers_yes_or_no(session_factory, two_layouts):
    _, (first, _) = two_layouts
    ids = first[3]
    s = session_factory()
    s.set_scene(scene_of(first))
    s.say("this is a flurb", ids[0])
    r = s.say("is this a flurb?", ids[1])
    assert r["reply"].startswith("no") and r["object_ids"] == [ids[1]], r
    r = s.say("is this a flurb?", ids[0])
    assert r["reply"].startswith("yes") and r["object_ids"] == [ids[0]], r
    s.say("a flurb is a tool")
    assert s.say("is this a tool?", ids[0])["reply"].startswith("yes")
    assert s.say("is this a tool?", ids[1])["reply"].startswith("no")
    assert s.say("is this a blick?", ids[0])["reply"] == "I do not know 'blick'"


@pytest.mark.parametrize("resolver", ["appearance", "dcg"])
def test_a_command_with_a_word_never_taught_is_refused(tiny_embedder, two_layouts, resolver):
    from vlgrasp.teaching.build import build_teaching_session
    _, (first, _) = two_layouts
    ran = []
    s = build_teaching_session(None, None, embedder=tiny_embedder, resolver=resolver,
                               executor=lambda plan, scene: ran.append(plan) or [])
    s.set_scene(scene_of(first))
    for line in ("pick up the zorble", "put the cube on the zorble",
                 "pick up the red zorble left of the cube"):
        r = s.say(line)
        assert (r["reply"], r["plan"], r["object_ids"]) == ("I do not know 'zorble'", [], []), r
    assert ran == []  # nothing was executed
    s.say("this is a zorble", first[3][0])
    r = s.say("pick up the zorble")  # taught now: grounded, planned and run
    assert [(p["primitive"], p["object_id"]) for p in r["plan"]] == [("pick_up", first[3][0])]
    assert len(ran) == 1


def test_a_definition_ending_put_it_down_is_learned_and_runs(session_factory, two_layouts):
    _, (first, _) = two_layouts
    cube = first[3][3]
    s = session_factory()
    s.set_scene(scene_of(first))
    r = s.say("to stash the X: step 1 pick up the X, step 2 lift it, step 3 put it down")
    assert r["learned"] == ["action:stash"], r
    r = s.say("stash the cube")
    assert [(p["primitive"], p["object_id"], p.get("place")) for p in r["plan"]] == [
        ("pick_up", cube, None), ("lift", cube, None), ("place", cube, "here")], r
    assert "down where it is" in r["reply"]


def test_cli_answers_pointed_questions_refuses_unknown_words_and_learns_put_down(
        scene_files, tmp_path):
    (s0, ids), _ = scene_files
    lines = [
        {"id": 1, "say": "this is a flurb", "point": ids[0], "scene": s0},
        {"id": 2, "say": "is this a flurb?", "point": ids[1]},
        {"id": 3, "say": "is this a flurb?", "point": ids[0]},
        {"id": 4, "say": "is this a zorp?", "point": ids[0]},
        {"id": 5, "say": "pick up the zorble"},
        {"id": 6, "say": "to stash the X: step 1 pick up the X, step 2 lift it, step 3 put it "
                         "down"},
        {"id": 7, "say": "stash the cube"},
    ]
    (tmp_path / "in.jsonl").write_text("".join(json.dumps(x) + "\n" for x in lines))
    status = main(["teach", "--batch", str(tmp_path / "in.jsonl"), "--out",
                   str(tmp_path / "out.jsonl"), "--memory", str(tmp_path / "m.json"),
                   "--appearance", str(tmp_path / "appearance.pt")])  # the default resolver
    out = [json.loads(x) for x in (tmp_path / "out.jsonl").read_text().splitlines()]
    assert status == 0
    assert out[1]["reply"].startswith("no") and out[2]["reply"].startswith("yes")
    assert out[3]["reply"] == "I do not know 'zorp'"
    assert (out[4]["reply"], out[4]["plan"]) == ("I do not know 'zorble'", [])
    assert out[5]["learned"] == ["action:stash"], out[5]
    assert [(p["primitive"], p["object_id"]) for p in out[6]["plan"]] == [
        ("pick_up", ids[3]), ("lift", ids[3]), ("place", ids[3])], out[6]
    assert "stash" in json.loads((tmp_path / "m.json").read_text())["actions"]
