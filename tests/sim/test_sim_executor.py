"""Image grasp → world pose, and the executed grasp's outcome on a lone cube."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from sim_grasp.robot.engine import Engine
from sim_grasp.robot.grasp_executor import (
    GRASP_DEPTH_MIN,
    LIFT_MIN,
    Z_MIN,
    GraspExecutor,
    GraspPose,
    ImageGrasp,
    TrialFailure,
    grasp_pose,
    rect_to_grasp,
)
from sim_grasp.robot.panda import PandaBody, PandaKinematics
from vlgrasp.core.geometry import make_transform, project_points
from vlgrasp.data.synthetic.generate import points_world
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import primitive_spec
from vlgrasp.tabletop.scene import WORKSPACE_CENTER, CameraSpec, TableScene

CUBE = primitive_spec("cube", "red", "large")
EDGE = CUBE.dims[0]


@pytest.fixture(scope="module")
def sim():
    engine = Engine()
    yield engine, TableScene(engine.client), PandaKinematics(), CameraSpec().camera()
    engine.close()


def lone_cube(sim, offset=(0.0, 0.0), seed=0):
    """Build the cube alone at the workspace centre + `offset`; (rgb, depth, labels)."""
    engine, table, _, camera = sim
    centre = (WORKSPACE_CENTER[0] + offset[0], WORKSPACE_CENTER[1] + offset[1])
    assert table.build([CUBE], np.random.default_rng(seed), center=centre, half=1e-6)
    return table.render(camera)


def true_top(sim) -> np.ndarray:
    engine, table, _, _ = sim
    pos, _ = table.objects[0].pose(engine.client)
    return np.asarray(pos) + [0.0, 0.0, EDGE / 2]


@pytest.mark.parametrize("offset", [(0.0, 0.0), (0.12, -0.1), (-0.15, 0.13)])
def test_pixel_plus_depth_lands_on_the_object_top(sim, offset):
    _, _, _, camera = sim
    _, depth, _ = lone_cube(sim, offset)
    top = true_top(sim)
    uv, _ = project_points(camera.K_array(), camera.T_array(), top[None])
    grasp = ImageGrasp(float(uv[0, 0]), float(uv[0, 1]), 0.3, 20.0)
    pose = grasp_pose(grasp, depth, camera)
    assert np.linalg.norm(pose.p_world_top - top) < 0.003
    # The tool goes below the top, never below the table clearance.
    z = pose.T_world_grasp[2, 3]
    assert Z_MIN - 1e-9 <= z <= top[2] - GRASP_DEPTH_MIN + 1e-9


def test_angle_and_width_convert_to_the_world(sim):
    _, _, _, camera = sim
    _, depth, _ = lone_cube(sim)
    uv, d = project_points(camera.K_array(), camera.T_array(), true_top(sim)[None])
    x, y = (float(v) for v in uv[0])
    # Image right is world -y and image up is world +x (the scene camera's convention).
    pose = grasp_pose(ImageGrasp(x, y, 0.0, 20.0), depth, camera)
    np.testing.assert_allclose(np.abs(pose.T_world_grasp[:3, 1]), [0, 1, 0], atol=1e-6)
    pose = grasp_pose(ImageGrasp(x, y, np.pi / 2 - 1e-9, 20.0), depth, camera)
    np.testing.assert_allclose(np.abs(pose.T_world_grasp[:3, 1]), [1, 0, 0], atol=1e-6)
    np.testing.assert_allclose(pose.T_world_grasp[:3, 2], [0, 0, -1], atol=1e-12)
    # Width: px at the top depth → metres (+ the margin), capped by the stroke.
    fx = camera.K_array()[0, 0]
    w_px = 0.05 * fx / d[0]
    assert grasp_pose(ImageGrasp(x, y, 0.0, w_px), depth, camera).opening == pytest.approx(
        0.06, abs=5e-4)
    assert grasp_pose(ImageGrasp(x, y, 0.0, 5 * w_px), depth, camera).opening == 0.08


def test_bad_grasps_are_refused_with_their_reason(sim):
    _, _, _, camera = sim
    _, depth, _ = lone_cube(sim)
    with pytest.raises(TrialFailure) as e:
        grasp_pose(ImageGrasp(-3.0, 50.0, 0.0, 20.0), depth, camera)
    assert e.value.reason == "invalid_grasp"
    with pytest.raises(TrialFailure) as e:
        grasp_pose(ImageGrasp(50.0, 224.4, 0.0, 20.0), depth, camera)
    assert e.value.reason == "invalid_grasp"
    holed = depth.copy()
    holed[100, 120] = np.nan
    with pytest.raises(TrialFailure) as e:
        grasp_pose(ImageGrasp(120.2, 99.8, 0.0, 20.0), holed, camera)
    assert e.value.reason == "invalid_depth"
    with pytest.raises(TrialFailure) as e:  # the image corner: the table beyond the reach
        grasp_pose(ImageGrasp(0.0, 0.0, 0.0, 20.0), depth, camera)
    assert e.value.reason == "unreachable"
    far = np.full_like(depth, 0.2)  # a "surface" 0.55 m above the table
    with pytest.raises(TrialFailure) as e:
        grasp_pose(ImageGrasp(112.0, 112.0, 0.0, 20.0), far, camera)
    assert e.value.reason == "unreachable"


@pytest.mark.parametrize("bad", [None, {"x": 1.0, "y": 2.0}, [1.0, 2.0, np.nan, 5.0],
                                 {"x": "a", "y": 1, "theta": 0, "width": 3},
                                 (1.0, 2.0, 0.0, -4.0), "grasp"])
def test_image_grasp_parse_refuses_malformed_grasps(bad):
    with pytest.raises(TrialFailure) as e:
        ImageGrasp.parse(bad)
    assert e.value.reason == "invalid_grasp"


def test_image_grasp_parse_accepts_the_planner_forms():
    expected = ImageGrasp(1.0, 2.0, 0.5, 30.0)
    assert ImageGrasp.parse({"x": 1, "y": 2, "theta": 0.5, "width": 30, "quality": 9}) == expected
    assert ImageGrasp.parse(np.array([1.0, 2.0, 0.5, 30.0, 8.0])) == expected
    assert ImageGrasp.parse(expected) == expected


def execute(sim, grasp) -> object:
    engine, table, kin, camera = sim
    _, depth, _ = table.render(camera)
    engine.configure()
    robot = PandaBody(engine, kin)
    pose = grasp_pose(ImageGrasp.parse(grasp), depth, camera)
    return GraspExecutor(engine, robot, kin).execute(pose, table.objects[0].body, [])


def test_the_oracle_grasp_lifts_a_lone_cube(sim):
    _, _, _, camera = sim
    _, depth, labels = lone_cube(sim, (0.05, 0.08), seed=4)
    labels_grasps = sample_grasps(points_world(camera, depth), labels, 0, camera,
                                  np.random.default_rng(0))
    result = execute(sim, rect_to_grasp(labels_grasps.positive[0]))
    assert result.outcome == "success", result.detail
    assert result.lift_m >= LIFT_MIN
    assert 0.045 < result.grip_opening < 0.055  # the fingers stopped on the 5 cm cube


def test_a_finger_landing_on_the_cube_is_a_collision(sim):
    _, _, _, camera = sim
    lone_cube(sim)
    uv, _ = project_points(camera.K_array(), camera.T_array(), true_top(sim)[None])
    narrow = {"x": uv[0, 0], "y": uv[0, 1], "theta": 0.0, "width": 8.0}  # 2 cm < 5 cm cube
    result = execute(sim, narrow)
    assert result.outcome == "collision_on_approach", result.detail


def test_a_grasp_beside_the_cube_misses(sim):
    lone_cube(sim)
    result = execute(sim, {"x": 30.0, "y": 40.0, "theta": 0.0, "width": 20.0})
    assert result.outcome == "missed", result.detail
    assert result.lift_m < 0.01


# ---------------------------------------------------------------------- bad calls and outcomes
def down_pose(p_world, opening=0.06) -> GraspPose:
    R_world_grasp = np.diag([1.0, -1.0, -1.0])  # tool z down, fingers closing along world -y
    return GraspPose(make_transform(R_world_grasp, np.asarray(p_world, float)), opening,
                     np.asarray(p_world, float), 0.7)


def executor(sim):
    engine, _, kin, _ = sim
    engine.configure()
    return GraspExecutor(engine, PandaBody(engine, kin), kin)


def test_a_pose_behind_the_robot_is_unreachable_and_nothing_moves(sim):
    lone_cube(sim)
    ex = executor(sim)
    q0 = ex.robot.q()
    result = ex.execute(down_pose([-0.45, 0.0, 0.03]), sim[1].objects[0].body, [])
    assert result.outcome == "unreachable", result.detail
    assert result.sim_s == 0.0 and np.allclose(ex.robot.q(), q0)


def test_a_non_orthonormal_rotation_is_refused(sim):
    lone_cube(sim)
    ex = executor(sim)
    pose = down_pose([0.5, 0.0, 0.03])
    sheared = pose.T_world_grasp.copy()
    sheared[0, 1] = 0.3
    with pytest.raises(ValueError, match="orthonormal"):
        ex.execute(replace(pose, T_world_grasp=sheared), sim[1].objects[0].body, [])
    mirrored = pose.T_world_grasp @ np.diag([1.0, 1.0, -1.0, 1.0])  # det −1
    with pytest.raises(ValueError, match="orthonormal"):
        ex.execute(replace(pose, T_world_grasp=mirrored), sim[1].objects[0].body, [])


@pytest.mark.parametrize("bad", [9999, -1, "obj0"])
def test_a_bad_body_id_is_a_clear_error(sim, bad):
    lone_cube(sim)
    ex = executor(sim)
    with pytest.raises(ValueError, match="body id"):
        ex.execute(down_pose([0.5, 0.0, 0.03]), bad, [])
    with pytest.raises(ValueError, match="body id"):  # the robot is no object to grasp
        ex.execute_any(down_pose([0.5, 0.0, 0.03]), [ex.robot.body])


def oracle_grasp(sim, offset=(0.05, 0.08), seed=4):
    _, _, _, camera = sim
    _, depth, labels = lone_cube(sim, offset, seed=seed)
    rects = sample_grasps(points_world(camera, depth), labels, 0, camera,
                          np.random.default_rng(0)).positive
    return rect_to_grasp(rects[0])


def test_a_gripped_object_that_slides_out_is_slipped_not_missed(sim):
    grasp = oracle_grasp(sim)
    engine, table, _, _ = sim
    # Ice on the cube: the fingers close on it, then it slides out as the hand rises.
    pb.changeDynamics(table.objects[0].body, -1, lateralFriction=0.02,
                      physicsClientId=engine.client)
    result = execute(sim, grasp)
    assert result.outcome == "slipped", result.detail
    assert result.grip_opening < 0.01  # the fingers closed once it had gone


def test_the_hold_needs_the_object_between_both_fingers(sim):
    grasp = oracle_grasp(sim)
    engine, table, kin, camera = sim
    _, depth, _ = table.render(camera)
    engine.configure()
    ex = GraspExecutor(engine, PandaBody(engine, kin), kin)
    cube = table.objects[0].body
    z0 = {cube: engine.body_position(cube)[2]}
    result = ex.execute(grasp_pose(ImageGrasp.parse(grasp), depth, camera), cube, [])
    assert result.outcome == "success" and result.held == cube
    assert "both fingers" in result.detail and ex._hold_check(cube, z0) is None
    # The same height, a hand's width beside the fingers: up, but not held.
    pos, quat = pb.getBasePositionAndOrientation(cube, physicsClientId=engine.client)
    pb.resetBasePositionAndOrientation(cube, [pos[0] + 0.12, pos[1], pos[2]], quat,
                                       physicsClientId=engine.client)
    assert ex._hold_check(cube, z0) == "not_between_fingers"
