"""The supporting plane of a depth image: exact pinhole renders of a tilted table (with and
without objects on it) give back the table, and the decoder's input is flat on it."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.geometry import intrinsics_from_fov
from vlgrasp.data.support_plane import fit_support_plane, height_above_plane, plane_depth
from vlgrasp.data.transforms import DEPTH_SCALE, depth_to_tensor, inpaint_depth


def render_plane(normal_cam, d: float, size: int = 200, fov: float = 45.0) -> np.ndarray:
    """(size, size) depth (m along the optical axis) of the plane n · X = d in the CAMERA
    frame: each pixel's ray X = z K⁻¹ (u, v, 1) meets it at z = d / (n · K⁻¹ (u, v, 1))."""
    K = intrinsics_from_fov(size, size, fov)
    v, u = np.mgrid[0:size, 0:size]
    rays = np.linalg.inv(K) @ np.stack([u.ravel(), v.ravel(), np.ones(u.size)])  # (3, N)
    n = np.asarray(normal_cam, dtype=float) / np.linalg.norm(normal_cam)
    return (d / (n @ rays)).reshape(size, size)


TILTED = ((0.0, -0.35, 1.0), 1.4)  # a table seen from 1.4 m, ~19° off straight down
OBJECTS = (slice(60, 110), slice(70, 140)), (slice(140, 170), slice(20, 60))


def with_objects(table: np.ndarray, height: float = 0.06) -> np.ndarray:
    depth = table.copy()
    for rows, cols in OBJECTS:
        depth[rows, cols] -= height  # nearer the camera: the objects' tops
    return depth


@pytest.mark.parametrize("normal, d", [TILTED, ((0.0, 0.0, 1.0), 0.75), ((0.2, 0.1, 1.0), 1.0)])
def test_the_plane_of_an_empty_table_comes_back_exactly(normal, d):
    table = render_plane(normal, d)
    fitted = plane_depth(fit_support_plane(table), table.shape)
    assert np.abs(fitted - table).max() < 1e-6


def test_objects_leave_the_fit_and_keep_their_height():
    table = render_plane(*TILTED)
    height = height_above_plane(with_objects(table))
    on_table = np.ones(table.shape, dtype=bool)
    for rows, cols in OBJECTS:
        on_table[rows, cols] = False
        np.testing.assert_allclose(height[rows, cols], 0.06, atol=1e-4)
    assert np.abs(height[on_table]).max() < 1e-4


def test_the_decoder_input_is_flat_on_a_tilted_table():
    # The image median would leave the tilt in: ±0.1 m across the image, ±2 input units.
    table = render_plane(*TILTED)
    assert np.ptp(table) > 0.15
    x = depth_to_tensor(with_objects(table).astype(np.float32))[0][0].numpy()  # (H, W)
    rows, cols = OBJECTS[0]
    assert np.abs(x[180:, 100:]).max() < 0.01
    assert x[rows, cols].mean() == pytest.approx(-0.06 / DEPTH_SCALE, abs=0.01)


def test_straight_down_it_is_the_median_centring():
    depth = with_objects(np.full((120, 160), 0.75))
    x = depth_to_tensor(depth.astype(np.float32))[0][0].numpy()
    expected = (depth - np.median(depth)) / DEPTH_SCALE
    np.testing.assert_allclose(x, expected, atol=1e-4)


def test_a_depth_with_holes_is_refused():
    depth = np.full((10, 10), 1.0)
    depth[3, 3] = np.nan
    with pytest.raises(ValueError, match="finite"):
        fit_support_plane(depth)


def test_inpainted_holes_stay_within_the_valid_range():
    # Stereo depth: holes beside flying pixels far nearer than the scene.  Telea on float
    # images overshoots there; a filled pixel must stay a positive depth for the plane fit.
    rng = np.random.default_rng(0)
    depth = render_plane(*TILTED).astype(np.float32)
    holes = rng.random(depth.shape) < 0.3
    depth[holes] = np.nan
    depth[rng.random(depth.shape) < 0.02] = 0.6  # flying pixels
    filled, n = inpaint_depth(depth)
    good = depth[np.isfinite(depth)]
    assert n == np.isnan(depth).sum() > 0
    assert filled.min() >= good.min() and filled.max() <= good.max()
    assert np.isfinite(depth_to_tensor(depth)[0].numpy()).all()


@pytest.mark.parametrize("eye, target", [((0.5, 0.0, 0.75), (0.5, 0.0, 0.0)),
                                         ((0.1, -0.4, 0.9), (0.5, 0.05, 0.0))])
def test_the_table_frame_round_trips_a_known_camera_pose(eye, target):
    # Render the world's z = 0 table from a known camera; the frame fitted from the depth
    # alone must put every table point back at world z = 0, the camera above it.
    from vlgrasp.core.geometry import look_at_transform, transform_points
    from vlgrasp.data.support_plane import plane_frame

    size = 160
    K = intrinsics_from_fov(size, size, 45.0)
    T_world_cam = look_at_transform(eye, target, (1.0, 0.0, 0.0))
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    v, u = np.mgrid[0:size, 0:size]
    rays_cam = np.linalg.inv(K) @ np.stack([u.ravel(), v.ravel(), np.ones(u.size)])  # (3, N)
    z = -t[2] / (R[2] @ rays_cam)  # world z of t + R (z ray) is 0
    depth = z.reshape(size, size)
    T = plane_frame(fit_support_plane(depth), K)
    p_world = transform_points(T, (rays_cam * z).T)  # (N, 3)
    assert np.abs(p_world[:, 2]).max() < 1e-6
    assert T[2, 3] == pytest.approx(eye[2], rel=1e-6)  # the camera's height above it
