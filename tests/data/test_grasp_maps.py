"""Ground-truth grasp maps and rectangle resizing."""

import math

import numpy as np
import pytest

from vlgrasp.data.grasp.maps import MAP_KEYS, draw_grasp_maps, resize_rects


def _fit_region(mask: np.ndarray):
    """Centre, axis angle (rad, y-down anticlockwise) and principal extents of a filled mask."""
    rows, cols = np.nonzero(mask)
    pts = np.column_stack([cols, rows]).astype(float)
    centre = pts.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((pts - centre).T))
    return centre, evals, evecs


def _axis_angle_error(theta_fit: float, theta: float) -> float:
    return abs((theta_fit - theta + math.pi / 2) % math.pi - math.pi / 2)


def test_rotated_rectangle_is_drawn_as_its_shrunk_centre_region():
    rect = np.array([[80.0, 60.0, math.radians(30), 90.0, 24.0]])
    maps = draw_grasp_maps(rect, (128, 160))
    assert set(maps) == set(MAP_KEYS)
    assert all(m.shape == (128, 160) and m.dtype == np.float32 for m in maps.values())
    q = maps["quality"]
    assert set(np.unique(q)) == {0.0, 1.0}
    # Area ≈ (w / 3) · h; the rasteriser includes boundary pixels, so allow one perimeter.
    area, perimeter = 30 * 24, 2 * (30 + 24)
    assert area <= q.sum() <= area + perimeter
    centre, evals, evecs = _fit_region(q > 0)
    np.testing.assert_allclose(centre, [80, 60], atol=0.5)
    # Shrunk length 30 along the axis exceeds the jaw 24 → the major axis is the grasp axis.
    major = evecs[:, 1]
    assert _axis_angle_error(math.atan2(-major[1], major[0]), math.radians(30)) < 0.05
    inside = q > 0
    np.testing.assert_allclose(maps["cos2"][inside], math.cos(math.radians(60)), rtol=1e-6)
    np.testing.assert_allclose(maps["sin2"][inside], math.sin(math.radians(60)), rtol=1e-6)
    np.testing.assert_allclose(maps["width"][inside], 90 / 150, rtol=1e-6)
    for key in MAP_KEYS:
        assert (maps[key][~inside] == 0).all()


@pytest.mark.parametrize("theta", [-math.pi / 2, -1.1, -0.3, 0.0, 0.7, 1.4])
def test_drawing_round_trip_recovers_rotated_rectangles(theta):
    rect = np.array([47.3, 52.6, theta, 44.0, 18.0])
    q = draw_grasp_maps(rect, (100, 100), shrink=1.0)["quality"]
    rows, cols = np.nonzero(q)
    # Every filled pixel centre lies within a pixel of the rectangle (boundary pixels included).
    local = np.column_stack([cols, rows]) - rect[:2]
    axis = np.array([math.cos(theta), -math.sin(theta)])
    across = np.array([math.sin(theta), math.cos(theta)])
    assert (np.abs(local @ axis) <= 22 + 1).all() and (np.abs(local @ across) <= 9 + 1).all()
    # Moments of the painted pixels give back centre, axis angle and side lengths.
    centre, evals, evecs = _fit_region(q > 0)
    np.testing.assert_allclose(centre, rect[:2], atol=0.5)
    major = evecs[:, 1]
    assert _axis_angle_error(math.atan2(-major[1], major[0]), theta) < math.radians(2)
    # A uniform rectangle's variance along a side of length L is L² / 12.
    np.testing.assert_allclose(np.sqrt(12 * evals), [18, 44], rtol=0.08)


def test_later_rectangle_wins_where_they_overlap_and_width_is_clipped():
    rects = np.array([[50.0, 50.0, 0.0, 60.0, 20.0], [50.0, 50.0, math.pi / 4, 300.0, 20.0]])
    maps = draw_grasp_maps(rects, (100, 100))
    np.testing.assert_allclose(maps["cos2"][50, 50], 0.0, atol=1e-6)
    assert maps["sin2"][50, 50] == pytest.approx(1.0)
    assert maps["width"][50, 50] == 1.0  # 300 px opening clipped to the 150 px scale
    only_first = draw_grasp_maps(rects[:1], (100, 100))
    assert only_first["cos2"][50, 50] == 1.0 and only_first["width"][50, 50] == pytest.approx(0.4)


def test_empty_degenerate_and_bad_inputs():
    maps = draw_grasp_maps(np.zeros((0, 5)), (8, 9))
    assert all(m.shape == (8, 9) and not m.any() for m in maps.values())
    assert not draw_grasp_maps([[4, 4, 0, 0, 6]], (8, 8))["quality"].any()
    with pytest.raises(ValueError, match="NaN"):
        draw_grasp_maps([[4, 4, 0, np.nan, 6]], (8, 8))
    with pytest.raises(ValueError, match=r"\(N, 5\)"):
        draw_grasp_maps(np.zeros((2, 4)), (8, 8))


def test_resize_rects_isotropic_and_anisotropic():
    rects = np.array([[10.0, 20.0, 0.3, 40.0, 10.0], [5.0, 5.0, math.pi / 4, 10.0, 4.0]])
    twice = resize_rects(rects, 2.0, 2.0)
    np.testing.assert_allclose(twice, rects * [2, 2, 1, 2, 2], atol=1e-9)
    stretched = resize_rects(rects[1:], 2.0, 1.0)[0]
    # Axis (cos 45°, -sin 45°) scaled by (2, 1) → angle atan(1/2), length 10·√(2.5).
    assert stretched[2] == pytest.approx(math.atan(0.5))
    assert stretched[3] == pytest.approx(10 * math.sqrt(2.5))
    assert stretched[4] == pytest.approx(4 * math.sqrt(2.5))
    np.testing.assert_allclose(stretched[:2], [10.0, 5.0])
    horizontal = resize_rects([[10.0, 20.0, 0.0, 40.0, 10.0]], 0.5, 2.0)[0]
    np.testing.assert_allclose(horizontal, [5.0, 40.0, 0.0, 20.0, 20.0], atol=1e-9)
    half = resize_rects([[0.0, 0.0, 0.0, 4.0, 2.0]], 2.0, 2.0, half_pixel=True)[0]
    np.testing.assert_allclose(half[:2], [0.5, 0.5])
    assert resize_rects(np.zeros((0, 5)), 2, 2).shape == (0, 5)
    with pytest.raises(ValueError, match="> 0"):
        resize_rects(rects, 0.0, 1.0)
