"""The trajectory optimiser: limits and goal, re-timing, the upright constraint on a detour,
velocity continuity from a moving start, infeasible goals reported."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.corrections import trajopt
from sim_grasp.robot.panda import Q_HOME, T_WORLD_BASE, PandaKinematics


@pytest.fixture(scope="module")
def kin():
    return PandaKinematics()


def problem(kin, goal_xyz, via=None, **kw):
    """Home → a top-down tool pose at `goal_xyz`; the initial path through IK at `via`."""
    T0 = T_WORLD_BASE @ kin.fk(Q_HOME)
    T_goal = T0.copy()
    T_goal[:3, 3] = goal_xyz
    q_goal = kin.ik(T_goal).q
    waypoints = [Q_HOME, q_goal]
    if via is not None:
        T_via = T0.copy()
        T_via[:3, 3] = via
        waypoints.insert(1, kin.ik(T_via).q)
    guess = trajopt.interpolate_knots(waypoints)
    return trajopt.MotionProblem(q_start=Q_HOME, T_world_goal=T_goal,
                                 duration=trajopt.nominal_duration(kin, guess), q_guess=guess,
                                 **kw)


def tool_path(kin, motion, samples=120):
    q = motion.spline()(np.linspace(0, motion.duration, samples))
    return q, np.array([(T_WORLD_BASE @ kin.fk(qk)) for qk in q])


def test_optimised_path_respects_limits_reaches_goal_and_clears_obstacle(kin):
    box = trajopt.Obstacle("box", np.array([0.5, 0.1, 0.0]), 0.12, 0.07)
    pb = problem(kin, [0.5, 0.25, 0.12], obstacles=[box], floor_z=0.03)
    m = trajopt.optimise(kin, pb)
    assert m.feasible, m.violations
    q, T = tool_path(kin, m)
    assert np.all(q >= kin.lower) and np.all(q <= kin.upper)
    assert np.linalg.norm(T[-1][:3, 3] - pb.T_world_goal[:3, 3]) < trajopt.GOAL_POS_TOL
    p = T[:, :3, 3]
    horizontal = np.linalg.norm(p[:, :2] - box.base_world[:2], axis=1)
    above = np.clip(p[:, 2], 0, box.height)
    dist = np.hypot(horizontal, p[:, 2] - above)
    assert dist.min() > box.radius - 0.01


def test_retiming_scales_joint_and_tool_speed_by_the_factor(kin):
    m = trajopt.optimise(kin, problem(kin, [0.45, 0.2, 0.2]))
    t = np.linspace(0, 1, 50)
    for factor in (0.5, 1.6):
        fast = m.retimed(factor)
        qd = m.spline()(t * m.duration, 1)
        qd_f = fast.spline()(t * fast.duration, 1)
        np.testing.assert_allclose(qd_f, factor * qd, atol=1e-9)
        assert np.isclose(fast.duration, m.duration / factor)


def test_speed_cap_keeps_joints_inside_the_urdf_limits(kin):
    m = trajopt.optimise(kin, problem(kin, [0.45, 0.2, 0.2])).retimed(20.0)
    capped = trajopt.within_speed_limits(kin, m)
    assert m.peak_joint_speed(kin) > 1.0  # uncapped: beyond the limit
    assert capped.peak_joint_speed(kin) <= trajopt.MAX_SPEED_FRACTION + 1e-6


def test_upright_constraint_holds_the_tilt_on_a_detour(kin):
    """A detour through a high region tilts the unconstrained tool; upright keeps it ≤ 10°."""
    up_ee = (T_WORLD_BASE @ kin.fk(Q_HOME))[:3, :3].T @ np.array([0.0, 0.0, 1.0])
    region = [(np.array([0.62, 0.05, 0.45]), np.array([0.7, 0.12, 0.55]))]
    tilts = {}
    for upright in (False, True):
        pb = problem(kin, [0.35, 0.25, 0.12], via=0.5 * (region[0][0] + region[0][1]),
                     rewards=region, held_up_ee=up_ee, upright=upright)
        m = trajopt.optimise(kin, pb)
        assert m.feasible, m.violations
        _, T = tool_path(kin, m)
        ups = np.einsum("nij,j->ni", T[:, :3, :3], up_ee)
        tilts[upright] = np.rad2deg(np.arccos(np.clip(ups[:, 2], -1, 1))).max()
        p = T[:, :3, 3]
        lo, hi = region[0]
        assert np.any(np.all((p >= lo - 0.01) & (p <= hi + 0.01), axis=1))  # passed through
    assert tilts[False] > 10.0
    assert tilts[True] <= 10.0


def test_replanning_from_a_moving_state_continues_its_velocity(kin):
    v0 = np.array([0.2, -0.1, 0.05, 0.1, 0.0, 0.1, -0.2])
    pb = problem(kin, [0.45, 0.2, 0.2], v_start=v0)
    m = trajopt.optimise(kin, pb)
    s = m.spline()
    np.testing.assert_allclose(s(0.0), Q_HOME, atol=1e-12)
    np.testing.assert_allclose(s(0.0, 1), v0, atol=1e-9)
    np.testing.assert_allclose(s(m.duration, 1), 0.0, atol=1e-9)


def test_unreachable_goal_is_reported_infeasible(kin):
    pb = problem(kin, [0.5, 0.2, 0.12])
    pb.T_world_goal = pb.T_world_goal.copy()
    pb.T_world_goal[:3, 3] = [1.4, 0.0, 0.2]  # beyond the arm's reach
    m = trajopt.optimise(kin, pb)
    assert not m.feasible
    assert "goal_position" in m.violations


def test_optimiser_is_deterministic(kin):
    a = trajopt.optimise(kin, problem(kin, [0.45, 0.2, 0.2]))
    b = trajopt.optimise(kin, problem(kin, [0.45, 0.2, 0.2]))
    np.testing.assert_array_equal(a.knots, b.knots)
