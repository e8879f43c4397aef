"""Jacquard grasping dataset: ``<root>/<obj>/<n>_<obj>_{RGB.png, perfect_depth.tiff,
stereo_depth.tiff, mask.png, grasps.txt}``.

A grasps file has one ``x;y;theta;w;h`` line per rectangle (the released files end lines with
CRLF) with ``theta`` in degrees and the opposite sign to the package convention
(clockwise-positive); ``w`` is the opening, ``h`` the jaw size, both in pixels. Conversion to the
package's (x, y, theta rad, w, h) happens here only; it gives the rectangles GR-ConvNet's
``load_from_jacquard_file`` gives (angle ``-theta``, ``w`` along the grasp axis).

Depth (float32 metres, the distance along the optical axis): ``perfect`` is the rendered
z-buffer (what GR-ConvNet trains and scores on), ``stereo`` the simulated stereo camera's, where
a pixel without a stereo match holds -1; it is read as NaN (no measurement), which the network's
input preparation inpaints.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from vlgrasp.core.geometry import jacquard_to_rect, rect_to_jacquard
from vlgrasp.core.io import atomic_write_text
from vlgrasp.data.datasets import image_io

SUFFIXES = {"rgb": "_RGB.png", "depth": "_perfect_depth.tiff", "mask": "_mask.png",
            "grasps": "_grasps.txt"}
DEPTH_KINDS = {"perfect": "_perfect_depth.tiff", "stereo": "_stereo_depth.tiff"}
DECIMALS = 3  # fixed precision of written grasp values (px and degrees)


def _check_depth_kind(depth: str) -> None:
    if depth not in DEPTH_KINDS:
        raise ValueError(f"Jacquard depth must be one of {', '.join(DEPTH_KINDS)}, "
                         f"got {depth!r}")


def sample_paths(root, obj: str, n: int, depth: str = "perfect") -> dict[str, Path]:
    """``{"rgb", "depth", "mask", "grasps"}`` → the paths of sample ``n`` of object ``obj``;
    ``depth`` picks the depth file (``perfect`` or ``stereo``)."""
    _check_depth_kind(depth)
    folder = Path(root, obj)
    suffixes = {**SUFFIXES, "depth": DEPTH_KINDS[depth]}
    return {key: folder / f"{n}_{obj}{suffix}" for key, suffix in suffixes.items()}


def read_jacquard_depth(path) -> np.ndarray:
    """(H, W) float32 metres of a Jacquard depth TIFF; negative values (the stereo files' -1,
    no stereo match) become NaN."""
    depth = image_io.read_depth(path)
    return np.where(depth < 0, np.float32(np.nan), depth).astype(np.float32, copy=False)


def format_jacquard_grasps(grasps: np.ndarray) -> str:
    """(N, 5) package-convention rects → grasps.txt text (fixed precision, one line each)."""
    grasps = np.asarray(grasps, dtype=np.float64).reshape(-1, 5)
    if not np.isfinite(grasps).all():
        raise ValueError("Jacquard grasps must be finite")
    rows = rect_to_jacquard(grasps) + 0.0  # + 0.0 turns -0.0 into 0.0: one spelling of zero
    fmt = ";".join([f"%.{DECIMALS}f"] * 5)
    return "".join(fmt % tuple(row) + "\n" for row in rows.tolist())


def write_jacquard_sample(root, obj: str, n: int, rgb: np.ndarray, depth: np.ndarray,
                          mask: np.ndarray, grasps: np.ndarray) -> dict[str, Path]:
    """Write the four files of one sample (atomic, deterministic); return their paths.

    ``rgb`` (H, W, 3) uint8, ``depth`` (H, W) float32 metres, ``mask`` (H, W) uint8,
    ``grasps`` (N, 5) package convention.
    """
    if not obj or os.sep in obj or "/" in obj or obj in (".", ".."):
        raise ValueError(f"object name {obj!r} must be a single folder name")
    paths = sample_paths(root, obj, int(n))
    image_io.write_rgb(paths["rgb"], rgb)
    image_io.write_depth(paths["depth"], np.asarray(depth, dtype=np.float32))
    image_io.write_mask(paths["mask"], mask)
    atomic_write_text(paths["grasps"], format_jacquard_grasps(grasps))
    return paths


def read_jacquard_grasps(path) -> np.ndarray:
    """Parse a grasps.txt file into (N, 5) package-convention rects (blank lines ignored).

    Raises ValueError naming the file and 1-based line number of a line that does not hold five
    finite ``;``-separated numbers (e.g. a truncated last line).
    """
    path = Path(path)
    rows = []
    for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if not line.strip():
            continue
        fields = line.strip().split(";")
        try:
            values = [float(v) for v in fields]
        except ValueError:
            values = []
        if len(values) != 5 or not np.isfinite(values).all():
            raise ValueError(f"{path}:{lineno}: expected 'x;y;theta;w;h', got {line!r}")
        rows.append(values)
    return jacquard_to_rect(np.array(rows, dtype=np.float64).reshape(-1, 5))


def _parse_name(path: Path) -> tuple[str, int] | None:
    """``(obj, n)`` of ``<root>/<obj>/<n>_<obj>_grasps.txt``; None for an unrelated file."""
    obj = path.parent.name
    tail = f"_{obj}{SUFFIXES['grasps']}"
    if not path.name.endswith(tail):
        return None
    n = path.name[: -len(tail)]
    if not n.isdigit():
        raise ValueError(f"{path}: expected <n>_{obj}{SUFFIXES['grasps']} with an integer n")
    return obj, int(n)


class JacquardDataset(Sequence):
    """Samples of a Jacquard root, sorted by (object, n); one per ``*_grasps.txt`` file.

    ``self[i]`` is ``{"obj", "n", "rgb_path", "depth_path", "mask_path", "grasps_path"}``
    (``pathlib.Path`` values); ``load_sample(i)`` reads them. ``depth`` picks the depth file:
    ``"perfect"`` (default, GR-ConvNet's) or ``"stereo"``.
    """

    def __init__(self, root, depth: str = "perfect"):
        _check_depth_kind(depth)
        self.depth = depth
        self.root = Path(root)
        if not self.root.is_dir():
            raise FileNotFoundError(f"{self.root}: Jacquard root folder not found")
        keys = filter(None, map(_parse_name, self.root.glob(f"*/*{SUFFIXES['grasps']}")))
        self.samples = [self._record(obj, n) for obj, n in sorted(keys)]

    def _record(self, obj: str, n: int) -> dict:
        paths = sample_paths(self.root, obj, n, self.depth)
        return {"obj": obj, "n": n, **{f"{k}_path": p for k, p in paths.items()}}

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        return dict(self.samples[i])

    @property
    def objects(self) -> list[str]:
        """Distinct object names, sorted."""
        return sorted({s["obj"] for s in self.samples})

    def load_sample(self, i: int) -> dict:
        """``self[i]`` plus ``rgb`` (uint8 RGB), ``depth`` (float32 m, NaN where unmeasured),
        ``mask``, ``grasps``.

        Raises FileNotFoundError naming the first of the sample's files that is missing.
        """
        sample = self[i]
        for key in ("rgb_path", "depth_path", "mask_path"):
            if not sample[key].is_file():
                raise FileNotFoundError(f"{sample[key]}: missing ({key[:-5]} of {sample['obj']}"
                                        f" sample {sample['n']})")
        sample["rgb"] = image_io.read_rgb(sample["rgb_path"])
        sample["depth"] = read_jacquard_depth(sample["depth_path"])
        sample["mask"] = image_io.read_mask(sample["mask_path"])
        sample["grasps"] = read_jacquard_grasps(sample["grasps_path"])
        return sample
