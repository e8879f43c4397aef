"""The gripper's clearance check on hand-made depth images: a free grasp passes, a finger in a
neighbour or a plate over the target fails, the palm meets a tall neighbour; pixels ↔ camera
round-trip; choosing among candidates."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.geometry import (
    backproject_pixels,
    intrinsics_from_fov,
    look_at_transform,
    project_points,
)
from vlgrasp.data.grasp.choice import (
    blocked_sentence,
    choose,
    height_blobs,
    with_angles,
    with_widths,
)
from vlgrasp.data.grasp.clearance import (
    PANDA_DEPTH_RULE,
    cam_to_pixels,
    clearance,
    pixels_to_cam,
    prepare_view,
)

SIZE = 224
K = intrinsics_from_fov(SIZE, SIZE, 45.0)
EYE = (0.5, 0.0, 0.75)  # the trials' camera: straight down onto the table (z = 0)
T_WORLD_CAM = look_at_transform(EYE, (0.5, 0.0, 0.0), (1.0, 0.0, 0.0))


def render(boxes) -> np.ndarray:
    """Depth (H, W) m of the table with axis-aligned boxes ``(x0, x1, y0, y1, z_bottom,
    z_top)`` world m, seen from above: each pixel sees the highest top its ray meets (a box
    floating above the table, a plate, hides what lies under it)."""
    v, u = np.indices((SIZE, SIZE), dtype=np.float64)
    uv = np.stack([u.ravel(), v.ravel()], -1)
    depth = np.full(SIZE * SIZE, EYE[2])  # the table
    for x0, x1, y0, y1, _, top in sorted(boxes, key=lambda b: b[5]):
        p = backproject_pixels(K, T_WORLD_CAM, uv, np.full(len(uv), EYE[2] - top))  # (P, 3)
        hit = (p[:, 0] >= x0) & (p[:, 0] <= x1) & (p[:, 1] >= y0) & (p[:, 1] <= y1)
        depth[hit] = EYE[2] - top
    return depth.reshape(SIZE, SIZE).astype(np.float32)


def image_grasp(x: float, y: float, axis_deg: float, width_m: float, top: float) -> list:
    """The image grasp (x, y, θ, w px) of a top-down grasp centred at world (x, y) on a top at
    height ``top``, its closing axis ``axis_deg`` from world x, ``width_m`` open."""
    a = np.deg2rad(axis_deg)
    ends = np.array([[x, y, top], [x + np.cos(a) * width_m, y + np.sin(a) * width_m, top]])
    uv, _ = project_points(K, T_WORLD_CAM, ends)
    d = uv[1] - uv[0]
    theta = np.arctan2(-d[1], d[0])  # anticlockwise on screen
    theta = (theta + np.pi / 2) % np.pi - np.pi / 2
    return [uv[0, 0], uv[0, 1], theta, float(np.hypot(*d))]


TARGET = (0.48, 0.52, -0.03, 0.03, 0.0, 0.05)  # 4 cm along x, 6 cm along y, 5 cm tall
GRASP = image_grasp(0.50, 0.0, 0.0, 0.04, 0.05)  # across its 4 cm, closing along world x


def check(boxes, grasps=(GRASP,)):
    return clearance(prepare_view(render(boxes), K, T_WORLD_CAM), np.array(grasps))


def test_pixels_and_camera_points_round_trip():
    rng = np.random.default_rng(0)
    uv = rng.uniform(0, SIZE - 1, (50, 2))
    depth = rng.uniform(0.3, 1.5, 50)
    p_cam = pixels_to_cam(uv, depth, K)
    back, z = cam_to_pixels(p_cam, K)
    np.testing.assert_allclose(back, uv, atol=1e-9)
    np.testing.assert_allclose(z, depth, atol=1e-12)
    # the same points as the world-frame back-projection, with the camera at the origin
    np.testing.assert_allclose(p_cam, backproject_pixels(K, np.eye(4), uv, depth), atol=1e-12)
    behind, _ = cam_to_pixels(np.array([[0.1, 0.0, -1.0]]), K)
    assert np.isnan(behind).all()


def test_a_free_grasp_passes_and_sits_where_the_executor_puts_it():
    c = check([TARGET])
    assert not c.collides[0] and c.clearance_mm[0] > 5.0
    # tool point half-way down the 5 cm object (the rule's fraction, within its limits)
    assert c.z_tool[0] == pytest.approx(0.05 - 0.025, abs=0.002)
    assert c.opening[0] == pytest.approx(0.04 + PANDA_DEPTH_RULE.opening_margin, abs=0.002)


def test_a_finger_inside_a_neighbour_fails():
    beside = (0.525, 0.56, -0.03, 0.03, 0.0, 0.05)  # 5 mm beyond the target's side
    c = check([TARGET, beside])
    assert c.collides[0] and c.clearance_mm[0] < 0 and c.limit[0].startswith("finger")
    far = (0.60, 0.64, -0.03, 0.03, 0.0, 0.05)  # the same neighbour out of the fingers' way
    assert not check([TARGET, far]).collides[0]
    # turned by 90° the fingers close along y and come down clear of it on the target's ends
    along_y = image_grasp(0.50, 0.0, 90.0, 0.06, 0.05)
    assert not check([TARGET, beside], [along_y]).collides[0]


def test_an_object_on_top_of_the_target_fails():
    plate = (0.46, 0.56, -0.02, 0.02, 0.05, 0.06)  # lying across the target, over both fingers
    c = check([TARGET, plate])
    assert c.collides[0] and c.clearance_mm[0] < -10.0


def test_the_palm_meets_a_tall_neighbour_beyond_the_fingers():
    tower = (0.58, 0.60, -0.01, 0.01, 0.0, 0.15)  # 8 cm from the centre: past the fingers
    c = check([TARGET, tower])
    assert c.collides[0] and c.limit[0] == "palm"
    low = (0.58, 0.60, -0.01, 0.01, 0.0, 0.03)  # as low as the target: the palm passes over
    assert not check([TARGET, low]).collides[0]


def test_candidates_are_checked_independently_of_each_other():
    beside = (0.525, 0.56, -0.03, 0.03, 0.0, 0.05)
    grasps = [GRASP, image_grasp(0.50, 0.0, 90.0, 0.06, 0.05), [-5.0, 10.0, 0.0, 30.0]]
    view = prepare_view(render([TARGET, beside]), K, T_WORLD_CAM)
    together = clearance(view, np.array(grasps))
    alone = [clearance(view, np.array([g])).clearance_mm[0] for g in grasps]
    np.testing.assert_allclose(together.clearance_mm, alone)
    assert together.collides.tolist() == [True, False, True]  # off the image: no pose
    assert together.clearance_mm[2] == -np.inf


def test_choose_takes_the_best_clear_candidate_and_says_when_there_is_none():
    beside = (0.525, 0.56, -0.03, 0.03, 0.0, 0.05)
    view = prepare_view(render([TARGET, beside]), K, T_WORLD_CAM)
    rows = np.array([[*GRASP, 0.9], [*image_grasp(0.50, 0.0, 90.0, 0.06, 0.05), 0.4]])
    picked = choose(view, rows)
    assert picked.index == 1  # the better quality collides
    blocked = choose(view, rows[:1])
    assert blocked.index is None
    sentence = blocked_sentence(blocked.clearance)
    assert sentence.startswith("Every grasp on the referred object collides")
    assert "finger" in sentence


def test_with_angles_turns_each_candidate_and_lowers_its_quality():
    rows = with_angles(np.array([[10.0, 20.0, 1.5, 30.0, 0.8]]), (0.0, 30.0))
    assert rows.shape == (2, 5)
    np.testing.assert_allclose(rows[0], [10.0, 20.0, 1.5, 30.0, 0.8])
    assert rows[1, 2] == pytest.approx(1.5 + np.deg2rad(30.0) - np.pi)  # wrapped
    assert rows[1, 4] == pytest.approx(0.8 * (1 - 30 / 90))


def test_a_wider_opening_clears_a_decoder_width_short_of_the_object():
    short = image_grasp(0.50, 0.0, 0.0, 0.025, 0.05)  # pads come down on the 4 cm target
    view = prepare_view(render([TARGET]), K, T_WORLD_CAM)
    rows = with_widths(np.array([[*short, 0.9]]), (1.0, 1.6), (1.0, 0.8))
    np.testing.assert_allclose(rows[:, 3], [short[3], 1.6 * short[3]])
    np.testing.assert_allclose(rows[:, 4], [0.9, 0.72])
    picked = choose(view, rows)
    assert picked.clearance.collides.tolist() == [True, False] and picked.index == 1


def test_height_blobs_are_the_raised_regions_highest_first():
    low = (0.40, 0.44, 0.05, 0.09, 0.0, 0.03)
    view = prepare_view(render([TARGET, low]), K, T_WORLD_CAM)
    blobs = height_blobs(view)
    assert [round(z, 3) for _, z in blobs] == [0.05, 0.03]
    x, y, w, h = blobs[0][0]
    u, v, _, _ = GRASP
    assert x <= u <= x + w and y <= v <= y + h
