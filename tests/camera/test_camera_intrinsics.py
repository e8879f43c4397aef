"""Intrinsics from the command line, and a planar grasp as a metric grasp in the camera."""

import json
import math

import numpy as np
import pytest

from vlgrasp.camera.intrinsics import Intrinsics, depth_at, metric_grasp, parse_intrinsics
from vlgrasp.core.geometry import backproject_pixels, project_points


def test_intrinsics_from_text_and_json(tmp_path):
    k = parse_intrinsics("600,610,320.5,240.25")
    assert k == Intrinsics(600.0, 610.0, 320.5, 240.25)
    (tmp_path / "a.json").write_text(json.dumps(k.as_dict()))
    (tmp_path / "b.json").write_text(json.dumps({"intrinsic_matrix": k.K.tolist()}))
    assert parse_intrinsics(tmp_path / "a.json") == k == parse_intrinsics(tmp_path / "b.json")
    for bad in ("600,610,320", "a,b,c,d", str(tmp_path / "missing.json"), "-1,1,0,0"):
        with pytest.raises(ValueError):
            parse_intrinsics(bad)


def test_a_metric_grasp_projects_back_onto_its_pixels():
    k = Intrinsics(631.5, 631.2, 638.4, 366.5)
    depth = np.full((720, 1280), 0.45, np.float32)
    depth[100, 200] = 0.0  # a hole inside the window does not count
    grasp = {"x": 201.0, "y": 101.0, "theta": 0.6, "width": 80.0}
    pose = metric_grasp(grasp, depth, k)
    assert pose["depth_m"] == pytest.approx(0.45)
    centre = np.array(pose["centre_m"])
    uv, z = project_points(k.K, np.eye(4), centre[None])
    assert uv[0] == pytest.approx([201.0, 101.0], abs=1e-2) and z[0] == pytest.approx(0.45)
    # The two finger contacts project to the ends of the opening along the image axis.
    axis = np.array(pose["axis"])
    ends, _ = project_points(k.K, np.eye(4), np.stack([centre - axis * pose["opening_m"] / 2,
                                                       centre + axis * pose["opening_m"] / 2]))
    along = np.array([math.cos(0.6), -math.sin(0.6)])
    assert ends[1] - ends[0] == pytest.approx(80.0 * along, abs=0.05)
    R = np.array(pose["R_cam_grasp"])
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-4) and np.linalg.det(R) > 0
    np.testing.assert_allclose(backproject_pixels(k.K, np.eye(4), uv, z)[0], centre, atol=1e-4)
    assert metric_grasp({**grasp, "x": 5000.0}, depth, k) is None
    assert depth_at(np.zeros((9, 9), np.float32), 4, 4) is None
