"""Cornell files as the released ones are and as GR-ConvNet reads them: robot-frame points,
range depth with inpainted holes, counter-clockwise corners, planar depth only through a camera
pose. GR-ConvNet's conventions are re-implemented here from its published steps (its
``generate_cornell_depth.py``, ``DepthImage.from_pcd`` / ``inpaint`` and
``GraspRectangles.load_from_cornell_file``), independently of the package's code."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from helpers import make_fixtures

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.datasets.cornell import CornellDataset, read_cornell_rects, write_cornell_sample
from vlgrasp.data.datasets.image_io import read_depth

SHAPE = (480, 640)


# -- GR-ConvNet's conventions, from the published facts ------------------------------------

def grconvnet_points(path) -> np.ndarray:
    """(N, 5) of the lines GR-ConvNet takes as points: five fields, the first a number."""
    rows = []
    for line in Path(path).read_text().splitlines():
        fields = line.split()
        if len(fields) != 5:
            continue
        try:
            float(fields[0])
        except ValueError:
            continue
        rows.append([float(v) for v in fields])
    return np.array(rows)


def grconvnet_inpaint(img: np.ndarray) -> np.ndarray:
    """Its hole filling: reflect-pad by one pixel, mask the zeros, scale by the largest absolute
    value into float32 (numpy-1 arithmetic keeps float32), OpenCV Navier-Stokes inpainting of
    radius 1, unpad, scale back."""
    padded = cv2.copyMakeBorder(np.asarray(img, dtype=np.float64), 1, 1, 1, 1,
                                cv2.BORDER_REFLECT_101)
    mask = (padded == 0).astype(np.uint8)
    scale = np.float32(np.abs(padded).max())
    filled = cv2.inpaint(padded.astype(np.float32) / scale, mask, 1, cv2.INPAINT_NS)
    return filled[1:-1, 1:-1] * scale


def grconvnet_depth(path) -> np.ndarray:
    """d.tiff as generate_cornell_depth.py makes it: sqrt(x²+y²+z²) of each point at pixel
    (index // 640, index % 640), divided by 1000, holes inpainted."""
    img = np.zeros(SHAPE)
    for x, y, z, _, index in grconvnet_points(path):
        i = int(index)
        img[i // SHAPE[1], i % SHAPE[1]] = math.sqrt(x * x + y * y + z * z)
    return grconvnet_inpaint(img / 1000.0).astype(np.float32)


def grconvnet_rects(path) -> np.ndarray:
    """(N, 5) ``(x, y, θ, length, width)`` as GR-ConvNet reads a cpos/cneg file: four lines at a
    time, each corner rounded to integers as (row, col), a rectangle with a corner that does not
    convert (NaN) dropped; centre = the integer part of the corners' mean, θ from the first edge
    wrapped to [-π/2, π/2), length = |p1 - p0|, width = |p2 - p1|."""
    lines = Path(path).read_text().splitlines()
    out = []
    for k in range(0, len(lines) - 3, 4):
        try:
            pts = np.array([[int(round(float(v))) for v in reversed(line.split())]
                            for line in lines[k:k + 4]])
        except ValueError:
            continue
        drow, dcol = pts[1] - pts[0]
        theta = (math.atan2(-drow, dcol) + math.pi / 2) % math.pi - math.pi / 2
        centre = pts.mean(axis=0).astype(int)
        out.append([centre[1], centre[0], theta, math.hypot(drow, dcol),
                    float(np.linalg.norm(pts[2] - pts[1]))])
    return np.array(out).reshape(-1, 5)


def signed_areas(path) -> np.ndarray:
    """Shoelace area of each NaN-free rectangle of a cpos/cneg file, in (x, y) pixels."""
    values = [[float(v) for v in line.split()] for line in Path(path).read_text().splitlines()]
    corners = np.array(values).reshape(-1, 4, 2)
    corners = corners[~np.isnan(corners).any(axis=(1, 2))]
    x, y = corners[..., 0], corners[..., 1]
    return 0.5 * (x * np.roll(y, -1, axis=1) - np.roll(x, -1, axis=1) * y).sum(axis=1)


def assert_same_rects(ours: np.ndarray, theirs: np.ndarray) -> None:
    """Ours against GR-ConvNet's reading: equal up to its rounding of corners to integers."""
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(ours[:, :2], theirs[:, :2], atol=1.5)
    np.testing.assert_allclose(ours[:, 3:], theirs[:, 3:], atol=1.5)
    assert np.all(angle_diff(ours[:, 2], theirs[:, 2]) <= 1.5 / np.minimum(ours[:, 3],
                                                                           theirs[:, 3]))


# -- the released files' exact text ---------------------------------------------------------

@pytest.fixture
def real_format(tmp_path) -> tuple[Path, dict]:
    root = tmp_path / "cornell_real"
    return root, make_fixtures.write_cornell_real_format_fixture(root)


def test_real_points_read_as_grconvnet_range_depth(real_format):
    root, written = real_format
    pcd = root / "01" / "pcd0100.txt"
    ours = CornellDataset(root, depth="pcd").load_sample(0)["depth"]
    np.testing.assert_allclose(ours, grconvnet_depth(pcd), rtol=1e-6)
    # The real first point: 1.92 m forward of the robot base, range 2.033 m.
    assert ours[25547 // 640, 25547 % 640] == pytest.approx(
        math.hypot(1924.064, -647.111, -119.4176) / 1000.0, rel=1e-6)
    assert ours[25547 // 640, 25547 % 640] == pytest.approx(2.0335, abs=1e-4)
    # No pixel is a hole: GR-ConvNet's d.tiff inpaints them from the points.
    assert ours.min() > 2.0
    # Without d.tiff the default reads the point cloud the same way.
    np.testing.assert_array_equal(CornellDataset(root).load_sample(0)["depth"], ours)


def test_planar_depth_of_robot_frame_points_needs_a_camera_pose(real_format):
    root, _ = real_format
    # Taking Cornell's z as a camera depth gave -0.119 m on the real point; it is refused.
    with pytest.raises(ValueError, match="T_robot_cam"):
        CornellDataset(root, depth="pcd-planar").load_sample(0)


def test_real_rectangle_lines_read_as_grconvnet_reads_them(real_format):
    root, _ = real_format
    path = root / "01" / "pcd0100cpos.txt"
    rects, skipped = read_cornell_rects(path)
    assert skipped == 2 and len(rects) == 3
    assert_same_rects(rects, grconvnet_rects(path))
    assert np.all(signed_areas(path) < 0)  # the real files' corners run counter-clockwise


def test_written_corners_turn_as_the_real_files(tmp_path, real_format):
    root, _ = real_format
    real_sign = np.sign(signed_areas(root / "01" / "pcd0100cpos.txt"))
    assert set(real_sign) == {-1.0}
    rects = np.array([[320.0, 240.0, 0.4, 60.0, 20.0], [100.5, 50.25, -1.0, 33.0, 15.0],
                      [200.0, 300.0, 1.5, 40.0, 10.0], [50.0, 60.0, -1.57, 20.0, 30.0]])
    paths = write_cornell_sample(tmp_path, 0, np.zeros((*SHAPE, 3), np.uint8),
                                 np.array([[1.9, -0.6, -0.1]]), np.array([5]), rects, rects[:1])
    for key in ("pos", "neg"):
        assert set(np.sign(signed_areas(paths[key]))) == {-1.0}
    assert_same_rects(read_cornell_rects(paths["pos"])[0], grconvnet_rects(paths["pos"]))


# -- the synthetic export, read by GR-ConvNet's conventions ---------------------------------

@pytest.fixture(scope="module")
def synthetic_cornell(tmp_path_factory) -> Path:
    from vlgrasp.data.synthetic.generate import GeneratorConfig, generate_scene

    out = tmp_path_factory.mktemp("synthetic_cornell")
    cfg = GeneratorConfig(seed=5, scenes=1, max_objects=2, jacquard_every=0, cornell_every=1)
    generate_scene(cfg, 0, out)
    return out / "cornell"


def test_synthetic_export_writes_robot_frame_points(synthetic_cornell):
    points = grconvnet_points(synthetic_cornell / "01" / "pcd0100.txt")
    x, y, z = points[:, 0], points[:, 1], points[:, 2]
    # The camera looks down on the table top (robot z = 0) from above x = 0.5 m, in mm.
    assert abs(float(np.median(z))) < 2.0
    assert 450.0 < float(np.median(x)) < 550.0 and abs(float(np.median(y))) < 50.0
    assert x.min() > 200.0 and x.max() < 800.0


def test_synthetic_export_reads_as_grconvnet_reads_it(synthetic_cornell):
    pcd = synthetic_cornell / "01" / "pcd0100.txt"
    theirs = grconvnet_depth(pcd)
    sample = CornellDataset(synthetic_cornell).load_sample(0)
    np.testing.assert_allclose(read_depth(synthetic_cornell / "01" / "pcd0100d.tiff"), theirs,
                               rtol=1e-6)
    np.testing.assert_allclose(sample["depth"], theirs, rtol=1e-6)
    from_pcd = CornellDataset(synthetic_cornell, depth="pcd").load_sample(0)["depth"]
    np.testing.assert_array_equal(from_pcd, sample["depth"])
    for key, ours in (("pos_path", sample["grasps"]), ("neg_path", sample["neg_grasps"])):
        assert len(ours) > 0
        assert_same_rects(ours, grconvnet_rects(sample[key]))
        assert np.all(signed_areas(sample[key]) < 0)


def test_synthetic_camera_pose_is_the_documented_one(synthetic_cornell):
    from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_T_ROBOT_CAM, points_in_camera
    from vlgrasp.data.synthetic.generate import cornell_T_robot_cam
    from vlgrasp.tabletop.scene import WORKSPACE_CENTER, CameraSpec

    camera = CameraSpec(width=640, height=480, fov_y_deg=40.0,
                        eye=(*WORKSPACE_CENTER, 0.55)).camera()
    np.testing.assert_allclose(cornell_T_robot_cam(camera), SYNTHETIC_T_ROBOT_CAM, atol=1e-12)
    # Planar depth through that pose: the table top lies 0.55 m down the optical axis.
    planar = CornellDataset(synthetic_cornell, depth="pcd-planar",
                            T_robot_cam=SYNTHETIC_T_ROBOT_CAM).load_sample(0)["depth"]
    assert float(np.median(planar)) == pytest.approx(0.55, abs=2e-3)
    p_cam = points_in_camera(SYNTHETIC_T_ROBOT_CAM, [[0.5, 0.0, 0.0]])
    np.testing.assert_allclose(p_cam, [[0.0, 0.0, 0.55]], atol=1e-12)


def test_module_text_says_holes_are_inpainted():
    import vlgrasp.data.datasets.cornell as cornell

    doc = " ".join(cornell.__doc__.split())
    assert "robot-base frame" in doc and "inpainted" in doc
    assert "0 where there is none" not in doc
