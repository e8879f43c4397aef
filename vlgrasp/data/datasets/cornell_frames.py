"""The frames of Cornell point clouds: robot base, and the camera of the synthetic export.

Cornell's README says the point-cloud coordinates are "relative to the base of the robot": a
right-handed robot-base frame with x forward, in millimetres — not the camera's frame. A real
point of ``pcd0100.txt`` is ``1924.064 -647.111 -119.4176``: 1.92 m forward, 0.12 m below the
base. Cornell does not publish its camera's pose in that frame, so a camera-frame (planar) depth
of a real Cornell file needs a ``T_robot_cam`` the user measured; the range depth of
GR-ConvNet's ``d.tiff`` needs none (it is the distance of each point from the robot-base
origin, whatever the camera).

The synthetic export (``python -m vlgrasp.data.synthetic``) has a fixed camera, documented
here. Its world frame is the robot-base frame (base at the origin, x forward, y to the robot's
left, z up, the table top at z = 0), and its Cornell camera looks straight down from 0.55 m above
the workspace centre ``(0.5, 0, 0)`` with image up along robot +x::

    T_robot_cam = [[ 0, -1,  0, 0.50],     x_cam (image right) = -y_robot
                   [-1,  0,  0, 0.00],     y_cam (image down)  = -x_robot
                   [ 0,  0, -1, 0.55],     z_cam (optical axis) = -z_robot
                   [ 0,  0,  0, 1   ]]

so a table point's planar depth (its camera z) is ``0.55 - z_robot`` metres.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.core.geometry import invert_transform, look_at_transform

__all__ = ["SYNTHETIC_CAMERA_EYE", "SYNTHETIC_CAMERA_TARGET", "SYNTHETIC_CAMERA_UP",
           "SYNTHETIC_FOV_Y_DEG", "SYNTHETIC_T_ROBOT_CAM", "check_transform", "points_in_camera"]

# The synthetic Cornell camera in the robot-base frame (metres): eye, target, image-up.
SYNTHETIC_CAMERA_EYE = (0.5, 0.0, 0.55)
SYNTHETIC_CAMERA_TARGET = (0.5, 0.0, 0.0)
SYNTHETIC_CAMERA_UP = (1.0, 0.0, 0.0)
SYNTHETIC_FOV_Y_DEG = 40.0
SYNTHETIC_T_ROBOT_CAM = look_at_transform(SYNTHETIC_CAMERA_EYE, SYNTHETIC_CAMERA_TARGET,
                                          SYNTHETIC_CAMERA_UP)
SYNTHETIC_T_ROBOT_CAM.setflags(write=False)


def check_transform(T_robot_cam, name: str = "T_robot_cam") -> np.ndarray:
    """``T_robot_cam`` as a float64 (4, 4) rigid transform; ValueError naming ``name`` when it
    is not 4x4, not finite, its last row is not ``0 0 0 1`` or its rotation is not a rotation."""
    T = np.asarray(T_robot_cam, dtype=np.float64)
    if T.shape != (4, 4) or not np.isfinite(T).all():
        raise ValueError(f"{name} must be a finite 4x4 matrix, got shape {T.shape}")
    R = T[:3, :3]
    if (not np.allclose(T[3], [0, 0, 0, 1]) or not np.allclose(R.T @ R, np.eye(3), atol=1e-6)
            or np.linalg.det(R) < 0):
        raise ValueError(f"{name} must be a rigid transform (rotation, translation, last row "
                         f"0 0 0 1), got {T.tolist()}")
    return T


def points_in_camera(T_robot_cam, p_robot: np.ndarray) -> np.ndarray:
    """Robot-base-frame points ``(N, 3)`` → the same points in the camera frame (same unit)."""
    T_cam_robot = invert_transform(check_transform(T_robot_cam))
    p = np.asarray(p_robot, dtype=np.float64).reshape(-1, 3)
    return p @ T_cam_robot[:3, :3].T + T_cam_robot[:3, 3]
