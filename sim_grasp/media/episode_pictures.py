"""Pictures of a corrections episode: the path over the scene from above and from the side, and
a video of the run (imageio: MP4 through imageio-ffmpeg, GIF when it is missing)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_bytes
from vlgrasp.tabletop.bullet import pb

VIDEO_FPS = 15
VIDEO_SIZE = (320, 240)
VIDEO_EYE, VIDEO_TARGET = (1.15, -0.55, 0.7), (0.45, 0.0, 0.05)


def plot_paths(path: Path, arrays: dict, split: int, baseline: dict | None, boxes: dict,
               spec) -> Path:
    """Top (x–y) and side (y–z) views: objects' boxes, the tool path before (blue) and after
    (orange) the correction, the uncorrected run (grey dashes)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    p = arrays["ee_pose"][:, :3]
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
    for ax, (i, j), title in zip(axes, ((1, 0), (1, 2)), ("from above", "from the side"),
                                 strict=True):
        for oid, (lo, hi) in boxes.items():
            ax.add_patch(Rectangle((lo[i], lo[j]), hi[i] - lo[i], hi[j] - lo[j], alpha=0.3,
                                   color="tab:green"))
            ax.annotate(oid, (0.5 * (lo[i] + hi[i]), hi[j]), fontsize=7, ha="center")
        if baseline is not None:
            b = baseline["ee_pose"][:, :3]
            ax.plot(b[:, i], b[:, j], "--", color="grey", lw=1, label="without correction")
        ax.plot(p[:split + 1, i], p[:split + 1, j], color="tab:blue", label="before")
        if split < len(p):
            ax.plot(p[split:, i], p[split:, j], color="tab:orange", label="after")
            ax.plot(p[split, i], p[split, j], "k*", ms=9, label="correction")
        ax.set_xlabel("y (m, robot's left +)")
        ax.set_ylabel("x (m, away from the robot)" if j == 0 else "z (m)")
        ax.invert_xaxis()  # the robot's left on the left, as its camera sees it
        ax.set_title(title)
        ax.set_aspect("equal", adjustable="datalim")
    axes[0].legend(fontsize=7, loc="best")
    fig.suptitle(f"{spec.command!r} + {spec.correction!r}", fontsize=9)
    fig.tight_layout()
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


class VideoRecorder:
    """Frames from a fixed oblique camera every 1/`VIDEO_FPS` s of simulated time."""

    def __init__(self, client: int, every_steps: int = int(240 / VIDEO_FPS)):
        self.client, self.every = client, every_steps
        self.frames: list[np.ndarray] = []
        w, h = VIDEO_SIZE
        self.view = pb.computeViewMatrix(VIDEO_EYE, VIDEO_TARGET, [0, 0, 1])
        self.proj = pb.computeProjectionMatrixFOV(50, w / h, 0.05, 4.0)

    def capture(self, step: int) -> None:
        if step % self.every:
            return
        w, h = VIDEO_SIZE
        _, _, rgba, _, _ = pb.getCameraImage(w, h, self.view, self.proj,
                                             renderer=pb.ER_TINY_RENDERER,
                                             physicsClientId=self.client)
        self.frames.append(np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3])

    def write(self, stem: Path) -> Path:
        """`stem`.mp4 when imageio-ffmpeg is there, else `stem`.gif; the path written."""
        import imageio.v3 as iio

        try:
            import imageio_ffmpeg  # noqa: F401

            path, kw = Path(f"{stem}.mp4"), {"fps": VIDEO_FPS, "codec": "libx264"}
            data = iio.imwrite("<bytes>", np.stack(self.frames), extension=".mp4", **kw)
        except ImportError:
            path = Path(f"{stem}.gif")
            data = iio.imwrite("<bytes>", np.stack(self.frames), extension=".gif",
                               duration=1000 / VIDEO_FPS, loop=0)
        return atomic_write_bytes(path, data)
