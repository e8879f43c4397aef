"""Real Cornell-format files (``../shared/realdata/cornell`` and the 96 multi-object annotation
files of ``../shared/realdata/grasp_multiObject``) through the Cornell reader: rectangles per
file and corners as GR-ConvNet's Cornell loader reads them, the frames' RGB and depth.

GR-ConvNet's reading (``GraspRectangles.load_from_cornell_file`` of skumra/robotic-grasping,
``utils/dataset_processing/grasp.py``) is restated here from its published steps, independently
of the package: read four lines at a time until end of file; each line ``x y`` becomes the
integer pixel ``[round(y), round(x)]`` (row, col); a rectangle where a value fails to convert
(``NaN`` cannot be rounded to an int) is skipped. A ``GraspRectangle``'s angle is that of edge
0→1 wrapped to [-pi/2, pi/2), its length |0→1|, its width |1→2|, its centre the corners' mean
truncated to int.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from realdata_paths import realdata

from vlgrasp.core.geometry import angle_diff, corners_to_rects
from vlgrasp.data.datasets.cornell import read_cornell_corners, read_cornell_rects
from vlgrasp.data.datasets.image_io import read_depth, read_rgb

N_MULTI_FILES, N_MULTI_RECTS = 96, 2904  # grasp_multiObject's annotations (README of realdata)
# pcd0140cneg.txt as released: its three rectangles, (x, y) per corner.
PCD0140_NEG = [[[327, 299.843], [312, 314], [286, 287], [301, 272.843]],
               [[223, 283.5], [236, 296], [255, 277], [242, 264.5]],
               [[190, 309.009], [201, 294], [220, 308], [209, 323.009]]]


def pillow():
    """Pillow's Image module (torchvision's image library): a second, independent decoder."""
    return pytest.importorskip("PIL.Image")


def grconvnet_corners(path) -> np.ndarray:
    """(N, 4, 2) integer (row, col) corners of the rectangles GR-ConvNet keeps."""
    kept = []
    with open(path) as f:
        while True:
            p0 = f.readline()
            if not p0:
                break
            lines = [p0, f.readline(), f.readline(), f.readline()]
            try:
                kept.append([[int(round(float(y))), int(round(float(x)))]
                             for x, y in (line.split() for line in lines)])
            except ValueError:
                continue
    return np.array(kept, dtype=np.int64).reshape(-1, 4, 2)


def grconvnet_rect_terms(points: np.ndarray):
    """(centre (N, 2) row/col, angle, length, width) of (N, 4, 2) (row, col) corners."""
    d01, d12 = points[:, 1] - points[:, 0], points[:, 2] - points[:, 1]
    angle = (np.arctan2(-d01[:, 0], d01[:, 1]) + np.pi / 2) % np.pi - np.pi / 2
    return points.mean(axis=1).astype(int), angle, np.hypot(*d01.T), np.hypot(*d12.T)


def rect_files() -> list[Path]:
    cornell = sorted(realdata("cornell").glob("pcd*c*.txt"))
    multi = sorted((realdata("grasp_multiObject") / "annotations").glob("*_annotations.txt"))
    return cornell + multi


def test_counts_per_file_are_grconvnets():
    files = rect_files()
    multi = [f for f in files if f.name.endswith("_annotations.txt")]
    assert len(multi) == N_MULTI_FILES and len(files) == N_MULTI_FILES + 2
    total = 0
    for path in files:
        corners, skipped = read_cornell_corners(path)
        lines = [line for line in path.read_text().splitlines() if line.strip()]
        assert len(corners) == len(grconvnet_corners(path)) == len(lines) // 4, path
        assert skipped == 0 and len(read_cornell_rects(path)[0]) == len(corners)
        total += len(corners) if path in multi else 0
    assert total == N_MULTI_RECTS


def test_one_files_corners_exactly():
    path = realdata("cornell") / "pcd0140cneg.txt"
    assert path.read_bytes().count(b"\r\n") == 12  # as released: CRLF, trailing spaces
    corners, skipped = read_cornell_corners(path)
    assert skipped == 0 and corners.tolist() == PCD0140_NEG


def test_corners_round_to_grconvnets_pixels():
    """Our float corners, rounded as it rounds them and swapped to (row, col), are its corners,
    in every file."""
    for path in rect_files():
        ours, _ = read_cornell_corners(path)  # (N, 4, 2) x, y
        assert np.array_equal(np.rint(ours)[..., ::-1].astype(np.int64), grconvnet_corners(path))


def test_rectangle_terms_are_grconvnets():
    """On its integer corners, our corner → rectangle reading gives its angle, length, width
    and (to the truncation of its centre) its centre."""
    for path in rect_files():
        theirs = grconvnet_corners(path)  # (N, 4, 2) row, col
        rects = corners_to_rects(theirs[..., ::-1].astype(np.float64))  # (N, 5)
        centre, angle, length, width = grconvnet_rect_terms(theirs)
        assert angle_diff(rects[:, 2], angle).max() < 1e-12, path
        np.testing.assert_allclose(rects[:, 3], length, rtol=1e-12)
        np.testing.assert_allclose(rects[:, 4], width, rtol=1e-12)
        assert np.array_equal(np.floor(rects[:, [1, 0]]).astype(int), centre)


def test_nan_rectangle_is_skipped_as_grconvnet_skips_it(tmp_path):
    """A NaN corner in a real file's layout (CRLF, trailing spaces) drops its rectangle only."""
    text = (realdata("cornell") / "pcd0140cneg.txt").read_bytes().decode()
    lines = text.split("\r\n")
    lines[5] = "NaN NaN "  # the second rectangle's second corner
    path = tmp_path / "pcd0140cneg.txt"
    path.write_bytes("\r\n".join(lines).encode())
    corners, skipped = read_cornell_corners(path)
    assert skipped == 1 and corners.tolist() == [PCD0140_NEG[0], PCD0140_NEG[2]]
    assert np.array_equal(np.rint(corners)[..., ::-1].astype(np.int64), grconvnet_corners(path))


@pytest.mark.parametrize("number", ["0100", "0101"])
def test_frames_read_as_stored(number):
    folder = realdata("cornell")
    image = pillow()
    rgb = read_rgb(folder / f"pcd{number}r.png")
    assert rgb.shape == (480, 640, 3) and rgb.dtype == np.uint8
    assert np.array_equal(rgb, np.asarray(image.open(folder / f"pcd{number}r.png").convert("RGB")))
    depth = read_depth(folder / f"pcd{number}d.tiff")  # (480, 640) float32 m
    assert depth.dtype == np.float32 and depth.shape == (480, 640)
    assert np.array_equal(depth, np.asarray(image.open(folder / f"pcd{number}d.tiff")))
    # GR-ConvNet's d.tiff: each point's range from the robot base in metres, holes inpainted.
    assert np.isfinite(depth).all() and (depth > 0).all() and depth.max() < 2.1
    assert 1.0 < np.median(depth) < 1.5


def test_absent_folder_skips_naming_where_it_looked():
    with pytest.raises(pytest.skip.Exception, match="not found at .*shared/realdata/no-such"):
        realdata("no-such")
