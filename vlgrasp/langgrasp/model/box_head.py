"""Box head: the referred box from the fused visual tokens, by attention pooling.

Each fused visual token scores how much it belongs to the referred object and proposes a box
(its cell centre plus an offset of at most one cell, and a size).  The head returns the
softmax-weighted mean of the proposals.  We chose pooling over a learned [REG] token (TransVG):
it localises to a fraction of a cell from few examples, and its weights are the grounding
heatmap drawn in the evaluation pictures.

In training the mean runs over every token, which gives every score a gradient.  In evaluation
it runs over the (2k+1)² tokens around the top score (`window` = k, default 2; None = every
token): when the scores are split between two objects, the global mean lands between them on
neither, while the local one frames the likelier; k = 1 cuts an object that straddles two cells
when the top score hops between them (measurements: docs/experiments.md).
"""

from __future__ import annotations

import torch
from torch import nn


class PooledBoxHead(nn.Module):
    """`forward(tokens (B, Hz·Wz, D), grid (Hz, Wz))` → dict `pred_boxes` (B, 4) normalised
    (cx, cy, w, h) in [0, 1], `box_attention` (B, Hz·Wz) (sums to 1) and the token scores
    `box_logits` (B, Hz·Wz) before the softmax.  `box_attention` is over every token; the
    evaluation-mode box pools the `window` neighbourhood of the top score (see above), and in
    training mode that box is `pred_boxes_local` (B, 4) beside the global `pred_boxes`."""

    def __init__(self, d_model: int = 256, hidden: int = 256, window: int | None = 2):
        super().__init__()
        self.window = window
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
        result = {"pred_boxes": boxes, "box_attention": weights, "box_logits": out[..., 0]}
        if self.window is not None:
            local = _local_softmax(out[..., 0], grid, self.window)  # (B, N)
            local_boxes = (local.unsqueeze(-1) * proposals).sum(dim=1).clamp(0.0, 1.0)
            # Training scores both boxes (the loss averages them), so that the proposals
            # near the peak are right on their own; evaluation answers with the local one.
            result["pred_boxes" if not self.training else "pred_boxes_local"] = local_boxes
        return result


def _local_softmax(logits: torch.Tensor, grid: tuple[int, int], k: int) -> torch.Tensor:
    """Softmax of `logits` (B, Hz·Wz) over the (2k+1)² cells around each row's maximum (cells
    off the grid left out); zero elsewhere."""
    Hz, Wz = grid
    top = logits.argmax(dim=-1)  # (B,)
    cells = torch.arange(Hz * Wz, device=logits.device)
    near = (((cells // Wz)[None] - (top // Wz)[:, None]).abs() <= k) & \
        (((cells % Wz)[None] - (top % Wz)[:, None]).abs() <= k)  # (B, N)
    return logits.masked_fill(~near, float("-inf")).softmax(dim=-1)


def build_box_head(d_model: int = 256, hidden: int = 256,
                   window: int | None = 2) -> PooledBoxHead:
    return PooledBoxHead(d_model, hidden, window)
