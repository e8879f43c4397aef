"""The wrist camera's view and the put-down after the lift, on the real simulator."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sim_grasp.robot.panda import PandaBody
from sim_grasp.scenes.trial_scene import TRIAL_CAMERA, load_scene
from sim_grasp.trials.place_task import TRAY_ID, add_place, check_place, place_held
from sim_grasp.trials.planners import make_planner
from sim_grasp.trials.run import run_trials
from sim_grasp.trials.runner import RunOptions, TrialContext
from sim_grasp.trials.wrist import (
    T_EE_CAM,
    check_height,
    observation_pose,
    wrist_camera,
    wrist_view,
)
from vlgrasp.tabletop.scene import TABLE_TOP_Z, WORKSPACE_CENTER


@pytest.fixture(scope="module")
def ctx():
    context = TrialContext()
    yield context
    context.engine.close()


@pytest.mark.parametrize("height", [0.35, 0.6, 0.75])
def test_the_observation_pose_puts_the_camera_above_the_centre_with_the_datasets_axes(height):
    camera = wrist_camera(observation_pose(height))
    T = camera.T_array()
    np.testing.assert_allclose(T[:3, 3], [*WORKSPACE_CENTER, TABLE_TOP_Z + height], atol=1e-12)
    np.testing.assert_allclose(T[:3, :3], TRIAL_CAMERA.camera().T_array()[:3, :3], atol=1e-12)
    # tool pose back from the camera pose: the mount is a rigid offset
    T_world_ee = T @ np.linalg.inv(T_EE_CAM)
    np.testing.assert_allclose(T_world_ee, observation_pose(height), atol=1e-12)


@pytest.mark.parametrize("bad", [0.2, 0.9, -1.0])
def test_an_unreachable_wrist_height_is_refused(bad):
    with pytest.raises(ValueError, match="wrist camera height"):
        check_height(bad)
    with pytest.raises(ValueError, match="wrist camera height"):
        RunOptions(view="wrist", wrist_height=bad)


def test_bad_view_and_place_are_refused_by_name():
    with pytest.raises(ValueError, match="view must be one of"):
        RunOptions(view="side")
    with pytest.raises(ValueError, match="unknown place 'shelf'"):
        check_place("shelf")


def test_the_wrist_view_is_taken_from_the_moved_hand(ctx):
    scene = load_scene(ctx.table, "seen/0/0")
    ctx.engine.configure()
    robot = PandaBody(ctx.engine, ctx.kin)
    seen = wrist_view(ctx, robot, scene, 0.5)
    # the arm moved there: the believed camera (Pinocchio) is where PyBullet has it
    there = wrist_camera(robot.T_world_ee()).T_array()
    np.testing.assert_allclose(seen.camera.T_array(), there, atol=1e-5)
    assert abs(there[2, 3] - (TABLE_TOP_Z + 0.5)) < 5e-3
    # closer than the fixed camera: the referred object covers more pixels
    target = scene.target
    assert (seen.labels == target).sum() > 1.5 * (scene.labels == target).sum()
    assert len(seen.grasps) > 0 and not np.allclose(seen.grasps[0], scene.grasps[0])


def test_the_oracle_grasps_from_the_wrist_view(tmp_path):
    fixed = run_trials(make_planner("oracle"), "seen", 2, out=tmp_path / "f", progress=False)
    wrist = run_trials(make_planner("oracle"), "seen", 2, out=tmp_path / "w", progress=False,
                       options=RunOptions(view="wrist"))
    assert wrist["view"] == "wrist at 0.6 m" and fixed["view"] == "fixed"
    assert wrist["successes"] == 2
    logs = [[json.loads(line) for line in (tmp_path / d / "trials.jsonl").open()]
            for d in ("f", "w")]
    for f, w in zip(*logs, strict=True):  # the same object, seen 0.15 m closer: wider in px
        assert w["grasp"]["width"] > 1.1 * f["grasp"]["width"]
        gap = np.subtract(w["grasp_world"]["position"], f["grasp_world"]["position"])
        assert np.linalg.norm(gap) < 0.03


@pytest.mark.parametrize("place", ["tray", "right"])
def test_a_grasped_object_is_put_down_at_its_place(tmp_path, place):
    summary = run_trials(make_planner("oracle"), "seen", 2, out=tmp_path, progress=False,
                         options=RunOptions(place=place))
    assert summary["place"] == place and summary["grasped"] == 2
    assert summary["successes"] == 2
    details = [json.loads(line)["detail"] for line in (tmp_path / "trials.jsonl").open()]
    assert all(("is in tray" if place == TRAY_ID else "the table's right side") in d
               for d in details)


def test_an_object_left_on_the_table_is_not_placed(ctx):
    scene = load_scene(ctx.table, "seen/0/1")
    ctx.engine.configure()
    robot = PandaBody(ctx.engine, ctx.kin)
    tray = add_place(ctx, TRAY_ID)
    outcome = place_held(ctx, robot, scene, TRAY_ID, tray)  # the fingers hold nothing
    assert outcome.outcome == "misplaced" and "not in tray" in outcome.detail
