"""Reading an episode folder (`vlgrasp.episode/1`) for a resolver: metadata, detections, depth.

`load_episode(folder)` checks what a resolver needs and fails with a message naming the file:
no `episode.json`, another schema version, no frames at all.  Two faults are *repaired* and
counted rather than fatal, because a long recording with one bad line is still worth
answering from: a `detections.jsonl` line that is truncated or not JSON is skipped
(`skipped_lines`, each with its line number), and a frame whose depth chunk is missing or
truncated is skipped by the perception (`Episode.frame_depth` returns None; the perception
counts it).  `truth.json` is never opened here: resolvers must not read it.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from vlgrasp.core.io import read_json
from vlgrasp.core.world import Camera
from vlgrasp.lgtap.episodes.framestore import FrameStore

EPISODE_SCHEMA = "vlgrasp.episode/1"


class EpisodeError(ValueError):
    """An episode folder a resolver cannot use; the message names the file and the fault."""


@dataclass
class Episode:
    folder: Path
    meta: dict
    camera: Camera
    times: np.ndarray  # (F,) frame times, ascending
    detections: list  # per frame: list of detection dicts (empty for a skipped line)
    skipped_lines: list = field(default_factory=list)  # 1-based line numbers
    frames: FrameStore | None = None

    @property
    def t0(self) -> float:
        return float(self.times[0])

    @property
    def t_end(self) -> float:
        return float(self.times[-1])

    @property
    def classes(self) -> tuple[str, ...]:
        return tuple(self.meta.get("classes", ()))

    def frame_index(self, t: float) -> int:
        """Index of the last frame at or before `t`."""
        return max(0, int(np.searchsorted(self.times, t + 1e-9, side="right")) - 1)

    def frame_depth(self, i: int) -> np.ndarray | None:
        """Depth of frame `i`, or None when its chunk is missing or truncated (skipped)."""
        try:
            return self.frames.depth(i)
        except ValueError:
            return None

    def check_time(self, t: float | None) -> float:
        """The utterance time: `t`, or the end; `EpisodeError` outside the history."""
        if t is None:
            return self.t_end
        if not (self.t0 - 1e-6 <= t <= self.t_end + 1e-6):
            raise EpisodeError(f"--time {t:g} is outside the episode's history "
                               f"[{self.t0:g}, {self.t_end:g}] s ({self.folder})")
        return float(t)


def load_episode(folder: str | os.PathLike) -> Episode:
    folder = Path(folder)
    meta_path = folder / "episode.json"
    if not folder.is_dir():
        raise EpisodeError(f"{folder}: not an episode folder")
    if not meta_path.exists():
        raise EpisodeError(f"{meta_path}: missing (not an episode folder, or still being "
                           "written)")
    meta = read_json(meta_path)
    if not isinstance(meta, dict) or meta.get("schema") != EPISODE_SCHEMA:
        got = meta.get("schema") if isinstance(meta, dict) else None
        raise EpisodeError(f"{meta_path}: schema {got!r}, expected {EPISODE_SCHEMA!r}")
    try:
        camera = Camera.from_dict(meta["camera"], str(meta_path))
        n_frames = int(meta["n_frames"])
        rate = float(meta["rate"])
    except (KeyError, TypeError, ValueError) as e:
        raise EpisodeError(f"{meta_path}: bad or missing field ({e})") from None
    det_path = folder / "detections.jsonl"
    frames_dir = folder / "frames"
    if n_frames < 1 or not det_path.exists() or not any(frames_dir.glob("depth_*.npz")):
        raise EpisodeError(f"{folder}: the episode has no frames (needs detections.jsonl and "
                           "frames/depth_*.npz)")
    times, dets, skipped = _read_detections(det_path, n_frames, rate)
    return Episode(folder, meta, camera, times, dets, skipped,
                   FrameStore(frames_dir, n_frames, int(meta.get("frames", {}).get("chunk",
                                                                                   40))))


def _read_detections(path: Path, n_frames: int, rate: float):
    """Per-frame detections; a bad line is skipped (its frame keeps no detections)."""
    times = np.arange(n_frames) / rate
    dets: list = [[] for _ in range(n_frames)]
    skipped = []
    for lineno, raw in enumerate(path.read_bytes().splitlines(), start=1):
        if not raw.strip():
            continue
        try:
            d = json.loads(raw.decode("utf-8"))
            t, frame = float(d["t"]), d["detections"]
            if not isinstance(frame, list):
                raise ValueError("detections is not a list")
            for x in frame:
                if not isinstance(x, dict) or len(x.get("bbox", ())) != 4:
                    raise ValueError("a detection without a 4-number bbox")
                x["score"] = float(x.get("score", 1.0))
            i = int(round(t * rate))
            if not 0 <= i < n_frames:
                raise ValueError(f"t = {t} outside the episode")
        except (ValueError, KeyError, TypeError, UnicodeDecodeError):
            skipped.append(lineno)
            continue
        dets[i] = frame
    if len(skipped) == n_frames:
        raise EpisodeError(f"{path}: no readable detection line")
    return times, dets, skipped
