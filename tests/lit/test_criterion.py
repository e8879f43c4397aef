"""LanguageGraspCriterion: terms, weighting, skipping, gradients."""

import numpy as np
import pytest
import torch

from vlgrasp.core import geometry as g
from vlgrasp.data.grasp.maps import draw_grasp_maps
from vlgrasp.langgrasp.lit.criterion import DEFAULT_WEIGHTS, LanguageGraspCriterion, build_criterion

MAPS = ("quality", "cos2", "sin2", "width")


def _targets(batch=2, shape=(24, 32)):
    rects = [[[10.0, 12.0, 0.4, 45.0, 10.0]], [[20.0, 8.0, -1.0, 30.0, 8.0]]][:batch]
    drawn = [draw_grasp_maps(r, shape) for r in rects]
    t = {k: torch.from_numpy(np.stack([d[k] for d in drawn]))[:, None] for k in MAPS}
    t["boxes"] = torch.tensor([[0.3, 0.4, 0.2, 0.3], [0.6, 0.5, 0.4, 0.2]])[:batch]
    labels = torch.stack([torch.arange(12) % 3, torch.arange(12) % 8, torch.arange(12) % 2])
    t["token_labels"] = labels.expand(batch, 3, 12).clone()  # (B, 3, N); category 2 = none
    t["verify_valid"] = torch.tensor([1.0, 0.0, 1.0, 1.0, 0.0])  # 5 candidate grasps
    t["verify_width_frac"] = torch.tensor([0.4, 0.0, 0.7, 1.1, 0.0])
    return t


def _outputs(batch=2, shape=(24, 32), seed=0):
    gen = torch.Generator().manual_seed(seed)
    raw = {k: torch.randn(batch, 1, *shape, generator=gen, requires_grad=True) for k in MAPS}
    raw["pred_boxes"] = torch.randn(batch, 4, generator=gen, requires_grad=True)
    raw["pred_boxes_refined"] = torch.randn(batch, 4, generator=gen, requires_grad=True)
    raw["box_logits"] = torch.randn(batch, 12, generator=gen, requires_grad=True)
    raw["verify_logit"] = torch.randn(5, generator=gen, requires_grad=True)
    raw["verify_width"] = torch.randn(5, generator=gen, requires_grad=True)
    for name, classes in (("category", 3), ("color", 8), ("size", 2)):
        raw[f"attr_{name}"] = torch.randn(batch, 12, classes, generator=gen, requires_grad=True)
    out = {"quality": raw["quality"].sigmoid(), "cos2": raw["cos2"].tanh(),
           "sin2": raw["sin2"].tanh(), "width": raw["width"].sigmoid(),
           "pred_boxes": raw["pred_boxes"].sigmoid(),
           "pred_boxes_refined": raw["pred_boxes_refined"].sigmoid(),
           "box_logits": raw["box_logits"] * 1.0, "verify_logit": raw["verify_logit"] * 1.0,
           "verify_width_frac": 2 * raw["verify_width"].sigmoid(),
           "grid": (3, 4), **{k: v * 1.0 for k, v in raw.items() if k.startswith("attr_")}}
    return raw, out


def test_all_terms_weighted_sum_and_gradients_flow():
    raw, out = _outputs()
    crit = LanguageGraspCriterion(DEFAULT_WEIGHTS)
    losses = crit(out, _targets())
    assert set(losses) == {*DEFAULT_WEIGHTS, "loss"}
    assert all(v.dim() == 0 and torch.isfinite(v) for v in losses.values())
    expected = sum(DEFAULT_WEIGHTS[k] * losses[k] for k in DEFAULT_WEIGHTS)
    torch.testing.assert_close(losses["loss"], expected)
    losses["loss"].backward()
    for key, leaf in raw.items():
        assert leaf.grad is not None and leaf.grad.abs().sum() > 0, key


def test_terms_match_their_definitions():
    _, out = _outputs()
    t = _targets()
    losses = LanguageGraspCriterion(DEFAULT_WEIGHTS)(out, t)
    mse = lambda k: ((out[k] - t[k]) ** 2).mean()  # noqa: E731
    torch.testing.assert_close(losses["loss_quality"], mse("quality"))
    torch.testing.assert_close(losses["loss_angle"], mse("cos2") + mse("sin2"))
    torch.testing.assert_close(losses["loss_width"], mse("width"))
    torch.testing.assert_close(losses["loss_l1"], (out["pred_boxes"] - t["boxes"]).abs().mean())
    torch.testing.assert_close(losses["loss_refine_l1"],
                               (out["pred_boxes_refined"] - t["boxes"]).abs().mean())
    torch.testing.assert_close(losses["loss_verify"], torch.nn.functional.binary_cross_entropy(
        out["verify_logit"].sigmoid(), t["verify_valid"]))
    pos = t["verify_valid"] > 0  # the opening is learnt where the candidate is a grasp
    err = (out["verify_width_frac"][pos] - t["verify_width_frac"][pos]).abs()
    smooth_l1 = torch.where(err < 1, 0.5 * err ** 2, err - 0.5).mean()
    torch.testing.assert_close(losses["loss_verify_width"], smooth_l1)
    # GIoU against the numpy reference.
    p = g.cxcywh_to_xyxy(out["pred_boxes"].detach().numpy())
    b = g.cxcywh_to_xyxy(t["boxes"].numpy())
    giou = np.diag(g.box_giou(p, b))
    assert losses["loss_giou"].item() == pytest.approx(float(np.mean(1 - giou)), rel=1e-5)


def test_zero_when_prediction_equals_target():
    t = _targets()
    out = {k: t[k].clone().requires_grad_() for k in MAPS}
    out["pred_boxes"] = t["boxes"].clone().requires_grad_()
    out["pred_boxes_refined"] = t["boxes"].clone().requires_grad_()
    losses = LanguageGraspCriterion(DEFAULT_WEIGHTS)(out, t)
    # no box_logits, no attribute logits, no verifier outputs given
    skipped = {"loss_center", "loss_attributes", "loss_verify", "loss_verify_width"}
    for key in set(DEFAULT_WEIGHTS) - skipped:
        assert losses[key].item() == pytest.approx(0.0, abs=1e-6), key
    assert not skipped & set(losses)
    losses["loss"].backward()  # still a graph to step through


def test_stage_one_and_stage_two_skip_missing_terms():
    raw, out = _outputs()
    t = _targets()
    crit = LanguageGraspCriterion(DEFAULT_WEIGHTS)
    stage1 = crit({"pred_boxes": out["pred_boxes"]}, {"boxes": t["boxes"]})  # no logits
    assert set(stage1) == {"loss_l1", "loss_giou", "loss"}
    torch.testing.assert_close(stage1["loss"], 5 * stage1["loss_l1"] + 2 * stage1["loss_giou"])
    # Frozen box head: box terms leave weight_dict; they are still reported when present.
    grasp_only = LanguageGraspCriterion({"loss_quality": 1, "loss_angle": 1, "loss_width": 1})
    stage2 = grasp_only(out, t)
    assert {"loss_l1", "loss_giou"} <= set(stage2)
    torch.testing.assert_close(stage2["loss"], stage2["loss_quality"] + stage2["loss_angle"]
                               + stage2["loss_width"])
    stage2["loss"].backward()
    assert raw["pred_boxes"].grad is None
    no_boxes = crit({k: out[k] for k in MAPS}, {k: t[k] for k in MAPS})
    assert "loss_l1" not in no_boxes


def test_targets_without_channel_axis_and_shape_errors():
    _, out = _outputs()
    t = _targets()
    flat = {**t, **{k: t[k][:, 0].numpy() for k in MAPS}}  # (B, H, W) numpy maps
    a = LanguageGraspCriterion(DEFAULT_WEIGHTS)(out, flat)["loss"]
    torch.testing.assert_close(a, LanguageGraspCriterion(DEFAULT_WEIGHTS)(out, t)["loss"])
    with pytest.raises(ValueError, match="'quality'"):
        LanguageGraspCriterion(DEFAULT_WEIGHTS)(out, {**t, "quality": t["quality"][:1]})
    with pytest.raises(ValueError, match="no weighted loss term"):
        LanguageGraspCriterion({"loss_l1": 1.0})({k: out[k] for k in MAPS}, t)


def test_build_criterion_and_bad_weights():
    assert build_criterion().weight_dict == DEFAULT_WEIGHTS
    assert build_criterion({"weight_dict": {"loss_l1": 1}}).weight_dict == {"loss_l1": 1.0}
    assert build_criterion({"loss_giou": 3}).weight_dict == {"loss_giou": 3.0}
    with pytest.raises(ValueError, match="unknown loss terms"):
        LanguageGraspCriterion({"loss_ce": 1.0})
    with pytest.raises(ValueError, match="unexpected keys"):
        build_criterion({"lr": 1e-4})


def test_center_term_prefers_scores_peaked_at_the_true_centre():
    crit = LanguageGraspCriterion(DEFAULT_WEIGHTS)
    boxes = torch.tensor([[0.125, 0.5, 0.1, 0.1]])  # centre in cell (row 1, col 0) of 3×4
    def loss_with_peak(cell: int) -> float:
        logits = torch.full((1, 12), -5.0)
        logits[0, cell] = 5.0
        out = {"box_logits": logits, "grid": (3, 4)}
        return crit.loss_center(out, {"boxes": boxes})["loss_center"].item()
    at_centre = loss_with_peak(4)
    assert all(at_centre < loss_with_peak(c) for c in range(12) if c != 4)


def test_box_terms_average_the_global_and_local_boxes():
    """In training the box head also gives its evaluation-mode box; each box term is then
    the mean of the two boxes' terms."""
    _, out = _outputs()
    t = _targets()
    crit = LanguageGraspCriterion({"loss_l1": 1.0, "loss_giou": 1.0})
    alone = crit({"pred_boxes": out["pred_boxes"]}, t)
    local = crit({"pred_boxes": t["boxes"] + 0.05}, t)
    both = crit({"pred_boxes": out["pred_boxes"], "pred_boxes_local": t["boxes"] + 0.05}, t)
    for key in ("loss_l1", "loss_giou"):
        torch.testing.assert_close(both[key], (alone[key] + local[key]) / 2)
