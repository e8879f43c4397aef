"""Visual branch (Language-Grasp §3.2.1, DETR-style): backbone → 1×1 projection → 2-D sine positions
→ an N-layer transformer encoder over the Hz·Wz visual tokens (its Table IV: 4 layers best)."""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.langgrasp.model.attention import EncoderLayer
from vlgrasp.langgrasp.model.backbones import build_backbone
from vlgrasp.langgrasp.model.position import PositionEmbeddingSine


class VisualEncoder(nn.Module):
    """`forward(images (B, 3, H, W))` → dict `tokens` (B, Hz·Wz, D), `pos` (B, Hz·Wz, D),
    `grid` (Hz, Wz); tokens are row-major over the feature map."""

    def __init__(self, backbone: nn.Module, d_model: int = 256, num_layers: int = 4,
                 nhead: int = 8, dim_feedforward: int = 2048, dropout: float = 0.1):
        super().__init__()
        self.backbone = backbone
        self.input_proj = nn.Conv2d(backbone.out_channels, d_model, kernel_size=1)
        self.position = PositionEmbeddingSine(d_model // 2)
        self.layers = nn.ModuleList(EncoderLayer(d_model, nhead, dim_feedforward, dropout)
                                    for _ in range(num_layers))
        self.d_model = d_model

    def forward(self, images: torch.Tensor) -> dict:
        fmap = self.input_proj(self.backbone(images))  # (B, D, Hz, Wz)
        B, _, Hz, Wz = fmap.shape
        tokens = fmap.flatten(2).transpose(1, 2)  # (B, Hz·Wz, D)
        pos = self.position(B, Hz, Wz, images.device).to(tokens.dtype)  # (B, Hz·Wz, D)
        for layer in self.layers:
            tokens = layer(tokens, pos)
        return {"tokens": tokens, "pos": pos, "grid": (Hz, Wz)}


def build_visual_encoder(backbone: str = "tiny", d_model: int = 256, num_layers: int = 4,
                         nhead: int = 8, dim_feedforward: int = 2048, dropout: float = 0.1,
                         norm: str | None = None, dilation: bool = False,
                         widths: tuple[int, ...] | None = None,
                         weights_path: str | None = None) -> VisualEncoder:
    net = build_backbone(backbone, norm, dilation, widths, weights_path)
    return VisualEncoder(net, d_model, num_layers, nhead, dim_feedforward, dropout)
