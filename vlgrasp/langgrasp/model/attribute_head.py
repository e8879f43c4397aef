"""Auxiliary token attribute head: what each visual token lies on (category, colour, size).

A training aid, not part of the paper's inference path: it stands in for the detection pre-training
of Language-Grasp's DETR visual branch (see `vlgrasp.data.scene_objects`), giving every visual token
a dense label from every object of the image.  Prediction never uses it.
"""

from __future__ import annotations

import torch
from torch import nn

ATTRIBUTES = ("category", "color", "size")


class TokenAttributeHead(nn.Module):
    """`forward(tokens (B, N, D))` → dict `attr_<name>` (B, N, classes) logits for each
    attribute of `classes` (`category` counts the background class too)."""

    def __init__(self, d_model: int, classes: dict[str, int]):
        super().__init__()
        unknown = sorted(set(classes) - set(ATTRIBUTES))
        if unknown:
            raise ValueError(f"unknown attributes {unknown}; known: {ATTRIBUTES}")
        self.heads = nn.ModuleDict({k: nn.Linear(d_model, n) for k, n in classes.items()})

    def forward(self, tokens: torch.Tensor) -> dict:
        return {f"attr_{k}": head(tokens) for k, head in self.heads.items()}


def build_attribute_head(d_model: int, classes: dict[str, int] | None) -> TokenAttributeHead | None:
    """None when `classes` is empty (the head is off)."""
    return TokenAttributeHead(d_model, dict(classes)) if classes else None
