"""Box head: the referred box from the fused visual tokens, by attention pooling.

Each fused visual token scores how much it belongs to the referred object and proposes a box
(its cell centre plus an offset of at most one cell, and a size).  The head returns the
softmax-weighted mean of the proposals.  We chose pooling over a learned [REG] token (TransVG):
it localises to a fraction of a cell from few examples, and its weights are the grounding
heatmap drawn in the evaluation pictures.
"""

from __future__ import annotations

import torch
from torch import nn


class PooledBoxHead(nn.Module):
    """`forward(tokens (B, Hz·Wz, D), grid (Hz, Wz))` → dict `pred_boxes` (B, 4) normalised
    (cx, cy, w, h) in [0, 1], `box_attention` (B, Hz·Wz) (sums to 1) and the token scores
    `box_logits` (B, Hz·Wz) before the softmax."""

    def __init__(self, d_model: int = 256, hidden: int = 256):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(d_model, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, 5))

    def forward(self, tokens: torch.Tensor, grid: tuple[int, int]) -> dict:
        Hz, Wz = grid
        out = self.mlp(tokens).float()  # (B, N, 5)
        weights = out[..., 0].softmax(dim=-1)  # (B, N)
        rows = (torch.arange(Hz, device=tokens.device, dtype=torch.float32) + 0.5) / Hz
        cols = (torch.arange(Wz, device=tokens.device, dtype=torch.float32) + 0.5) / Wz
        cy, cx = torch.meshgrid(rows, cols, indexing="ij")
        cx = cx.reshape(1, -1) + out[..., 1].tanh() / Wz  # (B, N)
        cy = cy.reshape(1, -1) + out[..., 2].tanh() / Hz
        size = out[..., 3:5].sigmoid()  # (B, N, 2)
        proposals = torch.stack([cx, cy, size[..., 0], size[..., 1]], dim=-1)  # (B, N, 4)
        boxes = (weights.unsqueeze(-1) * proposals).sum(dim=1).clamp(0.0, 1.0)  # (B, 4)
        return {"pred_boxes": boxes, "box_attention": weights, "box_logits": out[..., 0]}


def build_box_head(d_model: int = 256, hidden: int = 256) -> PooledBoxHead:
    return PooledBoxHead(d_model, hidden)
