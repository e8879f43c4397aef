"""The peer baselines: GR-ConvNet and GG-CNN as grasp networks, a TransVG-style grounding as
the fusion — their output contracts, that they plug into the one query path, that the default
configuration still builds Language-Grasp's parts, and that each overfits 8 samples."""

from __future__ import annotations

import copy
import dataclasses

import pytest
import torch
from helpers import eight_queries, overfit_boxes, overfit_grasps, tiny_config

from vlgrasp.langgrasp.baselines.ggcnn import GGCNN
from vlgrasp.langgrasp.baselines.grconvnet import GRConvNet
from vlgrasp.langgrasp.baselines.transvg import RegBoxHead, TransVGFusion
from vlgrasp.langgrasp.lit.module import LanguageGraspModule
from vlgrasp.langgrasp.model.box_head import PooledBoxHead
from vlgrasp.langgrasp.model.config import DecoderConfig, ModelConfig, build_grasp_network
from vlgrasp.langgrasp.model.fusion import Fusion
from vlgrasp.langgrasp.model.grasp_decoder import GraspDecoder
from vlgrasp.langgrasp.predictor import load_module

# Small widths for CPU; the kinds' paper widths are the DecoderConfig defaults.
GRASP_KINDS = {"grconvnet": {"channels": 8, "residual_blocks": 2},
               "ggcnn": {"filters": [16, 8, 8]}}
WINDOW = {"size": 64, "max_turn": 0.0, "jitter_scale": 1.0, "jitter_shift": 0.0}


def _config(**changes) -> ModelConfig:
    cfg = tiny_config()
    for part, values in changes.items():
        setattr(cfg, part, dataclasses.replace(getattr(cfg, part), **values))
    return cfg


def test_default_config_builds_002s_parts():
    net = LanguageGraspModule(model=tiny_config()).net
    assert type(net.fusion) is Fusion and type(net.box_head) is PooledBoxHead
    assert type(net.grasp_decoder) is GraspDecoder
    assert ModelConfig().decoder.kind == "language_grasp" and ModelConfig().fusion.kind == "dual"


def test_checkpoints_without_kinds_load_as_before(tmp_path):
    """A checkpoint written before the kinds existed (no `kind` or baseline fields in its
    hyper-parameters) loads into Language-Grasp's parts, every weight in place."""
    module = LanguageGraspModule(model=tiny_config())
    hp = copy.deepcopy(dict(module.hparams))
    for key in ("kind", "channels", "residual_blocks", "filters"):
        hp["model"]["decoder"].pop(key)
    hp["model"]["fusion"].pop("kind")
    torch.save({"state_dict": module.state_dict(), "hyper_parameters": hp}, tmp_path / "old.ckpt")
    loaded = load_module(tmp_path / "old.ckpt")  # strict: missing or extra weights raise
    assert type(loaded.net.grasp_decoder) is GraspDecoder and type(loaded.net.fusion) is Fusion


def test_unknown_kinds_are_refused():
    with pytest.raises(ValueError, match="decoder.kind"):
        build_grasp_network(DecoderConfig(kind="unet"))
    with pytest.raises(ValueError, match="fusion.kind"):
        LanguageGraspModule(model=_config(fusion={"kind": "concat"}))


@pytest.mark.parametrize("kind", list(GRASP_KINDS))
@pytest.mark.parametrize("side", [64, 96])
def test_grasp_network_output_contract(kind, side):
    torch.manual_seed(0)
    net = build_grasp_network(DecoderConfig(kind=kind, **GRASP_KINDS[kind]))
    assert isinstance(net, {"grconvnet": GRConvNet, "ggcnn": GGCNN}[kind])
    depth = torch.randn(3, 1, side, side) * 3  # far outside [0, 1]: the ranges must hold
    region = (torch.rand(3, 1, side, side) > 0.5).float()
    maps = net(depth, region)
    assert set(maps) == {"quality", "cos2", "sin2", "width"}
    for key, v in maps.items():
        assert v.shape == (3, 1, side, side) and v.dtype == torch.float32, key
    assert 0 <= maps["quality"].min() and maps["quality"].max() <= 1
    assert 0 <= maps["width"].min() and maps["width"].max() <= 1
    for key in ("cos2", "sin2"):
        assert -1 <= maps[key].min() and maps[key].max() <= 1
    # A real network: the maps depend on the input.
    other = net(depth.flip(-1), region)
    assert not torch.allclose(maps["quality"], other["quality"])


def test_grconvnet_needs_a_multiple_of_its_stride():
    net = build_grasp_network(DecoderConfig(kind="grconvnet", channels=4, residual_blocks=1))
    with pytest.raises(ValueError, match="multiple of 4"):
        net(torch.zeros(1, 1, 30, 30), torch.zeros(1, 1, 30, 30))


@pytest.mark.parametrize("kind", list(GRASP_KINDS))
def test_grasp_networks_answer_through_the_query_path(kind, tiny_synthetic):
    """In the grasp window and through `answer`: grasps in true and predicted boxes."""
    cfg = _config(decoder={"kind": kind, **GRASP_KINDS[kind]})
    cfg.grasp_window = WINDOW
    module = LanguageGraspModule(model=cfg).eval()
    batch = eight_queries(tiny_synthetic)
    res = module.evaluate_batch(batch, grasps=True)
    assert len(res["grasps_gt_box"]) == len(res["grasps_pred_box"]) == 8
    assert all(g.shape[-1] == 6 for g in res["grasps_gt_box"])


def test_transvg_grounding_output_contract(tiny_synthetic):
    module = LanguageGraspModule(model=_config(fusion={"kind": "transvg"})).train()
    assert type(module.net.fusion) is TransVGFusion and type(module.net.box_head) is RegBoxHead
    batch = eight_queries(tiny_synthetic)
    out = module.ground(batch)
    assert out["pred_boxes"].shape == (8, 4)
    assert 0 <= out["pred_boxes"].min() and out["pred_boxes"].max() <= 1
    Hz, Wz = out["grid"]
    assert out["box_attention"].shape == (8, Hz * Wz)
    assert torch.allclose(out["box_attention"].sum(-1), torch.ones(8), atol=1e-5)
    assert "box_logits" not in out and "pred_boxes_local" not in out
    # The criterion computes the box terms it has inputs for, and no centre term.
    losses = module.criterion(out, {"boxes": batch["boxes"]})
    assert {"loss_l1", "loss_giou", "loss"} <= set(losses) and "loss_center" not in losses
    losses["loss"].backward()
    assert module.net.fusion.reg.grad is not None and module.net.fusion.reg.grad.abs().sum() > 0
    # Each query's box depends on its sentence, not only on its image.
    module.eval()
    swapped = dict(batch, sentences=batch["sentences"][::-1])
    a, b = module.ground(batch)["pred_boxes"], module.ground(swapped)["pred_boxes"]
    assert not torch.allclose(a, b)
    res = module.evaluate_batch(batch, grasps=False)
    assert res["box_xywh"].shape == (8, 4)


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(GRASP_KINDS))
def test_grasp_network_overfits_eight_grasps(kind, tiny_synthetic):
    """As the Language-Grasp decoder does (tests/lit/test_training.py): on the true boxes of
    8 queries, through the grasp window, every top grasp correct by the rectangle metric."""
    torch.manual_seed(0)
    cfg = _config(decoder={"kind": kind, **GRASP_KINDS[kind]})
    cfg.grasp_window = WINDOW
    module = LanguageGraspModule(model=cfg, balanced_grasp_maps=True)
    result = overfit_grasps(module, eight_queries(tiny_synthetic))
    assert result["j1"] == 1.0, result


@pytest.mark.slow
def test_transvg_grounding_overfits_eight_boxes(tiny_synthetic):
    """As the dual cross-attention does (tests/lit/test_training.py): 8 referring queries fit
    to IoU > 0.9."""
    torch.manual_seed(0)
    module = LanguageGraspModule(model=_config(fusion={"kind": "transvg"}), lr=2e-3)
    ious = overfit_boxes(module, eight_queries(tiny_synthetic))
    assert ious.min() > 0.9, ious
