"""Arm motions: Cartesian straight lines planned through IK, and timed joint-path following.

Planning and execution are apart: a path is a list of joint waypoints found entirely before the
arm moves (so an IK failure anywhere on it is known up front, as a real controller would refuse
the motion), and `follow` streams interpolated joint targets to the position motors at every
physics step, with an optional monitor that may stop the motion (a contact-force limit).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from sim_grasp.robot.engine import TIME_STEP, Engine
from sim_grasp.robot.panda import T_WORLD_BASE, PandaBody, PandaKinematics
from vlgrasp.core.geometry import invert_transform

CARTESIAN_STEP = 0.01  # m between IK waypoints on a straight line
MAX_WAYPOINT_JUMP = 0.25  # rad: a larger joint change between close waypoints is a flip
SPEED_FRACTION = 0.35  # of each joint's velocity limit, on the fastest joint of a segment
MIN_DURATION = 0.25  # s for any motion
SETTLE_TIME = 0.5  # s allowed after a motion's nominal end for the arm to arrive
ARRIVED_TOL = 0.005  # rad: every joint this close to its final target


class PlanningError(Exception):
    """No joint path: `reason` is `ik_failed`; `detail` says where and by how much."""

    def __init__(self, reason: str, detail: str):
        super().__init__(detail)
        self.reason, self.detail = reason, detail


@dataclass
class MotionResult:
    """How a motion ended: `stopped` holds the monitor's reason when it cut the motion short."""

    arrived: bool
    stopped: str | None
    duration: float  # simulated s


def solve_pose(kin: PandaKinematics, T_world_ee: np.ndarray, q_seed: np.ndarray,
               what: str) -> np.ndarray:
    """Joint angles for a world tool pose, or `PlanningError('ik_failed')` naming `what`."""
    result = kin.ik(invert_transform(T_WORLD_BASE) @ T_world_ee, q_seed)
    if not result.success:
        raise PlanningError("ik_failed", f"no IK solution for the {what} pose "
                            f"(error {result.position_error * 1000:.1f} mm, "
                            f"{np.rad2deg(result.rotation_error):.1f} deg)")
    return result.q


def plan_line(kin: PandaKinematics, q_start: np.ndarray, T_world_from: np.ndarray,
              T_world_to: np.ndarray, what: str) -> list[np.ndarray]:
    """Joint waypoints (each (7,)) moving the tool on a straight line with fixed orientation
    from `T_world_from` (reached by `q_start`) to `T_world_to`; raises `PlanningError`."""
    p_from, p_to = T_world_from[:3, 3], T_world_to[:3, 3]
    n = max(1, int(np.ceil(np.linalg.norm(p_to - p_from) / CARTESIAN_STEP)))
    path, q = [np.asarray(q_start, dtype=np.float64)], np.asarray(q_start, dtype=np.float64)
    for k in range(1, n + 1):
        T_world_ee = T_world_to.copy()
        T_world_ee[:3, 3] = p_from + (p_to - p_from) * k / n
        q_next = solve_pose(kin, T_world_ee, q, f"{what} waypoint {k}/{n}")
        if np.abs(q_next - q).max() > MAX_WAYPOINT_JUMP:
            raise PlanningError("ik_failed", f"the {what} line needs a joint flip at "
                                f"waypoint {k}/{n}")
        path.append(q_next)
        q = q_next
    return path


def path_duration(kin: PandaKinematics, path: list[np.ndarray]) -> float:
    """Seconds for `path` with its fastest joint at `SPEED_FRACTION` of its limit."""
    steps = np.abs(np.diff(np.asarray(path), axis=0))  # (N-1, 7)
    per_joint = steps.sum(axis=0) / (SPEED_FRACTION * kin.velocity_limit)
    return max(MIN_DURATION, float(per_joint.max()))


def _interpolate(path: np.ndarray, s: float) -> np.ndarray:
    """Point at fraction `s` ∈ [0, 1] of a waypoint array (N, 7), by waypoint index."""
    x = s * (len(path) - 1)
    i = min(int(x), len(path) - 2)
    return path[i] + (x - i) * (path[i + 1] - path[i])


def follow(engine: Engine, robot: PandaBody, path: list[np.ndarray], duration: float,
           monitor: Callable[[], str | None] | None = None) -> MotionResult:
    """Track `path` in `duration` s (smooth-step timing: zero velocity at both ends).

    After every physics step `monitor()` may return a reason to stop; the arm is then held
    where it is.  Afterwards up to `SETTLE_TIME` s more are given to arrive at the last
    waypoint; `arrived` says whether every joint got within `ARRIVED_TOL`.
    """
    waypoints = np.asarray(path, dtype=np.float64)
    if len(waypoints) == 1:
        waypoints = np.vstack([waypoints, waypoints])
    start = engine.t
    n = max(1, int(round(duration / TIME_STEP)))
    for k in range(1, n + 1):
        u = k / n
        robot.command_arm(_interpolate(waypoints, u * u * (3.0 - 2.0 * u)))
        engine.step()
        reason = monitor() if monitor else None
        if reason:
            robot.command_arm(robot.q())
            return MotionResult(False, reason, engine.t - start)
    for _ in range(int(round(SETTLE_TIME / TIME_STEP))):
        if np.abs(robot.q() - waypoints[-1]).max() < ARRIVED_TOL:
            return MotionResult(True, None, engine.t - start)
        engine.step()
        reason = monitor() if monitor else None
        if reason:
            robot.command_arm(robot.q())
            return MotionResult(False, reason, engine.t - start)
    arrived = bool(np.abs(robot.q() - waypoints[-1]).max() < ARRIVED_TOL)
    return MotionResult(arrived, None, engine.t - start)


def wait(engine: Engine, seconds: float, monitor: Callable[[], str | None] | None = None,
         every: float = 0.0) -> str | None:
    """Step for `seconds`; call `monitor` every `every` s (each step when 0); its first
    reason ends the wait and is returned."""
    stride = max(1, int(round(every / TIME_STEP)))
    for k in range(1, int(round(seconds / TIME_STEP)) + 1):
        engine.step()
        if monitor and k % stride == 0:
            reason = monitor()
            if reason:
                return reason
    return None
