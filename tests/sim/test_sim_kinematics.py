"""Panda kinematics: Pinocchio agrees with PyBullet, the Jacobian with finite differences, and IK
reaches table-top poses or says that it cannot."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.robot.engine import TIME_STEP, Engine
from sim_grasp.robot.motion import follow, path_duration
from sim_grasp.robot.panda import (
    Q_HOME,
    T_WORLD_BASE,
    PandaBody,
    PandaKinematics,
    rotation_angle,
)
from vlgrasp.core.geometry import invert_transform, make_transform


@pytest.fixture(scope="module")
def kin() -> PandaKinematics:
    return PandaKinematics()


@pytest.fixture(scope="module")
def robot(kin):
    engine = Engine()
    engine.configure()
    yield PandaBody(engine, kin)
    engine.close()


def top_down(x: float, y: float, z: float, yaw: float) -> np.ndarray:
    """`T_world_ee` of a top-down grasp: tool z down, closing axis at `yaw` about world z."""
    y_axis = np.array([np.sin(yaw), -np.cos(yaw), 0.0])  # yaw 0: the home pose's -y
    z_axis = np.array([0.0, 0.0, -1.0])
    return make_transform(np.column_stack([np.cross(y_axis, z_axis), y_axis, z_axis]), [x, y, z])


def test_model_has_the_urdf_arm_and_limits(kin):
    assert kin.model.nq == 7
    assert kin.upper[3] == pytest.approx(0.0) and kin.lower[3] == pytest.approx(-3.1416)
    np.testing.assert_allclose(kin.velocity_limit, [2.175] * 4 + [2.61] * 3)
    np.testing.assert_allclose(kin.effort_limit, [87.0] * 4 + [12.0] * 3)


def test_pinocchio_and_pybullet_agree_on_the_grasp_target(kin, robot):
    rng = np.random.default_rng(0)
    for _ in range(50):
        q = rng.uniform(kin.lower, kin.upper)
        robot.reset(q, 0.04)
        T_world_pb = robot.T_world_ee()
        T_world_pin = T_WORLD_BASE @ kin.fk(q)
        assert np.linalg.norm(T_world_pb[:3, 3] - T_world_pin[:3, 3]) < 1e-4
        assert rotation_angle(T_world_pb[:3, :3].T @ T_world_pin[:3, :3]) < 1e-3


def test_jacobian_matches_finite_differences(kin):
    rng = np.random.default_rng(1)
    for _ in range(5):
        q = rng.uniform(kin.lower + 0.1, kin.upper - 0.1)
        J = kin.jacobian(q)
        T0 = kin.fk(q)
        for j in range(7):
            dq = np.zeros(7)
            dq[j] = 1e-6
            T1 = kin.fk(q + dq)
            np.testing.assert_allclose((T1[:3, 3] - T0[:3, 3]) / 1e-6, J[:3, j], atol=1e-5)
            dR = T1[:3, :3] @ T0[:3, :3].T  # ≈ I + [ω]× · 1e-6 in base axes
            omega = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]])
            np.testing.assert_allclose(omega / 2e-6, J[3:, j], atol=1e-5)


def test_ik_reaches_random_table_top_poses(kin, robot):
    rng = np.random.default_rng(2)
    for _ in range(30):
        T_world_target = top_down(rng.uniform(0.3, 0.7), rng.uniform(-0.2, 0.2),
                                  rng.uniform(0.015, 0.3), rng.uniform(-np.pi / 2, np.pi / 2))
        result = kin.ik(invert_transform(T_WORLD_BASE) @ T_world_target, Q_HOME)
        assert result.success
        assert kin.within_limits(result.q)
        # Check the answer independently, in PyBullet's kinematics.
        robot.reset(result.q, 0.04)
        T_world_ee = robot.T_world_ee()
        assert np.linalg.norm(T_world_ee[:3, 3] - T_world_target[:3, 3]) < 1e-3
        angle = rotation_angle(T_world_ee[:3, :3].T @ T_world_target[:3, :3])
        assert angle < np.deg2rad(1.0)


@pytest.mark.parametrize("xyz", [(1.3, 0.0, 0.1), (0.0, 0.0, -0.6), (0.4, 0.9, 0.4),
                                 (0.0, 0.0, 1.6)])
def test_ik_reports_failure_for_unreachable_poses(kin, xyz):
    T_base_target = invert_transform(T_WORLD_BASE) @ top_down(*xyz, 0.3)
    result = kin.ik(T_base_target, Q_HOME)
    assert not result.success
    # The flag is honest: the returned configuration really misses the target.
    T_reached = kin.fk(result.q)
    assert np.linalg.norm(T_reached[:3, 3] - T_base_target[:3, 3]) > 1e-3
    assert result.position_error > 1e-3


def test_ik_failure_flag_never_hides_a_wrong_pose(kin):
    """Whatever it answers, `success` agrees with the pose the answer reaches."""
    rng = np.random.default_rng(3)
    for _ in range(10):
        T_world_target = top_down(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 1),
                                  rng.uniform(-np.pi, np.pi))
        T_base_target = invert_transform(T_WORLD_BASE) @ T_world_target
        result = kin.ik(T_base_target, Q_HOME)
        T_reached = kin.fk(result.q)
        error = np.linalg.norm(T_reached[:3, 3] - T_base_target[:3, 3])
        angle = rotation_angle(T_reached[:3, :3].T @ T_base_target[:3, :3])
        assert result.position_error == pytest.approx(error, abs=1e-9)
        if result.success:
            assert error < 1e-3 and angle < np.deg2rad(1.0)
        else:
            assert error >= 1e-4 or angle >= 1e-3


def test_position_control_tracks_a_timed_path_under_the_limits(kin, robot):
    engine = robot.engine
    robot.reset(Q_HOME, 0.08)
    q_goal = Q_HOME + np.array([0.3, 0.2, -0.2, 0.3, 0.1, -0.2, 0.5])
    path = [Q_HOME, q_goal]
    speeds = []
    command = robot.command_arm

    def watched(q_target):  # measure the joint speeds at every streamed target
        speeds.append(np.abs(robot.q() - watched.last) / TIME_STEP)
        watched.last = robot.q()
        command(q_target)

    watched.last = robot.q()
    robot.command_arm = watched
    try:
        result = follow(engine, robot, path, path_duration(kin, path))
    finally:
        robot.command_arm = command
    assert result.arrived
    np.testing.assert_allclose(robot.q(), q_goal, atol=5e-3)
    assert np.all(np.max(speeds, axis=0) <= kin.velocity_limit)


def test_a_position_step_settles_on_the_target(kin, robot):
    robot.reset(Q_HOME, 0.08)
    q_goal = Q_HOME + np.array([0.3, 0.2, -0.2, 0.3, 0.1, -0.2, 0.5])
    robot.command_arm(q_goal)
    robot.engine.step(480)
    np.testing.assert_allclose(robot.q(), q_goal, atol=5e-3)
