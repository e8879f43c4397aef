"""Round trips and hand-computed cases for vlgrasp.core.geometry."""

import math

import numpy as np
import pytest

from vlgrasp.core import geometry as g


def test_box_conversions_round_trip():
    rng = np.random.default_rng(0)
    xywh = np.concatenate([rng.uniform(0, 100, (20, 2)), rng.uniform(1, 50, (20, 2))], axis=1)
    xyxy = g.xywh_to_xyxy(xywh)
    np.testing.assert_allclose(g.xyxy_to_xywh(xyxy), xywh)
    np.testing.assert_allclose(g.cxcywh_to_xyxy(g.xyxy_to_cxcywh(xyxy)), xyxy)
    norm = g.normalize_cxcywh(g.xyxy_to_cxcywh(xyxy), 640, 480)
    np.testing.assert_allclose(g.denormalize_cxcywh(norm, 640, 480), g.xyxy_to_cxcywh(xyxy))
    np.testing.assert_allclose(g.xyxy_to_cxcywh([0, 0, 10, 20]), [5, 10, 10, 20])
    assert g.xywh_to_xyxy(xywh.reshape(4, 5, 4)).shape == (4, 5, 4)


def test_box_iou_and_giou_hand_cases():
    a = np.array([[0, 0, 2, 2], [0, 0, 1, 1]])
    b = np.array([[1, 0, 3, 2], [0, 0, 2, 2], [5, 5, 6, 6]])
    iou = g.box_iou(a, b)
    assert iou.shape == (2, 3)
    np.testing.assert_allclose(iou, [[1 / 3, 1, 0], [0, 0.25, 0]])
    assert g.box_iou([0, 0, 2, 2], [0, 0, 2, 2]) == pytest.approx(1.0)
    assert g.box_iou([0, 0, 2, 2], b).shape == (3,)
    # Disjoint unit boxes one unit apart: hull 3, union 2 → GIoU = 0 - 1/3.
    assert g.box_giou([0, 0, 1, 1], [2, 0, 3, 1]) == pytest.approx(-1 / 3)
    assert g.box_giou([0, 0, 2, 2], [0, 0, 2, 2]) == pytest.approx(1.0)
    assert g.box_giou(a, b).shape == (2, 3)
    assert g.box_iou([0, 0, 0, 0], [0, 0, 0, 0]) == 0.0


def test_wrap_and_angle_diff():
    assert g.wrap_half_pi(math.pi / 2) == pytest.approx(-math.pi / 2)
    assert g.wrap_half_pi(-math.pi / 2) == pytest.approx(-math.pi / 2)
    assert g.wrap_half_pi(math.pi + 0.1) == pytest.approx(0.1)
    assert g.angle_diff(math.radians(89), math.radians(-89)) == pytest.approx(math.radians(2))
    assert g.angle_diff(0.0, math.pi) == pytest.approx(0.0, abs=1e-12)
    assert g.angle_diff(0.0, math.pi / 2) == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(g.angle_diff(np.array([0.0, 0.1]), 0.0), [0.0, 0.1])


def _random_rects(n, seed=1):
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(0, 640, n), rng.uniform(0, 480, n), rng.uniform(-1.5, 1.5, n),
        rng.uniform(5, 150, n), rng.uniform(5, 60, n),
    ])


def test_rect_corners_round_trip_vectorised():
    rects = _random_rects(200)
    corners = g.rects_to_corners(rects)
    assert corners.shape == (200, 4, 2)
    np.testing.assert_allclose(g.corners_to_rects(corners), rects, atol=1e-9)
    x, y, t, w, h = rects[0]
    np.testing.assert_allclose(g.rect_to_corners(x, y, t, w, h), corners[0])
    np.testing.assert_allclose(g.corners_to_rect(corners[0]), rects[0], atol=1e-9)


def test_corner_order_and_anticlockwise_angle():
    c = g.rect_to_corners(100, 100, math.radians(30), 40, 10)
    axis, across = c[1] - c[0], c[2] - c[1]
    assert np.linalg.norm(axis) == pytest.approx(40)
    assert np.linalg.norm(across) == pytest.approx(10)
    # θ = +30°: axis heads right and UP in the image (row decreases).
    assert axis[0] > 0 and c[1, 1] < c[0, 1]
    assert math.atan2(-axis[1], axis[0]) == pytest.approx(math.radians(30))
    np.testing.assert_allclose(c.mean(axis=0), [100, 100])
    # Cornell-file reading (GR-ConvNet): angle from the first edge, centre from the mean.
    x, y, t, w, h = g.corners_to_rect(c)
    assert (x, y, w, h) == pytest.approx((100, 100, 40, 10))
    assert t == pytest.approx(math.radians(30))


def test_jacquard_sign_convention_and_round_trip():
    row = np.array([512.0, 400.0, 30.0, 60.0, 20.0])
    rect = g.jacquard_to_rect(row)
    assert rect[2] == pytest.approx(-math.pi / 6)
    np.testing.assert_allclose(rect[[0, 1, 3, 4]], row[[0, 1, 3, 4]])
    rows = np.column_stack([_random_rects(50)[:, :2], np.linspace(-89, 89, 50),
                            np.full(50, 40.0), np.full(50, 10.0)])
    np.testing.assert_allclose(g.rect_to_jacquard(g.jacquard_to_rect(rows)), rows, atol=1e-9)
    # Jacquard's clockwise-positive angle: +30° points right and DOWN in the image.
    c = g.rect_to_corners(*rect)
    assert c[1, 1] > c[0, 1]


def test_rect_iou_hand_cases():
    sq = [0, 0, 0, 2, 2]
    assert g.rect_iou(sq, sq) == pytest.approx(1.0)
    assert g.rect_iou(sq, [10, 0, 0, 2, 2]) == 0.0
    assert g.rect_iou(sq, [1, 0, 0, 2, 2]) == pytest.approx(1 / 3)  # half-shifted square
    # A square rotated 90° is itself (orientation does not matter to the area).
    assert g.rect_iou(sq, [0, 0, math.pi / 2, 2, 2]) == pytest.approx(1.0)
    # 4x2 against the same rotated by 90°: overlap 2x2 = 4, union 8+8-4 = 12.
    assert g.rect_iou([0, 0, 0, 4, 2], [0, 0, math.pi / 2, 4, 2]) == pytest.approx(1 / 3)
    # Unit square against itself rotated 45°: overlap is the regular octagon 2(√2-1).
    octagon = 2 * (math.sqrt(2) - 1)
    expected = octagon / (2 - octagon)
    assert g.rect_iou([0, 0, 0, 1, 1], [0, 0, math.pi / 4, 1, 1]) == pytest.approx(expected)
    assert g.rect_iou([0, 0, 0.3, 5, 2], [0.5, 0.2, -0.4, 4, 3]) == pytest.approx(
        g.rect_iou([0.5, 0.2, -0.4, 4, 3], [0, 0, 0.3, 5, 2]))
    assert g.rect_iou(sq, [0, 0, 0, 0, 2]) == 0.0


def _raster_iou(a, b, step=0.02):
    """IoU of two rotated rectangles counted on a grid of points (a reference, not fast)."""
    lo = np.minimum(g.rect_to_corners(*a).min(0), g.rect_to_corners(*b).min(0)) - step
    hi = np.maximum(g.rect_to_corners(*a).max(0), g.rect_to_corners(*b).max(0)) + step
    xs, ys = np.meshgrid(np.arange(lo[0], hi[0], step), np.arange(lo[1], hi[1], step))
    pts = np.stack([xs.ravel(), ys.ravel()], 1)

    def inside(r):  # rectangle axes: d along w (image y down, θ anticlockwise), e along h
        x, y, t, w, h = r
        d, e = np.array([np.cos(t), -np.sin(t)]), np.array([np.sin(t), np.cos(t)])
        rel = pts - [x, y]
        return (np.abs(rel @ d) <= w / 2) & (np.abs(rel @ e) <= h / 2)

    ia, ib = inside(a), inside(b)
    return (ia & ib).sum() / max((ia | ib).sum(), 1)


def test_rect_iou_matches_a_raster_count_near_the_no_overlap_shortcut():
    """Pairs placed around the distance where their circumscribed circles part (the shortcut
    that answers 0 without clipping): the polygon IoU agrees with counting grid points."""
    rng = np.random.default_rng(4)
    touching = 0
    for _ in range(60):
        a = [0.0, 0.0, rng.uniform(-1.5, 1.5), rng.uniform(1, 4), rng.uniform(0.5, 2)]
        b_wh = rng.uniform(1, 4), rng.uniform(0.5, 2)
        reach = 0.5 * (math.hypot(a[3], a[4]) + math.hypot(*b_wh))
        direction = rng.uniform(-math.pi, math.pi)
        dist = reach * rng.uniform(0.6, 1.05)
        b = [dist * math.cos(direction), dist * math.sin(direction), rng.uniform(-1.5, 1.5),
             *b_wh]
        iou = g.rect_iou(a, b)
        assert iou == pytest.approx(_raster_iou(a, b), abs=0.02)
        touching += iou > 0
    assert touching >= 10  # the pairs do reach the clipping path


def _random_rotation(rng):
    q = rng.normal(size=4)
    return g.quat_to_matrix(q / np.linalg.norm(q))


def test_transform_inversion_and_points():
    rng = np.random.default_rng(2)
    T_a_b = g.make_transform(_random_rotation(rng), rng.normal(size=3))
    np.testing.assert_allclose(T_a_b @ g.invert_transform(T_a_b), np.eye(4), atol=1e-12)
    p_b = rng.normal(size=(10, 3))
    p_a = g.transform_points(T_a_b, p_b)
    np.testing.assert_allclose(g.transform_points(g.invert_transform(T_a_b), p_a), p_b)


def test_quaternion_round_trip():
    rng = np.random.default_rng(3)
    for _ in range(100):
        q = rng.normal(size=4)
        q /= np.linalg.norm(q)
        q = q if q[3] >= 0 else -q
        R = g.quat_to_matrix(q)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0)
        np.testing.assert_allclose(g.matrix_to_quat(R), q, atol=1e-12)
    # Rotation of 90° about z maps x to y.
    R = g.quat_to_matrix([0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)])
    np.testing.assert_allclose(R @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(g.matrix_to_quat(np.diag([1.0, -1.0, -1.0])), [1, 0, 0, 0])


def test_camera_round_trip_through_look_at():
    rng = np.random.default_rng(4)
    T_world_cam = g.look_at_transform([0.6, -0.4, 0.9], [0.0, 0.1, 0.0], [0, 0, 1])
    K = g.intrinsics_from_fov(224, 224, 60.0)
    p_world = rng.uniform(-0.3, 0.3, (100, 3))
    uv, depth = g.project_points(K, T_world_cam, p_world)
    assert np.all(depth > 0)
    np.testing.assert_allclose(g.backproject_pixels(K, T_world_cam, uv, depth), p_world,
                               atol=1e-9, rtol=0)
    # The target is on the optical axis, hence at the principal point.
    uv0, _ = g.project_points(K, T_world_cam, [[0.0, 0.1, 0.0]])
    np.testing.assert_allclose(uv0[0], [111.5, 111.5], atol=1e-9)
    behind, _ = g.project_points(K, T_world_cam, [[1.2, -0.9, 1.8]])
    assert np.all(np.isnan(behind))


def test_look_at_top_down_axes():
    T_world_cam = g.look_at_transform([0, 0, 1.0], [0, 0, 0], [1, 0, 0])
    R = T_world_cam[:3, :3]
    np.testing.assert_allclose(R[:, 0], [0, -1, 0], atol=1e-12)  # image right = world -y
    np.testing.assert_allclose(R[:, 1], [-1, 0, 0], atol=1e-12)  # image down = world -x
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)  # looking down
    np.testing.assert_allclose(T_world_cam[:3, 3], [0, 0, 1])
    assert np.linalg.det(R) == pytest.approx(1.0)
    with pytest.raises(ValueError):
        g.look_at_transform([0, 0, 1.0], [0, 0, 0], [0, 0, 1])


def test_intrinsics_depth_points_and_lengths():
    K = g.intrinsics_from_fov(640, 480, 90.0)
    assert K[0, 0] == pytest.approx(240.0) and K[1, 1] == pytest.approx(240.0)
    assert (K[0, 2], K[1, 2]) == (319.5, 239.5)
    depth = np.full((480, 640), 2.0, dtype=np.float32)
    pts = g.depth_to_points_cam(K, depth)
    assert pts.shape == (480, 640, 3)
    np.testing.assert_allclose(pts[0, 0], [(0 - 319.5) * 2 / 240, (0 - 239.5) * 2 / 240, 2.0])
    # Agrees with backproject_pixels under an identity pose (column u, row v).
    uv = np.array([[10.0, 20.0]])
    np.testing.assert_allclose(g.backproject_pixels(K, np.eye(4), uv, [2.0])[0], pts[20, 10])
    assert g.pixel_length_to_metres(120.0, 2.0, 240.0) == pytest.approx(1.0)
    assert g.metres_to_pixel_length(1.0, 2.0, 240.0) == pytest.approx(120.0)
