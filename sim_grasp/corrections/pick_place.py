"""Pick, carry and place on the Panda along optimised trajectories (the plan of a task).

A task (`TaskSettings`) becomes a list of `Segment`s, each either a joint motion (an
`OptimisedMotion`: knots + duration, tracked by the position motors at every control step) or
a gripper action:

    reach → descend → close → lift → (grasp: hold) | (place: carry → lower → open → retreat)

`reach` and `carry` are optimised (`sim_grasp.corrections.trajopt`) with the task's terms:
clearance from the table and from the other objects (for the carry, also of the held object's
lowest point), the held object upright when asked, and the language's reward / penalty regions
(on the carry, or on the reach when the task is a grasp).  A penalty `around` an object is a
keep-away ("avoid the box"): on every optimised motion the tool and the held object keep
`KEEP_AWAY_CLEARANCE` beyond it (the Cartesian lines keep their straight paths).

`descend`, `lift`, `lower` and `retreat` are short Cartesian lines through IK
(`sim_grasp.robot.motion.plan_line`).  Every motion's duration is its nominal one
(`trajopt.nominal_duration`) divided by the task's speed factor and capped at the URDF
velocity limits.

`TaskPlanner.plan(task, phase, q, v, held)` plans from any phase and any state, which is how a
correction re-plans from where the arm is; `PlanFailure` says why no plan exists.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_grasp.corrections import trajopt
from sim_grasp.corrections.task_terms import TaskSettings
from sim_grasp.robot.motion import PlanningError, plan_line, solve_pose
from sim_grasp.robot.panda import T_WORLD_BASE, PandaKinematics
from sim_grasp.scenes.grasp_parts import PartError, part_grasp
from sim_grasp.scenes.task_scene import (
    DIRECTIONS,
    OBSTACLE_MARGIN,
    ObjectGeometry,
    TaskScene,
    place_point,
    region_box,
)
from vlgrasp.core.geometry import invert_transform
from vlgrasp.tabletop.scene import TABLE_TOP_Z

PRE_GRASP = 0.10  # m back along the approach before the grasp
LIFT = 0.12  # m straight up after closing
PRE_PLACE = 0.10  # m above the place pose
RETREAT = 0.10  # m up after opening
RELEASE_HEIGHT = 0.008  # m between the held object's bottom and its support at release
CLOSE_TIME = 0.6  # s
OPEN_TIME = 0.4  # s
HOLD_TIME = 0.8  # s
TOOL_FLOOR = TABLE_TOP_Z + 0.03  # m: lowest tool height on the optimised motions
PICK = ("reach", "descend", "close", "lift")
PHASES = {"grasp": PICK + ("hold",), "place": PICK + ("carry", "lower", "open", "retreat")}
OPTIMISED = ("reach", "carry")


BESIDE = ("back", "front", "left", "right", "around")
OVER_TOP_RADIUS = 0.08  # m beyond its footprint: the ball over a landmark a path beside avoids
SHIFT = 0.15  # m a place without a landmark ("to the left") moves the object
KEEP_AWAY = ("around", "near", "away")  # a penalty on these regions keeps away from the object
KEEP_AWAY_CLEARANCE = 0.08  # m: the 5 cm measured target plus the spline's and tracking's slack


def target_point(scene: TaskScene, task: TaskSettings) -> np.ndarray:
    """World point (3,) under the held object's box centre at the task's place; z = support."""
    g = scene.geometry(task.object_id)
    if task.landmark_id is not None:
        return place_point(scene.geometry(task.landmark_id), g, task.relation)
    d = np.array([*DIRECTIONS[task.relation], 0.0])
    return np.array([*task.start_xy, TABLE_TOP_Z]) + SHIFT * d


class PlanFailure(Exception):
    """No plan: `reason` is `infeasible` (the optimiser's constraints), `unreachable` (IK) or
    `no_part`; `detail` says which motion and what failed."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason, self.detail = reason, detail


@dataclass
class Segment:
    """One step of a plan: a motion (`motion`) or a gripper action (`opening`, `duration`)."""

    phase: str
    motion: trajopt.OptimisedMotion | None = None
    opening: float | None = None
    duration: float = 0.0
    plan_ms: float = 0.0

    def __post_init__(self):
        if self.motion is not None:
            self.duration = self.motion.duration


@dataclass
class Held:
    """The held object relative to the tool: `T_ee_obj` (4, 4) and its resting pose."""

    T_ee_obj: np.ndarray
    T_world_obj_rest: np.ndarray


class TaskPlanner:
    """Plans a task's segments in one `TaskScene` (object geometry read live from PyBullet)."""

    def __init__(self, kin: PandaKinematics, scene: TaskScene):
        self.kin, self.scene = kin, scene
        self.client = scene.table.client

    # -- geometry --------------------------------------------------------------------------
    def grasp(self, task: TaskSettings) -> tuple[np.ndarray, float]:
        """The part's grasp, or the same grasp with the hand turned by π about its approach
        (the same for a symmetric gripper) when only that one is inside the joint limits."""
        try:
            candidates = part_grasp(task.part, self.scene.geometry(task.object_id), self.client)
        except PartError as e:
            raise PlanFailure("no_part", str(e)) from None
        for T_grasp, opening in candidates:
            for T in (T_grasp, T_grasp @ np.diag([-1.0, -1.0, 1.0, 1.0])):  # and turned Rz(π)
                T_pre = T.copy()
                T_pre[:3, 3] -= PRE_GRASP * T[:3, 2]
                if all(self.kin.ik(invert_transform(T_WORLD_BASE) @ X).success
                       for X in (T_pre, T)):
                    return T, opening
        if not candidates:
            raise PlanFailure("no_part", f"no {task.part} grasp of the object clear of its "
                              "handle")
        return candidates[0]

    def obstacles(self, skip: tuple[str, ...]) -> list[trajopt.Obstacle]:
        out = []
        for oid in self.scene.bodies:
            if oid in skip:
                continue
            g = self.scene.geometry(oid)
            base = np.array([*g.centre_world[:2], TABLE_TOP_Z])
            out.append(trajopt.Obstacle(oid, base, g.top_z - TABLE_TOP_Z,
                                        g.radius_xy + OBSTACLE_MARGIN))
        return out

    def keep_away(self, task: TaskSettings) -> list[trajopt.Obstacle]:
        """The objects' own capsules (no margin) the task keeps away from; never the held one."""
        ids = {oid for oid, region in task.penalties if region in KEEP_AWAY}
        return [trajopt.Obstacle(ob.name, ob.base_world, ob.height, ob.radius - OBSTACLE_MARGIN)
                for ob in self.obstacles((task.object_id,)) if ob.name in ids]

    def regions(self, task: TaskSettings, p_from: np.ndarray, p_to: np.ndarray):
        """(reward boxes, penalty balls) of the task's regions for a path from p_from to p_to
        (keep-away penalties are `keep_away`'s capsules instead)."""
        rewards, penalties = [], []
        for items, out in ((task.rewards, rewards), (task.penalties, penalties)):
            for oid, region in items:
                if oid not in self.scene.bodies or (out is penalties and region in KEEP_AWAY):
                    continue
                g = self.scene.geometry(oid)
                box = self._region(g, region, p_from, p_to)
                if out is rewards:
                    rewards.append(box)
                    if region in BESIDE:  # beside it, not over it: keep off its top
                        top = np.array([*g.centre_world[:2], g.top_z + OVER_TOP_RADIUS / 2])
                        penalties.append((top, g.radius_xy + OVER_TOP_RADIUS))
                else:
                    centre = 0.5 * (box[0] + box[1])
                    radius = 0.5 * float(np.linalg.norm(box[1] - box[0]))
                    penalties.append((centre, radius))
        return rewards, penalties

    @staticmethod
    def _region(g: ObjectGeometry, region: str, p_from, p_to):
        c = g.centre_world
        if region in ("near", "away"):
            r = g.radius_xy + 0.12
            return (np.array([c[0] - r, c[1] - r, TABLE_TOP_Z + 0.02]),
                    np.array([c[0] + r, c[1] + r, g.top_z + 0.12]))
        if region == "around":  # beside it, on the side the straight path is nearer
            mid = 0.5 * (np.asarray(p_from) + np.asarray(p_to))
            d = mid[:2] - c[:2]
            across = np.array([-(p_to - p_from)[1], (p_to - p_from)[0]])
            region = ("back" if d @ np.array([1.0, 0.0]) >= 0 else "front") \
                if abs(across[0]) >= abs(across[1]) else ("left" if d[1] >= 0 else "right")
        return region_box(g, region)

    # -- motions -----------------------------------------------------------------------------
    def _timed(self, motion: trajopt.OptimisedMotion, speed: float):
        return trajopt.within_speed_limits(self.kin, motion.retimed(speed))

    def line(self, phase, q_start, T_from, T_to, speed) -> Segment:
        try:
            path = plan_line(self.kin, q_start, T_from, T_to, phase)
        except PlanningError as e:
            raise PlanFailure("unreachable", e.detail) from None
        knots = trajopt.interpolate_knots(path, max(4, min(len(path), 24)))
        duration = trajopt.nominal_duration(self.kin, knots) * 0.6  # short lines: no cruise
        motion = trajopt.OptimisedMotion(knots, duration, np.zeros(7), True, {}, 0)
        return Segment(phase, self._timed(motion, speed))

    def optimised(self, phase, task, q_start, v_start, T_goal, held: Held | None,
                  shape_path: bool, guess_from=None) -> Segment:
        seed = q_start if guess_from is None else guess_from[-1]
        try:
            q_goal = solve_pose(self.kin, T_goal, seed, f"{phase} goal")
        except PlanningError as e:
            raise PlanFailure("unreachable", e.detail) from None
        p_from = (self.kin.fk(q_start))[:3, 3]
        rewards, penalties = self.regions(task, p_from, T_goal[:3, 3]) if shape_path else ([], [])
        waypoints = [q_start]
        for lo, hi in rewards:  # start from a path through the region: fewer local minima
            T_via = T_goal.copy()
            T_via[:3, 3] = 0.5 * (lo + hi)
            via = self.kin.ik(invert_transform(T_WORLD_BASE) @ T_via, q_goal)
            if via.success:
                waypoints.append(via.q)
        waypoints.append(q_goal)
        guess = (trajopt.interpolate_knots(waypoints) if guess_from is None
                 else np.asarray(guess_from))
        skip = (task.object_id,)
        problem = trajopt.MotionProblem(
            q_start=np.asarray(q_start, float), T_world_goal=T_goal,
            duration=trajopt.nominal_duration(self.kin, guess), v_start=v_start,
            obstacles=self.obstacles(skip), floor_z=TOOL_FLOOR, q_guess=guess,
            rewards=rewards, penalties=penalties, keep_away=self.keep_away(task),
            keep_clearance=KEEP_AWAY_CLEARANCE)
        if held is not None:
            g = self.scene.geometry(task.object_id)
            T_ee_rest = held.T_ee_obj @ invert_transform(held.T_world_obj_rest)
            # the held object's lowest point and its resting up axis, in the tool frame
            bottom_world = np.array([*g.centre_world[:2], g.aabb_lo[2]])
            T_world_ee_now = g.T_world_obj @ invert_transform(held.T_ee_obj)
            problem.held_low_ee = (invert_transform(T_world_ee_now) @ [*bottom_world, 1.0])[:3]
            problem.held_up_ee = T_ee_rest[:3, :3] @ np.array([0.0, 0.0, 1.0])
            problem.upright = task.upright
        result = trajopt.optimise(self.kin, problem)
        if not result.feasible:
            raise PlanFailure("infeasible", f"{phase}: constraints violated "
                              f"{result.violations} after {result.iterations} iterations")
        seg = Segment(phase, self._timed(result, task.speed))
        seg.plan_ms = result.ms
        return seg

    # -- a whole plan ----------------------------------------------------------------------
    def plan(self, task: TaskSettings, phase: str, q: np.ndarray, v: np.ndarray | None = None,
             held: Held | None = None, opening: float | None = None,
             guess: np.ndarray | None = None) -> list[Segment]:
        """Segments from `phase` on, starting at joint state (q, v); `held` once grasped."""
        phases = PHASES[task.goal]
        if phase not in phases:
            raise PlanFailure("infeasible", f"phase {phase!r} is not part of a {task.goal}")
        todo = phases[phases.index(phase):]
        out: list[Segment] = []
        q = np.asarray(q, float)
        T_now = T_WORLD_BASE @ self.kin.fk(q)
        # past the reach the hand is at (or on its line to) the grasp it planned
        T_grasp, grasp_opening = self.grasp(task) if "reach" in todo else (T_now, opening)
        for ph in todo:
            if ph == "reach":
                T_pre = T_grasp.copy()
                T_pre[:3, 3] -= PRE_GRASP * T_grasp[:3, 2]
                out.append(Segment("open", opening=grasp_opening, duration=0.0))
                out.append(self.optimised("reach", task, q, v, T_pre, None,
                                          task.goal == "grasp", guess))
                T_now = T_pre
            elif ph == "descend":
                out.append(self.line("descend", q, T_now, T_grasp, task.speed))
                T_now = T_grasp
            elif ph == "close":
                out.append(Segment("close", opening=0.0, duration=CLOSE_TIME))
            elif ph in ("lift", "retreat"):
                T_up = T_now.copy()
                T_up[2, 3] += LIFT if ph == "lift" else RETREAT
                out.append(self.line(ph, q, T_now, T_up, task.speed))
                T_now = T_up
            elif ph == "hold":
                out.append(Segment("hold", opening=0.0, duration=HOLD_TIME))
            elif ph == "carry":
                held = held or self._planned_held(task, T_grasp)
                T_place = self.place_pose(task, held)
                T_pre = T_place.copy()
                T_pre[2, 3] += PRE_PLACE
                out.append(self.optimised("carry", task, q, v, T_pre, held, True,
                                          guess if ph == phase else None))
                T_now = T_pre
            elif ph == "lower":
                T_place = self.place_pose(task, held or self._planned_held(task, T_grasp))
                out.append(self.line("lower", q, T_now, T_place, task.speed))
                T_now = T_place
            elif ph == "open":
                out.append(Segment("open", opening=0.08, duration=OPEN_TIME))
            if out[-1].motion is not None:
                q, v = out[-1].motion.knots[-1], None
            if ph == phase:
                guess = None
        return out

    def _planned_held(self, task: TaskSettings, T_world_grasp) -> Held:
        g = self.scene.geometry(task.object_id)
        return Held(invert_transform(T_world_grasp) @ g.T_world_obj, g.T_world_obj.copy())

    def place_pose(self, task: TaskSettings, held: Held) -> np.ndarray:
        """The tool pose that sets the held object down at the task's place, keeping the
        object's resting orientation."""
        g = self.scene.geometry(task.object_id)
        target = target_point(self.scene, task)
        T_rest = held.T_world_obj_rest
        R = T_rest[:3, :3]
        centre_offset = R @ g.local_center
        lo_rest = self._rest_bottom(held, g)
        T_obj = T_rest.copy()
        T_obj[:2, 3] = target[:2] - centre_offset[:2]
        T_obj[2, 3] = target[2] + RELEASE_HEIGHT + (T_rest[2, 3] - lo_rest)
        return T_obj @ invert_transform(held.T_ee_obj)

    @staticmethod
    def _rest_bottom(held: Held, g: ObjectGeometry) -> float:
        """World z of the object's lowest box corner when it rests."""
        R, t = held.T_world_obj_rest[:3, :3], held.T_world_obj_rest[:3, 3]
        corners = np.array([[sx, sy, sz] for sx in (-.5, .5) for sy in (-.5, .5)
                            for sz in (-.5, .5)]) * g.local_extent + g.local_center
        return float((corners @ R.T + t)[:, 2].min())
