"""Grasp window (ours, not the paper's): the grasp decoder run on a zoomed crop around the box.

On the demo's 224² images a table-top object is 15–40 px: one or two stride-16 tokens of the
decoder's attention layers, and its conv stem sees its outline at stride 8 as a handful of
cells. The window samples the depth and the region mask in a square a couple of times the box's
size around it, at `size`² (a zoom of ~2 for a 25 px object), runs the decoder there, and
pastes its maps back into the image frame, so the decoder's output contract — maps the size of
the input depth, widths in image pixels — is unchanged and every loss, post-processor and
picture reads them as before. A quarter of the pixels of the whole image also makes a
training step cheaper.

In training the window is also turned by a random angle, scaled and moved a little (the
augmentation of the grasp literature, done here by the sampling grid alone: the targets stay
in the image frame, and the pasted angle maps are turned back).

Frames. `image`: pixels of the (H, W) input, x right, y down; angles anticlockwise-positive on
screen (docs/design.md). `window`: the `size`² crop; the image turned ANTICLOCKWISE by `phi` about
the window centre and scaled by `size / side`, so a grasp at θ in the image is at θ + φ in the
window. Normalised coordinates are `F.affine_grid`'s: [-1, 1] over the image or the window
(align_corners=False).
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def window_affines(centres: torch.Tensor, sides: torch.Tensor, phi: torch.Tensor,
                   height: int, width: int) -> tuple[torch.Tensor, torch.Tensor]:
    """`affine_grid` matrices of square windows → `(T_image_window, T_window_image)`, each
    (Q, 2, 3) on normalised coordinates.

    `centres` (Q, 2) window centres in image px (x, y; continuous, pixel (0, 0) covers
    [0, 1)²), `sides` (Q,) px, `phi` (Q,) rad. `T_image_window` maps a window point to the
    image point it samples (for cropping); `T_window_image` its inverse (for pasting back).
    """
    c, s = torch.cos(phi), torch.sin(phi)
    half = sides / 2
    # window-normalised (u, v) → image px offset from the centre: half · R(φ)⁻¹ (u, v), where
    # R(φ) = [[c, s], [-s, c]] turns anticlockwise on screen in y-down pixels.
    ax, ay = 2 * half / width, 2 * half / height  # px offset → image-normalised units
    row_x = torch.stack([ax * c, -ax * s, 2 * centres[:, 0] / width - 1], dim=-1)
    row_y = torch.stack([ay * s, ay * c, 2 * centres[:, 1] / height - 1], dim=-1)
    forward = torch.stack([row_x, row_y], dim=1)  # (Q, 2, 3)
    A, t = forward[:, :, :2], forward[:, :, 2:]
    A_inv = torch.linalg.inv(A)  # (Q, 2, 2)
    inverse = torch.cat([A_inv, -A_inv @ t], dim=-1)  # (Q, 2, 3)
    return forward, inverse


def sample_with(pixels: torch.Tensor, theta: torch.Tensor, size: tuple[int, int],
                padding: str = "zeros") -> torch.Tensor:
    """Bilinear resampling of `pixels` (Q, C, h, w) through `theta` (Q, 2, 3) → (Q, C, *size)."""
    grid = F.affine_grid(theta.float(), [len(theta), pixels.shape[1], *size],
                         align_corners=False)
    return F.grid_sample(pixels.float(), grid, mode="bilinear", padding_mode=padding,
                         align_corners=False)


def turn_angle_maps(cos2: torch.Tensor, sin2: torch.Tensor, phi: torch.Tensor
                    ) -> tuple[torch.Tensor, torch.Tensor]:
    """(cos 2θ, sin 2θ) maps (Q, 1, H, W) of angles θ → those of θ - φ, `phi` (Q,) rad."""
    c2 = torch.cos(2 * phi).view(-1, 1, 1, 1)
    s2 = torch.sin(2 * phi).view(-1, 1, 1, 1)
    return cos2 * c2 + sin2 * s2, sin2 * c2 - cos2 * s2


class GraspWindow(nn.Module):
    """`forward(decoder, depth (Q, 1, H, W), region (Q, 1, H, W), boxes (Q, 4))` → the
    decoder's dict of maps (Q, 1, H, W) in the image frame, computed in a `size`² window.

    Window: centred on the box (normalised cxcywh `boxes`), side `scale` × its longer side in
    px, at least `min_px`. A window as large as the image (the whole-image region of the grasp
    benchmarks) gains no zoom; those queries run on the image itself. Outside the window the
    pasted maps are 0 (no grasp). In training mode each window is turned by an angle drawn
    uniformly from ±`max_turn` rad, its side scaled by a factor from [1/`jitter_scale`,
    `jitter_scale`] and its centre moved by up to `jitter_shift` × its side. In evaluation
    mode `test_turns` k > 1 averages the maps of k windows turned by 2π j / k (test-time
    augmentation; k times the decoder's work).
    """

    def __init__(self, size: int = 96, scale: float = 2.0, min_px: float = 48.0,
                 max_turn: float = math.pi, jitter_scale: float = 1.2,
                 jitter_shift: float = 0.1, test_turns: int = 1):
        super().__init__()
        if (size <= 0 or scale <= 0 or min_px <= 0 or jitter_scale < 1 or jitter_shift < 0
                or test_turns < 1):
            raise ValueError(f"grasp window: size, scale and min_px must be > 0, jitter_scale "
                             f">= 1, jitter_shift >= 0, test_turns >= 1; got {size}, {scale}, "
                             f"{min_px}, {jitter_scale}, {jitter_shift}, {test_turns}")
        self.test_turns = int(test_turns)
        self.size, self.scale, self.min_px = int(size), float(scale), float(min_px)
        self.max_turn, self.jitter_scale = float(max_turn), float(jitter_scale)
        self.jitter_shift = float(jitter_shift)

    def windows(self, boxes: torch.Tensor, height: int, width: int
                ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """(centres (Q, 2) px, sides (Q,) px, phi (Q,) rad) of `boxes` (Q, 4), jittered
        in training mode."""
        boxes = boxes.detach().float()
        centres = boxes[:, :2] * boxes.new_tensor([width, height])  # (Q, 2) px
        sides = torch.maximum(boxes[:, 2] * width, boxes[:, 3] * height) * self.scale
        sides = sides.clamp(min=self.min_px)
        phi = torch.zeros_like(sides)
        if self.training:
            q = len(boxes)
            phi = (torch.rand(q) * 2 - 1).to(sides) * self.max_turn
            log_s = math.log(self.jitter_scale)
            sides = sides * torch.exp((torch.rand(q) * 2 - 1).to(sides) * log_s)
            shift = (torch.rand(q, 2) * 2 - 1).to(sides) * self.jitter_shift
            centres = centres + shift * sides[:, None]
        return centres, sides, phi

    def forward(self, decoder: nn.Module, depth: torch.Tensor, region: torch.Tensor,
                boxes: torch.Tensor) -> dict:
        H, W = depth.shape[-2:]
        centres, sides, phi = self.windows(boxes, H, W)
        whole = sides >= max(H, W)  # no zoom to gain: the image itself
        if whole.all():
            return decoder(depth, region)
        zoom = (~whole).nonzero().squeeze(1)
        k = 1 if self.training else self.test_turns
        # k windows per query, turned by 2π j / k: one decoder batch, maps averaged.
        turns = torch.arange(k, device=phi.device, dtype=phi.dtype) * (2 * math.pi / k)
        phis = (phi[zoom][:, None] + turns).flatten()  # (Z·k,)

        def rep(t: torch.Tensor) -> torch.Tensor:
            return t[zoom].repeat_interleave(k, dim=0)

        maps = self.through_window(decoder, rep(depth), rep(region), rep(centres), rep(sides),
                                   phis)
        out = {key: v.unflatten(0, (len(zoom), k)).mean(1) for key, v in maps.items()}
        if whole.any():
            rest = whole.nonzero().squeeze(1)
            plain = decoder(depth[rest], region[rest])
            full = {}
            for key, v in out.items():
                merged = v.new_zeros((len(depth), *v.shape[1:]))
                merged[zoom] = v
                merged[rest] = plain[key].to(v.dtype)
                full[key] = merged
            out = full
        return out

    def through_window(self, decoder: nn.Module, depth: torch.Tensor, region: torch.Tensor,
                       centres: torch.Tensor, sides: torch.Tensor, phi: torch.Tensor) -> dict:
        """The decoder's maps (Q, 1, H, W) in the image frame, computed in the windows
        (`centres` (Q, 2) px, `sides` (Q,) px, turns `phi` (Q,) rad) of `depth` and `region`
        (Q, 1, H, W); 0 outside each window."""
        H, W = depth.shape[-2:]
        to_image, to_window = window_affines(centres, sides, phi, H, W)
        S = (self.size, self.size)
        # Depth reads the nearest edge outside the image (the table goes on); region reads 0.
        crop_depth = sample_with(depth, to_image, S, "border").to(depth.dtype)
        crop_region = sample_with(region, to_image, S).to(region.dtype)
        maps = decoder(crop_depth, crop_region)  # each (Q, 1, size, size), window frame
        stacked = torch.cat([maps[k] for k in ("quality", "cos2", "sin2", "width")], dim=1)
        pasted = sample_with(stacked, to_window, (H, W))  # (Q, 4, H, W), 0 outside
        cos2, sin2 = turn_angle_maps(pasted[:, 1:2], pasted[:, 2:3], phi)
        # Widths are fractions of 150 window px; one window px is side / size image px.
        widths = pasted[:, 3:4] * (sides / self.size).view(-1, 1, 1, 1)
        return {"quality": pasted[:, 0:1], "cos2": cos2, "sin2": sin2, "width": widths}


def build_grasp_window(size: int = 96, scale: float = 2.0, min_px: float = 48.0,
                       max_turn: float = math.pi, jitter_scale: float = 1.2,
                       jitter_shift: float = 0.1, test_turns: int = 1) -> GraspWindow:
    return GraspWindow(size, scale, min_px, max_turn, jitter_scale, jitter_shift, test_turns)
