"""The official Jacquard samples (``../shared/realdata/jacquard``: 5 objects, 25 scenes) through
``JacquardDataset``: scene and grasp counts, rectangles as GR-ConvNet reads them, depth in
metres, both depth kinds.

GR-ConvNet's reading (``GraspRectangles.load_from_jacquard_file`` of skumra/robotic-grasping,
``utils/dataset_processing/grasp.py``) is restated here from its published steps, independently
of the package: each text-mode line ``x;y;theta;w;h`` (the newline cut off) is a grasp centred
at row ``y``, column ``x``, angle ``-theta`` degrees (Jacquard's angles are flipped), length
(opening, along the grasp axis) ``w`` and width (jaw size, across it) ``h``; its rectangle's
corners are ``centre ± w/2 · (−sin a, cos a) ± h/2 · (cos a, sin a)`` in (row, col), taken in
the order ``(−,−), (+,−), (+,+), (−,+)`` of (axis, jaw) half-steps.
"""

from __future__ import annotations

import math
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from realdata_paths import realdata

from vlgrasp.core.geometry import angle_diff, rects_to_corners
from vlgrasp.data.datasets.jacquard import (
    DEPTH_KINDS,
    JacquardDataset,
    read_jacquard_depth,
    read_jacquard_grasps,
)

N_GRASP_LINES = 2901  # the sample pack's grasp lines over its 25 scenes (README of realdata)


def pillow():
    """Pillow's Image module (torchvision's image library): a second, independent decoder."""
    return pytest.importorskip("PIL.Image")


def grconvnet_corners(path) -> np.ndarray:
    """(N, 4, 2) corners (row, col) of every line, as GR-ConvNet's Jacquard loader forms them."""
    out = []
    with open(path) as f:  # text mode: CRLF arrives as "\n", which line[:-1] cuts off
        for line in f:
            x, y, theta, w, h = [float(v) for v in line[:-1].split(";")]
            a = -theta / 180.0 * math.pi
            xo, yo = math.cos(a), math.sin(a)
            y1, x1 = y + w / 2 * yo, x - w / 2 * xo
            y2, x2 = y - w / 2 * yo, x + w / 2 * xo
            out.append([[y1 - h / 2 * xo, x1 - h / 2 * yo], [y2 - h / 2 * xo, x2 - h / 2 * yo],
                        [y2 + h / 2 * xo, x2 + h / 2 * yo], [y1 + h / 2 * xo, x1 + h / 2 * yo]])
    return np.array(out).reshape(-1, 4, 2)


def grconvnet_rect_terms(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(angle, length, width) of (N, 4, 2) (row, col) corners, as its ``GraspRectangle``
    properties compute them: the angle of edge 0→1 wrapped to [-pi/2, pi/2), |0→1|, |1→2|."""
    d01, d12 = points[:, 1] - points[:, 0], points[:, 2] - points[:, 1]
    angle = (np.arctan2(-d01[:, 0], d01[:, 1]) + np.pi / 2) % np.pi - np.pi / 2
    return angle, np.hypot(*d01.T), np.hypot(*d12.T)


@pytest.fixture(scope="module")
def root() -> Path:
    return realdata("jacquard")


def test_scene_and_grasp_counts(root):
    ds = JacquardDataset(root)
    assert len(ds) == 25 and len(ds.objects) == 5
    assert Counter(s["obj"] for s in ds.samples) == {obj: 5 for obj in ds.objects}
    assert sorted({s["n"] for s in ds.samples}) == [0, 1, 2, 3, 4]
    total = 0
    for s in ds.samples:
        raw = s["grasps_path"].read_bytes()
        lines = raw.split(b"\r\n")
        assert lines[-1] == b"" and b"\n" not in b"".join(lines), f"{s['grasps_path']}: not CRLF"
        grasps = read_jacquard_grasps(s["grasps_path"])
        assert grasps.shape == (len(lines) - 1, 5) and np.isfinite(grasps).all()
        total += len(grasps)
    assert total == N_GRASP_LINES


@pytest.mark.parametrize("pick", [0, 12, 24])
def test_rectangles_are_grconvnets(root, pick):
    path = JacquardDataset(root)[pick]["grasps_path"]
    rects = read_jacquard_grasps(path)  # (N, 5) x, y, theta rad, w, h
    theirs = grconvnet_corners(path)  # (N, 4, 2) (row, col)
    assert len(rects) == len(theirs) > 0
    # The same four corners; GR-ConvNet lists them in the opposite turn (clockwise on screen,
    # ours counter-clockwise as Cornell's files), so its edge 3→2 is our edge 0→1.
    np.testing.assert_allclose(rects_to_corners(rects), theirs[:, ::-1, ::-1], rtol=0,
                               atol=1e-9)
    angle, length, width = grconvnet_rect_terms(theirs)
    assert angle_diff(rects[:, 2], angle).max() < 1e-9
    np.testing.assert_allclose(rects[:, 3], length, rtol=1e-12)  # opening along the axis
    np.testing.assert_allclose(rects[:, 4], width, rtol=1e-12)  # jaw size across it


def test_one_samples_fields_and_angle_sign(root):
    """The first line of one scene, field by field: degrees flipped, opening then jaw."""
    path = JacquardDataset(root)[10]["grasps_path"]
    x, y, theta, w, h = [float(v) for v in path.read_text().splitlines()[0].split(";")]
    got = read_jacquard_grasps(path)[0]
    assert (got[0], got[1], got[3], got[4]) == (x, y, w, h)
    assert angle_diff(got[2], -math.radians(theta)) < 1e-12


@pytest.mark.parametrize("kind", list(DEPTH_KINDS))
def test_depth_kinds_read_as_stored(root, kind):
    """Each depth kind decodes (float32 LZW) as Pillow decodes it; stereo's -1 reads NaN."""
    ds = JacquardDataset(root, depth=kind)
    assert all(s["depth_path"].name.endswith(DEPTH_KINDS[kind]) for s in ds.samples)
    for i in (0, 13, 24):
        sample = ds.load_sample(i)
        depth = sample["depth"]  # (1024, 1024) float32 m
        stored = np.asarray(pillow().open(sample["depth_path"]))
        assert depth.dtype == np.float32 and depth.shape == stored.shape == (1024, 1024)
        assert sample["rgb"].shape == (1024, 1024, 3) and sample["mask"].shape == (1024, 1024)
        missing = stored < 0
        assert set(np.unique(stored[missing]).tolist()) <= {-1.0}
        assert np.array_equal(np.isnan(depth), missing)
        assert np.array_equal(depth[~missing], stored[~missing])
        if kind == "perfect":
            assert not missing.any()
        else:  # a few percent of the pixels have no stereo match
            assert 0 < missing.mean() < 0.05


def test_perfect_depth_is_metres(root):
    """Metres, in every scene: the (slanted) table 1.4–1.6 m from the camera, objects nearer."""
    for s in JacquardDataset(root).samples:
        depth = read_jacquard_depth(s["depth_path"])
        assert np.isfinite(depth).all()
        assert 1.2 < depth.min() and depth.max() < 1.6
        assert 1.45 < np.median(depth) < 1.55  # mostly table


def test_unknown_depth_kind_is_refused(root):
    with pytest.raises(ValueError, match="perfect, stereo"):
        JacquardDataset(root, depth="kinect")
