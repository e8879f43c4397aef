"""Primitive actions of the Panda for taught composites: pick up, lift, put in / on, place at
a place, push, release — real physics, nothing attached: a friction grasp, and a release that
opens the fingers over the destination so the object falls or settles there.

`PrimitiveRunner(engine, robot, kin, camera, bodies)` acts on a built PyBullet scene whose
world objects are `bodies` (object id → body).  Each call returns a `StepOutcome` (``success``
or a reason, and a detail) and never raises for a physical failure.  Before each grasp the arm
goes home and the scene is observed again (the previous steps moved things): the grasp comes
from the dataset's depth-based grasp sampler on that observation, executed by the trials'
`GraspExecutor`.  The interface (`run(primitive, object_id, target_id, place)`) is small so
another motion (an optimised carry) can replace the motions here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim_grasp.robot.engine import Engine
from sim_grasp.robot.grasp_executor import (
    SUCCESS,
    GraspExecutor,
    TrialFailure,
    grasp_pose,
    rect_to_grasp,
)
from sim_grasp.robot.motion import PlanningError, follow, path_duration, plan_line, solve_pose, wait
from sim_grasp.robot.panda import GRIPPER_MAX_OPENING, Q_HOME, PandaBody, PandaKinematics
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.generate import points_world
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import (
    FAR,
    NEAR,
    TABLE_TOP_Z,
    WORKSPACE_CENTER,
    projection_matrix,
    view_matrix,
)

RELEASE_ABOVE = 0.02  # m between the held object's bottom and the destination when opening
CARRY_CLEARANCE = 0.08  # m above the destination's top while carrying
OPEN_WAIT = 0.8  # s for the fingers to open and the object to settle
PLACE_OFFSET = 0.12  # m from the workspace centre for "the left", "the front", …
PLACE_TOL = 0.06  # m: a placed object this close to its place is there
PUSH_DISTANCE = 0.08  # m the hand moves through the object
PUSH_MIN = 0.03  # m an object must move in the push direction
# image-relative places (docs/design.md: left = smaller column = world +y; front = nearer the
# robot = world -x for the dataset camera)
HERE = "here"  # the place "down where the hand holds it" (`vlgrasp.teaching.commands.HERE`)
DIRECTIONS = {"left": (0.0, 1.0), "right": (0.0, -1.0), "front": (-1.0, 0.0),
              "back": (1.0, 0.0), "middle": (0.0, 0.0)}
# the home posture turned about the base axis: the arm out of the camera's view while it looks
Q_ASIDE = Q_HOME + np.array([-1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
# R_world_ee of the tool pointing straight down, x = world −y, y = world −x: the dataset
# camera's axes, and the home posture's wrist turn
R_WORLD_TOP_DOWN = np.column_stack([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
TRAY_WALL = 0.006  # m thick
TRAY_HEIGHT = 0.035  # m


@dataclass
class StepOutcome:
    outcome: str
    detail: str

    def to_dict(self) -> dict:
        return {"outcome": self.outcome, "detail": self.detail}


def add_tray(client: int, center_xy, inner_half: float = 0.08, height: float = TRAY_HEIGHT,
             rgba=(0.85, 0.85, 0.85, 1.0)) -> int:
    """A static open tray (floor and four walls) on the table; returns its body id."""
    t, h, a = TRAY_WALL, height, inner_half
    half = [(a + t, a + t, t / 2), (t / 2, a + t, h / 2), (t / 2, a + t, h / 2),
            (a + t, t / 2, h / 2), (a + t, t / 2, h / 2)]
    pos = [(0, 0, t / 2), (a + t / 2, 0, h / 2), (-a - t / 2, 0, h / 2), (0, a + t / 2, h / 2),
           (0, -a - t / 2, h / 2)]
    col = pb.createCollisionShapeArray([pb.GEOM_BOX] * 5, halfExtents=half,
                                       collisionFramePositions=pos, physicsClientId=client)
    vis = pb.createVisualShapeArray([pb.GEOM_BOX] * 5, halfExtents=half,
                                    visualFramePositions=pos, rgbaColors=[rgba] * 5,
                                    physicsClientId=client)
    return pb.createMultiBody(0, col, vis, basePosition=[center_xy[0], center_xy[1],
                                                         TABLE_TOP_Z], physicsClientId=client)


def observe(client: int, camera: Camera):
    """(rgb, depth, seg) of the camera now; `seg` holds PyBullet body ids (-1: none)."""
    K, w, h = camera.K_array(), camera.width, camera.height
    _, _, rgba, zbuf, seg = pb.getCameraImage(
        w, h, view_matrix(camera.T_array()), projection_matrix(K, w, h),
        renderer=pb.ER_TINY_RENDERER, physicsClientId=client)
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
    zbuf = np.asarray(zbuf, dtype=np.float64).reshape(h, w)
    depth = (FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)).astype(np.float32)
    seg = np.asarray(seg, dtype=np.int64).reshape(h, w) & ((1 << 24) - 1)
    return rgb, depth, seg


class PrimitiveRunner:
    """Runs primitives on one robot in one built scene (see the module docstring)."""

    def __init__(self, engine: Engine, robot: PandaBody, kin: PandaKinematics, camera: Camera,
                 bodies: dict[str, int], seed: int = 0):
        self.engine, self.robot, self.kin, self.camera = engine, robot, kin, camera
        self.bodies = dict(bodies)
        self.rng = np.random.default_rng(seed)
        self.holding: str | None = None

    def run(self, primitive: str, object_id: str | None, target_id: str | None = None,
            place: str | None = None) -> StepOutcome:
        """One primitive; unknown ids or primitives are an ``error`` outcome."""
        if object_id not in self.bodies:
            return StepOutcome("error", f"no simulated body for {object_id!r}")
        if target_id is not None and target_id not in self.bodies:
            return StepOutcome("error", f"no simulated body for {target_id!r}")
        try:
            if primitive in ("pick_up", "lift"):
                return self.pick_up(object_id)
            if primitive in ("put_in", "put_on"):
                return self.put(object_id, target_id, inside=primitive == "put_in")
            if primitive == "place":
                return self.place(object_id, place or "middle")
            if primitive == "push":
                return self.push(object_id, place or "front")
            if primitive == "release":
                return self.release(object_id)
        except PlanningError as e:
            return StepOutcome(e.reason, e.detail)
        except TrialFailure as e:
            return StepOutcome(e.reason, e.detail)
        return StepOutcome("error", f"unknown primitive {primitive!r}")

    # -- motions -------------------------------------------------------------------------
    def go_aside(self) -> None:
        """Rise, then swing the arm out of the camera's view (to observe the table)."""
        q = self.robot.q()
        up = self.robot.T_world_ee()
        if up[2, 3] < 0.25:  # rise straight before swinging home, clear of the objects
            target = up.copy()
            target[2, 3] = 0.25
            try:
                path = plan_line(self.kin, q, up, target, "rise")
                follow(self.engine, self.robot, path, path_duration(self.kin, path))
                q = self.robot.q()
            except PlanningError:
                pass
        path = [q, Q_ASIDE]
        follow(self.engine, self.robot, path, path_duration(self.kin, path))

    def _move_to(self, T_world_to: np.ndarray, what: str) -> None:
        """Joint move above, then a straight line down to `T_world_to`."""
        above = T_world_to.copy()
        above[2, 3] = max(above[2, 3], self.robot.T_world_ee()[2, 3])
        q_above = solve_pose(self.kin, above, self.robot.q(), f"{what} (above)")
        path = [self.robot.q(), q_above]
        follow(self.engine, self.robot, path, path_duration(self.kin, path))
        line = plan_line(self.kin, self.robot.q(), above, T_world_to, what)
        follow(self.engine, self.robot, line, path_duration(self.kin, line))

    def _rise(self, dz: float) -> None:
        T = self.robot.T_world_ee()
        up = T.copy()
        up[2, 3] += dz
        try:
            line = plan_line(self.kin, self.robot.q(), T, up, "rise")
            follow(self.engine, self.robot, line, path_duration(self.kin, line))
        except PlanningError:
            pass

    def _aabb(self, oid: str):
        return self.engine.aabb(self.bodies[oid])

    # -- primitives ----------------------------------------------------------------------
    def pick_up(self, oid: str) -> StepOutcome:
        """Observe, choose a grasp from depth, grasp, lift and hold (the trials' executor)."""
        if self.holding == oid:
            return StepOutcome(SUCCESS, "already held")
        if self.holding is not None:
            self.release(self.holding)
        self.go_aside()
        rgb, depth, seg = observe(self.engine.client, self.camera)
        ids = list(self.bodies)
        labels = np.full(seg.shape, -1, np.int16)
        for i, k in enumerate(ids):
            labels[seg == self.bodies[k]] = i
        index = ids.index(oid)
        if not (labels == index).any():
            return StepOutcome("missed", f"{oid} is not visible")
        grasps = sample_grasps(points_world(self.camera, depth), labels, index, self.camera,
                               self.rng)
        if len(grasps.positive) == 0:
            return StepOutcome("missed", f"no grasp found on {oid}")
        pose = grasp_pose_of(grasps.positive[0], depth, self.camera)
        target = self.bodies[oid]
        others = [b for k, b in self.bodies.items() if k != oid
                  and self.engine.aabb(b)[0][2] < TABLE_TOP_Z + 0.01]
        result = GraspExecutor(self.engine, self.robot, self.kin).execute(
            pose, target, others, {b: k for k, b in self.bodies.items()})
        if result.outcome == SUCCESS:
            self.holding = oid
        return StepOutcome(result.outcome, result.detail)

    def put(self, oid: str, target_id: str, inside: bool) -> StepOutcome:
        """Carry `oid` over `target_id`, lower it and open the fingers; check where it lies."""
        if self.holding != oid:
            got = self.pick_up(oid)
            if got.outcome != SUCCESS:
                return got
        lo_t, hi_t = self._aabb(target_id)
        lo_o, _ = self._aabb(oid)
        T = self.robot.T_world_ee()
        bottom_below_tool = T[2, 3] - lo_o[2]
        top = hi_t[2] if not inside else lo_t[2] + TRAY_WALL
        release = T.copy()
        release[:2, 3] = self._free_spot(oid, target_id) if inside else (lo_t + hi_t)[:2] / 2

        release[2, 3] = max(top, hi_t[2] if inside else top) + RELEASE_ABOVE + bottom_below_tool
        carry = release.copy()
        carry[2, 3] = max(T[2, 3], hi_t[2] + CARRY_CLEARANCE + bottom_below_tool)
        self._move_to(carry, "carry")
        line = plan_line(self.kin, self.robot.q(), carry, release, "lower")
        follow(self.engine, self.robot, line, path_duration(self.kin, line))
        self._open()
        lo, hi = self._aabb(oid)
        c = (lo + hi) / 2.0
        over = bool(lo_t[0] < c[0] < hi_t[0] and lo_t[1] < c[1] < hi_t[1])
        if inside:  # the centre over the floor, the lowest point below the rim
            ok = over and lo[2] < hi_t[2] - 0.005
            where = "in" if ok else "not in"
        else:
            ok = over and lo[2] > hi_t[2] - 0.01
            where = "on" if ok else "not on"
        return StepOutcome(SUCCESS if ok else "misplaced", f"{oid} is {where} {target_id}")

    def _free_spot(self, oid: str, container: str) -> np.ndarray:
        """The point of the container's floor farthest from what already lies in it."""
        lo_t, hi_t = self._aabb(container)
        c, q = (lo_t + hi_t)[:2] / 2.0, (hi_t - lo_t)[:2] / 4.0
        spots = [c + q * np.array(s) for s in ((1, 1), (1, -1), (-1, 1), (-1, -1), (0, 0))]
        inside = []
        for k, b in self.bodies.items():
            if k in (oid, container):
                continue
            lo, hi = self.engine.aabb(b)
            m = (lo + hi)[:2] / 2.0
            if np.all(m > lo_t[:2]) and np.all(m < hi_t[:2]):
                inside.append(m)
        if not inside:  # a corner first: the centre would leave no corner free of it
            return spots[0]
        return max(spots, key=lambda p: min(float(np.hypot(*(p - m))) for m in inside))

    def place(self, oid: str, place: str) -> StepOutcome:
        """Put `oid` down on the table at a place ("the left", …) and let go; `HERE`: right
        below where the hand holds it (picked up first when it is not held)."""
        if self.holding != oid:
            got = self.pick_up(oid)
            if got.outcome != SUCCESS:
                return got
        if place == HERE:
            lo, hi = self._aabb(oid)
            return self.place_at(oid, (lo + hi)[:2] / 2.0, "where it was held")
        d = np.asarray(DIRECTIONS.get(place, (0.0, 0.0)))
        return self.place_at(oid, np.asarray(WORKSPACE_CENTER) + PLACE_OFFSET * d,
                             f"the {place}")

    def place_at(self, oid: str, goal, name: str) -> StepOutcome:
        """Put the held `oid` down on the table with its centre at `goal` (x, y, world) and
        let go; `name` words the detail."""
        goal = np.asarray(goal, dtype=float)
        lo_o, hi_o = self._aabb(oid)
        T = self.robot.T_world_ee()
        release = T.copy()  # the object's centre, not the tool, over the goal
        release[:2, 3] = goal + T[:2, 3] - (lo_o + hi_o)[:2] / 2.0
        release[2, 3] = TABLE_TOP_Z + 0.01 + (T[2, 3] - lo_o[2])
        self._move_to(release, "place")
        self._open()
        lo, hi = self._aabb(oid)
        dist = float(np.hypot(*((lo + hi)[:2] / 2.0 - goal)))
        ok = dist < PLACE_TOL and lo[2] < TABLE_TOP_Z + 0.01
        return StepOutcome(SUCCESS if ok else "misplaced",
                           f"{oid} is {dist * 100:.1f} cm from {name}")

    def push(self, oid: str, place: str) -> StepOutcome:
        """Closed fingers behind the object, a straight push of `PUSH_DISTANCE` towards
        `place`."""
        if self.holding is not None:
            self.release(self.holding)
        self.go_aside()
        d = np.asarray(DIRECTIONS.get(place, DIRECTIONS["front"]), dtype=float)
        if not d.any():
            d = np.asarray(DIRECTIONS["front"])
        lo, hi = self._aabb(oid)
        c0 = (lo + hi) / 2.0
        radius = 0.5 * float(np.hypot(*(hi - lo)[:2]))
        start = top_down_pose(self.robot)
        start[:2, 3] = c0[:2] - d * (radius + 0.03)
        start[2, 3] = max(TABLE_TOP_Z + 0.025, lo[2] + 0.5 * (hi[2] - lo[2]))
        self.robot.command_gripper(0.0)
        wait(self.engine, 0.4)
        self._move_to(start, "push start")
        end = start.copy()
        end[:2, 3] += d * (PUSH_DISTANCE + 0.03)
        line = plan_line(self.kin, self.robot.q(), start, end, "push")
        follow(self.engine, self.robot, line, path_duration(self.kin, line) * 2.0)
        self._rise(0.12)
        lo1, hi1 = self._aabb(oid)
        moved = float(np.dot((lo1 + hi1)[:2] / 2.0 - c0[:2], d))
        return StepOutcome(SUCCESS if moved >= PUSH_MIN else "missed",
                           f"{oid} moved {moved * 100:.1f} cm {place}")

    def release(self, oid: str) -> StepOutcome:
        """Open the fingers where the hand is."""
        was = self.holding
        self._open()
        return StepOutcome(SUCCESS, f"released {oid}" if was == oid else "the hand is open")

    def _open(self) -> None:
        self.robot.command_gripper(GRIPPER_MAX_OPENING)
        wait(self.engine, OPEN_WAIT)
        self.holding = None
        self._rise(0.1)


def top_down_pose(robot: PandaBody) -> np.ndarray:
    """The tool pose of the home posture, top-down (a copy to move)."""
    T = robot.T_world_ee().copy()
    T[:3, :3] = R_WORLD_TOP_DOWN
    return T


def grasp_pose_of(rect5, depth: np.ndarray, camera: Camera):
    """The world grasp of a dataset rectangle (x, y, θ, w, h) on this observation."""
    from sim_grasp.robot.grasp_executor import ImageGrasp
    return grasp_pose(ImageGrasp.parse(rect_to_grasp(rect5)), depth, camera)
