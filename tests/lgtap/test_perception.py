"""Depth perception: a box of raised depth pixels back-projects to the object's place."""

from __future__ import annotations

import numpy as np

from vlgrasp.core.geometry import intrinsics_from_fov, look_at_transform, project_points
from vlgrasp.lgtap.perception.lifting import DepthPerception, trimmed_range

W = H = 96
K = intrinsics_from_fov(W, H, 45.0)
T_world_cam = look_at_transform((0.5, 0.0, 1.0), (0.5, 0.0, 0.0), (1.0, 0.0, 0.0))


def test_object_centre_from_depth_round_trip():
    p_world = np.array([0.62, 0.11, 0.02])  # a 4 cm cube's centre
    depth = np.full((H, W), 1.0, np.float32)  # the table
    corners = p_world + np.array([[dx, dy, 0.02] for dx in (-0.02, 0.02) for dy in (-0.02, 0.02)])
    uv, _ = project_points(K, T_world_cam, corners)
    c0, r0 = np.floor(uv.min(0)).astype(int)
    c1, r1 = np.ceil(uv.max(0)).astype(int)
    depth[r0:r1, c0:c1] = 1.0 - 0.04  # its top face
    perception = DepthPerception(K, T_world_cam, W, H)
    det = {"type": "cube", "color": "red", "bbox": [c0 - 2, r0 - 2, c1 - c0 + 4, r1 - r0 + 4],
           "score": 0.9}
    (o,) = perception.observe(depth, [det])
    assert np.allclose(o.p_world[:2], p_world[:2], atol=0.008)
    assert abs(o.p_world[2] - 0.02) < 0.005 and 0.03 < o.extent[0] < 0.06
    assert perception.observe(depth, [det], classes={"mug"}) == []  # not engaged
    low = {**det, "score": 0.3}
    assert perception.observe(depth, [low]) == []  # below the score threshold
    bare = {**det, "bbox": [2, 2, 6, 6]}
    assert perception.observe(depth, [bare]) == []  # a false positive on bare table


def test_trimmed_range_matches_percentiles():
    p = np.random.default_rng(0).normal(size=(101, 3))
    lo, hi = trimmed_range(p)
    assert np.allclose(lo, np.percentile(p, 5, axis=0, method="lower"))
    assert np.allclose(hi, np.percentile(p, 95, axis=0, method="nearest"))
