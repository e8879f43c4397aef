"""Transformer layers shared by the branches: DETR-style post-norm layers whose positional
encodings are added to queries and keys (not values) at every layer."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn


def _with_pos(x: torch.Tensor, pos: torch.Tensor | None) -> torch.Tensor:
    return x if pos is None else x + pos


class FeedForward(nn.Module):
    """Linear → ReLU → dropout → Linear, residual, LayerNorm."""

    def __init__(self, d_model: int, dim_feedforward: int, dropout: float = 0.1):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(d_model, dim_feedforward), nn.ReLU(inplace=True),
                                 nn.Dropout(dropout), nn.Linear(dim_feedforward, d_model))
        self.drop = nn.Dropout(dropout)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.norm(x + self.drop(self.net(x)))


# Score matrices up to this many entries per head are computed explicitly on CPU (two matmuls
# and a softmax): for the fusion's short text sequences torch's fused CPU kernel was slower,
# above all its backward under bf16 autocast (benchmarks/train_speed.py).
EXPLICIT_MAX_SCORES = 8192
EXPLICIT = {"mode": "auto"}  # "auto" (the rule above), "always" or "never": for measurements


def explicit_attention(q: torch.Tensor, k: torch.Tensor) -> bool:
    """Whether attention of queries `q` (B, h, N, d) over keys `k` (B, h, M, d) takes the
    explicit form rather than `scaled_dot_product_attention` (the same result)."""
    mode = EXPLICIT["mode"]
    if mode != "auto":
        return mode == "always"
    return q.device.type == "cpu" and q.shape[-2] * k.shape[-2] <= EXPLICIT_MAX_SCORES


class MultiHeadAttention(nn.Module):
    """Multi-head attention on `torch.nn.functional.scaled_dot_product_attention` (its fused
    CPU/GPU kernels).  No dropout on the attention matrix: on CPU, sampling a mask the size
    of N×M per head cost more than the attention itself; residual dropout remains."""

    def __init__(self, d_model: int, nhead: int):
        super().__init__()
        if d_model % nhead:
            raise ValueError(f"d_model {d_model} is not divisible by nhead {nhead}")
        self.nhead = nhead
        self.q = nn.Linear(d_model, d_model)
        self.k = nn.Linear(d_model, d_model)
        self.v = nn.Linear(d_model, d_model)
        self.out = nn.Linear(d_model, d_model)

    def _heads(self, x: torch.Tensor) -> torch.Tensor:
        B, N, D = x.shape
        return x.view(B, N, self.nhead, D // self.nhead).transpose(1, 2)  # (B, h, N, D/h)

    def forward(self, query, key, value, key_padding_mask=None, need_weights: bool = False):
        """(B, N, D), (B, M, D), (B, M, D), padding (B, M) True = ignore → (B, N, D) and, with
        `need_weights`, the head-averaged attention (B, N, M)."""
        q, k, v = self._heads(self.q(query)), self._heads(self.k(key)), self._heads(self.v(value))
        mask = None
        if key_padding_mask is not None:
            mask = ~key_padding_mask[:, None, None, :]  # (B, 1, 1, M) True = attend
        weights = None
        if need_weights or explicit_attention(q, k):
            logits = q @ k.transpose(-2, -1) / q.shape[-1] ** 0.5  # (B, h, N, M)
            if mask is not None:
                logits = logits.masked_fill(~mask, float("-inf"))
            attn = logits.softmax(dim=-1)
            out = attn @ v
            weights = attn.mean(dim=1) if need_weights else None  # (B, N, M)
        else:
            out = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)  # (B, h, N, D/h)
        B, _, N, _ = out.shape
        return self.out(out.transpose(1, 2).reshape(B, N, -1)), weights


class AttentionSublayer(nn.Module):
    """Multi-head attention from `x` (queries) to `memory` (keys/values), residual, LayerNorm.

    `forward(x (B, N, D), memory (B, M, D), x_pos, mem_pos, memory_padding (B, M) True = pad)`
    returns (updated x (B, N, D), attention weights (B, N, M) averaged over heads, or None).
    """

    def __init__(self, d_model: int, nhead: int, dropout: float = 0.1):
        super().__init__()
        self.attn = MultiHeadAttention(d_model, nhead)
        self.drop = nn.Dropout(dropout)
        self.norm = nn.LayerNorm(d_model)

    def forward(self, x, memory, x_pos=None, mem_pos=None, memory_padding=None,
                need_weights: bool = False):
        out, weights = self.attn(_with_pos(x, x_pos), _with_pos(memory, mem_pos), memory,
                                 memory_padding, need_weights)
        return self.norm(x + self.drop(out)), weights


class EncoderLayer(nn.Module):
    """Self-attention + feed-forward over one token sequence (DETR's encoder layer)."""

    def __init__(self, d_model: int, nhead: int, dim_feedforward: int, dropout: float = 0.1):
        super().__init__()
        self.self_attn = AttentionSublayer(d_model, nhead, dropout)
        self.ffn = FeedForward(d_model, dim_feedforward, dropout)

    def forward(self, x: torch.Tensor, pos: torch.Tensor | None = None,
                padding: torch.Tensor | None = None) -> torch.Tensor:
        x, _ = self.self_attn(x, x, pos, pos, padding)
        return self.ffn(x)
