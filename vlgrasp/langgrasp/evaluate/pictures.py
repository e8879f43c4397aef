"""Evaluation pictures: true vs predicted box, the Q / angle / width maps over the image, and
the language-conditioned attention heatmap (Language-Grasp Fig. 7), one row per query."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import torch  # noqa: E402

from vlgrasp.data.datasets.image_io import read_depth, read_rgb  # noqa: E402
from vlgrasp.data.query_batch import rgb_batch  # noqa: E402
from vlgrasp.data.visualize import GREEN, RED, draw_box, draw_grasps  # noqa: E402
from vlgrasp.langgrasp.query import answer  # noqa: E402


@torch.no_grad()
def query_maps(module, rgb: np.ndarray, depth: np.ndarray, sentence: str) -> dict:
    """Everything a picture shows for one query: box, grasps, maps (H, W) and attention."""
    batch = rgb_batch(rgb, depth, [sentence])
    res = answer(module, batch, need_attention=True, keep_maps=True)
    out, maps, grasps = res["out"], res["maps"], res["grasps"][0]
    Hz, Wz = out["grid"]
    attention = out.get("text_attention", out["box_attention"])[0].float().view(Hz, Wz)
    box = res["box_xywh"][0]
    angle = 0.5 * torch.atan2(maps["sin2"], maps["cos2"])
    return {"box": box.numpy(), "grasps": grasps.numpy(),
            "quality": maps["quality"][0, 0].float().numpy(),
            "angle": angle[0, 0].float().numpy(), "width": maps["width"][0, 0].float().numpy(),
            "attention": attention.numpy()}


def where_graspable(values: np.ndarray, quality: np.ndarray,
                    fraction: float = 0.2) -> np.ma.MaskedArray:
    """`values` (H, W) masked where `quality` (H, W) is below `fraction` of its maximum.

    The angle and width heads answer at every pixel, but only where Q is high do their answers
    mean a grasp; unmasked, the angle panel is mostly the noise of the background.
    """
    if values.shape != quality.shape:
        raise ValueError(f"map shapes differ: {values.shape} vs quality {quality.shape}")
    return np.ma.masked_where(quality < fraction * float(quality.max()), values)


def draw_queries(module, samples: list[dict], path: str | Path) -> Path:
    """One row per sample: boxes + grasp, Q, angle, width, attention. Returns the PNG path."""
    rows = len(samples)
    fig, axes = plt.subplots(rows, 5, figsize=(15, 3.2 * rows), squeeze=False)
    for r, s in enumerate(samples):
        rgb = read_rgb(s["image_path"])
        depth = read_depth(s["depth_path"])
        q = query_maps(module, rgb, depth, s["sentence"])
        shown = draw_box(draw_box(rgb, s["true_box"], GREEN), q["box"], RED)
        shown = draw_grasps(shown, q["grasps"][:1, :5])
        panels = [(shown, None, f"{s['sentence']}\ngreen true, red predicted"),
                  (q["quality"], "viridis", "quality Q"),
                  (where_graspable(q["angle"], q["quality"]), "hsv", "angle Θ where Q ≥ 0.2 max"),
                  (where_graspable(q["width"], q["quality"]), "magma",
                   "width W / 150 px where Q ≥ 0.2 max"),
                  (q["attention"], "inferno", "text → image attention")]
        for ax, (img, cmap, title) in zip(axes[r], panels, strict=True):
            if cmap is None:
                ax.imshow(img)
            else:
                ax.imshow(rgb, alpha=1.0)
                ax.imshow(img, cmap=cmap, alpha=0.6,
                          extent=(-0.5, rgb.shape[1] - 0.5, rgb.shape[0] - 0.5, -0.5))
            ax.set_title(title, fontsize=8)
            ax.axis("off")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=80)
    plt.close(fig)
    tmp.replace(path)
    return path
