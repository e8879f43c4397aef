"""Cornell grasping dataset: ``<root>/<nn>/pcdNNNN{r.png, .txt, d.tiff, cpos.txt, cneg.txt}``.

* ``r.png``: 640x480 RGB.  ``.txt``: PCD v0.7 ASCII point cloud, fields ``x y z rgb index``; x y z
  in millimetres in the robot-base frame (x forward, "relative to the base of the robot" as
  Cornell's README says; see :mod:`vlgrasp.data.datasets.cornell_frames`), ``rgb`` the float32 bit
  pattern of ``0x00RRGGBB``, ``index`` = row * 640 + col.  ``d.tiff``: float32 depth in metres
  as GR-ConvNet's ``generate_cornell_depth.py`` makes it: the range sqrt(x²+y²+z²) / 1000 of
  the point at each pixel, the pixels without a point inpainted (OpenCV Navier-Stokes, radius 1;
  :func:`vlgrasp.data.datasets.cornell_pcd.fill_holes`).
* ``cpos.txt`` / ``cneg.txt``: four ``x y`` lines (column, row) per rectangle, corner 0 → 1 along
  the grasp axis, the corners counter-clockwise on screen; a rectangle with a NaN corner is
  skipped and counted.

Sample ``j`` (0-based) lives in folder ``nn = j // 100 + 1`` as ``NNNN = nn * 100 + j % 100``.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from vlgrasp.core.geometry import corners_to_rects, rects_to_corners
from vlgrasp.core.io import atomic_write_text
from vlgrasp.data.datasets.cornell_frames import check_transform
from vlgrasp.data.datasets.cornell_pcd import (
    PCD_SHAPE,
    fill_holes,
    format_pcd,
    pack_rgb,
    range_depth,
    read_pcd_depth,
)
from vlgrasp.data.datasets.image_io import read_depth, read_rgb, write_depth, write_rgb

__all__ = ["sample_paths", "write_cornell_sample", "read_pcd_depth", "read_cornell_corners",
           "read_cornell_rects", "CornellDataset"]

DECIMALS = 3  # fixed precision of written corner coordinates (px)
DEPTH_SOURCES = ("tiff", "pcd", "pcd-planar")  # `CornellDataset(depth=...)`
_NUMBER = re.compile(r"pcd(\d{4})cpos\.txt")


def sample_number(j: int) -> tuple[str, int]:
    """``(folder nn, NNNN)`` of 0-based sample ``j``: ``0 → ("01", 100)``, ``105 → ("02", 205)``."""
    if j < 0:
        raise ValueError(f"sample index must be >= 0, got {j}")
    nn = j // 100 + 1
    return f"{nn:02d}", nn * 100 + j % 100


def sample_paths(root, j: int) -> dict[str, Path]:
    """``{"rgb", "pcd", "depth", "pos", "neg"}`` → the file paths of 0-based sample ``j``."""
    folder, number = sample_number(j)
    stem = Path(root, folder, f"pcd{number:04d}")
    return {"rgb": Path(f"{stem}r.png"), "pcd": Path(f"{stem}.txt"),
            "depth": Path(f"{stem}d.tiff"), "pos": Path(f"{stem}cpos.txt"),
            "neg": Path(f"{stem}cneg.txt")}


def format_cornell_rects(rects: np.ndarray) -> str:
    """(N, 5) package rects → cpos/cneg text: four ``x y`` corner lines each; NaN as ``NaN``."""
    corners = rects_to_corners(np.asarray(rects, dtype=np.float64).reshape(-1, 5)) + 0.0

    def fmt(v: float) -> str:
        return "NaN" if np.isnan(v) else f"{v:.{DECIMALS}f}"

    return "".join(f"{fmt(x)} {fmt(y)}\n" for x, y in corners.reshape(-1, 2).tolist())


def read_cornell_corners(path) -> tuple[np.ndarray, int]:
    """Parse a cpos/cneg file into ``(corners (N, 4, 2) float64 (x, y) px as written,
    n_skipped_nan)``: four lines per rectangle, a rectangle with a NaN coordinate dropped and
    counted (GR-ConvNet's ``load_from_cornell_file`` drops it too; it also rounds each
    coordinate to an integer pixel, which is not done here).

    Blank lines and line ends (LF or CRLF, trailing spaces) are ignored. Raises ValueError naming
    the file and 1-based line of a line that is not two numbers, of an infinite coordinate, or
    where a rectangle is cut short (the count of corner lines is not a multiple of 4).
    """
    path = Path(path)
    numbered = [(n, line) for n, line in
                enumerate(path.read_text(encoding="utf-8").splitlines(), start=1) if line.strip()]
    values = []
    for lineno, line in numbered:
        parts = line.split()
        try:
            xy = [float(v) for v in parts]
        except ValueError:
            xy = []
        if len(xy) != 2 or np.isinf(xy).any():
            raise ValueError(f"{path}:{lineno}: expected a corner 'x y', got {line!r}")
        values.append(xy)
    if len(values) % 4:
        start = numbered[len(values) - len(values) % 4][0]
        raise ValueError(f"{path}:{start}: rectangle cut short ({len(values)} corner lines is "
                         f"not a multiple of 4)")
    corners = np.array(values, dtype=np.float64).reshape(-1, 4, 2)
    has_nan = np.isnan(corners).any(axis=(1, 2))
    return corners[~has_nan], int(has_nan.sum())


def read_cornell_rects(path) -> tuple[np.ndarray, int]:
    """Parse a cpos/cneg file into ``(rects (N, 5) package convention, n_skipped_nan)``: the
    corners of :func:`read_cornell_corners` through ``corners_to_rects``. Errors as there.
    """
    corners, skipped = read_cornell_corners(path)
    rects = corners_to_rects(corners) if len(corners) else np.zeros((0, 5))
    return rects, skipped


def _check_points(rgb, points_robot_m, pixel_index) -> tuple[np.ndarray, np.ndarray]:
    """Validate writer inputs; return (xyz millimetres float32 (N, 3), index int64 (N,))."""
    if rgb.shape != (*PCD_SHAPE, 3) or rgb.dtype != np.uint8:
        raise ValueError(f"rgb must be uint8 {(*PCD_SHAPE, 3)}, got {rgb.dtype} {rgb.shape}")
    points = np.asarray(points_robot_m, dtype=np.float64)
    index = np.asarray(pixel_index)
    if points.ndim != 2 or points.shape[1] != 3 or index.shape != (len(points),):
        raise ValueError(f"points must be (N, 3) with pixel_index (N,), got {points.shape} "
                         f"and {index.shape}")
    if not np.isfinite(points).all():
        raise ValueError("points must be finite")
    if index.size and (not np.array_equal(index, np.round(index)) or index.min() < 0
                       or index.max() >= rgb.shape[0] * rgb.shape[1]):
        raise ValueError("pixel_index must be integers in [0, 480 * 640)")
    index = index.astype(np.int64)
    if len(np.unique(index)) != len(index):
        raise ValueError("pixel_index must not repeat a pixel")
    return (points * 1000.0).astype(np.float32), index


def write_cornell_sample(root, j: int, rgb: np.ndarray, points_robot_m: np.ndarray,
                         pixel_index: np.ndarray, pos_rects: np.ndarray,
                         neg_rects: np.ndarray) -> dict[str, Path]:
    """Write the five files of 0-based sample ``j`` (atomic, deterministic); return their paths.

    ``rgb`` (480, 640, 3) uint8; ``points_robot_m`` (N, 3) robot-base-frame metres, as the real
    files hold them (stored as float32 millimetres); ``pixel_index`` (N,) distinct
    ``row * 640 + col``; rects (N, 5) / (M, 5) in the package convention. The d.tiff is
    GR-ConvNet's derivation (range, holes inpainted) of the float32 values the .txt stores, so
    ``read_pcd_depth`` of the .txt equals it exactly.
    """
    rgb = np.asarray(rgb)
    xyz_mm, index = _check_points(rgb, points_robot_m, pixel_index)
    paths = sample_paths(root, j)
    write_rgb(paths["rgb"], rgb)
    colours = pack_rgb(rgb.reshape(-1, 3)[index])
    atomic_write_text(paths["pcd"], format_pcd(xyz_mm, colours, index))
    write_depth(paths["depth"], fill_holes(range_depth(xyz_mm, index, rgb.shape[:2])))
    atomic_write_text(paths["pos"], format_cornell_rects(pos_rects))
    atomic_write_text(paths["neg"], format_cornell_rects(neg_rects))
    return paths


def _record(pos_path: Path) -> dict:
    number = int(_NUMBER.fullmatch(pos_path.name).group(1))
    stem = pos_path.parent / f"pcd{number:04d}"
    return {"number": number, "j": (number // 100 - 1) * 100 + number % 100,
            "rgb_path": Path(f"{stem}r.png"), "pcd_path": Path(f"{stem}.txt"),
            "depth_path": Path(f"{stem}d.tiff"), "pos_path": pos_path,
            "neg_path": Path(f"{stem}cneg.txt"), "object_id": None}


class CornellDataset(Sequence):
    """Samples of a Cornell root, one per ``pcdNNNNcpos.txt``, sorted by NNNN.

    ``self[i]``: ``number``, ``j``, ``rgb_path``, ``pcd_path``, ``depth_path`` (d.tiff),
    ``pos_path``, ``neg_path`` and ``object_id`` (always None here: object-wise splits read
    each image's object from Cornell's ``z.txt``, see :mod:`vlgrasp.data.grasp.splits`).
    ``depth="tiff"`` reads d.tiff and falls back to the point cloud when it is missing;
    ``depth="pcd"`` always derives it from the point cloud (the same range as d.tiff, holes
    inpainted alike); ``depth="pcd-planar"`` takes each point's z in the camera frame instead,
    through ``T_robot_cam`` (the camera's pose in the robot-base frame of the points, metres;
    required, since Cornell does not publish its camera's; the synthetic export's is
    :data:`vlgrasp.data.datasets.cornell_frames.SYNTHETIC_T_ROBOT_CAM`) — the planar depth of the
    synthetic scenes and of Jacquard, where a flat table is flat.
    """

    def __init__(self, root, depth: str = "tiff", T_robot_cam=None):
        if depth not in DEPTH_SOURCES:
            raise ValueError(f"depth must be one of {', '.join(DEPTH_SOURCES)}, got {depth!r}")
        if depth == "pcd-planar":
            if T_robot_cam is None:
                raise ValueError("depth='pcd-planar' needs T_robot_cam (the camera pose in the "
                                 "robot-base frame of Cornell's points)")
            T_robot_cam = check_transform(T_robot_cam)
        self.T_robot_cam = T_robot_cam
        self.root, self.depth = Path(root), depth
        if not self.root.is_dir():
            raise FileNotFoundError(f"{self.root}: Cornell root folder not found")
        found = [p for p in self.root.glob("*/pcd*cpos.txt") if _NUMBER.fullmatch(p.name)]
        self.samples = sorted((_record(p) for p in found), key=lambda r: r["number"])
        numbers = [r["number"] for r in self.samples]
        if len(set(numbers)) != len(numbers):
            raise ValueError(f"{self.root}: a pcdNNNN number appears in two folders")

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        return dict(self.samples[i])

    def _depth(self, sample: dict, shape: tuple[int, int]) -> np.ndarray:
        if self.depth == "tiff" and sample["depth_path"].is_file():
            return read_depth(sample["depth_path"])
        if sample["pcd_path"].is_file():
            kind = "planar" if self.depth == "pcd-planar" else "range"
            return read_pcd_depth(sample["pcd_path"], shape, kind, self.T_robot_cam)
        looked = [sample["pcd_path"]] if self.depth != "tiff" else [sample["depth_path"],
                                                                     sample["pcd_path"]]
        raise FileNotFoundError("no depth for sample: missing " + " and ".join(map(str, looked)))

    def load_sample(self, i: int) -> dict:
        """``self[i]`` plus ``rgb``, ``depth`` (float32 m), ``grasps`` (positive rects (N, 5)),
        ``neg_grasps`` (M, 5) and ``n_skipped`` (NaN rectangles dropped from both files).

        Raises FileNotFoundError naming a missing rgb, depth source or rectangle file.
        """
        sample = self[i]
        for key in ("rgb_path", "neg_path"):
            if not sample[key].is_file():
                raise FileNotFoundError(f"{sample[key]}: missing")
        sample["rgb"] = read_rgb(sample["rgb_path"])
        sample["depth"] = self._depth(sample, sample["rgb"].shape[:2])
        sample["grasps"], pos_skipped = read_cornell_rects(sample["pos_path"])
        sample["neg_grasps"], neg_skipped = read_cornell_rects(sample["neg_path"])
        sample["n_skipped"] = pos_skipped + neg_skipped
        return sample
