"""Training candidates of the grasp verifier and their targets (ours, not Language-Grasp's).

The verifier (`vlgrasp.langgrasp.refinement.grasp_verifier`) answers "would this grasp pass the
rectangle metric, and with what opening?" for a candidate centre and angle.  Its training candidates
are drawn around one object: half near its labels' centres (where the decoder's Q peaks land), half
anywhere in its box, each at an angle drawn uniformly.  A candidate's target is the rectangle metric
itself, read with the best label's own opening: valid when some label lies within `angle_deg` of its
angle and the rectangle (x, y, θ, w_label, w_label / 2) — the post-processor's h = w / 2 — overlaps
that label with IoU above `iou`; its width target is the opening of the label it overlaps most.

Frame: `image` pixels (x right, y down, θ anticlockwise-positive on screen; docs/design.md).  The
IoU is estimated on a regular grid of points in the candidate rectangle (16 × 8 by default: it
agrees with the exact polygon IoU of `vlgrasp.langgrasp.evaluate.metrics` on > 99 % of the validity
calls a training batch makes), so a batch's targets are one tensor expression, not a Python loop of
polygon clippings.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from vlgrasp.core.geometry import wrap_half_pi_tensor


def sample_candidates(rects: np.ndarray, box: np.ndarray, height: int, width: int, n: int,
                      rng: np.random.Generator, jitter_px: float = 2.0
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """`n` candidates (centres (n, 2) px, angles (n,) rad in [-π/2, π/2)) around one object.

    `rects` (M ≥ 1, 5) its grasp rectangles in image px; `box` (4,) its normalised (cx, cy, w,
    h) box. Even-numbered candidates sit at a label's centre moved by N(0, `jitter_px`), the
    others uniformly in the box; angles are uniform.
    """
    rects = np.asarray(rects, dtype=np.float64).reshape(-1, 5)
    if not len(rects):
        raise ValueError("sample_candidates needs at least one grasp rectangle")
    near = (n + 1) // 2
    picks = rects[rng.integers(len(rects), size=near), :2] + rng.normal(0, jitter_px, (near, 2))
    cx, cy, bw, bh = (float(v) for v in np.asarray(box).reshape(4))
    u = rng.random((n - near, 2)) - 0.5
    anywhere = np.column_stack([(cx + u[:, 0] * bw) * width, (cy + u[:, 1] * bh) * height])
    centres = np.empty((n, 2))
    centres[0::2], centres[1::2] = picks, anywhere
    theta = rng.uniform(-math.pi / 2, math.pi / 2, n)
    return torch.from_numpy(centres).float(), torch.from_numpy(theta).float()


def _grid(samples: tuple[int, int]) -> tuple[torch.Tensor, torch.Tensor]:
    """Cell centres of a `samples` grid over [-1/2, 1/2]² → (u, v) each (S,)."""
    u = (torch.arange(samples[0]) + 0.5) / samples[0] - 0.5
    v = (torch.arange(samples[1]) + 0.5) / samples[1] - 0.5
    uu, vv = torch.meshgrid(u, v, indexing="ij")
    return uu.flatten(), vv.flatten()


def candidate_targets(centres: torch.Tensor, theta: torch.Tensor, rects, angle_deg: float = 30.0,
                      iou: float = 0.25, samples: tuple[int, int] = (16, 8)
                      ) -> tuple[torch.Tensor, torch.Tensor]:
    """(valid (N,) in {0, 1}, width (N,) px) of candidates `centres` (N, 2) px, `theta` (N,)
    rad against one object's rectangles `rects` (M, 5) image px; width is 0 where no label is
    within `angle_deg` and overlapping at all."""
    g = torch.as_tensor(np.asarray(rects, dtype=np.float32).reshape(-1, 5))  # (M, 5)
    n = len(centres)
    if not len(g):
        return torch.zeros(n), torch.zeros(n)
    u, v = _grid(samples)  # (S,)
    w = g[None, :, 3, None]  # (1, M, 1): the candidate read with each label's opening
    h = w / 2
    c, s = torch.cos(theta)[:, None, None], torch.sin(theta)[:, None, None]  # (N, 1, 1)
    # Points of the candidate rectangle: the axis runs along (cos θ, -sin θ) in y-down px.
    px = centres[:, 0, None, None] + u * w * c + v * h * s  # (N, M, S)
    py = centres[:, 1, None, None] - u * w * s + v * h * c
    gc, gs = torch.cos(g[:, 2])[None, :, None], torch.sin(g[:, 2])[None, :, None]
    dx, dy = px - g[None, :, 0, None], py - g[None, :, 1, None]
    along, across = dx * gc - dy * gs, dx * gs + dy * gc  # in each label's own frame
    inside = (along.abs() <= g[None, :, 3, None] / 2) & (across.abs() <= g[None, :, 4, None] / 2)
    area_c = (w * h)[..., 0]  # (1, M)
    inter = inside.float().mean(-1) * area_c  # (N, M)
    overlap = inter / (area_c + (g[:, 3] * g[:, 4])[None] - inter).clamp(min=1e-9)
    diff = wrap_half_pi_tensor(theta[:, None] - g[None, :, 2])  # (N, M)
    overlap = torch.where(diff.abs() < math.radians(angle_deg), overlap, torch.zeros_like(overlap))
    best, which = overlap.max(1)  # (N,)
    width = torch.where(best > 0, g[which, 3], torch.zeros_like(best))
    return (best > iou).float(), width
