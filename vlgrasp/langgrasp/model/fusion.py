"""Language-conditioned fusion (Language-Grasp §3.2.2): N stacked dual cross-attention blocks.

Reading of the paper.  It says visual tokens are "query and value" and text tokens "key" in
one cross-attention (and the mirror in the other).  Softmax(Q Kᵀ) V with Q, V from Nv visual
tokens and K from Nt text tokens does not type-check (an Nv×Nt matrix times an Nv×D one), so we
implement the reading that works: in one branch visual tokens query the text (keys and values
from text), in the other text tokens query the image (keys and values from vision).  Both read
the block's inputs, their results are added back to their own stream, normalised and passed
through feed-forward layers ("aggregated and normalised").  Each block first lets the visual
tokens attend to each other (the paper's MSA), so that relations between objects ("left of the
mug") can be resolved after the text has marked the landmark; a CPU config may switch that
off (`visual_self_attention: false`), leaving relations to flow through the text tokens.
The two feed-forward widths are the paper's §5.3 "512 and 2048" (text, visual).
"""

from __future__ import annotations

from torch import nn

from vlgrasp.langgrasp.model.attention import AttentionSublayer, FeedForward


class DualCrossAttentionBlock(nn.Module):
    """One fusion block over visual tokens `v` (B, Nv, D) and text tokens `t` (B, Nt, D)."""

    def __init__(self, d_model: int, nhead: int, ffn_text: int = 512, ffn_visual: int = 2048,
                 dropout: float = 0.1, visual_self_attention: bool = True):
        super().__init__()
        self.visual_self = (AttentionSublayer(d_model, nhead, dropout)
                            if visual_self_attention else None)
        self.visual_from_text = AttentionSublayer(d_model, nhead, dropout)
        self.text_from_visual = AttentionSublayer(d_model, nhead, dropout)
        self.visual_ffn = FeedForward(d_model, ffn_visual, dropout)
        self.text_ffn = FeedForward(d_model, ffn_text, dropout)

    def forward(self, v, t, v_pos, t_padding, need_weights: bool = False):
        """Returns (v (B, Nv, D), t (B, Nt, D), text→visual weights (B, Nt, Nv) or None)."""
        if self.visual_self is not None:
            v, _ = self.visual_self(v, v, v_pos, v_pos)
        v_new, _ = self.visual_from_text(v, t, v_pos, None, t_padding)
        t_new, weights = self.text_from_visual(t, v, None, v_pos, None, need_weights)
        return self.visual_ffn(v_new), self.text_ffn(t_new), weights


class Fusion(nn.Module):
    """`forward(visual (B, Nv, D), visual_pos, text (B, Nt, D), text_mask (B, Nt) True = real)`
    → dict `visual` (B, Nv, D), `text` (B, Nt, D), `text_attention` (B, Nv): how strongly the
    real text tokens of the last block attended to each visual token (Language-Grasp Fig. 7)."""

    def __init__(self, d_model: int = 256, num_blocks: int = 6, nhead: int = 8,
                 ffn_text: int = 512, ffn_visual: int = 2048, dropout: float = 0.1,
                 visual_self_attention: bool = True):
        super().__init__()
        self.blocks = nn.ModuleList(
            DualCrossAttentionBlock(d_model, nhead, ffn_text, ffn_visual, dropout,
                                    visual_self_attention)
            for _ in range(num_blocks))

    def forward(self, visual, visual_pos, text, text_mask, need_attention: bool = False) -> dict:
        padding = ~text_mask
        weights = None
        for i, block in enumerate(self.blocks):
            last = i == len(self.blocks) - 1
            visual, text, weights = block(visual, text, visual_pos, padding,
                                          need_weights=need_attention and last)
        out = {"visual": visual, "text": text}
        if weights is not None:
            m = text_mask.to(weights.dtype).unsqueeze(-1)  # (B, Nt, 1)
            out["text_attention"] = (weights * m).sum(1) / m.sum(1).clamp(min=1.0)  # (B, Nv)
        return out


def build_fusion(d_model: int = 256, num_blocks: int = 6, nhead: int = 8, ffn_text: int = 512,
                 ffn_visual: int = 2048, dropout: float = 0.1,
                 visual_self_attention: bool = True) -> Fusion:
    return Fusion(d_model, num_blocks, nhead, ffn_text, ffn_visual, dropout,
                  visual_self_attention)
