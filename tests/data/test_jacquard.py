"""Jacquard files: grasp text round trip, the angle sign, listing order and corrupt input."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.core.geometry import wrap_half_pi
from vlgrasp.data.datasets import __main__ as datasets_command
from vlgrasp.data.datasets import jacquard
from vlgrasp.data.datasets.jacquard import (
    JacquardDataset,
    read_jacquard_grasps,
    write_jacquard_sample,
)

TOL = 0.5 * 10.0**-jacquard.DECIMALS  # half a unit of the written precision


def _assert_same_grasps(read, written):
    np.testing.assert_allclose(read[:, [0, 1, 3, 4]], written[:, [0, 1, 3, 4]], atol=TOL)
    # θ is written in degrees: the tolerance in radians is TOL degrees.
    np.testing.assert_allclose(wrap_half_pi(read[:, 2] - written[:, 2]), 0.0,
                               atol=np.deg2rad(TOL) + 1e-12)


def test_grasps_round_trip(jacquard_root):
    root, written = jacquard_root
    for (obj, n), grasps in written.items():
        read = read_jacquard_grasps(root / obj / f"{n}_{obj}_grasps.txt")
        assert read.shape == grasps.shape
        _assert_same_grasps(read, grasps)


def test_angle_is_degrees_with_opposite_sign(tmp_path):
    rgb, depth = np.zeros((4, 4, 3), np.uint8), np.ones((4, 4), np.float32)
    grasps = np.array([[10.0, 20.0, np.pi / 6, 30.0, 8.0]])  # 30° anticlockwise
    paths = write_jacquard_sample(tmp_path, "o", 0, rgb, depth, np.zeros((4, 4), np.uint8),
                                  grasps)
    assert paths["grasps"].read_text() == "10.000;20.000;-30.000;30.000;8.000\n"
    paths["grasps"].write_text("1;2;45;3;4\n")  # Jacquard 45° = ours -π/4
    np.testing.assert_allclose(read_jacquard_grasps(paths["grasps"]),
                               [[1.0, 2.0, -np.pi / 4, 3.0, 4.0]])


def test_writes_are_deterministic(tmp_path):
    args = (np.full((4, 4, 3), 9, np.uint8), np.full((4, 4), 0.7, np.float32),
            np.eye(4, dtype=np.uint8), np.array([[1.0, 2.0, -0.0, 3.0, 4.0]]))
    a = write_jacquard_sample(tmp_path / "a", "o", 3, *args)
    b = write_jacquard_sample(tmp_path / "b", "o", 3, *args)
    assert all(a[k].read_bytes() == b[k].read_bytes() for k in a)
    assert "-0.000" not in a["grasps"].read_text()


def test_dataset_lists_sorted_and_loads(jacquard_root):
    root, written = jacquard_root
    data = JacquardDataset(root)
    assert [(s["obj"], s["n"]) for s in data] == sorted(written)  # numeric n: 0 before 10
    assert data.objects == ["3c9a2d", "b7e1f0"]
    record = data[2]
    assert record["rgb_path"] == root / "b7e1f0" / "10_b7e1f0_RGB.png"
    assert record["depth_path"].name == "10_b7e1f0_perfect_depth.tiff"
    assert record["mask_path"].name == "10_b7e1f0_mask.png"
    sample = data.load_sample(2)
    assert sample["rgb"].shape == (16, 16, 3) and sample["depth"].dtype == np.float32
    assert sample["mask"].shape == (16, 16)
    _assert_same_grasps(sample["grasps"], written[("b7e1f0", 10)])


def test_truncated_line_names_file_and_line(jacquard_root):
    root, _ = jacquard_root
    path = root / "3c9a2d" / "1_3c9a2d_grasps.txt"
    path.write_text(path.read_text() + "12.5;40.0;3")
    n_lines = len(path.read_text().splitlines())
    with pytest.raises(ValueError, match=rf"1_3c9a2d_grasps\.txt:{n_lines}: expected"):
        read_jacquard_grasps(path)
    path.write_text("1;2;3;4;five\n")
    with pytest.raises(ValueError, match=r"grasps\.txt:1:"):
        read_jacquard_grasps(path)


def test_missing_depth_file_is_named(jacquard_root):
    root, _ = jacquard_root
    (root / "b7e1f0" / "0_b7e1f0_perfect_depth.tiff").unlink()
    data = JacquardDataset(root)
    with pytest.raises(FileNotFoundError, match=r"0_b7e1f0_perfect_depth\.tiff"):
        data.load_sample(1)


def test_missing_root(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        JacquardDataset(tmp_path / "nowhere")


def test_cli_prints_counts(jacquard_root, capsys):
    root, written = jacquard_root
    assert datasets_command.main(["jacquard", "--root", str(root)]) == 0
    n_grasps = sum(len(g) for g in written.values())
    assert f"2 objects, 3 samples, {n_grasps} grasps" in capsys.readouterr().out
