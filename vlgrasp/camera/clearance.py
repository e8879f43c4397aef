"""The gripper clearance check on a real camera frame, with no camera pose given.

The simulator's planners know the camera's pose to the table; a real frame comes with its
intrinsics only.  The table is the frame's supporting plane (`vlgrasp.data.support_plane`:
fitted from the depth), which gives a table frame (`plane_frame`: world z up, z = 0 on the
table) in which `vlgrasp.data.grasp.clearance` sweeps the Panda hand's volumes down to each
grasp, as it does in simulation.  Frames: grasps in the frame's image px; ``T_world_cam`` from
the camera (OpenCV) to the fitted table frame.
"""

from __future__ import annotations

import numpy as np

from vlgrasp.camera.intrinsics import Intrinsics
from vlgrasp.data.grasp.clearance import clearance, prepare_view
from vlgrasp.data.support_plane import fit_support_plane, plane_frame
from vlgrasp.data.transforms import inpaint_depth

__all__ = ["frame_clearance", "table_pose"]


def table_pose(depth_m: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """``T_world_cam`` (4, 4) of the frame's fitted table (`plane_frame`) from its (H, W)
    depth in metres (holes allowed: filled for the fit only)."""
    filled, _ = inpaint_depth(depth_m)
    return plane_frame(fit_support_plane(filled), intrinsics.K)


def frame_clearance(depth_m: np.ndarray, intrinsics: Intrinsics, grasps: list[dict]
                    ) -> list[dict]:
    """Per grasp {x, y, theta, width} (frame px): ``clearance_mm`` (the hand's least vertical
    clearance; None where no pose can be placed), ``collides`` (clearance < 0 or no pose)
    and ``limit`` (the hand volume with the least clearance).  Same order as ``grasps``."""
    if not grasps:
        return []
    T_world_cam = table_pose(depth_m, intrinsics)
    view = prepare_view(depth_m, intrinsics.K, T_world_cam)
    rows = np.array([[g["x"], g["y"], g["theta"], g["width"]] for g in grasps], np.float64)
    c = clearance(view, rows)  # (N,) each
    return [{"clearance_mm": round(float(mm), 1) if np.isfinite(mm) else None,
             "collides": bool(hit), "limit": str(limit)}
            for mm, hit, limit in zip(c.clearance_mm, c.collides, c.limit, strict=True)]
