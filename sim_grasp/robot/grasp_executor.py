"""A planar image grasp executed by the Panda: pixel + depth → world pose → motion → outcome.

The grasp `(x, y, θ, w)` is read in the observation the planner saw (docs/design.md conventions: θ
anticlockwise-positive in the image, `w` the opening in px at the object's top depth).  Its
centre pixel is back-projected through the camera's `K` and `T_world_cam` at the top depth under
the rectangle (the nearest surface between the jaws, so a mug's rim, not its inside), the width
is converted to metres at that depth, and the axis is turned into a top-down tool orientation.

Execution (Language-Grasp §4.2): pre-grasp above the object, a Cartesian descent with a
contact-force limit, close the force-limited gripper, lift `LIFT_HEIGHT`, hold `HOLD_TIME`.  The
outcome is `success` when the *referred* object is at least `LIFT_MIN` above where it was and
between both fingers (each in contact with it) throughout the hold, and no other object left the
table; otherwise one of `FAILURES`.  `execute_any` is the clutter-removal form: whichever object the
fingers hold counts.

Bad calls are refused before anything moves: a pose that is not a rigid transform (`ValueError`
naming `pose`), a body id the simulation does not hold (`ValueError` naming the argument); a
pose outside the arm's table-top reach (behind the robot, say) is the outcome `unreachable`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from sim_grasp.robot.engine import Engine
from sim_grasp.robot.motion import PlanningError, follow, path_duration, plan_line, solve_pose, wait
from sim_grasp.robot.panda import GRIPPER_MAX_OPENING, Q_HOME, PandaBody, PandaKinematics
from vlgrasp.core.geometry import backproject_pixels, make_transform, pixel_length_to_metres
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.grasps import GripperSpec
from vlgrasp.tabletop.scene import TABLE_HALF, TABLE_TOP_Z, WORKSPACE_CENTER

SUCCESS = "success"
# Outcomes of an executed grasp ...
FAILURES = ("ik_failed", "collision_on_approach", "missed", "wrong_object", "dropped",
            "unreachable", "slipped", "not_between_fingers")
# ... and of a trial that never got to execute one (bad input; the run goes on).
INPUT_FAILURES = ("invalid_grasp", "invalid_depth", "unknown_scene", "planner_error", "error")

# The tool frame goes to half the object's height (the widest part of a blob resting on the
# table; above it the squeeze would push the object down and out of the fingers), at least
# GRASP_DEPTH_MIN and at most GRASP_DEPTH_MAX below the top (the palm must clear the top).
GRASP_DEPTH_MIN = 0.015  # m
GRASP_DEPTH_MAX = 0.035  # m: the palm is 0.047 m above the tool frame
FINGERTIP_BELOW_EE = 0.011  # m: finger tips below `panda_grasptarget` (URDF finger mesh)
TABLE_CLEARANCE = 0.004  # m kept between the finger tips and the table
Z_MIN = TABLE_TOP_Z + FINGERTIP_BELOW_EE + TABLE_CLEARANCE
PRE_GRASP_HEIGHT = 0.12  # m above the grasp pose
LIFT_HEIGHT = 0.15  # m the hand rises after closing
LIFT_MIN = 0.10  # m the referred object must stay above its start during the hold
HOLD_TIME = 1.0  # s
HOLD_CHECK_EVERY = 0.05  # s between checks of the object during the hold
OPENING_MARGIN = 0.01  # m added to the grasp's opening before closing
CLOSE_TIME = 0.6  # s for the fingers to close (0.04 m per finger at 0.1 m/s, then squeeze)
EMPTY_OPENING = 0.002  # m: fingers closer than this hold nothing
CONTACT_FORCE_LIMIT = 10.0  # N of robot–world contact before the hand touches: a collision
OFF_TABLE = 0.02  # m: an object whose lowest point is this high has left the table
IN_HAND = 0.02  # m: a referred object raised this much was lifted, then dropped
# m from the base axis: the Panda's reach for top-down grasps near the table (its IK succeeds
# from about 0.25 m out to 0.76–0.79 m, depending on the angle; the arm's 0.855 m reach is from
# the shoulder, 0.333 m above the table).
REACH_XY = (0.25, 0.78)
MAX_TOP_Z = 0.35  # m: a "surface" higher than this above the table is not an object top
# m added to the finger pad's footprint: the finger body above the pad is wider and thicker
FINGER_FOOTPRINT_MARGIN = 0.01
FINGER_CONTACT = 0.002  # m: a finger this close to the object touches it (contacts flicker)
ORTHONORMAL_TOL = 1e-6  # of |RᵀR − I| and |det R − 1| for a pose's rotation


class TrialFailure(Exception):
    """A trial that ends before or during execution, with its `reason` and a `detail`."""

    def __init__(self, reason: str, detail: str):
        super().__init__(f"{reason}: {detail}")
        self.reason, self.detail = reason, detail


@dataclass(frozen=True)
class ImageGrasp:
    """A planner's grasp: centre (x, y) px, θ rad (anticlockwise in the image), width px."""

    x: float
    y: float
    theta: float
    width: float

    @classmethod
    def parse(cls, grasp) -> ImageGrasp:
        """From an `ImageGrasp`, a mapping with keys x, y, theta, width (others ignored), or a
        sequence (x, y, θ, w[, …]); raises `TrialFailure('invalid_grasp')` otherwise."""
        if isinstance(grasp, ImageGrasp):
            values = [grasp.x, grasp.y, grasp.theta, grasp.width]
        elif isinstance(grasp, Mapping):
            missing = [k for k in ("x", "y", "theta", "width") if k not in grasp]
            if missing:
                raise TrialFailure("invalid_grasp", f"grasp lacks {missing}")
            values = [grasp["x"], grasp["y"], grasp["theta"], grasp["width"]]
        elif isinstance(grasp, Sequence | np.ndarray) and len(grasp) >= 4:
            values = list(grasp[:4])
        else:
            raise TrialFailure("invalid_grasp", f"not a grasp: {grasp!r:.80}")
        try:
            x, y, theta, width = (float(v) for v in values)
        except (TypeError, ValueError) as e:
            raise TrialFailure("invalid_grasp", f"non-numeric grasp {values!r:.80}") from e
        if not np.all(np.isfinite([x, y, theta, width])) or width <= 0:
            raise TrialFailure("invalid_grasp", f"grasp {[x, y, theta, width]} is not finite "
                               "with a positive width")
        return cls(x, y, theta, width)

    def as_dict(self) -> dict:
        return {"x": self.x, "y": self.y, "theta": self.theta, "width": self.width}


@dataclass(frozen=True)
class GraspPose:
    """The grasp in the world: tool pose `T_world_grasp`, pre-grasp opening (m), the surface
    point under the grasp centre `p_world_top`, and the camera depth used (m)."""

    T_world_grasp: np.ndarray
    opening: float
    p_world_top: np.ndarray
    depth: float


def _grasp_frame_px(shape, grasp: ImageGrasp):
    """Every pixel's (along, across) offset from the grasp centre in the grasp's axes (px)."""
    h, w = shape
    v, u = np.mgrid[0:h, 0:w]
    axis = np.array([np.cos(grasp.theta), -np.sin(grasp.theta)])  # image (x, y_down)
    du, dv = u - grasp.x, v - grasp.y
    return du * axis[0] + dv * axis[1], -du * axis[1] + dv * axis[0]


def top_depth(depth: np.ndarray, grasp: ImageGrasp, jaw_px: float) -> float:
    """Smallest finite depth (nearest surface) inside the grasp rectangle (w × jaw px)."""
    along, across = _grasp_frame_px(depth.shape, grasp)
    inside = (np.abs(along) <= grasp.width / 2) & (np.abs(across) <= max(jaw_px, 1.0) / 2)
    values = depth[inside & np.isfinite(depth) & (depth > 0)]
    return float(values.min()) if values.size else float("nan")


def finger_floor(depth: np.ndarray, grasp: ImageGrasp, camera: Camera, opening_px: float,
                 thickness_px: float, jaw_px: float) -> float:
    """World z (m) of the highest surface under either open finger's footprint — the pads
    from `opening_px / 2` to `opening_px / 2 + thickness_px` out along the axis, `jaw_px`
    across — as its 95th percentile (a few noisy pixels do not lift the hand); −inf when no
    pixel there has a depth."""
    along, across = _grasp_frame_px(depth.shape, grasp)
    out = np.abs(along) - opening_px / 2
    under = (out >= 0) & (out <= thickness_px) & (np.abs(across) <= max(jaw_px, 1.0) / 2)
    under &= np.isfinite(depth) & (depth > 0)
    rows, cols = np.nonzero(under)
    if rows.size == 0:
        return float("-inf")
    uv = np.column_stack([cols, rows]).astype(np.float64)
    p_world = backproject_pixels(camera.K_array(), camera.T_array(), uv, depth[rows, cols])
    return float(np.percentile(p_world[:, 2], 95))


GRIPPER = GripperSpec()


def grasp_pose(grasp: ImageGrasp, depth: np.ndarray, camera: Camera,
               gripper: GripperSpec = GRIPPER) -> GraspPose:
    """The world grasp of an image grasp; raises `TrialFailure` with reason `invalid_grasp`
    (centre outside the image), `invalid_depth` (no finite depth there) or `unreachable`."""
    H, W = depth.shape
    col, row = int(round(grasp.x)), int(round(grasp.y))
    if not (0 <= col < W and 0 <= row < H):
        raise TrialFailure("invalid_grasp", f"centre ({grasp.x:.1f}, {grasp.y:.1f}) px is "
                           f"outside the {W}x{H} image")
    d_centre = float(depth[row, col])
    if not np.isfinite(d_centre) or d_centre <= 0:
        raise TrialFailure("invalid_depth", f"depth {d_centre} at pixel ({col}, {row})")
    K, T_world_cam = camera.K_array(), camera.T_array()
    jaw_px = gripper.jaw * K[0, 0] / d_centre
    d_top = min(d_centre, top_depth(depth, grasp, jaw_px))
    axis_px = np.array([np.cos(grasp.theta), -np.sin(grasp.theta)])
    uv = np.array([[grasp.x, grasp.y], [grasp.x + axis_px[0], grasp.y + axis_px[1]]])
    p_world = backproject_pixels(K, T_world_cam, uv, [d_top, d_top])  # (2, 3)
    p_world_top = p_world[0]
    _check_reachable(p_world_top)
    y_world = p_world[1] - p_world[0]
    y_world[2] = 0.0  # top-down grasp: the closing axis is horizontal
    if np.linalg.norm(y_world) < 1e-9:
        raise TrialFailure("invalid_grasp", "grasp axis is parallel to the view direction")
    y_world /= np.linalg.norm(y_world)
    if y_world[1] > 0:  # of ±axis, the one nearer the home pose's (world -y): less wrist turn
        y_world = -y_world
    z_world = np.array([0.0, 0.0, -1.0])
    R_world_grasp = np.column_stack([np.cross(y_world, z_world), y_world, z_world])
    p_grasp = p_world_top.copy()
    below_top = np.clip(0.5 * (p_world_top[2] - TABLE_TOP_Z), GRASP_DEPTH_MIN, GRASP_DEPTH_MAX)
    p_grasp[2] = max(p_world_top[2] - below_top, Z_MIN)
    width_m = float(pixel_length_to_metres(grasp.width, d_top, K[0, 0]))
    opening = float(min(width_m + OPENING_MARGIN, GRIPPER_MAX_OPENING))
    # In a pile the fingers may come down on a neighbour well above the table: stop the
    # finger tips above whatever lies under their pads, as long as GRASP_DEPTH_MIN of the
    # object stays between them (higher, no grasp is left: the pose stays, and collides).
    to_px = K[0, 0] / d_top
    floor = finger_floor(depth, grasp, camera, opening * to_px,
                         (gripper.finger_thickness + FINGER_FOOTPRINT_MARGIN) * to_px,
                         (gripper.jaw + FINGER_FOOTPRINT_MARGIN) * to_px)
    z_clear = floor + FINGERTIP_BELOW_EE + TABLE_CLEARANCE
    if z_clear <= p_world_top[2] - GRASP_DEPTH_MIN:
        p_grasp[2] = max(p_grasp[2], z_clear)
    return GraspPose(make_transform(R_world_grasp, p_grasp), opening, p_world_top, d_top)


def _check_reachable(p_world: np.ndarray) -> None:
    """`TrialFailure('unreachable')` for a point outside the table-top the arm reaches."""
    r = float(np.hypot(p_world[0], p_world[1]))
    on_table = (abs(p_world[0] - WORKSPACE_CENTER[0]) <= TABLE_HALF[0]
                and abs(p_world[1] - WORKSPACE_CENTER[1]) <= TABLE_HALF[1])
    if not (REACH_XY[0] <= r <= REACH_XY[1]) or not on_table or p_world[2] > MAX_TOP_Z:
        raise TrialFailure("unreachable", f"grasp point {np.round(p_world, 3).tolist()} m is "
                           "outside the reachable table-top")


def check_pose(T_world_grasp: np.ndarray, what: str = "pose") -> np.ndarray:
    """`T_world_grasp` as a (4, 4) float array; `ValueError` naming `what` unless it is a finite
    rigid transform (orthonormal rotation with det +1, last row 0 0 0 1)."""
    T = np.asarray(T_world_grasp, dtype=np.float64)
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        raise ValueError(f"{what}: T_world_grasp must be a finite 4x4 transform, "
                         f"got shape {T.shape}")
    R = T[:3, :3]
    err = max(float(np.abs(R.T @ R - np.eye(3)).max()), abs(float(np.linalg.det(R)) - 1.0))
    if err > ORTHONORMAL_TOL or not np.allclose(T[3], [0, 0, 0, 1]):
        raise ValueError(f"{what}: T_world_grasp's rotation is not orthonormal with det +1 "
                         f"(error {err:.2g}) or its last row is not 0 0 0 1")
    return T


@dataclass
class Execution:
    """What happened: `outcome` (`success` or a reason), a `detail`, the referred object's
    rise at the end (m), the fingers' opening after closing (m) and simulated seconds;
    `held` is the body the fingers held through the hold (None unless `success`)."""

    outcome: str
    detail: str
    lift_m: float
    grip_opening: float
    sim_s: float
    held: int | None = None


class GraspExecutor:
    """Runs grasps on one robot in one scene; `target` and `others` are PyBullet body ids."""

    def __init__(self, engine: Engine, robot: PandaBody, kin: PandaKinematics):
        self.engine, self.robot, self.kin = engine, robot, kin
        self.names: dict[int, str] = {}

    def execute(self, pose: GraspPose, target: int, others: list[int],
                names: dict[int, str] | None = None) -> Execution:
        """Plan every motion first (IK), then move; never raises for a physical outcome.

        `names` (body → object id) only words the outcome's detail.  Raises `ValueError` for a
        pose that is not a rigid transform or a body id the simulation does not hold.
        """
        return self._run(pose, [target], [target, *others], names, exclusive=True)

    def execute_any(self, pose: GraspPose, bodies: list[int],
                    names: dict[int, str] | None = None) -> Execution:
        """As `execute`, but whichever one of `bodies` the fingers lift and hold is a success
        (vgn's clutter removal); `Execution.held` names it, `lift_m` is its rise.  Others
        raised with it (one resting on it) do not fail the grasp."""
        return self._run(pose, list(bodies), list(bodies), names, exclusive=False)

    def _run(self, pose: GraspPose, candidates: list[int], bodies: list[int],
             names: dict[int, str] | None, exclusive: bool) -> Execution:
        T_world_grasp = check_pose(pose.T_world_grasp, "pose")
        self._check_bodies(bodies)
        self.names = names or {}
        start = self.engine.t
        z0 = {b: self.engine.body_position(b)[2] for b in bodies}
        try:
            _check_reachable(T_world_grasp[:3, 3])
        except TrialFailure as e:
            return Execution(e.reason, e.detail, 0.0, self.robot.opening(), 0.0)
        try:
            q_pre, approach, lift = self._plan(pose)
        except PlanningError as e:
            return Execution(e.reason, e.detail, 0.0, self.robot.opening(), 0.0)
        self.robot.command_gripper(pose.opening)
        transit = [self.robot.q(), q_pre]
        moves = [("pre-grasp", transit), ("approach", approach)]
        for what, path in moves:
            result = follow(self.engine, self.robot, path, path_duration(self.kin, path),
                            monitor=self._collision)
            if result.stopped or not result.arrived:
                why = result.stopped or "the arm did not arrive"
                return self._end("collision_on_approach", f"{what}: {why}", candidates, z0,
                                 start)
        self.robot.command_gripper(0.0)
        wait(self.engine, CLOSE_TIME)
        grip = self.robot.opening()
        if grip < EMPTY_OPENING:
            return self._end("missed", f"fingers closed to {grip * 1000:.1f} mm", candidates,
                             z0, start)
        gripped = [b for b in candidates if self._between_fingers(b)]
        follow(self.engine, self.robot, lift, path_duration(self.kin, lift))
        risen = [b for b in candidates if self._rise(b, z0) >= LIFT_MIN]
        body = max(risen, key=lambda b: self._rise(b, z0)) if risen else candidates[0]
        if risen:
            held = wait(self.engine, HOLD_TIME, every=HOLD_CHECK_EVERY,
                        monitor=lambda: self._hold_check(body, z0))
        else:
            held = "low"
        return self._classify(held, body, gripped, bodies if exclusive else [body], z0, start)

    def _check_bodies(self, bodies: list[int]) -> None:
        """`ValueError` naming a body id that is not in this simulation (or is the robot)."""
        known = self.engine.bodies()
        for b in bodies:
            if not isinstance(b, int | np.integer) or int(b) not in known \
                    or int(b) == self.robot.body:
                raise ValueError(f"body id {b!r} (target or others) is not an object of this "
                                 f"simulation (its bodies: {sorted(known)}, robot "
                                 f"{self.robot.body})")

    def _between_fingers(self, body: int) -> bool:
        """Both finger links within `FINGER_CONTACT` of `body`."""
        return all(self.engine.within(self.robot.body, body, FINGER_CONTACT, f)
                   for f in self.robot.fingers)

    def _hold_check(self, body: int, z0: dict) -> str | None:
        if self._rise(body, z0) < LIFT_MIN:
            return "low"
        return None if self._between_fingers(body) else "not_between_fingers"

    def _plan(self, pose: GraspPose):
        """(q_pre, approach path, lift path); the hand turned by π about its axis (the same
        grasp for a symmetric gripper) is tried when the first orientation has no plan."""
        T_grasp_turned = make_transform(np.diag([-1.0, -1.0, 1.0]), np.zeros(3))  # Rz(π)
        try:
            return self._plan_for(pose.T_world_grasp)
        except PlanningError:
            return self._plan_for(pose.T_world_grasp @ T_grasp_turned)

    def _plan_for(self, T_world_grasp: np.ndarray):
        T_world_pre = T_world_grasp.copy()
        T_world_pre[2, 3] += PRE_GRASP_HEIGHT
        T_world_lift = T_world_grasp.copy()
        T_world_lift[2, 3] += LIFT_HEIGHT
        q_pre = solve_pose(self.kin, T_world_pre, Q_HOME, "pre-grasp")
        approach = plan_line(self.kin, q_pre, T_world_pre, T_world_grasp, "approach")
        lift = plan_line(self.kin, approach[-1], T_world_grasp, T_world_lift, "lift")
        return q_pre, approach, lift

    def _collision(self) -> str | None:
        """A contact-force limit on the arm and hand (not the fixed base)."""
        force = sum(c.normal_force for c in self.engine.contacts(self.robot.body)
                    if c.b != self.robot.body and c.link_a >= 0)
        return f"contact force {force:.1f} N" if force > CONTACT_FORCE_LIMIT else None

    def _rise(self, body: int, z0: dict) -> float:
        return float(self.engine.body_position(body)[2] - z0[body])

    def _end(self, outcome, detail, candidates, z0, start) -> Execution:
        rise = max(self._rise(b, z0) for b in candidates)
        return Execution(outcome, detail, rise, self.robot.opening(), self.engine.t - start)

    def _classify(self, held: str | None, body: int, gripped: list[int], bodies: list[int],
                  z0: dict, start: float) -> Execution:
        """The outcome after the hold: `held` is None when `body` stayed up between both
        fingers, else why not; `gripped` were between both fingers after closing."""
        rise = self._rise(body, z0)
        lifted_others = [b for b in bodies if b != body
                         and self.engine.aabb(b)[0][2] > TABLE_TOP_Z + OFF_TABLE]
        name = self.names.get(body, f"body {body}")
        if lifted_others:
            lifted = ", ".join(self.names.get(b, f"body {b}") for b in lifted_others)
            outcome, detail = "wrong_object", f"{lifted} left the table"
        elif held is None:
            return Execution(SUCCESS, f"lifted {rise * 100:.1f} cm and held {HOLD_TIME:g} s "
                             "between both fingers", rise, self.robot.opening(),
                             self.engine.t - start, held=body)
        elif held == "not_between_fingers":
            outcome, detail = held, (f"{name} rose {rise * 100:.1f} cm but was not held "
                                     "between both fingers")
        elif rise >= IN_HAND:
            outcome, detail = "dropped", f"object fell back to {rise * 100:.1f} cm"
        elif gripped:
            names = ", ".join(self.names.get(b, f"body {b}") for b in gripped)
            outcome, detail = "slipped", (f"{names} was between both fingers after closing "
                                          "and slipped out during the lift")
        else:
            outcome, detail = "missed", "the referred object was not lifted"
        return Execution(outcome, detail, rise, self.robot.opening(), self.engine.t - start)


def rect_to_grasp(rect5) -> dict:
    """A dataset rectangle (x, y, θ, w, h) → the planners' grasp mapping."""
    x, y, theta, w, _ = (float(v) for v in rect5)
    return {"x": x, "y": y, "theta": theta, "width": w, "quality": 1.0}
