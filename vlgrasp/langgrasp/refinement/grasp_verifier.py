"""Grasp verifier (ours, not the paper's): a small CNN that judges one candidate grasp.

Language-Grasp's decoder regresses one angle per pixel (as cos 2θ, sin 2θ) under an MSE.  Where an
object's labels cross at different angles — most pixels of an irregular shape — the regression
learns their mean, which is often no grasp at all, while at the decoder's top Q peak some
other angle at the same pixel often is (docs/experiments.md).  The verifier asks, for a
centre and an angle, the question a classifier can answer (as GQ-CNN does for Dex-Net's
antipodal candidates): it reads the depth and the region mask in a square patch centred on the
candidate and turned so that the grasp axis runs along the patch's x axis, and returns the
logit that the grasp is valid, and the opening it should have (an auxiliary target of
training: the decoder's width at the peak scores better, so post-processing keeps that).
Post-processing (`vlgrasp.langgrasp.postprocess.verify_grasps`) scores a fan of angles at the
decoder's peaks and keeps the best.

Frames. `image`: pixels of the (H, W) depth, x right, y down, θ anticlockwise-positive on screen
(docs/design.md).  `patch`: the `patch`² crop, centred on the candidate, side `scale` × the region
box's longer side (at least `min_px`), the image turned by -θ so that the candidate's axis is the
patch's +x (`vlgrasp.langgrasp.refinement.grasp_window.window_affines`, φ = -θ).  The width read-out
is a fraction of the patch side, converted to image px.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from vlgrasp.langgrasp.refinement.grasp_window import window_affines


def _conv(c_in: int, c_out: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class GraspVerifier(nn.Module):
    """`forward(depth (B, 1, H, W) normalised, image_index (N,), boxes (N, 4) normalised
    cxcywh, centres (N, 2) image px, theta (N,) rad)` — candidate n in image `image_index[n]`,
    about the object in `boxes[n]` — → dict `logit` (N,) (valid
    grasp), `width_frac` (N,) ∈ (0, 2) of the patch side, `width` (N,) image px, `side` (N,)
    image px.

    `widths`: the conv channels; the first keeps the patch's resolution, each further one
    halves it. The flattened last map (its layout says where the edges are relative to the
    centre) goes through an MLP of `hidden` units. `angles` and `peaks` are the inference
    settings of `vlgrasp.langgrasp.postprocess.verify_grasps` (angles tried at each of the first
    `peaks` Q peaks). `margin`: the region box grows by this share of its size on each side
    (the decoder's region, `vlgrasp.langgrasp.model.language_grasp.REGION_MARGIN`).
    """

    def __init__(self, patch: int = 32, scale: float = 1.5, min_px: float = 24.0,
                 widths: tuple[int, ...] = (16, 32, 64, 64), hidden: int = 128,
                 angles: int = 24, peaks: int = 1, margin: float = 0.1):
        super().__init__()
        if (not widths or patch % 2 ** (len(widths) - 1) or scale <= 0 or min_px <= 0
                or angles < 1 or peaks < 1):
            raise ValueError(f"grasp verifier: patch must be a multiple of "
                             f"{2 ** (len(widths) - 1)}, scale and min_px > 0, angles and "
                             f"peaks >= 1; got {patch}, {scale}, {min_px}, {angles}, {peaks}")
        self.patch, self.scale, self.min_px = int(patch), float(scale), float(min_px)
        self.angles, self.peaks, self.margin = int(angles), int(peaks), float(margin)
        chans = [2, *widths]
        pairs = enumerate(zip(chans[:-1], chans[1:], strict=True))
        self.convs = nn.Sequential(*(_conv(a, b, 1 if i == 0 else 2) for i, (a, b) in pairs))
        cells = (patch // 2 ** (len(widths) - 1)) ** 2
        self.head = nn.Sequential(nn.Flatten(), nn.Linear(widths[-1] * cells, hidden),
                                  nn.ReLU(inplace=True), nn.Linear(hidden, 2))

    def patches(self, depth: torch.Tensor, image_index: torch.Tensor, boxes: torch.Tensor,
                centres: torch.Tensor, theta: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The turned patches (N, 2, patch, patch) (depth, region) of candidates in images
        `image_index` (N,) of `depth` (B, 1, H, W), and their sides (N,) px.

        Each image's candidates are sampled in one pass with their grids stacked, so no
        depth image is copied per candidate. The region channel is the box grown by
        `margin` on each side (the decoder's region), evaluated at the patch's points.
        """
        H, W = depth.shape[-2:]
        boxes = boxes.detach().float()
        sides = (torch.maximum(boxes[:, 2] * W, boxes[:, 3] * H) * self.scale).clamp(
            min=self.min_px)  # (N,) px
        to_image, _ = window_affines(centres.float(), sides, -theta.float(), H, W)
        P = self.patch
        grid = F.affine_grid(to_image, [len(centres), 1, P, P], align_corners=False)  # (N,P,P,2)
        d = depth.new_zeros((len(centres), 1, P, P), dtype=torch.float32)
        for b in image_index.unique().tolist():
            sel = (image_index == b).nonzero().squeeze(1)
            g = grid[sel].reshape(1, len(sel) * P, P, 2)
            # Depth reads the nearest edge outside the image (the table goes on).
            d[sel] = F.grid_sample(depth[b:b + 1].float(), g, mode="bilinear",
                                   padding_mode="border", align_corners=False).view(-1, 1, P, P)
        xy = (grid + 1) / 2  # (N, P, P, 2) image-normalised [0, 1]
        half = boxes[:, 2:] * (0.5 + self.margin)  # (N, 2)
        inside = ((xy - boxes[:, None, None, :2]).abs() <= half[:, None, None]).all(-1)
        return torch.cat([d, inside[:, None].float()], dim=1), sides

    def forward(self, depth: torch.Tensor, image_index: torch.Tensor, boxes: torch.Tensor,
                centres: torch.Tensor, theta: torch.Tensor) -> dict:
        x, sides = self.patches(depth, image_index, boxes, centres, theta)
        out = self.head(self.convs(x)).float()  # (N, 2)
        frac = 2 * out[:, 1].sigmoid()
        return {"logit": out[:, 0], "width_frac": frac, "width": frac * sides, "side": sides}


def build_grasp_verifier(patch: int = 32, scale: float = 1.5, min_px: float = 24.0,
                         widths: tuple[int, ...] = (16, 32, 64, 64), hidden: int = 128,
                         angles: int = 24, peaks: int = 1, margin: float = 0.1
                         ) -> GraspVerifier:
    return GraspVerifier(patch, scale, min_px, tuple(widths), hidden, angles, peaks, margin)
