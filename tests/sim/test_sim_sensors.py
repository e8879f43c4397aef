"""The sensor noise model: seeded, edges only for drop-outs, refusing bad settings."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.robot.sensors import SensorNoise, depth_edges
from vlgrasp.tabletop.scene import CameraSpec


def step_depth() -> np.ndarray:
    depth = np.full((40, 40), 0.75, np.float32)
    depth[10:30, 10:30] = 0.70  # a 5 cm tall box seen from above
    return depth


def test_edges_are_the_pixels_around_a_depth_step():
    edges = depth_edges(step_depth())
    assert edges[10, 20] and edges[9, 20] and edges[20, 29] and edges[20, 30]
    assert not edges[20, 20] and not edges[0, 0] and not edges[7, 20]


def test_depth_noise_is_seeded_gaussian_with_drop_outs_on_edges_only():
    noise = SensorNoise(depth_sigma=0.003, edge_dropout=0.5, seed=1)
    depth = step_depth()
    a = noise.corrupt_depth(depth, noise.rng("seen/0/0"))
    b = noise.corrupt_depth(depth, noise.rng("seen/0/0"))
    c = noise.corrupt_depth(depth, noise.rng("seen/0/1"))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(np.nan_to_num(a), np.nan_to_num(c))
    missing = np.isnan(a)
    edges = depth_edges(depth)
    assert np.all(edges[missing]) and 0.3 < missing[edges].mean() < 0.7
    residual = (a - depth)[~missing]
    assert residual.std() == pytest.approx(0.003, rel=0.15)


def test_miscalibration_moves_the_true_camera_only_by_its_flags():
    calibrated = CameraSpec().camera()
    rng = np.random.default_rng(0)
    assert SensorNoise().true_camera(calibrated, rng) == calibrated
    jittered = SensorNoise(pose_jitter_m=0.01, seed=0).true_camera(calibrated, rng)
    assert jittered.K == calibrated.K
    shift = np.linalg.norm(jittered.T_array()[:3, 3] - calibrated.T_array()[:3, 3])
    assert 0 < shift < 0.06
    skewed = SensorNoise(intrinsics_error=0.02).true_camera(calibrated, rng)
    assert skewed.T_world_cam == calibrated.T_world_cam and skewed.K != calibrated.K
    R = np.asarray(SensorNoise(pose_jitter_deg=2.0).true_camera(calibrated, rng).T_world_cam)
    np.testing.assert_allclose(R[:3, :3].T @ R[:3, :3], np.eye(3), atol=1e-9)


@pytest.mark.parametrize("kwargs, name", [({"depth_sigma": -0.1}, "depth_sigma"),
                                          ({"edge_dropout": 1.5}, "edge_dropout"),
                                          ({"pose_jitter_m": float("nan")}, "pose_jitter_m"),
                                          ({"seed": -1}, "seed")])
def test_bad_settings_are_refused_by_name(kwargs, name):
    with pytest.raises(ValueError, match=name):
        SensorNoise(**kwargs)
