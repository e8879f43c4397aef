"""Antipodal grasp labels on hand-made point clouds (no renderer): widths, angles, neighbours."""

from __future__ import annotations

import numpy as np

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.synthetic.grasps import GripperSpec, sample_grasps
from vlgrasp.tabletop.scene import CameraSpec

CAMERA = CameraSpec().camera()  # top-down: image θ = world yaw of the axis + 90°
PITCH = 0.001  # 1 mm grid


def cloud(shapes: list[tuple[np.ndarray, float]]) -> tuple[np.ndarray, np.ndarray]:
    """A 1 mm grid over the workspace with each (mask function, height) as object i."""
    xs, ys = np.meshgrid(np.arange(0.4, 0.6, PITCH), np.arange(-0.1, 0.1, PITCH), indexing="ij")
    z = np.zeros_like(xs)
    labels = np.full(xs.shape, -1, dtype=np.int16)
    for i, (inside, height) in enumerate(shapes):
        m = inside(xs, ys)
        labels[m] = i
        z[m] = height
    return np.stack([xs, ys, z], axis=-1), labels


def square(cx, cy, half, yaw=0.0):
    def inside(x, y):
        dx, dy = x - cx, y - cy
        u = np.cos(yaw) * dx + np.sin(yaw) * dy
        v = -np.sin(yaw) * dx + np.cos(yaw) * dy
        return (np.abs(u) <= half) & (np.abs(v) <= half)
    return inside


def image_theta_to_world_yaw(theta):
    return theta - np.pi / 2


def test_lone_square_is_grasped_across_its_faces_only():
    yaw = np.deg2rad(30)
    pts, lab = cloud([(square(0.5, 0.0, 0.02, yaw), 0.04)])
    g = sample_grasps(pts, lab, 0, CAMERA, np.random.default_rng(0))
    assert len(g.positive) >= 4
    spec = GripperSpec()

    def off_normal(theta):  # angle between the grasp axis and the nearest face normal
        world = image_theta_to_world_yaw(theta)
        return min(angle_diff(world, yaw), angle_diff(world, yaw + np.pi / 2))

    # Every grasp is inside the friction cone of a face pair; the best is square to it.
    assert all(off_normal(t) < np.deg2rad(spec.friction_deg) for t in g.positive[:, 2])
    assert off_normal(g.positive[0, 2]) < np.deg2rad(3)
    square_on = np.array([off_normal(t) < np.deg2rad(3) for t in g.positive[:, 2]])
    expected = 0.04 + 2 * spec.clearance
    assert np.all(np.abs(g.opening_m[square_on] - expected) < 0.003)
    assert len(g.negative) > 0  # the diagonal candidates


def test_a_close_neighbour_rules_out_the_axis_pointing_at_it():
    # Neighbour 12 mm away along +y: a finger (8 mm clearance + 12 mm) cannot go there.
    pts, lab = cloud([(square(0.5, 0.0, 0.02), 0.04), (square(0.5, 0.052, 0.02), 0.04)])
    g = sample_grasps(pts, lab, 0, CAMERA, np.random.default_rng(0))
    assert len(g.positive) > 0
    for theta in g.positive[:, 2]:
        assert angle_diff(image_theta_to_world_yaw(theta), 0.0) < np.deg2rad(8)  # along x
    free, flab = cloud([(square(0.5, 0.0, 0.02), 0.04)])
    g_free = sample_grasps(free, flab, 0, CAMERA, np.random.default_rng(0))
    axes = [image_theta_to_world_yaw(t) for t in g_free.positive[:, 2]]
    assert any(angle_diff(a, np.pi / 2) < np.deg2rad(8) for a in axes)  # along y when alone


def test_too_wide_for_the_stroke_has_no_grasp():
    pts, lab = cloud([(square(0.5, 0.0, 0.045), 0.04)])  # 9 cm square
    g = sample_grasps(pts, lab, 0, CAMERA, np.random.default_rng(0))
    assert len(g.positive) == 0 and len(g.negative) > 0


def test_disc_is_grasped_through_its_centre_at_any_angle():
    def disc(x, y):
        return np.hypot(x - 0.5, y) <= 0.025
    pts, lab = cloud([(disc, 0.05)])
    g = sample_grasps(pts, lab, 0, CAMERA, np.random.default_rng(0))
    thetas = g.positive[:, 2]
    assert len(np.unique(np.round(np.rad2deg(thetas)))) >= 6  # many directions
    centre_uv = g.positive[:, :2]
    spread_px = np.linalg.norm(centre_uv - centre_uv.mean(axis=0), axis=1)
    depth = CAMERA.T_world_cam[2][3] - 0.05  # the disc's top
    spread_m = spread_px * depth / CAMERA.K[0][0]
    # Off-centre lines are antipodal only while the contact normal stays in the friction cone.
    assert spread_m.max() <= 0.025 * np.sin(np.deg2rad(GripperSpec().friction_deg)) + 0.002
