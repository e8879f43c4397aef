"""Running a task plan on the PyBullet Panda, with a correction that may arrive mid-motion.

`TaskExecutor.run(task, at_s, correct)` streams each segment's joint targets to the position
motors at every physics step (240 Hz) and logs, per step, the time, measured and commanded
joints, the tool pose and the held object's pose (`StepLog`).  When the simulated clock passes
`at_s`, `correct(task)` is called (it grounds the correction; None keeps the plan).  During an
optimised motion (reach, carry) the task is re-planned at once from the *commanded* state — its
joint positions and velocities — so the targets continue without a jump; during a line or a
gripper action the re-plan waits for that segment's end.  When no plan exists after the
correction the arm stops where it is, holding what it holds (`outcome` names the reason).
A STOP correction ("stop!", `task.stop`) is obeyed at once in any phase: the commanded joints
decelerate to rest within the acceleration limits (`stopping.stop_profile`) and are held there
(phase `halt`); the episode ends with outcome `stopped`.  The log also keeps the measured joint
velocities `qd`, from which the time to standstill is measured (`path_measures.standstill_s`).

Grasps are friction grasps only: the fingers close on the object and the physics holds it.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from sim_grasp.corrections import pick_place as pp
from sim_grasp.corrections import stopping
from sim_grasp.corrections.task_terms import TaskSettings
from sim_grasp.robot.engine import TIME_STEP, Engine
from sim_grasp.robot.panda import Q_HOME, PandaBody, PandaKinematics
from sim_grasp.scenes.grasp_parts import grasp_part
from sim_grasp.scenes.task_scene import TaskScene
from vlgrasp.core.geometry import invert_transform, matrix_to_quat
from vlgrasp.tabletop.bullet import pb

SETTLE_TIME = 0.4  # s allowed before a gripper action for the arm to arrive
ARRIVED_TOL = 0.003  # rad
STOP_TIME = 0.5  # s held in place after a failed re-plan
LIFT_MIN = 0.08  # m the object must be above its start at the end of a grasp
PLACE_TOL = 0.04  # m between the placed object's box centre and the place point (xy)
SUPPORT_TOL = 0.015  # m between the placed object's bottom and its support
PLACED_TILT = np.deg2rad(20.0)


@dataclass
class StepLog:
    """Per control step: t (s), q, qd (measured, rad/s) and q_cmd (7,), ee and object poses
    (x y z qx qy qz qw)."""

    t: list = field(default_factory=list)
    q: list = field(default_factory=list)
    qd: list = field(default_factory=list)
    q_cmd: list = field(default_factory=list)
    ee_pose: list = field(default_factory=list)
    object_pose: list = field(default_factory=list)
    phase: list = field(default_factory=list)

    def arrays(self) -> dict[str, np.ndarray]:
        return {"t": np.asarray(self.t, float), "q": np.asarray(self.q, float).reshape(-1, 7),
                "qd": np.asarray(self.qd, float).reshape(-1, 7),
                "q_cmd": np.asarray(self.q_cmd, float).reshape(-1, 7),
                "ee_pose": np.asarray(self.ee_pose, float).reshape(-1, 7),
                "object_pose": np.asarray(self.object_pose, float).reshape(-1, 7),
                "phase": np.asarray(self.phase, dtype="U8")}


@dataclass
class Episode:
    """What happened: `outcome` (`success` or a reason), the log, the correction's record."""

    outcome: str
    detail: str
    log: StepLog
    task: TaskSettings
    correction_index: int = -1  # first step on the new plan; -1 when there is none
    correction: dict = field(default_factory=dict)
    grasp: dict = field(default_factory=dict)
    plan_ms: float = 0.0


def pose7(T: np.ndarray) -> list[float]:
    return [*T[:3, 3].tolist(), *matrix_to_quat(T[:3, :3]).tolist()]


class TaskExecutor:
    """Runs plans of one `TaskPlanner` on one robot in one scene."""

    def __init__(self, engine: Engine, robot: PandaBody, kin: PandaKinematics,
                 scene: TaskScene, planner: pp.TaskPlanner, camera_follow=None):
        self.engine, self.robot, self.kin, self.scene = engine, robot, kin, scene
        self.planner = planner
        self.on_step = camera_follow  # optional callable(step index): frames for a video

    def _object_T(self, task: TaskSettings) -> np.ndarray:
        return self.scene.geometry(task.object_id).T_world_obj

    def _log(self, log: StepLog, task, q_cmd, phase) -> None:
        states = pb.getJointStates(self.robot.body, self.robot.arm,
                                   physicsClientId=self.engine.client)
        log.t.append(self.engine.t)
        log.q.append([s[0] for s in states])
        log.qd.append([s[1] for s in states])
        log.q_cmd.append(np.asarray(q_cmd, float).tolist())
        log.ee_pose.append(pose7(self.robot.T_world_ee()))
        log.object_pose.append(pose7(self._object_T(task)))
        log.phase.append(phase)
        if self.on_step:
            self.on_step(len(log.t) - 1)

    def run(self, task: TaskSettings, at_s: float | None = None,
            correct: Callable[[TaskSettings], tuple[TaskSettings | None, dict]] | None = None
            ) -> Episode:
        self.robot.reset(Q_HOME, 0.08)
        self.engine.reset_clock()
        log = StepLog()
        T_obj_rest = self._object_T(task).copy()
        t0 = time.perf_counter()
        try:
            segments = self.planner.plan(task, "reach", Q_HOME)
        except pp.PlanFailure as e:
            self._stop(log, task, Q_HOME)
            return Episode(e.reason, e.detail, log, task)
        episode = Episode("running", "", log, task, plan_ms=(time.perf_counter() - t0) * 1e3)
        held: pp.Held | None = None
        heard, pending = at_s is None or correct is None, False
        i, q_cmd = 0, Q_HOME.copy()
        planned_part = task.part  # the part the current segments grasp
        while i < len(segments):
            seg = segments[i]
            if seg.opening is not None:
                self.robot.command_gripper(seg.opening)
            spline = seg.motion.spline() if seg.motion is not None else None
            replaced = False
            for k in range(int(round(seg.duration / TIME_STEP))):
                if spline is not None:
                    q_cmd = spline((k + 1) * TIME_STEP)
                    self.robot.command_arm(q_cmd)
                self.engine.step()
                self._log(log, task, q_cmd, seg.phase)
                if not heard and self.engine.t >= at_s:
                    heard = True
                    new_task, info = correct(task)
                    episode.correction = info
                    if new_task is None:
                        continue
                    if new_task.stop:
                        v_cmd = spline((k + 1) * TIME_STEP, 1) if spline is not None else None
                        self._halt(episode, new_task, q_cmd, v_cmd)
                        return episode
                    planned_part = task.part
                    task = new_task
                    episode.task = task
                    if seg.phase not in pp.OPTIMISED:
                        pending = True
                        continue
                    t_now = (k + 1) * TIME_STEP
                    ts = np.linspace(t_now, seg.duration, pp.trajopt.KNOTS)
                    guess = spline(ts)
                    new = self._replan(episode, task, seg.phase, q_cmd, spline(t_now, 1),
                                       held, guess)
                    if new is None:
                        self._stop(log, task, q_cmd)
                        return episode
                    segments = segments[:i] + new
                    replaced = True
                    break
            if replaced:
                continue
            if seg.phase == "close":
                held = self._grasped(episode, task, T_obj_rest)
            nxt = segments[i + 1] if i + 1 < len(segments) else None
            if nxt is not None and nxt.motion is None and seg.motion is not None:
                self._settle(log, task, q_cmd, seg.phase)
            if pending and nxt is not None:
                pending = False
                # a new grasp part before the fingers closed: back up to its pre-grasp
                phase = ("reach" if held is None and seg.phase != "close"
                         and task.part != planned_part else nxt.phase)
                new = self._replan(episode, task, phase, q_cmd, None, held, None)
                if new is None:
                    self._stop(log, task, q_cmd)
                    return episode
                segments = segments[:i + 1] + new
            i += 1
        episode.outcome, episode.detail = self._outcome(task, T_obj_rest)
        return episode

    def _replan(self, episode: Episode, task, phase, q, v, held, guess):
        t0 = time.perf_counter()
        try:
            new = self.planner.plan(task, phase, q, v, held,
                                    opening=self.robot.opening(), guess=guess)
        except pp.PlanFailure as e:
            episode.outcome, episode.detail = e.reason, f"after the correction: {e.detail}"
            episode.correction.update(replanned=False, replan_ms=(time.perf_counter() - t0)
                                      * 1e3)
            return None
        episode.correction.update(replanned=True, replan_ms=(time.perf_counter() - t0) * 1e3,
                                  replan_phase=phase)
        episode.correction_index = len(episode.log.t)
        return new

    def _halt(self, episode: Episode, task, q_cmd, v_cmd) -> None:
        """Decelerate the commanded joints from (q_cmd, v_cmd) to rest, then hold them there
        for `stopping.HOLD_TIME` (the gripper keeps its command: a held object stays held)."""
        log = episode.log
        v = np.zeros(7) if v_cmd is None else np.asarray(v_cmd, float)
        episode.correction_index = len(log.t)  # the first step of the halt
        episode.correction.update(replanned=False, stopped=True,
                                  stop_commanded_s=round(stopping.stop_duration(
                                      v, stopping.STOP_DECEL_FRACTION
                                      * stopping.ACCEL_LIMIT), 4))
        profile = stopping.stop_profile(q_cmd, v, TIME_STEP)  # (N, 7)
        hold = np.repeat(profile[-1:], int(round(stopping.HOLD_TIME / TIME_STEP)), axis=0)
        for q in np.vstack([profile, hold]):
            self.robot.command_arm(q)
            self.engine.step()
            self._log(log, task, q, "halt")
        episode.task = task
        q_rest = profile[-1]
        episode.outcome = "stopped"
        episode.detail = (f"stopped on the word at {episode.correction.get('heard_s', 0):.2f} s"
                          f"; held at rest, {np.abs(self.robot.q() - q_rest).max():.4f} rad "
                          "from the commanded rest")

    def _settle(self, log, task, q_cmd, phase) -> None:
        for _ in range(int(round(SETTLE_TIME / TIME_STEP))):
            if np.abs(self.robot.q() - q_cmd).max() < ARRIVED_TOL:
                return
            self.engine.step()
            self._log(log, task, q_cmd, phase)

    def _stop(self, log, task, q_hold) -> None:
        """Hold the arm where it is (its measured joints) for `STOP_TIME`."""
        q_here = self.robot.q()
        self.robot.command_arm(q_here)
        for _ in range(int(round(STOP_TIME / TIME_STEP))):
            self.engine.step()
            self._log(log, task, q_here, "stop")

    def _grasped(self, episode: Episode, task, T_obj_rest) -> pp.Held:
        T_world_ee = self.robot.T_world_ee()
        g = self.scene.geometry(task.object_id)
        c = self.engine.client
        points = [p[5] for j in self.robot.fingers
                  for p in pb.getContactPoints(self.robot.body, g.body, j, -1,
                                               physicsClientId=c)]
        part, point = grasp_part(T_world_ee, np.asarray(points).reshape(-1, 3), g, c)
        episode.grasp = {"part": part, "position": [round(float(x), 4) for x in point],
                         "contacts": len(points), "opening": round(self.robot.opening(), 4)}
        return pp.Held(invert_transform(T_world_ee) @ g.T_world_obj, T_obj_rest)

    def _outcome(self, task: TaskSettings, T_obj_rest) -> tuple[str, str]:
        g = self.scene.geometry(task.object_id)
        if task.goal == "grasp":
            rise = float(g.T_world_obj[2, 3] - T_obj_rest[2, 3])
            if rise >= LIFT_MIN:
                return "success", f"lifted {rise * 100:.1f} cm"
            return "dropped" if rise > 0.01 else "missed", f"object rose {rise * 100:.1f} cm"
        target = pp.target_point(self.scene, task)
        off = float(np.linalg.norm(g.centre_world[:2] - target[:2]))
        gap = float(g.aabb_lo[2] - target[2])
        up = g.T_world_obj[:3, :3] @ T_obj_rest[:3, :3].T @ np.array([0.0, 0.0, 1.0])
        tilt = float(np.arccos(np.clip(up[2], -1.0, 1.0)))
        if off <= PLACE_TOL and abs(gap) <= SUPPORT_TOL and tilt <= PLACED_TILT:
            return "success", f"placed {off * 100:.1f} cm from the place point"
        return "misplaced", (f"{off * 100:.1f} cm from the place point, {gap * 100:.1f} cm "
                             f"over its support, tilted {np.rad2deg(tilt):.0f} deg")
