"""The Cornell point-cloud text file (PCD v0.7, ``DATA ascii``, fields ``x y z rgb index``).

The header is the ten lines the real files carry (no ``VERSION`` line). A point line is
``x y z rgb index``: millimetres in the robot-base frame (x forward; see
:mod:`vlgrasp.data.datasets.cornell_frames`), the float32 bit pattern of the packed colour
``0x00RRGGBB``, and the pixel ``index = row * width + col``.

Depth as GR-ConvNet's ``generate_cornell_depth.py`` derives ``d.tiff`` (:func:`range_depth`,
:func:`fill_holes`): each point's range sqrt(x² + y² + z²) / 1000 in metres at its pixel — the
distance from the robot-base origin, since that is the frame of the coordinates — and the
pixels without a point filled by OpenCV's Navier-Stokes inpainting. A camera-frame (planar)
depth needs the camera's pose in the robot frame (:func:`planar_depth`). Values are float32
on disk (PCD ``TYPE F``), so coordinates are rounded to float32 before any depth is taken —
writer and reader then agree bit for bit.
"""

from __future__ import annotations

import io
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.data.datasets.cornell_frames import points_in_camera

PCD_SHAPE = (480, 640)
PCD_FIELDS = ("x", "y", "z", "rgb", "index")
_FLOAT_FMT = "%.9g"  # 9 significant digits round-trip any float32, subnormal colours included


def pcd_header(n_points: int) -> str:
    """The 10 header lines of a Cornell PCD file with ``n_points`` points, as the real files
    have them (``pcd0100.txt``: no ``VERSION`` line)."""
    return (
        "# .PCD v.7 - Point Cloud Data file format\n"
        f"FIELDS {' '.join(PCD_FIELDS)}\n"
        "SIZE 4 4 4 4 4\n"
        "TYPE F F F F U\n"
        "COUNT 1 1 1 1 1\n"
        f"WIDTH {n_points}\n"
        "HEIGHT 1\n"
        "VIEWPOINT 0 0 0 1 0 0 0\n"
        f"POINTS {n_points}\n"
        "DATA ascii\n"
    )


def pack_rgb(rgb_n3: np.ndarray) -> np.ndarray:
    """(N, 3) uint8 colours → (N,) float32 whose bits are ``0x00RRGGBB``."""
    c = np.asarray(rgb_n3, dtype=np.uint32).reshape(-1, 3)
    return ((c[:, 0] << 16) | (c[:, 1] << 8) | c[:, 2]).astype(np.uint32).view(np.float32)


def unpack_rgb(packed: np.ndarray) -> np.ndarray:
    """Inverse of :func:`pack_rgb`: (N,) float32 → (N, 3) uint8."""
    bits = np.asarray(packed, dtype=np.float32).view(np.uint32)
    return np.stack([(bits >> 16) & 255, (bits >> 8) & 255, bits & 255], axis=1).astype(np.uint8)


def range_depth(xyz_mm: np.ndarray, index: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) float32 metres: sqrt(x² + y² + z²) / 1000 of float32 ``xyz_mm`` at ``index``, 0 at
    pixels without a point (GR-ConvNet's per-point depth, before :func:`fill_holes`)."""
    xyz = np.asarray(xyz_mm, dtype=np.float32).astype(np.float64)
    return _scatter(np.sqrt((xyz**2).sum(axis=1)) / 1000.0, index, shape)


def planar_depth(xyz_mm: np.ndarray, index: np.ndarray, shape: tuple[int, int],
                 T_robot_cam=None) -> np.ndarray:
    """(H, W) float32 metres: each point's z in the camera frame, ``T_robot_cam⁻¹ · p_robot``
    of the float32 robot-frame ``xyz_mm`` — the distance along the optical axis, the z-buffer
    convention of the synthetic scenes and of Jacquard; 0 at pixels without a point.

    Raises ValueError when ``T_robot_cam`` (the camera's pose in the robot-base frame, metres)
    is missing or not a rigid transform: Cornell's points are not in the camera frame.
    """
    if T_robot_cam is None:
        raise ValueError("planar depth needs T_robot_cam, the camera pose in the robot-base "
                         "frame of the points (the synthetic export's is "
                         "vlgrasp.data.datasets.cornell_frames.SYNTHETIC_T_ROBOT_CAM)")
    p_robot_m = np.asarray(xyz_mm, dtype=np.float32).astype(np.float64).reshape(-1, 3) / 1000.0
    return _scatter(points_in_camera(T_robot_cam, p_robot_m)[:, 2], index, shape)


def fill_holes(depth: np.ndarray) -> np.ndarray:
    """(H, W) float32: the zero pixels of ``depth`` filled as GR-ConvNet's ``d.tiff`` are.

    The facts of its ``DepthImage.inpaint``: pad one pixel on each side by reflection (OpenCV's
    default border, which its inpainting needs), take the zero pixels as the mask, divide by the
    largest absolute value, ``cv2.inpaint`` with radius 1 and the Navier-Stokes method in
    float32, drop the padding and multiply back. Pixels that hold a value keep it (to float32
    rounding of the scaling). An image with no nonzero pixel is returned as is.
    """
    img = np.asarray(depth, dtype=np.float32)
    scale = np.float32(np.abs(img).max()) if img.size else np.float32(0)
    if scale == 0 or not np.isfinite(scale):
        return img.copy()
    padded = cv2.copyMakeBorder(img, 1, 1, 1, 1, cv2.BORDER_DEFAULT)
    mask = (padded == 0).astype(np.uint8)
    filled = cv2.inpaint(padded / scale, mask, 1, cv2.INPAINT_NS)
    return (filled[1:-1, 1:-1] * scale).astype(np.float32)


def _scatter(values: np.ndarray, index: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """(H, W) float32 with ``values`` at the flat pixel ``index`` and 0 elsewhere."""
    depth = np.zeros(shape[0] * shape[1], dtype=np.float32)
    depth[np.asarray(index, dtype=np.int64)] = values
    return depth.reshape(shape)


DEPTH_KINDS = ("range", "planar")


def format_pcd(xyz_mm: np.ndarray, colours: np.ndarray, index: np.ndarray) -> str:
    """The whole PCD text: header plus one ``x y z rgb index`` line per point (deterministic)."""
    table = np.column_stack([np.asarray(xyz_mm, dtype=np.float32).astype(np.float64),
                             np.asarray(colours, dtype=np.float32).astype(np.float64),
                             np.asarray(index, dtype=np.float64)])
    buffer = io.StringIO()
    buffer.write(pcd_header(len(table)))
    np.savetxt(buffer, table, fmt=[_FLOAT_FMT] * 4 + ["%d"], delimiter=" ", newline="\n")
    return buffer.getvalue()


def _split_header(text: str, path: Path) -> tuple[dict[str, tuple[int, list[str]]], int, int]:
    """Header fields ``{KEY: (lineno, values)}``, the body's offset and its first line number."""
    fields, pos, lineno = {}, 0, 0
    while pos < len(text):
        end = text.find("\n", pos)
        end = len(text) if end < 0 else end
        lineno, line = lineno + 1, text[pos:end].strip()
        pos = end + 1
        if not line or line.startswith("#"):
            continue
        key, *values = line.split()
        fields[key.upper()] = (lineno, values)
        if key.upper() == "DATA":
            return fields, pos, lineno + 1
    raise ValueError(f"{path}: no 'DATA ascii' line; not a PCD file or header truncated")


def _check_header(fields: dict, path: Path) -> int:
    """Validate FIELDS / DATA / POINTS; return the number of points announced."""
    lineno, data = fields["DATA"]
    if data != ["ascii"]:
        raise ValueError(f"{path}:{lineno}: DATA {' '.join(data)} unsupported; expected ascii")
    if "FIELDS" not in fields:
        raise ValueError(f"{path}: header has no FIELDS line")
    lineno, names = fields["FIELDS"]
    if tuple(names) != PCD_FIELDS:
        raise ValueError(f"{path}:{lineno}: FIELDS must be '{' '.join(PCD_FIELDS)}', "
                         f"got {' '.join(names)!r}")
    lineno, points = fields.get("POINTS", (None, []))
    if len(points) != 1 or not points[0].isdigit():
        raise ValueError(f"{path}:{lineno or '?'}: header needs 'POINTS <n>'")
    return int(points[0])


def _bad_point(values: list[float] | None, n_pixels: int) -> bool:
    if values is None or len(values) != 5 or not np.isfinite(values[:3]).all():
        return True
    i = values[4]
    return not (i == int(i) and 0 <= i < n_pixels)


def _locate_error(body: str, first_lineno: int, n_pixels: int, path: Path) -> None:
    """Raise ValueError naming the first malformed point line (slow path, errors only)."""
    for offset, line in enumerate(body.split("\n")):
        if not line.strip():
            continue
        try:
            values = [float(v) for v in line.split()]
        except ValueError:
            values = None
        if _bad_point(values, n_pixels):
            raise ValueError(f"{path}:{first_lineno + offset}: malformed point line {line!r} "
                             f"(expected 'x y z rgb index', finite x y z, 0 <= index < "
                             f"{n_pixels})")


def _parse_points(body: str) -> np.ndarray | None:
    """(N, 5) float64 table of the point lines with numpy's C parser; None if it cannot parse."""
    if not body.strip():
        return np.zeros((0, 5))
    try:
        table = np.loadtxt(io.StringIO(body), dtype=np.float64, ndmin=2, comments=None)
    except ValueError:
        return None
    return table if table.shape[1] == 5 else None


def _all_good(table: np.ndarray, n_pixels: int) -> bool:
    index = table[:, 4]
    return bool(np.isfinite(table[:, :3]).all() and (index == np.floor(index)).all()
                and (index >= 0).all() and (index < n_pixels).all())


def read_pcd_depth(path, shape: tuple[int, int] = PCD_SHAPE, kind: str = "range",
                   T_robot_cam=None, fill: bool = True) -> np.ndarray:
    """Depth image (H, W) float32 metres from a Cornell PCD text file: each point's range
    (``kind="range"``, GR-ConvNet's d.tiff) or its camera z (``"planar"``, through
    ``T_robot_cam``, see :func:`planar_depth`); pixels without a point are filled by
    :func:`fill_holes` (``fill=False``: left 0).

    Raises ValueError naming the file (and line) for a header without ``FIELDS x y z rgb index``
    or ``DATA ascii``, a malformed point line, or a point count differing from ``POINTS``;
    ValueError for ``kind="planar"`` without a valid ``T_robot_cam``.
    """
    if kind not in DEPTH_KINDS:
        raise ValueError(f"depth kind must be one of {sorted(DEPTH_KINDS)}, got {kind!r}")
    if kind == "planar":  # fail before parsing a 10 MB file
        planar_depth(np.zeros((0, 3)), np.zeros(0, np.int64), (1, 1), T_robot_cam)
    path = Path(path)
    text = path.read_text(encoding="latin1")
    fields, offset, first_lineno = _split_header(text, path)
    n_points = _check_header(fields, path)
    body, n_pixels = text[offset:], shape[0] * shape[1]
    table = _parse_points(body)
    if table is None or not _all_good(table, n_pixels):
        _locate_error(body, first_lineno, n_pixels, path)
        raise ValueError(f"{path}: point lines could not be parsed")  # numpy stricter than us
    if len(table) != n_points:
        raise ValueError(f"{path}: {len(table)} point lines, header says POINTS {n_points} "
                         f"(file truncated?)")
    xyz_mm, index = table[:, :3], table[:, 4].astype(np.int64)
    depth = (range_depth(xyz_mm, index, shape) if kind == "range"
             else planar_depth(xyz_mm, index, shape, T_robot_cam))
    return fill_holes(depth) if fill else depth
