"""Grasp augmentation: image and rectangles move together; round trips; angle wrapping."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from vlgrasp.core.geometry import angle_diff, rects_to_corners
from vlgrasp.data.grasp import augment as ga

RECTS = np.array([[60.0, 50.0, 0.5, 40.0, 16.0], [100.0, 70.0, -1.2, 30.0, 12.0]])


def _mask(rects, hw) -> np.ndarray:
    """Pixels covered by the rectangles (cv2 rasteriser, 1/16-px corners)."""
    mask = np.zeros(hw, np.uint8)
    for corners in rects_to_corners(rects):
        cv2.fillPoly(mask, [np.round(corners * 16).astype(np.int32)], 1, shift=4)
    return mask.astype(bool)


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    return (a & b).sum() / (a | b).sum()


def _assert_same_rects(a, b, tol=1e-6):
    np.testing.assert_allclose(a[:, [0, 1, 3, 4]], b[:, [0, 1, 3, 4]], atol=tol)
    assert np.all(angle_diff(a[:, 2], b[:, 2]) < tol)


TRANSFORMS = {
    "rotate 0.7": ga.rotation_about((80, 60), 0.7),
    "quarter turn": ga.rotation_about((79.5, 59.5), math.pi / 2),
    "zoom 1.6": ga.scale_about((70, 55), 1.6),
    "crop + resize": ga.window_transform(20, 10, 100, 160),
    "flip": ga.horizontal_flip(160),
    "all": (ga.horizontal_flip(160) @ ga.window_transform(15, 5, 110, 160)
            @ ga.rotation_about((80, 60), -2.3)),
}


@pytest.mark.parametrize("name", TRANSFORMS)
def test_drawn_rectangles_stay_on_their_pixels(name):
    T = TRANSFORMS[name]
    hw = (120, 160)
    depth = np.where(_mask(RECTS, hw), 0.4, 0.7).astype(np.float32)
    rgb = np.zeros((*hw, 3), np.uint8)
    rgb[_mask(RECTS, hw)] = (255, 0, 0)
    out = ga.augment_sample(rgb, depth, RECTS, T, out_side=160)
    assert out["kept"].all() and out["depth"].shape == (160, 160)
    drawn = _mask(out["grasps"], (160, 160))
    d = out["depth"]  # 0 where the output looks outside the input ("invalid")
    assert _iou((d > 0) & (d < 0.55), drawn) > 0.9
    assert _iou(out["rgb"][..., 0] > 127, drawn) > 0.9


@pytest.mark.parametrize("name", TRANSFORMS)
def test_rectangles_round_trip_and_angles_wrap(name):
    T = TRANSFORMS[name]
    moved = ga.transform_rects(RECTS, T)
    assert np.all((moved[:, 2] >= -math.pi / 2) & (moved[:, 2] < math.pi / 2))
    _assert_same_rects(ga.transform_rects(moved, np.linalg.inv(T)), RECTS)


def test_rotation_adds_the_angle_anticlockwise():
    T = ga.rotation_about((0.0, 0.0), math.pi / 2)
    # Anticlockwise on screen: the +x axis turns to -y (up), a pixel right of the centre goes up.
    np.testing.assert_allclose(ga.map_pixels(T, [10.0, 0.0]), [0.0, -10.0], atol=1e-12)
    for phi in (0.3, 1.4, 2.0, -2.9):
        moved = ga.transform_rects(RECTS, ga.rotation_about((80, 60), phi))
        expected = (RECTS[:, 2] + phi + math.pi / 2) % math.pi - math.pi / 2
        assert np.all(angle_diff(moved[:, 2], expected) < 1e-9)
        np.testing.assert_allclose(moved[:, 3:], RECTS[:, 3:])


def test_rotation_matches_opencv_and_flip_negates_the_angle():
    expected = np.vstack([cv2.getRotationMatrix2D((30.0, 20.0), 35.0, 1.0), [0, 0, 1]])
    np.testing.assert_allclose(ga.rotation_about((30, 20), math.radians(35)), expected,
                               atol=1e-12)
    flipped = ga.transform_rects(RECTS, ga.horizontal_flip(160))
    np.testing.assert_allclose(flipped[:, 0], 159 - RECTS[:, 0])
    assert np.all(angle_diff(flipped[:, 2], -RECTS[:, 2]) < 1e-9)
    twice = ga.horizontal_flip(160) @ ga.horizontal_flip(160)
    np.testing.assert_allclose(twice, np.eye(3))


def test_quarter_turn_equals_rot90_exactly():
    image = np.arange(64 * 64, dtype=np.float32).reshape(64, 64)
    T = ga.rotation_about((31.5, 31.5), math.pi / 2)
    np.testing.assert_array_equal(ga.warp_image(image, T, (64, 64), nearest=True),
                                  np.rot90(image))


def test_window_maps_pixel_edges_like_resize():
    T = ga.window_transform(10, 20, 50, 100)  # 50 px from column 10 / row 20 → 100 px
    np.testing.assert_allclose(ga.map_pixels(T, [[9.5, 19.5], [59.5, 69.5]]),
                               [[-0.5, -0.5], [99.5, 99.5]])
    image = np.random.default_rng(0).uniform(size=(80, 90)).astype(np.float32)
    crop = ga.warp_image(image, ga.window_transform(7, 4, 40, 40), (40, 40))
    np.testing.assert_array_equal(crop, image[4:44, 7:47])
    whole = ga.resize_transform((80, 90), 45)
    np.testing.assert_allclose(ga.map_pixels(whole, [[-0.5, -0.5], [89.5, 79.5]]),
                               [[-0.5, -0.5], [44.5, 44.5]])


def test_clamped_window_follows_grconvnet():
    assert ga.clamped_window((320.7, 240.2), 224, (480, 640)) == (208, 128)
    assert ga.clamped_window((20.0, 470.0), 224, (480, 640)) == (0, 256)  # kept inside
    assert ga.clamped_window((639.0, 0.0), 224, (480, 640)) == (416, 0)
    np.testing.assert_allclose(ga.grasp_centre(RECTS), [80.0, 60.0])
    with pytest.raises(ValueError, match="at least one rectangle"):
        ga.grasp_centre(np.zeros((0, 5)))


def test_augment_drops_rectangles_whose_centre_leaves_the_image():
    T = ga.window_transform(0, 0, 80, 80)  # the top-left 80 px: the second rect is outside
    out = ga.augment_sample(None, None, RECTS, T, out_side=80)
    assert out["kept"].tolist() == [True, False] and out["rgb"] is None
    _assert_same_rects(out["grasps"], RECTS[:1])


def test_random_transform_is_seeded_and_keeps_the_centre():
    draws = [ga.random_transform(np.random.default_rng(5), (80, 60), 100, 224, flip=True)
             for _ in range(2)]
    np.testing.assert_array_equal(draws[0][0], draws[1][0])
    angles, zooms = set(), []
    rng = np.random.default_rng(1)
    for _ in range(40):
        T, p = ga.random_transform(rng, (80, 60), 100, 224)
        angles.add(round(p["angle"] / (math.pi / 2)))
        zooms.append(p["zoom"])
        np.testing.assert_allclose(ga.map_pixels(T, [80.0, 60.0]), [111.5, 111.5], atol=1e-9)
    assert angles == {0, 1, 2, 3} and 0.5 <= min(zooms) and max(zooms) <= 1.0
    with pytest.raises(ValueError, match="rotation must be"):
        ga.random_transform(rng, (0, 0), 10, 10, rotation="sideways")
