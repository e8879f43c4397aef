"""2-D sine positional encoding (DETR): per-pixel (y, x) sines and cosines, normalised to the
feature map, so the same weights serve any image size.

A cell's coordinate is `(index + offset) / size · 2π`: offset 0.5 (the cell centre) is ours;
DETR's cumulative-sum form gives `(index + 1) / size · 2π` (offset 1), which a DETR-trained
encoder expects (see `vlgrasp.langgrasp.detr_import`)."""

from __future__ import annotations

import math

import torch
from torch import nn


class PositionEmbeddingSine(nn.Module):
    """`forward(B, H, W, device)` → (B, H·W, 2·num_pos_feats) positions, row-major tokens."""

    def __init__(self, num_pos_feats: int = 128, temperature: float = 10000.0,
                 offset: float = 0.5):
        super().__init__()
        self.num_pos_feats = num_pos_feats
        self.temperature = temperature
        self.offset = offset

    def forward(self, batch: int, height: int, width: int, device=None) -> torch.Tensor:
        scale = 2 * math.pi
        y = (torch.arange(height, device=device, dtype=torch.float32) + self.offset) / height
        x = (torch.arange(width, device=device, dtype=torch.float32) + self.offset) / width
        y, x = y * scale, x * scale
        i = torch.arange(self.num_pos_feats, device=device, dtype=torch.float32)
        dim_t = self.temperature ** (2 * torch.div(i, 2, rounding_mode="floor")
                                     / self.num_pos_feats)
        pos_y = y[:, None] / dim_t  # (H, F)
        pos_x = x[:, None] / dim_t  # (W, F)
        pos_y = torch.stack([pos_y[:, 0::2].sin(), pos_y[:, 1::2].cos()], dim=2).flatten(1)
        pos_x = torch.stack([pos_x[:, 0::2].sin(), pos_x[:, 1::2].cos()], dim=2).flatten(1)
        pos = torch.cat([pos_y[:, None, :].expand(height, width, -1),
                         pos_x[None, :, :].expand(height, width, -1)], dim=-1)  # (H, W, 2F)
        return pos.flatten(0, 1).unsqueeze(0).expand(batch, -1, -1)  # (B, H·W, 2F)
