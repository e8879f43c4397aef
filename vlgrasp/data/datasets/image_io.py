"""Image files on disk: RGB PNG, float32-metre depth TIFF, integer label-mask PNG.

Arrays in memory are RGB (OpenCV's BGR is confined to this file). Writes are atomic: the image
is encoded in memory with ``cv2.imencode`` and written with
:func:`vlgrasp.core.io.atomic_write_bytes`.
Float32 TIFF through OpenCV round-trips bit-exactly (NaN and inf included; checked in tests).
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.core.io import atomic_write_bytes

__all__ = ["write_rgb", "read_rgb", "write_depth", "read_depth", "read_depth_raw", "write_mask",
           "read_mask"]


def _encode(ext: str, image: np.ndarray, path: Path) -> bytes:
    ok, buf = cv2.imencode(ext, image)
    if not ok:
        raise ValueError(f"{path}: OpenCV could not encode a {image.dtype} {image.shape} image")
    return buf.tobytes()


def _decode(path: str | os.PathLike, flags: int) -> np.ndarray:
    """Read and decode ``path``; FileNotFoundError when missing, ValueError when undecodable."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: image file not found")
    # np.fromfile + imdecode (not imread) so non-ASCII paths work and errors are ours to word.
    data = np.fromfile(str(path), dtype=np.uint8)
    image = cv2.imdecode(data, flags) if data.size else None
    if image is None:
        raise ValueError(f"{path}: not a decodable image")
    return image


def _check(array: np.ndarray, ndim: int, dtypes: tuple, what: str, path: Path) -> None:
    if array.ndim != ndim or (ndim == 3 and array.shape[2] != 3) or array.dtype not in dtypes:
        raise ValueError(
            f"{path}: {what} must be {'(H,W,3)' if ndim == 3 else '(H,W)'} of "
            f"{'/'.join(np.dtype(d).name for d in dtypes)}, got {array.dtype} {array.shape}"
        )


def write_rgb(path: str | os.PathLike, rgb: np.ndarray) -> Path:
    """Write an (H, W, 3) uint8 RGB image as PNG (atomic)."""
    path = Path(path)
    rgb = np.asarray(rgb)
    _check(rgb, 3, (np.uint8,), "rgb", path)
    bgr = np.ascontiguousarray(rgb[..., ::-1])
    return atomic_write_bytes(path, _encode(".png", bgr, path))


def read_rgb(path: str | os.PathLike) -> np.ndarray:
    """Read a colour image as (H, W, 3) uint8 RGB (greyscale files are expanded to 3 channels)."""
    bgr = _decode(path, cv2.IMREAD_COLOR)
    return np.ascontiguousarray(bgr[..., ::-1])


def write_depth(path: str | os.PathLike, depth: np.ndarray) -> Path:
    """Write an (H, W) float32 depth image in metres as a float32 TIFF (atomic, bit-exact)."""
    path = Path(path)
    depth = np.asarray(depth)
    _check(depth, 2, (np.float32,), "depth", path)
    return atomic_write_bytes(path, _encode(".tiff", np.ascontiguousarray(depth), path))


def read_depth_raw(path: str | os.PathLike) -> np.ndarray:
    """Read an (H, W) depth image as stored (its dtype and units kept; e.g. uint16 mm).

    Multi-channel files are an error (a depth image has one channel).  A camera's file of
    unknown units goes through `vlgrasp.camera.depth.read_metric_depth` instead.
    """
    path = Path(path)
    depth = _decode(path, cv2.IMREAD_UNCHANGED)
    if depth.ndim != 2:
        raise ValueError(f"{path}: depth must have one channel, got shape {depth.shape}")
    return depth


def read_depth(path: str | os.PathLike) -> np.ndarray:
    """Read an (H, W) depth image as float32 metres (the datasets' own files).

    Single-channel files of another numeric type are converted to float32 without rescaling;
    multi-channel files are an error (a depth image has one channel).
    """
    return read_depth_raw(path).astype(np.float32, copy=False)


def write_mask(path: str | os.PathLike, mask: np.ndarray) -> Path:
    """Write an (H, W) uint8 or uint16 label mask as PNG (atomic, lossless)."""
    path = Path(path)
    mask = np.asarray(mask)
    _check(mask, 2, (np.uint8, np.uint16), "mask", path)
    return atomic_write_bytes(path, _encode(".png", np.ascontiguousarray(mask), path))


def read_mask(path: str | os.PathLike) -> np.ndarray:
    """Read a mask unchanged (dtype and channels as stored; uint8 or uint16 for our masks)."""
    return _decode(path, cv2.IMREAD_UNCHANGED)
