"""Box refiner (ours, not the paper's): the referred box re-framed from a high-resolution crop.

The box head answers from the stride-16 visual tokens, on which a table-top object covers one
or two cells.  On a demo checkpoint half the grounding misses put the box centre on the right
object and still missed IoU 0.5: the coarse grid picks the object, but cannot frame a
15–40 px object to a few pixels.  The refiner crops the RGB (and depth, when there is one)
around the coarse box at full resolution, in a square window a few times its size, and
regresses the box inside that window with a small CNN — the second stage of a two-stage
detector, for the one box a sentence names.  It does not read the sentence: the coarse box has
chosen the object, which sits at the window's centre.

Frames: boxes are normalised image (cx, cy, w, h) in [0, 1] (`image`); a *window* is a box in
that frame; a box `in_window` is normalised to the window, (0, 0) its top-left corner.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.langgrasp.refinement.grasp_window import sample_with


def box_windows(boxes: torch.Tensor, height: int, width: int, scale: float = 2.5,
                min_px: float = 40.0) -> torch.Tensor:
    """Square windows (in pixels) centred on `boxes` (Q, 4) image-normalised cxcywh: side
    `scale` × the box's longer side in px, at least `min_px` and at most the image's longer
    side → (Q, 4) image-normalised cxcywh."""
    side = (torch.maximum(boxes[:, 2] * width, boxes[:, 3] * height) * scale)
    side = side.clamp(min=min_px, max=float(max(height, width)))  # (Q,) px
    return torch.stack([boxes[:, 0], boxes[:, 1], side / width, side / height], dim=-1)


def box_in_window(boxes: torch.Tensor, windows: torch.Tensor) -> torch.Tensor:
    """Image-normalised cxcywh `boxes` (Q, 4) → the same boxes in their `windows`' frame."""
    origin = windows[:, :2] - windows[:, 2:] / 2  # (Q, 2) the windows' top-left corners
    return torch.cat([(boxes[:, :2] - origin) / windows[:, 2:], boxes[:, 2:] / windows[:, 2:]],
                     dim=-1)


def box_from_window(boxes: torch.Tensor, windows: torch.Tensor) -> torch.Tensor:
    """Inverse of `box_in_window`: window-frame cxcywh (Q, 4) → image-normalised cxcywh."""
    origin = windows[:, :2] - windows[:, 2:] / 2
    return torch.cat([origin + boxes[:, :2] * windows[:, 2:], boxes[:, 2:] * windows[:, 2:]],
                     dim=-1)


def crop_windows(pixels: torch.Tensor, windows: torch.Tensor, size: int) -> torch.Tensor:
    """Bilinear `size`² crops of `pixels` (Q, C, H, W) in `windows` (Q, 4) image-normalised
    cxcywh → (Q, C, size, size); outside the image reads zeros."""
    cx, cy, w, h = windows.float().unbind(-1)
    zero = torch.zeros_like(cx)
    # affine_grid's frame is [-1, 1] over the image: x_n = 2 x - 1 for x in [0, 1].
    theta = torch.stack([torch.stack([w, zero, 2 * cx - 1], -1),
                         torch.stack([zero, h, 2 * cy - 1], -1)], dim=1)  # (Q, 2, 3)
    return sample_with(pixels, theta, (size, size))


def refiner_inputs(pred: torch.Tensor, target: torch.Tensor, generator: torch.Generator,
                   shift: float = 0.3, log_scale: float = 0.4) -> torch.Tensor:
    """The coarse boxes (Q, 4) the refiner trains from: each predicted box whose centre lies in
    its true box (the errors it will meet), else the true box moved by up to `shift` of its
    size and resized by up to e^±`log_scale` — a wrong object is not the refiner's to mend."""
    pred, target = pred.detach().float(), target.float()
    inside = ((pred[:, :2] - target[:, :2]).abs() <= target[:, 2:] / 2).all(dim=-1)  # (Q,)
    u = torch.rand(len(target), 4, generator=generator).to(target.device) * 2 - 1  # (Q, 4)
    jittered = torch.cat([target[:, :2] + u[:, :2] * shift * target[:, 2:],
                          target[:, 2:] * torch.exp(u[:, 2:] * log_scale)], dim=-1)
    return torch.where(inside[:, None], pred, jittered).clamp(0.0, 1.0)


def _conv(c_in: int, c_out: int, stride: int) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride, 1, bias=False),
                         nn.GroupNorm(8, c_out), nn.ReLU(inplace=True))


class BoxRefiner(nn.Module):
    """`forward(images (Q, 3, H, W), depth (Q, 1, H, W) or None, boxes (Q, 4))` → refined boxes
    (Q, 4) image-normalised cxcywh.  `images` and `depth` are the queries' own (one row per
    box), normalised as the data module gives them; missing depth reads as zeros.

    Args:
        crop: side of the resampled window in cells.  scale / min_px: the window (see
            `box_windows`).  width: channels of the first conv (doubled at the third).
            hidden: width of the regression MLP.
    """

    def __init__(self, crop: int = 48, scale: float = 2.5, min_px: float = 40.0,
                 width: int = 32, hidden: int = 256):
        super().__init__()
        if crop % 8:
            raise ValueError(f"BoxRefiner: crop must be a multiple of 8, got {crop}")
        self.crop, self.scale, self.min_px = crop, scale, min_px
        self.convs = nn.Sequential(_conv(4, width, 1), _conv(width, width, 2),
                                   _conv(width, 2 * width, 2), _conv(2 * width, 2 * width, 2))
        flat = 2 * width * (crop // 8) ** 2
        self.mlp = nn.Sequential(nn.Linear(flat + 4, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, 4))

    def forward(self, images: torch.Tensor, depth: torch.Tensor | None,
                boxes: torch.Tensor) -> torch.Tensor:
        H, W = images.shape[-2:]
        boxes = boxes.detach().float()
        windows = box_windows(boxes, H, W, self.scale, self.min_px)  # (Q, 4)
        if depth is None:
            depth = images.new_zeros(images.shape[0], 1, H, W)
        pixels = torch.cat([images, depth.to(images.dtype)], dim=1)  # (Q, 4, H, W)
        crops = crop_windows(pixels, windows, self.crop).to(images.dtype)  # (Q, 4, c, c)
        feats = self.convs(crops).flatten(1)  # (Q, 2w·(c/8)²)
        coarse = box_in_window(boxes, windows)  # (Q, 4) window frame
        out = self.mlp(torch.cat([feats, coarse.to(feats.dtype)], dim=-1)).float()  # (Q, 4)
        refined = torch.cat([0.5 + 0.5 * out[:, :2].tanh(), out[:, 2:].sigmoid()], dim=-1)
        return box_from_window(refined, windows).clamp(0.0, 1.0)


def build_box_refiner(crop: int = 48, scale: float = 2.5, min_px: float = 40.0,
                      width: int = 32, hidden: int = 256) -> BoxRefiner:
    return BoxRefiner(crop, scale, min_px, width, hidden)
