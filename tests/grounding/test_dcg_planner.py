"""The simulator's `dcg` planner: resolver → object → that object's labelled grasp."""

from __future__ import annotations

import pickle

import pytest

from sim_grasp.robot.engine import Engine
from sim_grasp.scenes.trial_scene import load_scene
from sim_grasp.trials.planners import make_planner
from vlgrasp.tabletop.scene import TableScene

pytestmark = pytest.mark.usefixtures("dcg_cache")


def test_the_dcg_planner_grasps_the_object_it_resolves():
    engine = Engine()
    try:
        scene = load_scene(TableScene(engine.client), "seen/0/0")
    finally:
        engine.close()
    planner = make_planner("dcg")
    planner = pickle.loads(pickle.dumps(planner))  # trials may run in worker processes
    planner.set_truth(scene)
    grasp = planner(scene.rgb, scene.depth, scene.text, scene.camera)
    assert grasp["object_id"] == scene.world.objects[scene.target].id
    assert {"x", "y", "theta", "width"} <= set(grasp) and grasp["dcg_confidence"] >= 0.75
    with pytest.raises(RuntimeError, match="world model"):
        planner(scene.rgb, scene.depth, scene.text, scene.camera)  # truth serves one call
