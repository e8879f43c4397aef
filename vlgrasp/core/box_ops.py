"""Differentiable torch box utilities for the box head and its loss (DETR's ``util/box_ops``).

The numpy twins live in :mod:`vlgrasp.core.geometry` (``cxcywh_to_xyxy``, ``box_iou``,
``box_giou``);
these match them (tests compare) but work elementwise on pairs — the referring task has one
prediction and one target per sample, so no pairwise ``(N, M)`` matrix is needed.

Boxes are ``(..., 4)`` tensors, ``xyxy`` = ``[x0, y0, x1, y1]`` and ``cxcywh`` = ``[cx, cy, w, h]``,
in any consistent unit (normalised inside models). A box with ``x1 < x0`` (or ``y1 < y0``) has
area 0, as in :mod:`vlgrasp.core.geometry`.
"""

from __future__ import annotations

import torch

__all__ = [
    "box_cxcywh_to_xyxy", "box_xyxy_to_cxcywh", "box_area", "box_iou_pairs",
    "generalized_box_iou_pairs",
]


def box_cxcywh_to_xyxy(t: torch.Tensor) -> torch.Tensor:
    """``(..., 4)`` ``[cx, cy, w, h]`` → ``(..., 4)`` ``[x0, y0, x1, y1]``."""
    cx, cy, w, h = t.unbind(-1)
    return torch.stack([cx - w / 2, cy - h / 2, cx + w / 2, cy + h / 2], dim=-1)


def box_xyxy_to_cxcywh(t: torch.Tensor) -> torch.Tensor:
    """``(..., 4)`` ``[x0, y0, x1, y1]`` → ``(..., 4)`` ``[cx, cy, w, h]``."""
    x0, y0, x1, y1 = t.unbind(-1)
    return torch.stack([(x0 + x1) / 2, (y0 + y1) / 2, x1 - x0, y1 - y0], dim=-1)


def box_area(b_xyxy: torch.Tensor) -> torch.Tensor:
    """``(..., 4)`` xyxy → ``(...)`` area; inverted boxes count as empty."""
    wh = (b_xyxy[..., 2:] - b_xyxy[..., :2]).clamp(min=0)  # (..., 2)
    return wh[..., 0] * wh[..., 1]


def _safe_ratio(num: torch.Tensor, den: torch.Tensor) -> torch.Tensor:
    """``num / den`` where ``den > 0``, else 0 — without a 0/0 NaN leaking into the gradient."""
    positive = den > 0
    return torch.where(positive, num / torch.where(positive, den, torch.ones_like(den)),
                       torch.zeros_like(num))


def _check_pairs(a: torch.Tensor, b: torch.Tensor) -> None:
    if a.shape != b.shape or a.shape[-1:] != (4,):
        raise ValueError(f"box pairs need equal (..., 4) shapes, got {tuple(a.shape)} and "
                         f"{tuple(b.shape)}")


def box_iou_pairs(a_xyxy: torch.Tensor, b_xyxy: torch.Tensor):
    """Elementwise IoU of box pairs.

    Args:
        a_xyxy, b_xyxy: ``(N, 4)`` (any ``(..., 4)``, same shape) xyxy boxes.

    Returns:
        ``(iou, union)``, each ``(N,)``; IoU is 0 where the union is empty (two empty boxes).
    """
    _check_pairs(a_xyxy, b_xyxy)
    lt = torch.maximum(a_xyxy[..., :2], b_xyxy[..., :2])  # (N, 2)
    rb = torch.minimum(a_xyxy[..., 2:], b_xyxy[..., 2:])  # (N, 2)
    wh = (rb - lt).clamp(min=0)  # (N, 2)
    inter = wh[..., 0] * wh[..., 1]  # (N,)
    union = box_area(a_xyxy) + box_area(b_xyxy) - inter  # (N,)
    return _safe_ratio(inter, union), union


def generalized_box_iou_pairs(a_xyxy: torch.Tensor, b_xyxy: torch.Tensor) -> torch.Tensor:
    """Elementwise generalised IoU (Rezatofighi et al. 2019) in [-1, 1]: ``(N, 4), (N, 4) → (N,)``.

    ``GIoU = IoU - (hull - union) / hull`` with ``hull`` the smallest enclosing box's area.
    """
    iou, union = box_iou_pairs(a_xyxy, b_xyxy)  # (N,), (N,)
    lt = torch.minimum(a_xyxy[..., :2], b_xyxy[..., :2])  # (N, 2)
    rb = torch.maximum(a_xyxy[..., 2:], b_xyxy[..., 2:])  # (N, 2)
    wh = (rb - lt).clamp(min=0)  # (N, 2)
    hull = wh[..., 0] * wh[..., 1]  # (N,)
    return iou - _safe_ratio(hull - union, hull)
