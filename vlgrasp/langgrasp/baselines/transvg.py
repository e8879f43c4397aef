"""TransVG-style grounding (Deng et al., 2021), a peer of Language-Grasp's stacked dual
cross-attention: visual tokens, text tokens and one learnable [REG] token through a single joint
transformer encoder (its "visual-linguistic transformer"), the box regressed from [REG] alone.

From the paper's description: both branches' tokens are projected to one width (here the
branches already give `d_model` tokens), [REG] is prepended, each modality carries its own
positional encoding, and N post-norm encoder layers attend over the joint sequence; a
three-layer MLP on the output [REG] token regresses the normalised box (cx, cy, w, h) through a
sigmoid, trained with L1 + GIoU (the criterion's box terms).

Positions.  The visual tokens keep the visual branch's sine encoding; the text tokens already
carry BERT's positions in their features, so each modality (and [REG]) adds a learnt type
embedding instead of TransVG's per-position table (whose length would bind the sentence
length).  The box head's extras (`box_logits`, `pred_boxes_local`) have no counterpart here:
the criterion leaves out the terms they feed.  `box_attention` is [REG]'s attention over the
visual tokens in the last layer (head-averaged, renormalised), for the grounding pictures.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.langgrasp.model.attention import AttentionSublayer, FeedForward


class TransVGFusion(nn.Module):
    """`forward(visual (B, Nv, D), visual_pos (B, Nv, D), text (B, Nt, D), text_mask (B, Nt)
    True = real)` → dict `reg` (B, D) the output [REG] token, `visual` (B, Nv, D), `text`
    (B, Nt, D) and `box_attention` (B, Nv) (sums to 1): [REG]'s last-layer attention over the
    visual tokens.  `need_attention` is accepted for the `Fusion` signature; the attention is
    always returned (one row of the last layer)."""

    def __init__(self, d_model: int = 256, num_layers: int = 6, nhead: int = 8,
                 dim_feedforward: int = 2048, dropout: float = 0.1):
        super().__init__()
        self.reg = nn.Parameter(torch.zeros(1, 1, d_model))
        self.types = nn.Parameter(torch.zeros(3, d_model))  # [REG], text, visual
        nn.init.normal_(self.reg, std=0.02)
        nn.init.normal_(self.types, std=0.02)
        self.attn = nn.ModuleList(AttentionSublayer(d_model, nhead, dropout)
                                  for _ in range(num_layers))
        self.ffn = nn.ModuleList(FeedForward(d_model, dim_feedforward, dropout)
                                 for _ in range(num_layers))

    def forward(self, visual, visual_pos, text, text_mask, need_attention: bool = False) -> dict:
        B, Nv, D = visual.shape
        Nt = text.shape[1]
        x = torch.cat([self.reg.expand(B, -1, -1).to(visual.dtype), text, visual], dim=1)
        pos = torch.cat([self.types[0].expand(B, 1, D), self.types[1].expand(B, Nt, D),
                         visual_pos + self.types[2]], dim=1).to(visual.dtype)  # (B, 1+Nt+Nv, D)
        padding = torch.cat([text_mask.new_zeros(B, 1), ~text_mask,
                             text_mask.new_zeros(B, Nv)], dim=1)  # (B, 1+Nt+Nv) True = pad
        weights = None
        for i, (attn, ffn) in enumerate(zip(self.attn, self.ffn, strict=True)):
            last = i == len(self.attn) - 1
            x, weights = attn(x, x, pos, pos, padding, need_weights=last)
            x = ffn(x)
        out = {"reg": x[:, 0], "text": x[:, 1:1 + Nt], "visual": x[:, 1 + Nt:]}
        if weights is not None:
            w = weights[:, 0, 1 + Nt:].float()  # (B, Nv): [REG] → visual tokens
            out["box_attention"] = w / w.sum(-1, keepdim=True).clamp(min=1e-12)
        return out


class RegBoxHead(nn.Module):
    """`forward(reg (B, D))` → dict `pred_boxes` (B, 4) normalised (cx, cy, w, h) in [0, 1]:
    a three-layer MLP and a sigmoid (TransVG's prediction head)."""

    def __init__(self, d_model: int = 256, hidden: int = 256):
        super().__init__()
        self.mlp = nn.Sequential(nn.Linear(d_model, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, hidden), nn.ReLU(inplace=True),
                                 nn.Linear(hidden, 4))

    def forward(self, reg: torch.Tensor) -> dict:
        return {"pred_boxes": self.mlp(reg).float().sigmoid()}  # (B, 4)


def build_transvg_fusion(d_model: int = 256, num_layers: int = 6, nhead: int = 8,
                         dim_feedforward: int = 2048, dropout: float = 0.1) -> TransVGFusion:
    return TransVGFusion(d_model=d_model, num_layers=num_layers, nhead=nhead,
                         dim_feedforward=dim_feedforward, dropout=dropout)


def build_reg_box_head(d_model: int = 256, hidden: int = 256) -> RegBoxHead:
    return RegBoxHead(d_model=d_model, hidden=hidden)
