"""Exploration (DCG-UPUP Fig. 7): unknown or unseen objects → `explore`, views, the sim planner."""

from __future__ import annotations

import dataclasses
import json

import pytest

from sim_grasp.robot.engine import Engine
from sim_grasp.scenes.trial_scene import load_scene
from sim_grasp.trials.planners import make_planner
from vlgrasp.cli.main import main
from vlgrasp.core.world import World, save_world
from vlgrasp.tabletop.scene import TableScene

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def scene():
    engine = Engine()
    try:
        return load_scene(TableScene(engine.client), "seen/0/0")
    finally:
        engine.close()


def without(world: World, object_id: str) -> World:
    d = world.to_dict()
    d["objects"] = [o for o in d["objects"] if o["id"] != object_id]
    return World.from_dict(d)


def test_the_planner_asks_the_scene_for_the_next_view_on_a_hypothetical_id(scene):
    target = scene.world.objects[scene.target]
    first = dataclasses.replace(scene, world=without(scene.world, target.id))
    first.next_view = lambda: scene  # the exploratory move reveals the whole table
    planner = make_planner("dcg", resolver="dcg-upup")
    planner.set_truth(first)
    grasp = planner(first.rgb, first.depth, f"pick up the {target.color} {target.type}",
                    first.camera)
    assert grasp["object_id"] == target.id


def test_without_a_next_view_the_planner_says_so(scene):
    target = scene.world.objects[scene.target]
    first = dataclasses.replace(scene, world=without(scene.world, target.id))
    planner = make_planner("dcg", resolver="dcg-upup")
    planner.set_truth(first)
    with pytest.raises(RuntimeError, match="no further view"):
        planner(first.rgb, first.depth, f"pick up the {target.type}", first.camera)


def test_ground_with_views_explores_until_the_phrase_grounds(scene, tmp_path, capsys):
    target = scene.world.objects[scene.target]
    save_world(tmp_path / "v0.json", without(scene.world, target.id))
    save_world(tmp_path / "v1.json", without(scene.world, target.id))
    save_world(tmp_path / "v2.json", scene.world)
    rc = main(["ground", "--resolver", "dcg-upup", "--world", str(tmp_path / "v0.json"),
               "--views", f"{tmp_path / 'v1.json'},{tmp_path / 'v2.json'}",
               "--text", f"pick up the {target.type}"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and out["object_ids"] == [target.id] and out["action"] == "none"
    assert [p.rsplit("/", 1)[-1] for p in out["path"]] == ["v0.json", "v1.json", "v2.json"]
