"""Each task-space term's Jacobian against central finite differences, and the optimiser's
stacked residual Jacobian (the terms chained with Pinocchio's frame Jacobian) against the same."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from sim_grasp.corrections import cost_terms as ct
from sim_grasp.corrections import trajopt
from sim_grasp.robot.panda import Q_HOME, T_WORLD_BASE, PandaKinematics

EPS = 1e-6
RNG = np.random.default_rng(3)


def numeric(f, x: np.ndarray) -> np.ndarray:
    cols = []
    for i in range(len(x)):
        d = np.zeros_like(x)
        d[i] = EPS
        cols.append((f(x + d) - f(x - d)) / (2 * EPS))
    return np.column_stack(cols)


POINT_TERMS = {
    "position_error": lambda p: ct.position_error(p, np.array([0.1, -0.2, 0.3])),
    "below_floor": lambda p: ct.below_floor(p, 0.5),
    "capsule_clearance": lambda p: ct.capsule_clearance(p, np.array([0.0, 0.0, 0.0]), 0.2, 0.9),
    "outside_box": lambda p: ct.outside_box(p, np.array([-0.1, -0.1, 0.6]),
                                            np.array([0.1, 0.1, 0.9])),
    "inside_sphere": lambda p: ct.inside_sphere(p, np.array([0.1, 0.1, 0.1]), 0.8),
}


@pytest.mark.parametrize("name", sorted(POINT_TERMS))
def test_point_term_jacobian_matches_finite_differences(name):
    f = POINT_TERMS[name]
    p = np.array([0.21, 0.13, 0.34])
    r, J = f(p)
    assert np.abs(r).max() > 1e-3  # the term is active at this point: the test means something
    np.testing.assert_allclose(J, numeric(lambda x: f(x)[0], p), atol=1e-5)


def _rotated(R: np.ndarray, w: np.ndarray) -> np.ndarray:
    return pin.exp3(w) @ R  # a world-frame angular displacement


@pytest.mark.parametrize("name", ["rotation_error", "axis_alignment", "tilt_excess"])
def test_rotation_term_jacobian_matches_finite_differences(name):
    R = pin.exp3(np.array([0.4, -0.3, 0.2]))
    R_goal = pin.exp3(np.array([0.1, 0.2, -0.1]))
    up_ee = np.array([0.0, 0.3, 0.95]) / np.linalg.norm([0.0, 0.3, 0.95])
    if name == "rotation_error":
        def f(R_):
            return ct.rotation_error(R_, R_goal)
    elif name == "axis_alignment":
        def f(R_):
            return ct.axis_alignment(R_, np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -1.0]))
    else:
        def f(R_):
            r, Ju = ct.tilt_excess(R_ @ up_ee, np.deg2rad(5.0))
            return r, Ju @ ct.rotated_direction_jacobian(R_, up_ee)
    r, J = f(R)
    assert np.abs(r).max() > 1e-3
    np.testing.assert_allclose(J, numeric(lambda w: f(_rotated(R, w))[0], np.zeros(3)),
                               atol=1e-5)


def test_point_jacobian_of_a_point_on_the_tool():
    kin = PandaKinematics()
    p_ee = np.array([0.01, -0.02, 0.05])

    def point(q):
        T = kin.fk(q)
        return T[:3, :3] @ p_ee + T[:3, 3]

    q = Q_HOME + 0.1
    J = ct.point_jacobian(kin.jacobian(q), kin.fk(q)[:3, :3], p_ee)
    np.testing.assert_allclose(J, numeric(point, q), atol=1e-5)


def test_stacked_residual_jacobian_matches_finite_differences():
    """Every active term at once: clearance, held point, tilt, regions, goal, limits."""
    kin = PandaKinematics()
    T0 = T_WORLD_BASE @ kin.fk(Q_HOME)
    T_goal = T0.copy()
    T_goal[:3, 3] = [0.45, 0.2, 0.15]
    q_goal = kin.ik(T_goal).q
    guess = trajopt.interpolate_knots([Q_HOME, q_goal], 6) + RNG.normal(0, 0.05, (6, 7))
    problem = trajopt.MotionProblem(
        q_start=Q_HOME, T_world_goal=T_goal, duration=1.0, v_start=np.full(7, 0.1),
        obstacles=[trajopt.Obstacle("o", np.array([0.45, 0.1, 0.0]), 0.2, 0.3)],
        floor_z=0.3, held_low_ee=np.array([0.0, 0.0, 0.05]), held_floor_z=0.3,
        held_up_ee=np.array([0.0, 0.2, -0.98]) / np.linalg.norm([0, 0.2, -0.98]), upright=True,
        max_tilt=np.deg2rad(2.0), rewards=[(np.array([0.6, 0.3, 0.5]), np.array([0.7, 0.4, 0.6]))],
        penalties=[(np.array([0.45, 0.1, 0.3]), 0.3)], q_guess=guess, knots=6)
    res = trajopt._Residuals(kin, problem, [3])
    x = guess[1:].reshape(-1)
    r, J, parts = res.evaluate(x, 1.0)
    for term in ("clearance", "table", "tilt", "reward", "penalty", "goal_position"):
        assert parts.get(term, 0.0) > 1e-3, term  # all active
    # the set of active hinges must not change inside the difference step
    J_num = numeric(lambda z: res.evaluate(z, 1.0)[0], x)
    np.testing.assert_allclose(J, J_num, atol=2e-4)
