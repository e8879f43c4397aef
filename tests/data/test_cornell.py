"""Cornell files: numbering, PCD text and depth, corner files, dataset listing, corrupt input."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.geometry import angle_diff
from vlgrasp.data.datasets import __main__ as datasets_command
from vlgrasp.data.datasets import cornell
from vlgrasp.data.datasets.cornell import (
    CornellDataset,
    read_cornell_rects,
    read_pcd_depth,
    sample_paths,
    write_cornell_sample,
)
from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_T_ROBOT_CAM
from vlgrasp.data.datasets.cornell_pcd import pcd_header, unpack_rgb
from vlgrasp.data.datasets.image_io import read_depth

TOL = 0.5 * 10.0**-cornell.DECIMALS + 1e-9


def _point_table(path) -> np.ndarray:
    return np.loadtxt(path, skiprows=10, ndmin=2)


def _assert_same_rects(read, written):
    np.testing.assert_allclose(read[:, :2], written[:, :2], atol=TOL)
    np.testing.assert_allclose(read[:, 3:], written[:, 3:], atol=4 * TOL)
    # Corner rounding of ±TOL moves the axis direction by about TOL / w radians.
    assert np.all(angle_diff(read[:, 2], written[:, 2]) < 4 * TOL / written[:, 3])


@pytest.mark.parametrize(("j", "folder", "number"), [(0, "01", 100), (99, "01", 199),
                                                      (105, "02", 205), (934, "10", 1034)])
def test_numbering(j, folder, number):
    assert cornell.sample_number(j) == (folder, number)
    assert sample_paths("R", j)["rgb"].as_posix() == f"R/{folder}/pcd{number:04d}r.png"


def test_pcd_header_and_pixel_index(cornell_root):
    root, written = cornell_root
    sample = written[101]
    paths = sample_paths(root, 101)
    lines = paths["pcd"].read_text().splitlines()
    assert lines[:10] == pcd_header(200).splitlines()
    assert lines[0] == "# .PCD v.7 - Point Cloud Data file format"
    assert lines[1] == "FIELDS x y z rgb index" and lines[9] == "DATA ascii"
    table = _point_table(paths["pcd"])
    np.testing.assert_array_equal(table[:, 4], sample["index"])
    np.testing.assert_allclose(table[:, :3], sample["points"] * 1000.0, rtol=1e-6, atol=1e-4)
    # rgb holds the colour of the pixel the index names (row = index // 640, col = index % 640).
    rows, cols = sample["index"] // 640, sample["index"] % 640
    colours = unpack_rgb(table[:, 3].astype(np.float32))
    np.testing.assert_array_equal(colours, sample["rgb"][rows, cols])


def test_depth_from_pcd_equals_tiff(cornell_root):
    root, written = cornell_root
    sample, paths = written[0], sample_paths(root, 0)
    from_pcd = read_pcd_depth(paths["pcd"])
    from_tiff = read_depth(paths["depth"])
    assert from_pcd.dtype == np.float32 and from_pcd.shape == (480, 640)
    np.testing.assert_array_equal(from_pcd, from_tiff)
    rows, cols = sample["index"] // 640, sample["index"] % 640
    np.testing.assert_allclose(from_pcd[rows, cols], np.linalg.norm(sample["points"], axis=1),
                               rtol=1e-6)
    hole = np.ones((480, 640), bool)
    hole[rows, cols] = False
    # Holes are inpainted from the points around them (GR-ConvNet's d.tiff), never left 0.
    known = from_pcd[rows, cols]
    assert known.min() - 1e-6 <= from_pcd[hole].min() and from_pcd[hole].max() <= known.max()
    raw = read_pcd_depth(paths["pcd"], fill=False)
    assert np.all(raw[hole] == 0.0)
    np.testing.assert_allclose(raw[rows, cols], known, rtol=1e-6)  # inpainting's scaling


def test_rects_round_trip_and_nan_skip(cornell_root):
    root, written = cornell_root
    pos, skipped = read_cornell_rects(sample_paths(root, 0)["pos"])
    expected = written[0]["pos"]
    assert skipped == 1 and len(pos) == 2
    _assert_same_rects(pos, expected[~np.isnan(expected).any(axis=1)])
    neg, skipped = read_cornell_rects(sample_paths(root, 101)["neg"])
    assert skipped == 0
    _assert_same_rects(neg, written[101]["neg"])


def test_first_corner_edge_is_the_grasp_axis(tmp_path):
    path = tmp_path / "pcd0100cpos.txt"
    path.write_text("10 20\n40 20\n40 30\n10 30\n")  # 30 px along x, 10 px jaws
    rects, _ = read_cornell_rects(path)
    np.testing.assert_allclose(rects, [[25.0, 25.0, 0.0, 30.0, 10.0]])


def test_bad_corner_files_name_file_and_line(tmp_path):
    path = tmp_path / "pcd0100cpos.txt"
    path.write_text("1 2\n3 4\n5 6\n7 8\n9 10\n11 12\n")
    with pytest.raises(ValueError, match=r"pcd0100cpos\.txt:5: rectangle cut short"):
        read_cornell_rects(path)
    path.write_text("1 2\n3\n5 6\n7 8\n")
    with pytest.raises(ValueError, match=r"pcd0100cpos\.txt:2: expected a corner"):
        read_cornell_rects(path)
    path.write_text("")
    assert read_cornell_rects(path)[0].shape == (0, 5)


def test_malformed_point_line_names_file_and_line(cornell_root):
    root, _ = cornell_root
    path = sample_paths(root, 0)["pcd"]
    lines = path.read_text().splitlines()
    lines[14] = lines[14].rsplit(" ", 2)[0]  # drop the rgb and index fields
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"pcd0100\.txt:15: malformed point line"):
        read_pcd_depth(path)
    lines[14] = "1 2 3 4 999999999"  # index beyond the image
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"pcd0100\.txt:15:.*index"):
        read_pcd_depth(path)


def test_bad_header_and_truncation(cornell_root):
    root, _ = cornell_root
    path = sample_paths(root, 0)["pcd"]
    text = path.read_text()
    path.write_text(text.replace("FIELDS x y z rgb index", "FIELDS x y z index"))
    with pytest.raises(ValueError, match=r"pcd0100\.txt:2: FIELDS"):
        read_pcd_depth(path)
    path.write_text(text[: len(text) // 2].rsplit("\n", 1)[0] + "\n")
    with pytest.raises(ValueError, match="POINTS 200"):
        read_pcd_depth(path)
    path.write_text("not a point cloud\n")
    with pytest.raises(ValueError, match="no 'DATA ascii'"):
        read_pcd_depth(path)


def test_writes_are_deterministic(tmp_path, cornell_root):
    _, written = cornell_root
    s = written[101]
    args = (s["rgb"], s["points"], s["index"], s["pos"], s["neg"])
    a = write_cornell_sample(tmp_path / "a", 101, *args)
    b = write_cornell_sample(tmp_path / "b", 101, *args)
    assert all(a[k].read_bytes() == b[k].read_bytes() for k in a)


def test_writer_rejects_repeated_pixels(tmp_path):
    rgb = np.zeros((480, 640, 3), np.uint8)
    with pytest.raises(ValueError, match="repeat"):
        write_cornell_sample(tmp_path, 0, rgb, np.ones((2, 3)), np.array([5, 5]),
                             np.zeros((0, 5)), np.zeros((0, 5)))


def test_dataset_lists_and_loads(cornell_root):
    root, written = cornell_root
    data = CornellDataset(root)
    assert [s["number"] for s in data] == [100, 201] and [s["j"] for s in data] == [0, 101]
    assert all(s["object_id"] is None for s in data)
    sample = data.load_sample(0)
    assert sample["rgb"].shape == (480, 640, 3) and sample["n_skipped"] == 1
    assert sample["grasps"].shape == (2, 5) and sample["neg_grasps"].shape == (1, 5)
    np.testing.assert_array_equal(sample["rgb"], written[0]["rgb"])
    from_pcd = CornellDataset(root, depth="pcd").load_sample(0)["depth"]
    np.testing.assert_array_equal(from_pcd, sample["depth"])


def test_missing_tiff_falls_back_to_pcd_then_fails(cornell_root):
    root, _ = cornell_root
    paths = sample_paths(root, 101)
    expected = read_depth(paths["depth"])
    paths["depth"].unlink()
    data = CornellDataset(root)
    np.testing.assert_array_equal(data.load_sample(1)["depth"], expected)
    paths["pcd"].unlink()
    with pytest.raises(FileNotFoundError, match=r"pcd0201d\.tiff and .*pcd0201\.txt"):
        data.load_sample(1)


def test_planar_depth_is_each_points_camera_z(cornell_root):
    root, written = cornell_root
    sample = written[0]
    planar = CornellDataset(root, depth="pcd-planar",
                            T_robot_cam=SYNTHETIC_T_ROBOT_CAM).load_sample(0)["depth"]
    assert planar.dtype == np.float32 and planar.shape == (480, 640)
    rows, cols = sample["index"] // 640, sample["index"] % 640
    np.testing.assert_allclose(planar[rows, cols], sample["points_cam"][:, 2], rtol=1e-6)
    raw = read_pcd_depth(sample_paths(root, 0)["pcd"], kind="planar",
                         T_robot_cam=SYNTHETIC_T_ROBOT_CAM, fill=False)
    hole = np.ones((480, 640), bool)
    hole[rows, cols] = False
    assert np.all(raw[hole] == 0.0) and np.all(planar[hole] > 0.0)
    with pytest.raises(ValueError, match="depth kind must be one of"):
        read_pcd_depth(sample_paths(root, 0)["pcd"], kind="disparity")
    # Cornell's points are robot-frame: a planar depth without the camera pose is refused.
    with pytest.raises(ValueError, match="needs T_robot_cam"):
        CornellDataset(root, depth="pcd-planar")
    with pytest.raises(ValueError, match="needs T_robot_cam"):
        read_pcd_depth(sample_paths(root, 0)["pcd"], kind="planar")
    with pytest.raises(ValueError, match="T_robot_cam must be a rigid transform"):
        CornellDataset(root, depth="pcd-planar", T_robot_cam=np.diag([2.0, 1, 1, 1]))


def test_depth_argument_is_checked(tmp_path):
    with pytest.raises(ValueError, match="depth must be"):
        CornellDataset(tmp_path, depth="png")


def test_cli_prints_counts(cornell_root, capsys):
    root, _ = cornell_root
    assert datasets_command.main(["cornell", "--root", str(root)]) == 0
    out = capsys.readouterr().out
    assert "2 samples in 2 folders, 4 positive and 2 negative" in out
    assert "1 NaN rectangles skipped" in out
