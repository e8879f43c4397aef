"""Trajectory optimisation over joint knots: costs and constraints in task spaces (the
corrections paper's eq. 7).

A motion is `KNOTS` joint configurations equally spaced in time over `duration` s, the first
fixed at the arm's current state.  `optimise(kin, problem)` minimises, by Levenberg–Marquardt
Gauss–Newton steps on the stacked residuals, the sum of

* smoothness — second differences of the knots, with a virtual knot before the first that
  carries the current joint velocity (a re-plan mid-motion continues smoothly) and one after
  the last that repeats it (the motion ends at rest);
* the goal — the tool pose at the last knot (position and either the full orientation or only
  the approach axis), weighted up with the constraints in each continuation round;
* inequality constraints as squared hinges whose weight grows until they hold (a quadratic
  penalty continuation in place of RieMO's barrier / augmented-Lagrangian terms): joint limits,
  clearance of the tool point and of the held object's lowest point from the table and from the
  other objects (vertical capsules), the held object's tilt (`upright`);
* the language's task-space costs: reward regions pull the path's nearest knot into a box,
  penalty regions push every knot out of a ball, keep-away objects ("avoid the box") push the
  tool point and the held object's lowest point of every knot `keep_clearance` m beyond the
  object's capsule, all weighted up with the constraints while a knot is still on the wrong
  side (a detour behind a box must not clip its top on the way back).

Task-space terms are the pure functions of `sim_grasp.corrections.cost_terms`, chained with
Pinocchio's frame Jacobian.  `OptimisedMotion.feasible` is False when, after the last continuation
round, the goal is missed or a constraint is still violated beyond its tolerance: such a motion must
not be executed (`violations` says what failed).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicSpline
from threadpoolctl import threadpool_limits

from sim_grasp.corrections import cost_terms as ct
from sim_grasp.robot.panda import T_WORLD_BASE, PandaKinematics

KNOTS = 16
LIMIT_MARGIN = 0.02  # rad kept clear of the joint limits
W_SMOOTH = 1.0
W_GOAL = 300.0
W_REGION = 100.0
W_INEQ0 = 100.0  # first weight of the hinge constraints ...
W_INEQ_GROWTH = 10.0  # ... multiplied by this each round they are still violated
ROUNDS = 3
MAX_ITERS = 40  # Gauss–Newton steps per round
LM_DAMPING0 = 1e-3
STEP_TOL = 1e-6  # rad: converged when no knot moves more than this
GOAL_POS_TOL = 0.004  # m
GOAL_ROT_TOL = np.deg2rad(3.0)
CLEARANCE_TOL = 0.004  # m of allowed residual penetration of the inflated obstacles
REWARD_TOL = 0.01  # m outside a reward region that still ends the continuation
TILT_TOL = np.deg2rad(5.0)  # the hinge sits this far inside the bound: the spline between
# knots, the tracking lag and the object turning in the fingers add up to ~4 deg
SPEED_FRACTION = 0.35  # nominal peak of the fastest joint, of its URDF velocity limit
MAX_SPEED_FRACTION = 0.9  # no re-timing takes a joint above this share of its limit
MIN_DURATION = 0.6  # s


@dataclass(frozen=True)
class Obstacle:
    """A vertical capsule: axis from `base_world` (3,) up `height` m, `radius` m (object's
    half-diagonal plus the clearance margin)."""

    name: str
    base_world: np.ndarray
    height: float
    radius: float


@dataclass
class MotionProblem:
    """What one motion must do.  `held_low_ee` / `held_up_ee`: the held object's lowest point
    and its up axis in the tool frame (None when the hand is empty); `axis_only`: the goal fixes
    the approach axis (tool z) but not the turn about it."""

    q_start: np.ndarray  # (7,)
    T_world_goal: np.ndarray  # (4, 4)
    duration: float  # s
    v_start: np.ndarray | None = None  # (7,) rad/s, zero when None
    obstacles: list[Obstacle] = field(default_factory=list)
    floor_z: float = 0.0  # m: lowest allowed height of the tool point
    held_low_ee: np.ndarray | None = None
    held_floor_z: float = 0.005
    held_up_ee: np.ndarray | None = None
    upright: bool = False
    max_tilt: float = np.deg2rad(10.0)
    rewards: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)  # (lo, hi)
    penalties: list[tuple[np.ndarray, float]] = field(default_factory=list)  # (centre, r)
    keep_away: list[Obstacle] = field(default_factory=list)  # objects' own capsules
    keep_clearance: float = 0.08  # m beyond a keep-away object's capsule
    axis_only: bool = False
    q_guess: np.ndarray | None = None  # (KNOTS, 7) initial knots
    knots: int = KNOTS


@dataclass
class OptimisedMotion:
    """The optimiser's answer: `knots` (K, 7) over `duration` s starting with `v_start`."""

    knots: np.ndarray
    duration: float
    v_start: np.ndarray
    feasible: bool
    violations: dict
    iterations: int
    ms: float = 0.0

    def spline(self) -> CubicSpline:
        t = np.linspace(0.0, self.duration, len(self.knots))
        return CubicSpline(t, self.knots, axis=0,
                           bc_type=((1, self.v_start), (1, np.zeros(self.knots.shape[1]))))

    def retimed(self, factor: float) -> OptimisedMotion:
        """The same path `factor` times as fast (duration / factor)."""
        return OptimisedMotion(self.knots, self.duration / factor, self.v_start, self.feasible,
                               dict(self.violations), self.iterations, self.ms)

    def peak_joint_speed(self, kin: PandaKinematics, samples: int = 200) -> float:
        """Largest |q̇_j| / limit_j over the motion."""
        qd = self.spline()(np.linspace(0.0, self.duration, samples), 1)
        return float(np.max(np.abs(qd) / kin.velocity_limit))


def nominal_duration(kin: PandaKinematics, knots: np.ndarray) -> float:
    """Seconds for a path with its fastest joint peaking near `SPEED_FRACTION` of its limit
    (a rest-to-rest cubic profile peaks at 1.5 times its mean speed)."""
    travel = np.abs(np.diff(knots, axis=0)).sum(axis=0)
    return max(MIN_DURATION, float(np.max(1.5 * travel / (SPEED_FRACTION * kin.velocity_limit))))


def within_speed_limits(kin: PandaKinematics, motion: OptimisedMotion) -> OptimisedMotion:
    """`motion`, slowed where needed so that no joint exceeds `MAX_SPEED_FRACTION` of its
    URDF velocity limit."""
    peak = motion.peak_joint_speed(kin)
    if peak <= MAX_SPEED_FRACTION:
        return motion
    return motion.retimed(MAX_SPEED_FRACTION / peak)


class _Residuals:
    """Stacked residuals r(x) and Jacobian J(x) of a `MotionProblem`; x = knots 1..K−1."""

    def __init__(self, kin: PandaKinematics, pb: MotionProblem, reward_knots: list[int]):
        self.kin, self.pb = kin, pb
        self.K = pb.knots
        self.dt = pb.duration / (self.K - 1)
        v0 = np.zeros(7) if pb.v_start is None else np.asarray(pb.v_start, float)
        self.q_before = pb.q_start - v0 * self.dt  # virtual knot carrying the start velocity
        self.reward_knots = reward_knots
        self.R_base = T_WORLD_BASE[:3, :3]
        self.lo = kin.lower + LIMIT_MARGIN
        self.hi = kin.upper - LIMIT_MARGIN

    def knots(self, x: np.ndarray) -> np.ndarray:
        return np.vstack([self.pb.q_start, x.reshape(self.K - 1, 7)])

    def frames(self, q: np.ndarray):
        """(p_world (3,), R_world_ee (3, 3), J_world (6, 7)) of the tool at `q`."""
        model, data = self.kin.model, self.kin.data
        pin.computeJointJacobians(model, data, q)  # also the forward kinematics
        pin.updateFramePlacements(model, data)
        T_world_ee = T_WORLD_BASE @ data.oMf[self.kin.ee].homogeneous
        J = pin.getFrameJacobian(model, data, self.kin.ee, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        Jw = np.vstack([self.R_base @ J[:3], self.R_base @ J[3:]])
        return T_world_ee[:3, 3], T_world_ee[:3, :3], Jw

    def evaluate(self, x: np.ndarray, w_ineq: float):
        """(r, J, parts) where parts maps a term's name to its largest unweighted residual."""
        Q = self.knots(x)
        n = 7 * (self.K - 1)
        rows_r, blocks = [], []  # residual pieces; (first row, knot, weighted (m, 7) block)
        parts: dict[str, float] = {}
        row = 0

        def add(name, r, J_knots, weight):
            """J_knots: list of (knot index, (m, 7) block); the fixed knot 0 has none."""
            nonlocal row
            r = np.atleast_1d(r)
            if name:
                parts[name] = max(parts.get(name, 0.0), float(np.max(np.abs(r), initial=0.0)))
            if name and not r.any():
                return  # an inactive hinge: zero residual and zero Jacobian
            sw = np.sqrt(weight)
            rows_r.append(sw * r)
            blocks.extend((row, k, sw * Jk) for k, Jk in J_knots if k >= 1)
            row += len(r)

        # smoothness: second differences with the virtual knots at both ends
        ext = np.vstack([self.q_before, Q, Q[-1]])
        eye = np.eye(7)
        for k in range(self.K):  # second difference centred on knot k (ext index k + 1)
            acc = ext[k + 2] - 2 * ext[k + 1] + ext[k]
            add("", acc, [(k - 1, eye), (k, -2 * eye), (min(k + 1, self.K - 1), eye)],
                W_SMOOTH)
        pb = self.pb
        # the goal is an equality: its weight grows with the hinges' so neither gives way
        w_goal = W_GOAL * w_ineq / W_INEQ0
        for k in range(1, self.K):
            q = Q[k]
            p, R, Jw = self.frames(q)
            lo_gap, hi_gap = np.maximum(0.0, self.lo - q), np.maximum(0.0, q - self.hi)
            add("joint_limits", lo_gap + hi_gap, [(k, np.diag((hi_gap > 0) * 1.0
                                                          - (lo_gap > 0) * 1.0))], w_ineq)
            r, Jp = ct.below_floor(p, pb.floor_z)
            add("table", r, [(k, Jp @ Jw[:3])], w_ineq)
            points = [(p, Jw[:3], "")]
            if pb.held_low_ee is not None:
                p_low = p + R @ pb.held_low_ee
                J_low = ct.point_jacobian(Jw, R, pb.held_low_ee)
                r, Jp = ct.below_floor(p_low, pb.held_floor_z)
                add("table", r, [(k, Jp @ J_low)], w_ineq)
                points.append((p_low, J_low, "held "))
            for ob in pb.obstacles:
                for pt, Jpt, _ in points:
                    r, Jp = ct.capsule_clearance(pt, ob.base_world, ob.height, ob.radius)
                    add("clearance", r, [(k, Jp @ Jpt)], w_ineq)
            if pb.upright and pb.held_up_ee is not None:
                u = R @ pb.held_up_ee
                r, Ju = ct.tilt_excess(u, pb.max_tilt - TILT_TOL)
                add("tilt", r, [(k, Ju @ ct.rotated_direction_jacobian(R, pb.held_up_ee)
                                 @ Jw[3:])], w_ineq)
            for ob in pb.keep_away:
                for pt, Jpt, _ in points:
                    r, Jp = ct.keep_away(pt, ob.base_world, ob.height, ob.radius,
                                         pb.keep_clearance)
                    add("keep_away", r, [(k, Jp @ Jpt)], W_REGION * w_ineq / W_INEQ0)
            for centre, radius in pb.penalties:
                r, Jp = ct.inside_sphere(p, centre, radius)
                add("penalty", r, [(k, Jp @ Jw[:3])], W_REGION * w_ineq / W_INEQ0)
            for (lo, hi), kr in zip(pb.rewards, self.reward_knots, strict=True):
                if kr == k:
                    r, Jp = ct.outside_box(p, lo, hi)
                    add("reward", r, [(k, Jp @ Jw[:3])], W_REGION * w_ineq / W_INEQ0)
            if k == self.K - 1:
                r, Jp = ct.position_error(p, pb.T_world_goal[:3, 3])
                add("goal_position", r, [(k, Jp @ Jw[:3])], w_goal)
                if pb.axis_only:
                    r, Jr = ct.axis_alignment(R, np.array([0.0, 0.0, 1.0]),
                                              pb.T_world_goal[:3, 2])
                else:
                    r, Jr = ct.rotation_error(R, pb.T_world_goal[:3, :3])
                add("goal_rotation", r, [(k, Jr @ Jw[3:])], w_goal)
        J = np.zeros((row, n))
        for r0, k, Jk in blocks:
            J[r0:r0 + len(Jk), 7 * (k - 1):7 * k] += Jk
        return np.concatenate(rows_r), J, parts


def _reward_knots(res: _Residuals, Q: np.ndarray) -> list[int]:
    """For each reward region, the inner knot of the initial path nearest to its centre."""
    out = []
    for lo, hi in res.pb.rewards:
        centre = 0.5 * (np.asarray(lo) + np.asarray(hi))
        d = [np.linalg.norm(res.frames(q)[0] - centre) for q in Q[1:-1]]
        out.append(1 + int(np.argmin(d)))
    return out


def optimise(kin: PandaKinematics, problem: MotionProblem) -> OptimisedMotion:
    """Solve `problem` (see the module docstring).  Deterministic: no random restarts."""
    # BLAS threads only contend on systems this small (a 100-variable solve): one thread.
    with threadpool_limits(limits=1):
        return _optimise(kin, problem)


def _optimise(kin: PandaKinematics, problem: MotionProblem) -> OptimisedMotion:
    t0 = time.perf_counter()
    if problem.q_guess is None:
        raise ValueError("MotionProblem.q_guess (KNOTS, 7) is required: the initial path")
    Q0 = np.asarray(problem.q_guess, float).copy()
    Q0[0] = problem.q_start
    res = _Residuals(kin, problem, [])
    res.reward_knots = _reward_knots(res, Q0)
    x = Q0[1:].reshape(-1)
    w_ineq, iterations, parts = W_INEQ0, 0, {}
    for _ in range(ROUNDS):
        lam = LM_DAMPING0
        r, J, parts = res.evaluate(x, w_ineq)
        cost = float(r @ r)
        for _ in range(MAX_ITERS):
            iterations += 1
            H = J.T @ J
            g = J.T @ r
            dx = -np.linalg.solve(H + lam * (np.diag(np.diag(H)) + 1e-9 * np.eye(len(x))), g)
            x_new = x + dx
            r_new, J_new, parts_new = res.evaluate(x_new, w_ineq)
            cost_new = float(r_new @ r_new)
            if cost_new < cost:
                x, r, J, parts, cost = x_new, r_new, J_new, parts_new, cost_new
                lam = max(lam / 3.0, 1e-7)
                if np.abs(dx).max() < STEP_TOL:
                    break
            else:
                lam *= 5.0
                if lam > 1e6:
                    break
        # a region is a cost, never infeasible, but an unmet one is weighted up too
        if (_violations(parts, problem.max_tilt) == {} and parts.get("reward", 0.0) < REWARD_TOL
                and parts.get("penalty", 0.0) < REWARD_TOL
                and parts.get("keep_away", 0.0) < CLEARANCE_TOL):
            break
        w_ineq *= W_INEQ_GROWTH
    violations = _violations(parts, problem.max_tilt)
    knots = res.knots(x)
    v0 = np.zeros(7) if problem.v_start is None else np.asarray(problem.v_start, float)
    ms = (time.perf_counter() - t0) * 1000.0
    return OptimisedMotion(knots, problem.duration, v0, not violations, violations,
                           iterations, ms)


def _violations(parts: dict, max_tilt: float) -> dict:
    """The terms still violated beyond their tolerances (name → largest residual).  The tilt
    hinge sits `TILT_TOL` inside `max_tilt`: a residual up to that margin is still within it."""
    tol = {"goal_position": GOAL_POS_TOL, "goal_rotation": GOAL_ROT_TOL,
           "joint_limits": 1e-3, "table": CLEARANCE_TOL, "clearance": CLEARANCE_TOL,
           "tilt": float(np.cos(max_tilt - TILT_TOL) - np.cos(max_tilt))}
    return {k: round(v, 5) for k, v in parts.items() if k in tol and v > tol[k]}


def interpolate_knots(waypoints: list[np.ndarray], knots: int = KNOTS) -> np.ndarray:
    """(knots, 7) knots along the piecewise-linear joint path through `waypoints`."""
    W = np.asarray(waypoints, float)
    seg = np.linalg.norm(np.diff(W, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    if s[-1] < 1e-12:
        return np.repeat(W[:1], knots, axis=0)
    u = np.linspace(0.0, s[-1], knots)
    return np.column_stack([np.interp(u, s, W[:, j]) for j in range(W.shape[1])])
