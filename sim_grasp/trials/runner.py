"""What every trial process shares: its simulator (`TrialContext`), the run's options, the pool.

A task — one single-grasp trial, one clutter-removal round — is a pure function of its id, the
planner and the `RunOptions`, so it runs the same in this process or in a spawned worker;
`results(work, planner, options, tasks, workers)` yields the tasks' results as they finish.
`RunOptions` carries what the command line asks beyond the trials themselves: the sensor noise,
the output folder, whether to log trajectories and record video, and the PyBullet window.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from sim_grasp.media.recording import VIDEO_FORMATS, Recorder
from sim_grasp.robot.engine import Engine
from sim_grasp.robot.panda import PandaBody, PandaKinematics
from sim_grasp.robot.sensors import SensorNoise
from vlgrasp.tabletop.scene import CameraSpec, TableScene

# A second, oblique camera for the "after" frame and the videos: a lifted object is invisible
# from above.
AFTER_CAMERA = CameraSpec(width=224, height=224, fov_y_deg=55.0, eye=(0.62, -0.75, 0.42),
                          target=(0.5, 0.0, 0.1), up=(0.0, 0.0, 1.0))


@dataclass(frozen=True)
class RunOptions:
    """A run's settings beyond its trials: `noise` on the observations; under `out`, per task,
    `trajectories/<task>.npz` when `trajectories` and `videos/<task>.<video>` when `video` is
    mp4 or gif; `gui` opens PyBullet's window (one process only); `episode` is the LG-TAP
    episode folder of `temporal` trials (`sim_grasp.trials.temporal`); `view` is the camera the
    planner sees (``fixed``, the dataset's, or ``wrist`` at `wrist_height` m:
    `sim_grasp.trials.wrist`);
    `place` puts a grasped object down there after the hold (`sim_grasp.trials.place_task`)."""

    noise: SensorNoise = field(default_factory=SensorNoise)
    out: Path | None = None
    trajectories: bool = False
    video: str | None = None
    gui: bool = False
    episode: Path | None = None
    view: str = "fixed"
    wrist_height: float = 0.6  # m: sim_grasp.trials.wrist.DEFAULT_HEIGHT
    place: str | None = None

    def __post_init__(self):
        from sim_grasp.trials import place_task, wrist

        if self.view not in wrist.VIEWS:
            raise ValueError(f"view must be one of {wrist.VIEWS}, got {self.view!r}")
        wrist.check_height(self.wrist_height)
        place_task.check_place(self.place)
        if self.video is not None and self.video not in VIDEO_FORMATS:
            raise ValueError(f"video must be one of {VIDEO_FORMATS}, got {self.video!r}")
        if (self.trajectories or self.video) and self.out is None:
            raise ValueError("trajectories and video need an output folder")

    def recorder(self, ctx: TrialContext, robot: PandaBody) -> Recorder:
        camera = ctx.after_camera if self.video else None
        return Recorder(ctx.engine, robot, ctx.table, camera)

    def save(self, recorder: Recorder, name: str, video: bool = True) -> dict:
        """Write what `recorder` holds under `out` (its frames too when `video`); the paths
        written, for the task's log."""
        written = {}
        if self.trajectories:
            written["trajectory"] = str(recorder.save_npz(self.out / "trajectories"
                                                          / f"{name}.npz"))
        if self.video and video:
            path = recorder.save_video(self.out / "videos" / f"{name}.{self.video}")
            written["video"] = str(path) if path else None
        return written


class TrialContext:
    """One process's simulator: a PyBullet client, the table scene and the Panda model."""

    def __init__(self, gui: bool = False):
        self.engine = Engine(gui=gui)
        self.table = TableScene(self.engine.client)
        self.kin = PandaKinematics()
        self.after_camera = AFTER_CAMERA.camera()


_CTX: TrialContext | None = None
_STATE: tuple | None = None


def _init_worker(work: Callable, planner, options: RunOptions) -> None:
    global _CTX, _STATE
    if _CTX is not None:  # this process's previous run: one client at a time
        _CTX.engine.close()
    _CTX, _STATE = TrialContext(options.gui), (work, planner, options)


def _run(task: tuple):
    assert _CTX is not None and _STATE is not None
    work, planner, options = _STATE
    return work(_CTX, planner, options, *task)


def picklable(obj) -> bool:
    try:
        pickle.dumps(obj)
        return True
    except Exception:
        return False


def results(work: Callable, planner, options: RunOptions, tasks: list[tuple],
            workers: int) -> Iterator:
    """Yield `work(ctx, planner, options, *task)` for each task as it finishes, in this
    process or in `workers` spawned ones (`work` must be a module-level function)."""
    if workers <= 1 or len(tasks) <= 1:
        _init_worker(work, planner, options)
        for task in tasks:
            yield _run(task)
        return
    # spawn: every worker opens its own PyBullet client and loads its own model copy.
    with mp.get_context("spawn").Pool(workers, _init_worker, (work, planner, options)) as pool:
        yield from pool.imap_unordered(_run, tasks, chunksize=1)
