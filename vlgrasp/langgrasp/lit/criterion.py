"""Training criterion of Language-Grasp (its §3.3): box regression (Eq. 5) and heatmap MSE (Eq. 6).

One method per loss group, DETR-style, and a ``weight_dict`` that names which terms make the
total. ``forward`` computes every term whose prediction AND target are present, so the same
criterion serves both training stages: stage 1 (grounding) has no grasp maps, stage 2 may have no
box loss when the box head is frozen (leave its terms out of the batch or out of ``weight_dict``).

Terms:

* ``loss_l1``   mean |b̂ - b| over the 4 normalised ``(cx, cy, w, h)`` numbers of every box (λ1);
* ``loss_giou`` mean(1 - GIoU(b̂, b)) (λ2);
* ``loss_refine_l1``, ``loss_refine_giou`` the same two for the box refiner's box (ours);
* ``loss_quality``, ``loss_width`` MSE of the Q and W maps; ``loss_angle`` MSE(cos 2θ) +
  MSE(sin 2θ). Eq. 6 sums them with weight 1; the paper writes a sum of squares but calls it the
  mean square error — the mean is used, so a term's size does not depend on the map size;
* ``loss_verify`` the grasp verifier's binary cross-entropy on candidate grasps, and
  ``loss_verify_width`` its smooth-L1 opening (as a fraction of its patch side) on the valid
  ones (ours; see :mod:`vlgrasp.langgrasp.refinement.grasp_verifier`).
"""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from vlgrasp.core.box_ops import box_cxcywh_to_xyxy, generalized_box_iou_pairs
from vlgrasp.data.scene_objects import IGNORE
from vlgrasp.langgrasp.model.attribute_head import ATTRIBUTES

__all__ = ["LOSS_TERMS", "DEFAULT_WEIGHTS", "LanguageGraspCriterion", "build_criterion"]

LOSS_TERMS = ("loss_l1", "loss_giou", "loss_center", "loss_attributes", "loss_refine_l1",
              "loss_refine_giou", "loss_quality", "loss_angle", "loss_width", "loss_verify",
              "loss_verify_width")
# The paper gives no λ values; λ1 = 5, λ2 = 2 are DETR's / TransVG's, Eq. 6 weights its terms 1.
# loss_center, loss_attributes, loss_refine_* and loss_verify* are ours, not the paper's: see their
# methods.
DEFAULT_WEIGHTS = {"loss_l1": 5.0, "loss_giou": 2.0, "loss_center": 1.0, "loss_attributes": 1.0,
                   "loss_refine_l1": 5.0, "loss_refine_giou": 2.0,
                   "loss_quality": 1.0, "loss_angle": 1.0, "loss_width": 1.0,
                   "loss_verify": 1.0, "loss_verify_width": 5.0}
_MAP_KEYS = ("quality", "cos2", "sin2", "width")


def _aligned(pred: torch.Tensor, target, name: str) -> torch.Tensor:
    """``target`` as a tensor shaped, typed and placed like ``pred`` — never broadcast."""
    t = torch.as_tensor(target, dtype=pred.dtype, device=pred.device)
    if t.dim() == pred.dim() - 1 and pred.dim() == 4 and pred.shape[1] == 1:
        t = t.unsqueeze(1)  # (B, H, W) maps → (B, 1, H, W)
    if t.shape != pred.shape:
        raise ValueError(f"LanguageGraspCriterion: target {name!r} has shape {tuple(t.shape)}, "
                         f"prediction {tuple(pred.shape)}")
    return t


def _present(outputs: dict, targets: dict, *keys: str, target_keys=None) -> bool:
    target_keys = keys if target_keys is None else target_keys
    return (all(outputs.get(k) is not None for k in keys)
            and all(targets.get(k) is not None for k in target_keys))


def _box_terms(pred: torch.Tensor, target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """(mean L1, mean 1 - GIoU) of paired normalised cxcywh boxes (B, 4)."""
    giou = generalized_box_iou_pairs(box_cxcywh_to_xyxy(pred), box_cxcywh_to_xyxy(target))
    return F.l1_loss(pred, target), (1 - giou).mean()


def _balanced_ce(logits: torch.Tensor, target: torch.Tensor, background: int) -> torch.Tensor:
    """Mean cross-entropy over the non-background labels plus the mean over the background
    ones; `logits` (N, C), `target` (N,) with IGNORE skipped.  Either group may be empty."""
    ce = F.cross_entropy(logits, target, ignore_index=IGNORE, reduction="none")  # (N,)
    terms = [ce[where].mean() for where in (target == background,
                                            (target != background) & (target != IGNORE))
             if where.any()]
    return torch.stack(terms).sum()


class LanguageGraspCriterion(nn.Module):
    """Weighted sum of the Language-Grasp loss terms.

    Args:
        weight_dict: ``{term: weight}`` with terms among :data:`LOSS_TERMS`; only these terms
            enter ``"loss"`` (the others are still computed and returned when their inputs are
            present, for logging).
        balanced_grasp_maps: balance the heatmap terms between the few grasp pixels and the
            many background ones (ours; the paper's Eq. 6 averages each map over all pixels): the
            quality MSE is the mean of its means over grasp and over background pixels, and the
            angle and width MSE are taken on grasp pixels only — they are read only at quality
            peaks.  Over the whole map a grasp's few pixels drown in the background's zeros,
            and the heads learn the openings slowly.
    """

    def __init__(self, weight_dict: dict[str, float], balanced_grasp_maps: bool = False):
        super().__init__()
        self.balanced_grasp_maps = balanced_grasp_maps
        unknown = sorted(set(weight_dict) - set(LOSS_TERMS))
        if unknown:
            raise ValueError(f"unknown loss terms {unknown}; expected some of {LOSS_TERMS}")
        self.weight_dict = {k: float(v) for k, v in weight_dict.items()}

    def loss_boxes(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """``outputs["pred_boxes"]``, ``targets["boxes"]``: ``(B, 4)`` normalised cxcywh →
        ``{"loss_l1", "loss_giou"}`` scalars.  When the box head also gives
        ``pred_boxes_local`` (its evaluation-mode box, in training), each term is the mean of
        the two boxes' terms."""
        preds = [outputs[k] for k in ("pred_boxes", "pred_boxes_local") if k in outputs]
        target = _aligned(preds[0], targets["boxes"], "boxes")  # (B, 4)
        l1, giou = zip(*(_box_terms(p, target) for p in preds), strict=True)
        return {"loss_l1": torch.stack(l1).mean(), "loss_giou": torch.stack(giou).mean()}

    def loss_refined(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """L1 and 1 - GIoU of the box refiner's ``outputs["pred_boxes_refined"]`` (B, 4)
        against ``targets["boxes"]`` → ``{"loss_refine_l1", "loss_refine_giou"}`` (ours: the
        refiner's own terms, so that it does not dilute the box head's)."""
        pred = outputs["pred_boxes_refined"]
        l1, giou = _box_terms(pred, _aligned(pred, targets["boxes"], "boxes"))
        return {"loss_refine_l1": l1, "loss_refine_giou": giou}

    def loss_center(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """Cross-entropy of the box head's token scores against the true box (ours, not the
        paper's).

        ``outputs["box_logits"]`` (B, Hz·Wz) and ``outputs["grid"]`` (Hz, Wz); the target
        distribution puts Gaussian weight (σ = a quarter of the box size, at least one cell) on
        the cells around the true centre.  Regressing a softmax-pooled box through L1/GIoU
        alone gives the scores a weak, indirect signal; this term tells them where to look, and
        training from scratch on a CPU converges in a few epochs instead of not at all.
        """
        logits = outputs["box_logits"].float()  # (B, N)
        Hz, Wz = outputs["grid"]
        boxes = _aligned(logits.new_zeros(len(logits), 4), targets["boxes"], "boxes")
        rows = (torch.arange(Hz, device=logits.device, dtype=torch.float32) + 0.5) / Hz
        cols = (torch.arange(Wz, device=logits.device, dtype=torch.float32) + 0.5) / Wz
        cy, cx = torch.meshgrid(rows, cols, indexing="ij")  # (Hz, Wz)
        sx = (boxes[:, 2] / 4).clamp(min=1.0 / Wz)[:, None]  # (B, 1)
        sy = (boxes[:, 3] / 4).clamp(min=1.0 / Hz)[:, None]
        d2 = ((cx.reshape(1, -1) - boxes[:, :1]) / sx) ** 2 + \
            ((cy.reshape(1, -1) - boxes[:, 1:2]) / sy) ** 2  # (B, N)
        target = torch.softmax(-0.5 * d2, dim=-1)  # (B, N)
        return {"loss_center": -(target * logits.log_softmax(dim=-1)).sum(-1).mean()}

    def loss_attributes(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """Token cross-entropy of the auxiliary attribute head (ours, not the paper's; it
        stands in for the detection pre-training of Language-Grasp's DETR branch).

        ``outputs["attr_<name>"]`` (B, N, classes) logits; ``targets["token_labels"]``
        (B, len(ATTRIBUTES), N) long, IGNORE (-100) where a token has no label.  The term is
        the sum over the attributes present of their mean cross-entropy; the category's is the
        mean over object tokens plus the mean over background tokens (the last class), because
        objects cover a few percent of the tokens and a plain mean let the background swamp
        them: category accuracy on object tokens stayed near 0.2.
        """
        labels = targets["token_labels"]
        total = None
        for k, name in enumerate(ATTRIBUTES):
            logits = outputs.get(f"attr_{name}")
            if logits is None or not (labels[:, k] != IGNORE).any():
                continue
            logits, target = logits.float().flatten(0, 1), labels[:, k].flatten()
            if name == "category":
                ce = _balanced_ce(logits, target, background=logits.shape[-1] - 1)
            else:
                ce = F.cross_entropy(logits, target, ignore_index=IGNORE)
            total = ce if total is None else total + ce
        return {} if total is None else {"loss_attributes": total}

    def loss_grasp(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """Heatmap MSE terms; each map ``(B, 1, H, W)`` (targets may be ``(B, H, W)``).

        ``outputs``: ``"quality"`` (sigmoid), ``"cos2"``, ``"sin2"`` (tanh), ``"width"`` (sigmoid,
        fraction of 150 px); ``targets``: the same keys, as drawn by
        :func:`vlgrasp.data.grasp.maps.draw_grasp_maps`. Returns the terms among
        ``{"loss_quality", "loss_angle", "loss_width"}`` whose maps are present.
        """
        mask = None
        if self.balanced_grasp_maps and _present(outputs, targets, "quality"):
            mask = _aligned(outputs["quality"], targets["quality"], "quality") > 0

        def masked(key: str, where: torch.Tensor) -> torch.Tensor:
            if not where.any():  # no such pixel: nothing to learn from it
                return outputs[key].sum() * 0.0
            target = _aligned(outputs[key], targets[key], key)
            return F.mse_loss(outputs[key][where], target[where])

        def mse(key: str) -> torch.Tensor:
            if mask is None:
                return F.mse_loss(outputs[key], _aligned(outputs[key], targets[key], key))
            if key == "quality":
                return 0.5 * (masked(key, mask) + masked(key, ~mask))
            return masked(key, mask)

        losses = {}
        if _present(outputs, targets, "quality"):
            losses["loss_quality"] = mse("quality")
        if _present(outputs, targets, "cos2", "sin2"):
            losses["loss_angle"] = mse("cos2") + mse("sin2")
        if _present(outputs, targets, "width"):
            losses["loss_width"] = mse("width")
        return losses

    def loss_verify(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """The verifier's terms: ``outputs["verify_logit"]``, ``["verify_width_frac"]`` (N,)
        against ``targets["verify_valid"]`` (N,) in {0, 1} and ``["verify_width_frac"]`` (N,)
        → ``{"loss_verify", "loss_verify_width"}`` (the width term 0 without a valid one)."""
        logit = outputs["verify_logit"].float()
        valid = _aligned(logit, targets["verify_valid"], "verify_valid")
        frac = _aligned(logit, targets["verify_width_frac"], "verify_width_frac")
        pos = valid > 0
        width = (F.smooth_l1_loss(outputs["verify_width_frac"].float()[pos], frac[pos])
                 if pos.any() else logit.sum() * 0.0)
        return {"loss_verify": F.binary_cross_entropy_with_logits(logit, valid),
                "loss_verify_width": width}

    def forward(self, outputs: dict, targets: dict) -> dict[str, torch.Tensor]:
        """Every term whose inputs are present, plus ``"loss"`` = Σ weight · term over the
        present terms named in ``weight_dict``; all values are scalar tensors.

        Raises ``ValueError`` when no weighted term can be computed (a batch that would train
        nothing is a wiring mistake, not a zero loss).
        """
        losses = {}
        if _present(outputs, targets, "pred_boxes", target_keys=("boxes",)):
            losses.update(self.loss_boxes(outputs, targets))
        if _present(outputs, targets, "pred_boxes_refined", target_keys=("boxes",)):
            losses.update(self.loss_refined(outputs, targets))
        if _present(outputs, targets, "box_logits", target_keys=("boxes",)):
            losses.update(self.loss_center(outputs, targets))
        if _present(outputs, targets, "attr_category", target_keys=("token_labels",)):
            losses.update(self.loss_attributes(outputs, targets))
        if any(_present(outputs, targets, k) for k in _MAP_KEYS):
            losses.update(self.loss_grasp(outputs, targets))
        if _present(outputs, targets, "verify_logit", target_keys=("verify_valid",)):
            losses.update(self.loss_verify(outputs, targets))
        weighted = [self.weight_dict[k] * v for k, v in losses.items() if k in self.weight_dict]
        if not weighted:
            raise ValueError(f"no weighted loss term has its inputs: computed {sorted(losses)}, "
                             f"weights {sorted(self.weight_dict)}, outputs {sorted(outputs)}, "
                             f"targets {sorted(targets)}")
        losses["loss"] = torch.stack(weighted).sum()
        return losses


def build_criterion(cfg: dict | None = None) -> LanguageGraspCriterion:
    """Criterion from a config: ``{"weight_dict": {...}}`` or the term weights at the top level
    (``{"loss_l1": 5.0, ...}``); nothing given → :data:`DEFAULT_WEIGHTS`."""
    cfg = dict(cfg or {})
    weights = cfg.pop("weight_dict", None)
    top_level = {k: cfg.pop(k) for k in LOSS_TERMS if k in cfg}
    if cfg or (weights is not None and top_level):
        raise ValueError(f"build_criterion: unexpected keys {sorted(cfg) or sorted(top_level)} "
                         f"(give weights either in 'weight_dict' or at the top level)")
    if weights is None:
        weights = top_level or DEFAULT_WEIGHTS
    return LanguageGraspCriterion(dict(weights))
