"""A camera on the Panda's wrist (Language-Grasp used a wrist-mounted RealSense): the trial's
scene seen from the hand at a pre-grasp observation pose.

The camera is fixed in the tool frame (`panda_grasptarget`, "ee"): `T_EE_CAM` is a translation
only — `WRIST_OFFSET` m beside the hand along the tool's x, `WRIST_ABOVE` m above the grasp
point — so the optical axis is the tool's approach axis.  With the tool pointing straight down
in its home orientation (`primitives.R_WORLD_TOP_DOWN`) the camera's axes are those of the
dataset camera (image right = world −y, image down = world −x), so only the height and a small
offset differ from the fixed view the model was trained on.  Intrinsics are the dataset's
(224², 45° vertical field of view).

`wrist_view(ctx, robot, scene, height)` moves the arm (position control, the real motion) to
the pose that puts the camera `height` m above the workspace centre, renders the RGB-D image
where PyBullet has the camera, and returns the scene as the planner sees it: that image, its
labels, the referred object's labelled grasps re-found in it (for the oracle), and the camera
the robot *believes* — its Pinocchio forward kinematics of the measured joints composed with
`T_EE_CAM` — through which the planner's pixel grasp is back-projected.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from sim_grasp.robot.motion import follow, path_duration, solve_pose
from sim_grasp.robot.panda import T_WORLD_BASE, PandaBody
from sim_grasp.scenes.trial_scene import TRIAL_CAMERA, TrialScene
from sim_grasp.teaching.primitives import R_WORLD_TOP_DOWN
from vlgrasp.core.geometry import invert_transform, make_transform
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.generate import points_world
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.tabletop.scene import TABLE_TOP_Z, WORKSPACE_CENTER

WRIST_OFFSET = 0.07  # m beside the tool axis (tool x): clear of the hand's body
WRIST_ABOVE = 0.12  # m above the grasp point along the tool axis (level with the hand)
T_EE_CAM = make_transform(np.eye(3), np.array([WRIST_OFFSET, 0.0, -WRIST_ABOVE]))
DEFAULT_HEIGHT = 0.6  # m of the camera above the table at the observation pose
HEIGHT_RANGE = (0.35, 0.75)  # m the arm reaches top-down above the workspace centre
VIEWS = ("fixed", "wrist")


def check_height(height: float) -> float:
    """`height` if the observation pose is within `HEIGHT_RANGE`; `ValueError` otherwise."""
    lo, hi = HEIGHT_RANGE
    if not lo <= height <= hi:
        raise ValueError(f"wrist camera height must be within [{lo}, {hi}] m, got {height}")
    return float(height)


def observation_pose(height: float = DEFAULT_HEIGHT) -> np.ndarray:
    """T_world_ee (4, 4) that puts the wrist camera `height` m above the workspace centre,
    looking straight down."""
    T_world_cam = make_transform(R_WORLD_TOP_DOWN,
                                 np.array([*WORKSPACE_CENTER, TABLE_TOP_Z + height]))
    return T_world_cam @ invert_transform(T_EE_CAM)


def wrist_camera(T_world_ee: np.ndarray) -> Camera:
    """The wrist camera (dataset intrinsics) with the tool at `T_world_ee`."""
    base = TRIAL_CAMERA.camera()
    T_world_cam = np.asarray(T_world_ee, float) @ T_EE_CAM
    return Camera(base.width, base.height, base.K, T_world_cam.tolist())


def wrist_view(ctx, robot: PandaBody, scene: TrialScene,
               height: float = DEFAULT_HEIGHT) -> TrialScene:
    """Move to the observation pose and return `scene` as the wrist camera sees it (see the
    module docstring).  Raises `sim_grasp.robot.motion.PlanningError` when the pose has no IK."""
    T_world_obs = observation_pose(check_height(height))
    q_obs = solve_pose(ctx.kin, T_world_obs, robot.q(), "wrist observation pose")
    path = [robot.q(), q_obs]
    follow(ctx.engine, robot, path, path_duration(ctx.kin, path))
    seen = wrist_camera(robot.T_world_ee())  # where the camera is (PyBullet)
    believed = wrist_camera(T_WORLD_BASE @ ctx.kin.fk(robot.q()))  # where the robot thinks
    rgb, depth, labels = ctx.table.render(seen)
    found = sample_grasps(points_world(seen, depth), labels, scene.target, seen,
                          np.random.default_rng(0)).positive
    return replace(scene, camera=believed, rgb=rgb, depth=depth, labels=labels,
                   grasps=found if len(found) else scene.grasps[:0])


def label_bbox(labels: np.ndarray, index: int) -> list[float] | None:
    """[x, y, w, h] (px) of the pixels labelled `index`; None when none are."""
    ys, xs = np.nonzero(labels == index)
    if len(xs) == 0:
        return None
    return [float(xs.min()), float(ys.min()), float(xs.max() - xs.min() + 1),
            float(ys.max() - ys.min() + 1)]
