"""The clearance check's Panda: its boxes are the simulator's URDF meshes, its depth rule the
executor's, and it places grasps where the executor does."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.robot.engine import Engine
from sim_grasp.robot.grasp_executor import ImageGrasp, TrialFailure, grasp_pose
from sim_grasp.robot.gripper_volumes import executor_depth_rule, panda_hand_volumes
from sim_grasp.robot.panda import PandaBody, PandaKinematics
from sim_grasp.trials.clutter import ROUND_CAMERA, build_round, observe, round_id
from sim_grasp.trials.runner import RunOptions
from vlgrasp.data.grasp.clearance import (
    PANDA_DEPTH_RULE,
    PANDA_HAND,
    grasp_heights,
    prepare_view,
)
from vlgrasp.tabletop.bullet import pb


def test_the_written_out_hand_and_rule_are_the_simulators():
    assert panda_hand_volumes() == PANDA_HAND
    assert executor_depth_rule() == PANDA_DEPTH_RULE


def test_the_finger_boxes_match_the_loaded_fingers():
    """The pad's tip and its span along the closing axis, in the tool frame of the Panda
    PyBullet loads (its AABBs are the meshes grown by a margin: compare within it)."""
    engine = Engine()
    try:
        robot = PandaBody(engine, PandaKinematics())
        T = robot.T_world_ee()  # tool frame: z down the approach, y the closing axis
        lo, hi = pb.getAABB(robot.body, robot.fingers[0], physicsClientId=engine.client)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        p_tool = (corners - T[:3, 3]) @ T[:3, :3]  # (8, 3)
        opening = robot.opening()
    finally:
        engine.close()
    slack = 0.0045  # PyBullet's AABB margin (4 mm) and rounding
    pad = PANDA_HAND.boxes[0]
    tip_below = float(p_tool[:, 2].max())  # z down: the lowest point
    assert tip_below == pytest.approx(-pad.bottom, abs=slack)
    outer = float(np.abs(p_tool[:, 1]).max()) - opening / 2
    assert outer == pytest.approx(max(b.along[1] for b in PANDA_HAND.boxes if b.from_pad),
                                  abs=slack)
    assert float(np.abs(p_tool[:, 0]).max()) == pytest.approx(pad.across, abs=slack)


@pytest.fixture(scope="module")
def pile(table):
    build_round(table, round_id("pile", 5, 0, 1))
    camera = ROUND_CAMERA.camera()
    return observe(table, camera, "pile/5/0/1/0", "p", RunOptions()), camera


def test_grasps_are_placed_where_the_executor_places_them(pile):
    view, camera = pile
    rng = np.random.default_rng(0)
    labelled = np.concatenate([g[:, :4] for _, g in view.objects])
    raised = np.argwhere(view.labels >= 0)[rng.choice(int((view.labels >= 0).sum()), 60)]
    anywhere = np.column_stack([raised[:, 1], raised[:, 0], rng.uniform(-1.5, 1.5, 60),
                                rng.uniform(15, 60, 60)])
    grasps = np.concatenate([labelled, anywhere])  # (N, 4)
    placed = grasp_heights(prepare_view(view.depth, camera.K_array(), camera.T_array()),
                           grasps)
    dz, dopen = [], []
    for k, g in enumerate(grasps):
        try:
            pose = grasp_pose(ImageGrasp(*g), view.depth, camera)
        except TrialFailure:
            continue
        dz.append(pose.T_world_grasp[2, 3] - placed["z_tool"][k])
        dopen.append(pose.opening - placed["opening"][k])
    dz, dopen = np.abs(dz), np.abs(dopen)
    assert len(dz) > 60
    assert np.median(dz) < 0.001 and np.percentile(dz, 90) < 0.004
    assert np.percentile(dopen, 90) < 0.002
