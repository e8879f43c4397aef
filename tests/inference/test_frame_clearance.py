"""The clearance check on a camera frame with no pose given: a tilted camera's hand-made depth of
a table with boxes on it, checked in the table frame fitted from the depth alone, gives the
verdicts the check gives with the camera's true pose."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.camera.clearance import frame_clearance, table_pose
from vlgrasp.camera.intrinsics import Intrinsics
from vlgrasp.core.geometry import (
    intrinsics_from_fov,
    look_at_transform,
    project_points,
    transform_points,
)
from vlgrasp.data.grasp.clearance import clearance, prepare_view

SIZE = 240
K = intrinsics_from_fov(SIZE, SIZE, 45.0)
T_WORLD_CAM = look_at_transform((0.44, -0.06, 0.72), (0.50, 0.0, 0.0), (1.0, 0.0, 0.0))  # ~7° tilt
INTRINSICS = Intrinsics(K[0, 0], K[1, 1], K[0, 2], K[1, 2])
TARGET = (0.48, 0.52, -0.03, 0.03, 0.05)  # boxes: x0, x1, y0, y1, top (m, on the table z = 0)
BESIDE = (0.525, 0.56, -0.03, 0.03, 0.05)  # where a finger closing along x comes down


def render(boxes) -> np.ndarray:
    """(SIZE, SIZE) depth (m along the optical axis) of the table and the boxes' tops: each
    pixel's ray meets the nearest of the planes z = top (inside its box) and z = 0."""
    v, u = np.mgrid[0:SIZE, 0:SIZE]
    rays_cam = np.linalg.inv(K) @ np.stack([u.ravel(), v.ravel(), np.ones(u.size)])  # (3, N)
    R, eye = T_WORLD_CAM[:3, :3], T_WORLD_CAM[:3, 3]
    rays = R @ rays_cam  # (3, N) world, z_cam = 1
    depth = (0.0 - eye[2]) / rays[2]  # the table
    for x0, x1, y0, y1, top in boxes:
        t = (top - eye[2]) / rays[2]
        x, y = eye[0] + t * rays[0], eye[1] + t * rays[1]
        inside = (x >= x0) & (x <= x1) & (y >= y0) & (y <= y1)
        depth = np.where(inside & (t < depth), t, depth)
    return depth.reshape(SIZE, SIZE)


def image_grasp(x: float, y: float, axis_deg: float, width_m: float, top: float) -> dict:
    """The frame-pixel grasp {x, y, theta, width} of a top-down grasp at world (x, y)."""
    a = np.deg2rad(axis_deg)
    half = np.array([np.cos(a), np.sin(a), 0.0]) * width_m / 2
    c = np.array([x, y, top])
    uv, _ = project_points(K, T_WORLD_CAM, np.stack([c - half, c + half]))
    centre, _ = project_points(K, T_WORLD_CAM, c[None])
    d = uv[1] - uv[0]
    theta = (np.arctan2(-d[1], d[0]) + np.pi / 2) % np.pi - np.pi / 2
    return {"x": float(centre[0, 0]), "y": float(centre[0, 1]), "theta": float(theta),
            "width": float(np.hypot(*d))}


DEPTH = render([TARGET, BESIDE])
CLEAR = image_grasp(0.50, 0.0, 90.0, 0.07, 0.05)  # along y across the target: free
BLOCKED = image_grasp(0.50, 0.0, 0.0, 0.04, 0.05)  # along x: a finger comes down on BESIDE


def test_the_fitted_table_is_the_true_one():
    T = table_pose(DEPTH, INTRINSICS)
    on_table = DEPTH == render([])
    v, u = np.nonzero(on_table)
    rays = np.linalg.inv(K) @ np.stack([u, v, np.ones(u.size)])  # (3, N)
    p_cam = (rays * DEPTH[on_table]).T  # (N, 3)
    assert np.abs(transform_points(T, p_cam)[:, 2]).max() < 1e-6
    assert T[2, 3] == pytest.approx(0.72, abs=1e-6)  # the camera's height


def test_verdicts_match_the_check_with_the_true_pose():
    fitted = frame_clearance(DEPTH, INTRINSICS, [CLEAR, BLOCKED])
    rows = np.array([[g[k] for k in ("x", "y", "theta", "width")] for g in (CLEAR, BLOCKED)])
    truth = clearance(prepare_view(DEPTH, K, T_WORLD_CAM), rows)
    assert [f["collides"] for f in fitted] == [False, True] == truth.collides.tolist()
    for f, mm in zip(fitted, truth.clearance_mm, strict=True):
        assert f["clearance_mm"] == pytest.approx(mm, abs=3.0)  # a 2 mm map, turned


def test_no_grasps_no_work():
    assert frame_clearance(DEPTH, INTRINSICS, []) == []
