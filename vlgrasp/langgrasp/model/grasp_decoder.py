"""Grasp decoder (Language-Grasp §3.2.3): depth + the referred box's coarse region → Q, Θ, W maps.

conv stem (strides 2, 4, 8[, 16]) → N attention layers over the coarsest tokens (its Table V: 6
best) → feature-pyramid fusion → three parallel 1×1 heads at input resolution: quality Q ∈
[0, 1], the angle as (cos 2θ, sin 2θ) ∈ [-1, 1]² (θ ∈ [-π/2, π/2] is recovered without the
±π/2 wrap-around), and the opening W as a fraction of 150 px.

Pyramid fusion: the paper resizes every attention stage to the output size before the 1×1
heads; upsampling N·D channels to full resolution costs N times the memory of one, so the stage
outputs are first merged at the token stride by a 1×1 conv over their concatenation, then
upsampled level by level through the stem's features (lateral 1×1 connections) to full size.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from vlgrasp.langgrasp.model.attention import EncoderLayer
from vlgrasp.langgrasp.model.position import PositionEmbeddingSine


def _conv(c_in: int, c_out: int, stride: int = 1, k: int = 3) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, k, stride, k // 2, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


def grasp_maps(logits: torch.Tensor) -> dict:
    """The four maps of the grasp networks' output contract from their raw head outputs
    `logits` (B, 4, H, W): `quality` = sigmoid ∈ [0, 1], `cos2`, `sin2` = tanh ∈ [-1, 1],
    `width` = sigmoid ∈ [0, 1] (a fraction of 150 px); each (B, 1, H, W), fp32."""
    maps = logits.float()
    return {"quality": maps[:, 0:1].sigmoid(), "cos2": maps[:, 1:2].tanh(),
            "sin2": maps[:, 2:3].tanh(), "width": maps[:, 3:4].sigmoid()}


def check_side(depth: torch.Tensor, stride: int, name: str) -> tuple[int, int]:
    """(H, W) of `depth` (B, 1, H, W); ValueError naming the network `name` unless both are
    multiples of its `stride`."""
    H, W = depth.shape[-2:]
    if H % stride or W % stride:
        raise ValueError(f"{name} input must be a multiple of {stride} px, got {W}x{H}")
    return H, W


class GraspDecoder(nn.Module):
    """`forward(depth (B, 1, H, W) normalised, region (B, 1, H, W) in {0, 1})` → dict
    `quality`, `cos2`, `sin2`, `width` each (B, 1, H, W); `width` is a fraction of 150 px.

    `widths` are the stem's channels before the token level: two widths give tokens at
    stride 8 (the paper's reading), three at stride 16 (a quarter of the tokens, for CPU).
    """

    def __init__(self, in_channels: int = 2, widths: tuple[int, ...] = (16, 32),
                 d_model: int = 64, num_layers: int = 6, nhead: int = 4,
                 dim_feedforward: int = 256, dropout: float = 0.1):
        super().__init__()
        chans = [in_channels, *widths, d_model]
        pairs = zip(chans[:-1], chans[1:], strict=True)
        self.stem = nn.ModuleList(_conv(a, b, 2) for a, b in pairs)
        self.stride = 2 ** len(self.stem)
        self.position = PositionEmbeddingSine(d_model // 2)
        self.layers = nn.ModuleList(EncoderLayer(d_model, nhead, dim_feedforward, dropout)
                                    for _ in range(num_layers))
        self.merge = nn.Conv2d(d_model * max(num_layers, 1), d_model, 1)
        ups = [d_model, *reversed(widths)]  # channels on the way up, coarse to fine
        self.laterals = nn.ModuleList(
            nn.Conv2d(w, c, 1) for w, c in zip(reversed(widths), ups[:-1], strict=True))
        self.ups = nn.ModuleList(_conv(c, w) for c, w in zip(ups[:-1], ups[1:], strict=True))
        self.heads = nn.Conv2d(widths[0], 4, 1)  # quality, cos2θ, sin2θ, width
        self.in_channels = in_channels

    def forward(self, depth: torch.Tensor, region: torch.Tensor) -> dict:
        H, W = check_side(depth, self.stride, "grasp decoder")
        feats = [torch.cat([depth, region], dim=1)]  # (B, 2, H, W)
        for conv in self.stem:
            feats.append(conv(feats[-1]))  # strides 2, 4, …
        top = feats[-1]  # (B, D, H/s, W/s)
        B, D, hs, ws = top.shape
        tokens = top.flatten(2).transpose(1, 2)  # (B, hs·ws, D)
        pos = self.position(B, hs, ws, depth.device).to(tokens.dtype)
        stages = []
        for layer in self.layers:
            tokens = layer(tokens, pos)
            stages.append(tokens.transpose(1, 2).reshape(B, D, hs, ws))
        y = self.merge(torch.cat(stages or [top], dim=1))  # (B, D, H/s, W/s)
        skips = reversed(feats[1:-1])
        for lateral, up, skip in zip(self.laterals, self.ups, skips, strict=True):
            y = F.interpolate(y, size=skip.shape[-2:], mode="bilinear", align_corners=False)
            y = up(y + lateral(skip))  # one level finer
        y = F.interpolate(y, size=(H, W), mode="bilinear", align_corners=False)
        return grasp_maps(self.heads(y))  # (B, 4, H, W) → the four maps


def build_grasp_decoder(in_channels: int = 2, widths: tuple[int, ...] = (16, 32),
                        d_model: int = 64, num_layers: int = 6, nhead: int = 4,
                        dim_feedforward: int = 256, dropout: float = 0.1) -> GraspDecoder:
    return GraspDecoder(in_channels, tuple(widths), d_model, num_layers, nhead,
                        dim_feedforward, dropout)
