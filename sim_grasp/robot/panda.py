"""The Franka Panda: Pinocchio kinematics (FK, Jacobian, IK) and the PyBullet body it drives.

Both are built from the same `pybullet_data/franka_panda/panda.urdf`.  Pinocchio gets the
kinematic tree only (no geometry: the URDF's mesh paths are `package://` URLs), reduced to the
seven arm joints with the fingers locked; the tool frame is the URDF's `panda_grasptarget`, a
fixed frame 0.105 m below the hand between the finger pads, with z along the approach and y
along the fingers' closing axis.

Frames: `world` (the table scene's), `base` (the robot's `panda_link0`, at `ROBOT_BASE` with the
world's axes), `ee` (= `panda_grasptarget`).  Kinematics speak in the base frame; the PyBullet
body and the executor in the world frame, through `T_world_base`.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import pybullet_data

from sim_grasp.robot.engine import Engine
from vlgrasp.core.geometry import make_transform, quat_to_matrix
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import ROBOT_BASE

PANDA_URDF = os.path.join(pybullet_data.getDataPath(), "franka_panda", "panda.urdf")
ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
EE_FRAME = "panda_grasptarget"
# Hand pointing down, fingers closing along world y: the usual "ready" pose of the Panda.
Q_HOME = np.array([0.0, -0.35, 0.0, -2.3, 0.0, 1.95, np.pi / 4])
T_WORLD_BASE = make_transform(np.eye(3), ROBOT_BASE)

# Damped-least-squares IK (pinocchio examples/inverse-kinematics.py, with a posture task in the
# null space that keeps the elbow and the wrist away from their limits).
IK_POS_TOL = 1e-4  # m: converged when the position error is below this ...
IK_ROT_TOL = 1e-3  # rad: ... and the orientation error below this
IK_MAX_ITERS = 300
IK_DAMPING = 1e-4  # λ² of (J Jᵀ + λ² I)
IK_STEP = 1.0  # fraction of the Gauss-Newton step taken per iteration
IK_MAX_JOINT_STEP = 0.3  # rad per iteration: no overshoot from far seeds
IK_POSTURE_GAIN = 0.05  # pull towards Q_HOME inside the null space of the tool task
IK_RESTARTS = 4  # extra seeds (home, then seeded random) when the given seed fails
LIMIT_MARGIN = 0.01  # rad kept clear of every joint limit


@dataclass(frozen=True)
class IKResult:
    """An IK answer: `success` is True only when `q` reaches the target within tolerance and
    inside the joint limits; otherwise `q` is the best attempt and must not be executed."""

    q: np.ndarray  # (7,)
    success: bool
    position_error: float  # m
    rotation_error: float  # rad
    iterations: int


def rotation_angle(R_a_b: np.ndarray) -> float:
    """Angle (rad) of a rotation matrix, robust near 0 and π."""
    c = np.clip((np.trace(R_a_b) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.arccos(c))


class PandaKinematics:
    """Pinocchio model and data of the arm (7 joints, fingers locked) with its tool frame."""

    def __init__(self, urdf: str = PANDA_URDF):
        full = pin.buildModelFromUrdf(urdf)
        locked = [full.getJointId(name) for name in FINGER_JOINTS]
        self.model = pin.buildReducedModel(full, locked, pin.neutral(full))
        self.data = self.model.createData()
        self.ee = self.model.getFrameId(EE_FRAME)
        self.lower = self.model.lowerPositionLimit.copy()  # (7,) rad
        self.upper = self.model.upperPositionLimit.copy()
        self.velocity_limit = self.model.velocityLimit.copy()  # (7,) rad/s
        self.effort_limit = self.model.effortLimit.copy()  # (7,) N·m

    def fk(self, q: np.ndarray) -> np.ndarray:
        """`T_base_ee` (4, 4) of joint angles `q` (7,)."""
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=np.float64))
        return self.data.oMf[self.ee].homogeneous.copy()

    def jacobian(self, q: np.ndarray) -> np.ndarray:
        """(6, 7) geometric Jacobian of the tool frame: rows (v, ω) in base-aligned axes at the
        tool's origin."""
        q = np.asarray(q, dtype=np.float64)
        pin.computeJointJacobians(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return pin.getFrameJacobian(self.model, self.data, self.ee,
                                    pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).copy()

    def within_limits(self, q: np.ndarray) -> bool:
        return bool(np.all(q >= self.lower - 1e-9) and np.all(q <= self.upper + 1e-9))

    def ik(self, T_base_target: np.ndarray, q_seed: np.ndarray | None = None,
           rng_seed: int = 0) -> IKResult:
        """Joint angles that put the tool frame at `T_base_target` (4, 4).

        Starts from `q_seed` (default `Q_HOME`); when that fails, from `Q_HOME` and then from
        `IK_RESTARTS` random in-limit seeds drawn from `rng_seed` (deterministic).  The answer
        with the smallest error is returned; `success` says whether it is within
        `IK_POS_TOL` / `IK_ROT_TOL` — a pose outside the workspace gives `success=False`.
        """
        target = pin.SE3(np.asarray(T_base_target, dtype=np.float64))
        rng = np.random.default_rng(rng_seed)
        seeds = [Q_HOME if q_seed is None else np.asarray(q_seed, dtype=np.float64), Q_HOME]
        lo, hi = self.lower + LIMIT_MARGIN, self.upper - LIMIT_MARGIN
        seeds += [rng.uniform(lo, hi) for _ in range(IK_RESTARTS)]
        best: IKResult | None = None
        for seed in seeds:
            result = self._solve(target, seed)
            if result.success:
                return result
            if best is None or result.position_error < best.position_error:
                best = result
        assert best is not None
        return best

    def _solve(self, target: pin.SE3, q0: np.ndarray) -> IKResult:
        """One damped-least-squares run from `q0`, clamped to the joint limits each step."""
        lo, hi = self.lower + LIMIT_MARGIN, self.upper - LIMIT_MARGIN
        q = np.clip(q0, lo, hi)
        eye6 = np.eye(6)
        for it in range(IK_MAX_ITERS):
            pin.framesForwardKinematics(self.model, self.data, q)
            current = self.data.oMf[self.ee]
            pos_err = float(np.linalg.norm(target.translation - current.translation))
            rot_err = rotation_angle(current.rotation.T @ target.rotation)
            if pos_err < IK_POS_TOL and rot_err < IK_ROT_TOL:
                return IKResult(q.copy(), self.within_limits(q), pos_err, rot_err, it)
            # Error of the tool frame in its own axes, and the matching Jacobian.
            current_T_target = current.actInv(target)
            err = pin.log6(current_T_target).vector  # (6,)
            J = pin.computeFrameJacobian(self.model, self.data, q, self.ee,
                                         pin.ReferenceFrame.LOCAL)  # (6, 7)
            J = pin.Jlog6(current_T_target) @ J
            JJt = J @ J.T + IK_DAMPING * eye6
            J_pinv = J.T @ np.linalg.inv(JJt)  # (7, 6)
            dq = IK_STEP * (J_pinv @ err)
            dq += (np.eye(7) - J_pinv @ J) @ (IK_POSTURE_GAIN * (Q_HOME - q))
            dq *= min(1.0, IK_MAX_JOINT_STEP / max(np.abs(dq).max(), 1e-12))
            q = np.clip(q + dq, lo, hi)
        pin.framesForwardKinematics(self.model, self.data, q)
        current = self.data.oMf[self.ee]
        pos_err = float(np.linalg.norm(target.translation - current.translation))
        rot_err = rotation_angle(current.rotation.T @ target.rotation)
        return IKResult(q.copy(), False, pos_err, rot_err, IK_MAX_ITERS)


# ------------------------------------------------------------------------------ PyBullet body
ARM_GAIN = 0.3  # PyBullet position-control gain (the velocity constraint's kp)
GRIPPER_MAX_OPENING = 0.08  # m between the finger pads (0.04 per finger)
GRIPPER_FORCE = 20.0  # N per finger: the URDF's effort limit of the finger joints
GRIPPER_SPEED = 0.1  # m/s per finger (below the URDF's 0.2 m/s limit)
GEAR_FORCE = 50.0  # N the finger-coupling constraint may apply (the URDF's `mimic`)


class PandaBody:
    """The Panda in a PyBullet world: position-controlled arm, force-limited parallel gripper.

    Joint targets are tracked with PyBullet's position motors under the URDF's velocity and
    effort limits (2.175 / 2.61 rad/s, 87 / 12 N·m); the two fingers are coupled by a gear
    constraint, as the real hand's single motor couples them, and each pushes with at most
    `GRIPPER_FORCE`.
    """

    def __init__(self, engine: Engine, kinematics: PandaKinematics, q: np.ndarray = Q_HOME):
        self.engine = engine
        self.kin = kinematics
        c = engine.client
        flags = pb.URDF_ENABLE_CACHED_GRAPHICS_SHAPES
        self.body = pb.loadURDF(PANDA_URDF, ROBOT_BASE, useFixedBase=True, flags=flags,
                                physicsClientId=c)
        names = {pb.getJointInfo(self.body, j, physicsClientId=c)[1].decode(): j
                 for j in range(pb.getNumJoints(self.body, physicsClientId=c))}
        self.arm = [names[n] for n in ARM_JOINTS]
        self.fingers = [names[n] for n in FINGER_JOINTS]
        self.ee_link = names["panda_grasptarget_hand"]  # a fixed joint's child link = its index
        gear = pb.createConstraint(self.body, self.fingers[0], self.body, self.fingers[1],
                                   pb.JOINT_GEAR, [1, 0, 0], [0, 0, 0], [0, 0, 0],
                                   physicsClientId=c)
        pb.changeConstraint(gear, gearRatio=-1, erp=0.1, maxForce=GEAR_FORCE, physicsClientId=c)
        self.reset(q, GRIPPER_MAX_OPENING)

    def reset(self, q: np.ndarray, opening: float) -> None:
        """Teleport to joint angles `q` (7,) with the gripper `opening` m, targets the same."""
        c = self.engine.client
        for j, qj in zip(self.arm, q, strict=True):
            pb.resetJointState(self.body, j, float(qj), 0.0, physicsClientId=c)
        for j in self.fingers:
            pb.resetJointState(self.body, j, opening / 2.0, 0.0, physicsClientId=c)
        self.command_arm(q)
        self.command_gripper(opening)

    def q(self) -> np.ndarray:
        """Measured arm joint angles (7,)."""
        states = pb.getJointStates(self.body, self.arm, physicsClientId=self.engine.client)
        return np.array([s[0] for s in states])

    def opening(self) -> float:
        """Measured distance between the finger pads (m)."""
        states = pb.getJointStates(self.body, self.fingers, physicsClientId=self.engine.client)
        return float(states[0][0] + states[1][0])

    def command_arm(self, q_target: np.ndarray) -> None:
        """Joint position targets (7,), clamped to the limits, tracked under the URDF limits."""
        q_target = np.clip(q_target, self.kin.lower, self.kin.upper)
        for k, j in enumerate(self.arm):
            pb.setJointMotorControl2(
                self.body, j, pb.POSITION_CONTROL, targetPosition=float(q_target[k]),
                positionGain=ARM_GAIN, force=float(self.kin.effort_limit[k]),
                maxVelocity=float(self.kin.velocity_limit[k]),
                physicsClientId=self.engine.client)

    def command_gripper(self, opening: float) -> None:
        """Drive the fingers towards `opening` m (0 closes) with at most `GRIPPER_FORCE` each."""
        half = float(np.clip(opening, 0.0, GRIPPER_MAX_OPENING)) / 2.0
        for j in self.fingers:
            pb.setJointMotorControl2(self.body, j, pb.POSITION_CONTROL, targetPosition=half,
                                     force=GRIPPER_FORCE, maxVelocity=GRIPPER_SPEED,
                                     physicsClientId=self.engine.client)

    def T_world_ee(self) -> np.ndarray:
        """The tool frame (`panda_grasptarget`) as PyBullet computes it, (4, 4) world."""
        state = pb.getLinkState(self.body, self.ee_link, computeForwardKinematics=True,
                                physicsClientId=self.engine.client)
        return make_transform(quat_to_matrix(state[5]), state[4])
