"""A camera's depth file → float32 metres, or a clear refusal.

The model reads depth in metres (`vlgrasp.data.transforms`). Camera files come in two kinds:
integer units (a RealSense PNG is uint16 millimetres) that need a scale, and float TIFFs already
in metres. A file read in the wrong unit does not fail on its own — uint16 millimetres read as
metres put the table 441 m away and every answer changes — so depth whose median cannot be a
table-top distance is refused, saying what was seen (dtype, median) and which option fixes it.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vlgrasp.data.datasets.image_io import read_depth_raw

# A table-top camera sees its scene between these distances (m); a median outside them means
# the units are wrong (mm read as m: hundreds; m scaled by 0.001: a millimetre).
MIN_MEDIAN_M = 0.02
MAX_MEDIAN_M = 10.0
SCALE_OPTION = "--depth-scale"

__all__ = ["MAX_MEDIAN_M", "MIN_MEDIAN_M", "depth_in_metres", "read_metric_depth"]


def _median(depth: np.ndarray) -> float | None:
    """The median of the valid (finite, > 0) pixels; None when there is none."""
    d = np.asarray(depth, dtype=np.float64)
    good = d[np.isfinite(d) & (d > 0)]
    return float(np.median(good)) if good.size else None


def depth_in_metres(raw: np.ndarray, scale: float | None, source: str,
                    option: str = SCALE_OPTION) -> np.ndarray:
    """(H, W) depth as stored → (H, W) float32 metres (0 and NaN stay invalid).

    `scale` is metres per stored unit (0.001 for millimetres); None reads float values as
    metres and refuses integer ones. ValueError naming `source`, the dtype, the median and
    `option` when the values cannot be metres: integer units without a scale, or a median
    outside [`MIN_MEDIAN_M`, `MAX_MEDIAN_M`].
    """
    raw = np.asarray(raw)
    if raw.ndim != 2:
        raise ValueError(f"{source}: depth must be (H, W), got shape {raw.shape}")
    if scale is not None and not (np.isfinite(scale) and scale > 0):
        raise ValueError(f"{option} must be a positive number of metres per unit, got {scale}")
    median = _median(raw)
    if median is None:
        raise ValueError(f"{source}: depth has no valid pixel (all 0, NaN or inf)")
    seen = f"{raw.dtype} depth, median {median:g} over its valid pixels"
    if scale is None and np.issubdtype(raw.dtype, np.integer):
        raise ValueError(f"{source}: {seen}: integer units, not metres; give {option} "
                         f"(metres per unit: 0.001 for millimetres, as a RealSense PNG)")
    depth = raw.astype(np.float32) * np.float32(1.0 if scale is None else scale)
    metres = median * (1.0 if scale is None else scale)
    if not MIN_MEDIAN_M <= metres <= MAX_MEDIAN_M:
        read = f"read as {metres:g} m" + ("" if scale is None else f" with {option} {scale:g}")
        fix = (f"give {option} (metres per unit: 0.001 for millimetres)" if scale is None
               else f"check {option} (metres per unit: 0.001 for millimetres)")
        raise ValueError(f"{source}: {seen}, {read}: not a table-top distance "
                         f"({MIN_MEDIAN_M:g}-{MAX_MEDIAN_M:g} m); {fix}")
    return depth


def read_metric_depth(path: str | os.PathLike, scale: float | None = None,
                      option: str = SCALE_OPTION) -> np.ndarray:
    """Read a camera's depth file (uint16 PNG with `scale`, or float TIFF in metres) as (H, W)
    float32 metres; see `depth_in_metres` for what is refused."""
    path = Path(path)
    return depth_in_metres(read_depth_raw(path), scale, str(path), option)
