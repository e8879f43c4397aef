"""Watching a trial afterwards: its joint and tool trajectories (`.npz`) and a video (MP4 / GIF).

A `Recorder` is an `Engine` observer: after every `TRAJECTORY_EVERY`-th physics step it samples
the arm's seven joint angles, the finger opening and the tool pose `T_world_ee` (position and
quaternion xyzw, world frame); with a camera it also renders a frame every `frame_every` steps
(the renderer's pixels, the same TinyRenderer the observations come from).  `save_npz` writes

    t (N,) s, q (N, 7) rad, gripper (N,) m, p_world_ee (N, 3) m, quat_world_ee (N, 4) xyzw

and `save_video` the frames through imageio (the suffix picks MP4, through imageio-ffmpeg's
bundled binary, or GIF); both atomically.
"""

from __future__ import annotations

import io
import os
import tempfile
from pathlib import Path

import numpy as np

from sim_grasp.robot.engine import TIME_STEP, Engine
from sim_grasp.robot.panda import PandaBody
from vlgrasp.core.geometry import matrix_to_quat
from vlgrasp.core.io import atomic_write_bytes
from vlgrasp.core.world import Camera
from vlgrasp.tabletop.scene import TableScene

TRAJECTORY_EVERY = 4  # physics steps between samples: 60 Hz
VIDEO_FPS = 6  # rendering a frame is costly on a CPU: enough to watch, not a film
VIDEO_FORMATS = ("mp4", "gif")


class Recorder:
    """Samples the robot (and, with `camera`, renders frames) while attached to `engine`."""

    def __init__(self, engine: Engine, robot: PandaBody, table: TableScene | None = None,
                 camera: Camera | None = None, fps: int = VIDEO_FPS):
        if camera is not None and table is None:
            raise ValueError("a video Recorder needs the table scene to render")
        self.engine, self.robot, self.table, self.camera = engine, robot, table, camera
        self.frame_every = max(1, int(round(1.0 / (fps * TIME_STEP))))
        self.fps = fps
        self.t: list[float] = []
        self.q: list[np.ndarray] = []
        self.gripper: list[float] = []
        self.p_world_ee: list[np.ndarray] = []
        self.quat_world_ee: list[np.ndarray] = []
        self.frames: list[np.ndarray] = []
        self._count = 0

    def __enter__(self) -> Recorder:
        self.engine.observers.append(self)
        self._sample()
        if self.camera is not None:
            self._frame()
        return self

    def __exit__(self, *exc) -> None:
        self.engine.observers.remove(self)

    def __call__(self) -> None:
        self._count += 1
        if self._count % TRAJECTORY_EVERY == 0:
            self._sample()
        if self.camera is not None and self._count % self.frame_every == 0:
            self._frame()

    def _sample(self) -> None:
        T_world_ee = self.robot.T_world_ee()
        self.t.append(self.engine.t)
        self.q.append(self.robot.q())
        self.gripper.append(self.robot.opening())
        self.p_world_ee.append(T_world_ee[:3, 3].copy())
        self.quat_world_ee.append(np.asarray(matrix_to_quat(T_world_ee[:3, :3])))

    def _frame(self) -> None:
        assert self.table is not None and self.camera is not None
        self.frames.append(self.table.render(self.camera)[0])

    def arrays(self) -> dict[str, np.ndarray]:
        return {"t": np.asarray(self.t), "q": np.asarray(self.q).reshape(-1, 7),
                "gripper": np.asarray(self.gripper),
                "p_world_ee": np.asarray(self.p_world_ee).reshape(-1, 3),
                "quat_world_ee": np.asarray(self.quat_world_ee).reshape(-1, 4)}

    def save_npz(self, path: str | os.PathLike) -> Path:
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **self.arrays())
        return atomic_write_bytes(path, buffer.getvalue())

    def save_video(self, path: str | os.PathLike) -> Path | None:
        """The frames as `.mp4` or `.gif` (by suffix), atomically; None when there are none."""
        return write_video(path, self.frames, self.fps)


def write_video(path: str | os.PathLike, frames: list[np.ndarray], fps: int) -> Path | None:
    """RGB frames (H, W, 3) uint8 → MP4 or GIF at `path` (atomic); None for no frames."""
    import imageio.v3 as iio  # only a run that asks for video needs imageio

    path = Path(path)
    kind = path.suffix.lower().lstrip(".")
    if kind not in VIDEO_FORMATS:
        raise ValueError(f"video {path}: the suffix must be one of {VIDEO_FORMATS}")
    if not frames:
        return None
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        stack = np.stack(frames)  # (N, H, W, 3)
        if kind == "mp4":
            # 16-pixel-aligned sizes keep the encoder from resizing (and warning).
            h, w = (s - s % 16 for s in stack.shape[1:3])
            iio.imwrite(tmp, stack[:, :h, :w], extension=".mp4", plugin="FFMPEG", fps=fps,
                        macro_block_size=16)
        else:
            iio.imwrite(tmp, stack, extension=".gif", duration=1000.0 / fps, loop=0)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path
