"""Training: a tiny model overfits 8 queries; Lightning fit, checkpoint, resume, predict."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers import eight_queries, overfit_boxes, overfit_grasps, tiny_config

from vlgrasp.langgrasp.lit.module import LanguageGraspModule

# Steps for the decoder to fit 8 queries' grasps: 300 sufficed on AVX2 CPUs, but the
# decoder's top grasp was still wrong on half of them after 300 (1 or 2 threads) on an
# AVX-512 EPYC, where float sums round differently; 500 fit all 8 on both.
GRASP_STEPS = 500


@pytest.mark.slow
def test_tiny_model_overfits_eight_boxes(tiny_synthetic):
    """Stage 1 learns: 8 referring queries fit to IoU > 0.9 in a few hundred steps."""
    torch.manual_seed(0)
    module = LanguageGraspModule(model=tiny_config(), lr=2e-3)
    ious = overfit_boxes(module, eight_queries(tiny_synthetic))
    assert ious.min() > 0.9, ious


def test_attribute_stage_trains_the_visual_branch_alone(tiny_synthetic):
    """The visual pre-training stage comes first, reaches only the visual branch and the
    attribute head, and teaches the object tokens their categories."""
    torch.manual_seed(0)
    cfg = tiny_config()
    cfg.attributes = {"category": 12, "color": 8, "size": 2}
    module = LanguageGraspModule(model=cfg, attribute_epochs=2, grounding_epochs=1,
                                 grasp_epochs=1, joint_epochs=1)
    assert [module.stage_of(e) for e in range(6)] == [
        "attributes", "attributes", "grounding", "grasp", "joint", "joint"]
    batch = eight_queries(tiny_synthetic)
    module.train()
    opt = torch.optim.AdamW(module.parameters(), lr=3e-3, weight_decay=0.0)
    before, n = module.category_hits(batch)
    turns = torch.Generator().manual_seed(0)  # a new turn / mirror every step
    for _ in range(80):
        outputs, targets = module.attribute_step(batch, turns)
        loss = module.criterion(outputs, targets)["loss"]
        opt.zero_grad()
        loss.backward()
        opt.step()
    reached = {name for name, p in module.net.named_parameters() if p.grad is not None}
    assert reached and all(name.startswith(("visual_encoder.", "attribute_head."))
                           for name in reached)
    module.eval()
    after, n_after = module.category_hits(batch)
    assert n == n_after > 0 and after / n > 0.9 > before / n


def test_each_part_gets_its_learning_rate():
    module = LanguageGraspModule(model=tiny_config(), lr=1e-3, lr_backbone=5e-4,
                                 lr_decoder=2e-3)
    groups = {g["lr"]: {id(p) for p in g["params"]} for g in module.param_groups()}
    net = module.net
    assert {id(p) for p in net.grasp_decoder.parameters()} == groups[2e-3]
    assert {id(p) for p in net.visual_encoder.backbone.parameters()} == groups[5e-4]
    assert {id(p) for p in net.fusion.parameters()} <= groups[1e-3]
    trainable = {id(p) for p in module.parameters() if p.requires_grad}
    assert set().union(*groups.values()) == trainable  # every trainable weight, once
    assert sum(map(len, groups.values())) == len(trainable)


def test_attribute_stage_needs_the_attribute_head():
    with pytest.raises(ValueError, match="model.attributes"):
        LanguageGraspModule(model=tiny_config(), attribute_epochs=1)


@pytest.mark.slow
@pytest.mark.parametrize("window", [None, {"size": 64, "max_turn": 0.0, "jitter_scale": 1.0,
                                             "jitter_shift": 0.0}], ids=["image", "window"])
def test_tiny_decoder_overfits_eight_grasps(tiny_synthetic, window):
    """Stage 2 learns: on the true boxes of 8 queries the decoder's top grasp is correct
    (rectangle metric) for every one of them after a few hundred steps — on the whole image,
    and through the grasp window's crop and paste (`vlgrasp.langgrasp.refinement.grasp_window`)."""
    torch.manual_seed(0)
    cfg = tiny_config()
    cfg.grasp_window = window
    module = LanguageGraspModule(model=cfg, balanced_grasp_maps=True)
    assert (module.net.grasp_window is None) == (window is None)
    result = overfit_grasps(module, eight_queries(tiny_synthetic), GRASP_STEPS)
    assert result["j1"] == 1.0, result


def test_grasp_targets_mark_the_rectangles(tiny_synthetic):
    """The decoder's targets: Q = 1 at every labelled grasp centre, the angle and width there."""
    module = LanguageGraspModule(model=tiny_config())
    batch = eight_queries(tiny_synthetic)
    maps = module.grasp_targets(batch, [0])
    for x, y, _theta, _w, _h in batch["grasps"][0]:
        r, c = int(round(y)), int(round(x))
        assert maps["quality"][0, 0, r, c] == 1.0
    x, y, theta, w, _h = batch["grasps"][0][-1]  # the last one drawn wins where they overlap
    r, c = int(round(y)), int(round(x))
    assert float(maps["width"][0, 0, r, c]) == pytest.approx(w / 150.0, abs=1e-6)
    assert float(maps["cos2"][0, 0, r, c]) == pytest.approx(np.cos(2 * theta), abs=1e-6)
