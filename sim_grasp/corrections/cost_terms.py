"""Task-space residuals of the trajectory optimiser: pure functions with their Jacobians.

Every term maps a task-space quantity (a world point `p_world` (3,), a world direction
`u_world` (3,), a rotation `R_world_ee` (3, 3)) to a residual vector `r` and its Jacobian
`dr/dx`; the optimiser (`sim_grasp.corrections.trajopt`) chains them with Pinocchio's frame
Jacobians.
Inequalities are squared hinges (the residual is zero inside the feasible set), so a term's
residual doubles as its violation.  All are smooth where they are non-zero; `tests/sim/
test_sim_cost_terms.py` checks each Jacobian against finite differences.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin


def position_error(p_world: np.ndarray, p_world_goal: np.ndarray):
    """r = p − p_goal (3,); J = I (3, 3)."""
    return np.asarray(p_world, float) - np.asarray(p_world_goal, float), np.eye(3)


def rotation_error(R_world_ee: np.ndarray, R_world_goal: np.ndarray):
    """r = log3(R_goalᵀ R) (3,) and its Jacobian (3, 3) with respect to a world-frame angular
    velocity ω (R → exp(ω×) R)."""
    R_goal_ee = R_world_goal.T @ R_world_ee
    r = pin.log3(R_goal_ee)
    # R_goalᵀ·exp(ω×)·R = R_goalᵀ·R·exp((Rᵀω)×): the error moves by Jlog3 · Rᵀ · ω
    return r, pin.Jlog3(R_goal_ee) @ R_world_ee.T


def axis_alignment(R_world_ee: np.ndarray, axis_ee: np.ndarray, axis_world: np.ndarray):
    """r = R·axis_ee − axis_world (3,): the tool axis `axis_ee` along `axis_world` (only the
    approach direction, the turn about it free); J (3, 3) with respect to world ω."""
    u = R_world_ee @ axis_ee
    return u - axis_world, -pin.skew(u)


def below_floor(p_world: np.ndarray, z_min: float):
    """Clearance above a horizontal plane: r = max(0, z_min − z) (1,); J (1, 3)."""
    gap = z_min - float(p_world[2])
    if gap <= 0.0:
        return np.zeros(1), np.zeros((1, 3))
    return np.array([gap]), np.array([[0.0, 0.0, -1.0]])


def capsule_clearance(p_world: np.ndarray, base_world: np.ndarray, height: float,
                      radius: float):
    """Clearance from a vertical capsule (an object: axis from `base_world` up `height` m,
    `radius` m including the margin): r = max(0, radius − distance) (1,); J (1, 3)."""
    p, base = np.asarray(p_world, float), np.asarray(base_world, float)
    z = float(np.clip(p[2] - base[2], 0.0, height))
    d_vec = p - (base + np.array([0.0, 0.0, z]))
    d = float(np.linalg.norm(d_vec))
    if d >= radius or d < 1e-12:
        return np.zeros(1), np.zeros((1, 3))
    return np.array([radius - d]), -(d_vec / d)[None, :]


def keep_away(p_world: np.ndarray, base_world: np.ndarray, height: float, radius: float,
              clearance: float):
    """Keep-away from an object ("stay away from the box"): the object is a vertical capsule
    (axis from `base_world` up `height` m, `radius` m: its half-diagonal, so the capsule holds
    its box), and the point must stay `clearance` m beyond it: r = max(0, radius + clearance −
    distance) (1,); J (1, 3).  Zero residual implies at least `clearance` m from every point
    of the object's box (each lies within `radius` of the axis)."""
    return capsule_clearance(p_world, base_world, height, radius + clearance)


def outside_box(p_world: np.ndarray, lo_world: np.ndarray, hi_world: np.ndarray):
    """Pull into an axis-aligned region: r = p − clip(p, lo, hi) (3,), zero inside; J (3, 3)."""
    p = np.asarray(p_world, float)
    r = p - np.clip(p, lo_world, hi_world)
    return r, np.diag((r != 0.0).astype(float))


def inside_sphere(p_world: np.ndarray, centre_world: np.ndarray, radius: float):
    """Push out of a ball: r = max(0, radius − |p − c|) (1,); J (1, 3)."""
    d_vec = np.asarray(p_world, float) - np.asarray(centre_world, float)
    d = float(np.linalg.norm(d_vec))
    if d >= radius or d < 1e-12:
        return np.zeros(1), np.zeros((1, 3))
    return np.array([radius - d]), -(d_vec / d)[None, :]


def tilt_excess(u_world: np.ndarray, max_tilt: float):
    """A direction within `max_tilt` rad of world up: r = max(0, cos(max_tilt) − u_z) (1,);
    J (1, 3) with respect to u.  (u is a unit vector: the held object's up axis.)"""
    gap = float(np.cos(max_tilt) - u_world[2])
    if gap <= 0.0:
        return np.zeros(1), np.zeros((1, 3))
    return np.array([gap]), np.array([[0.0, 0.0, -1.0]])


def rotated_direction_jacobian(R_world_ee: np.ndarray, d_ee: np.ndarray) -> np.ndarray:
    """d(R·d_ee)/dω (3, 3) for a world-frame angular velocity ω: −[R·d_ee]×."""
    return -pin.skew(R_world_ee @ d_ee)


def point_jacobian(J_world: np.ndarray, R_world_ee: np.ndarray, p_ee: np.ndarray) -> np.ndarray:
    """(3, n) Jacobian of the world point at `p_ee` in the tool frame, from the tool frame's
    (6, n) LOCAL_WORLD_ALIGNED Jacobian: v + ω × (R·p_ee)."""
    return J_world[:3] - pin.skew(R_world_ee @ p_ee) @ J_world[3:]
