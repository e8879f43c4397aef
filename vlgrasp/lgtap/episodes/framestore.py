"""The frames of an episode on disk: chunked `.npz` files that are the same bytes for the same
arrays, and a reader that loads one chunk at a time.

`numpy.savez` stamps each member with the current time, so two runs of the same seed would
differ; `write_chunk` writes the zip itself with a fixed timestamp.  Depth (float32 metres,
camera z) and RGB (uint8) live in separate files (`depth_000.npz`, `rgb_000.npz`, ...) so the
perception, which reads only depth, never decompresses colour.
"""

from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_bytes

CHUNK = 40  # frames per chunk file
_EPOCH = (1980, 1, 1, 0, 0, 0)


def chunk_name(kind: str, index: int) -> str:
    return f"{kind}_{index:03d}.npz"


def write_chunk(path: str | os.PathLike, arrays: dict[str, np.ndarray]) -> Path:
    """Write `arrays` as a compressed `.npz` with deterministic bytes (atomic)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", compression=zipfile.ZIP_DEFLATED) as zf:
        for name in sorted(arrays):
            info = zipfile.ZipInfo(f"{name}.npy", date_time=_EPOCH)
            info.compress_type = zipfile.ZIP_DEFLATED
            member = io.BytesIO()
            np.lib.format.write_array(member, np.ascontiguousarray(arrays[name]),
                                      allow_pickle=False)
            zf.writestr(info, member.getvalue())
    return atomic_write_bytes(path, buf.getvalue())


class FrameStore:
    """Random access to an episode's depth (and RGB) frames by frame index.

    Keeps the most recently read chunk of each kind in memory: perception reads frames in
    time order (forward or backward), so each chunk is decompressed once per pass.  A missing
    or unreadable chunk raises `ValueError` naming the file.
    """

    def __init__(self, folder: str | os.PathLike, n_frames: int, chunk: int = CHUNK):
        self.folder = Path(folder)
        self.n_frames = n_frames
        self.chunk = chunk
        self._cache: dict[str, tuple[int, np.ndarray]] = {}

    def _load(self, kind: str, index: int) -> np.ndarray:
        cached = self._cache.get(kind)
        if cached is not None and cached[0] == index:
            return cached[1]
        path = self.folder / chunk_name(kind, index)
        try:
            with np.load(path, allow_pickle=False) as z:
                data = z[kind]
        except FileNotFoundError:
            raise ValueError(f"{path}: frame chunk is missing") from None
        except (OSError, ValueError, KeyError, zipfile.BadZipFile) as e:
            raise ValueError(f"{path}: frame chunk is unreadable ({e})") from None
        self._cache[kind] = (index, data)
        return data

    def frame(self, kind: str, i: int) -> np.ndarray:
        """Frame `i` of `kind` ("depth" (H, W) float32 or "rgb" (H, W, 3) uint8)."""
        if not 0 <= i < self.n_frames:
            raise IndexError(f"frame {i} outside 0..{self.n_frames - 1}")
        data = self._load(kind, i // self.chunk)
        j = i % self.chunk
        if j >= len(data):
            raise ValueError(f"{self.folder / chunk_name(kind, i // self.chunk)}: truncated "
                             f"(frame {i} missing)")
        return data[j]

    def depth(self, i: int) -> np.ndarray:
        return self.frame("depth", i)

    def rgb(self, i: int) -> np.ndarray:
        return self.frame("rgb", i)
