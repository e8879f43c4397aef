"""DETR checkpoint import: a state dict in DETR's exact key layout and shapes (random values)
fills the visual branch completely, reports DETR-only keys as skipped, and the loaded encoder
computes what DETR's own layers compute with those weights."""

from __future__ import annotations

import argparse
import math

import pytest
import torch
import torch.nn.functional as F
import torchvision
from torch import nn

from vlgrasp.langgrasp.detr_import import (
    DetrImportError,
    detr_targets,
    load_detr_weights,
    read_detr_state,
)
from vlgrasp.langgrasp.model.config import (
    ModelConfig,
    TextConfig,
    VisualConfig,
    build_language_grasp,
)
from vlgrasp.langgrasp.model.position import PositionEmbeddingSine
from vlgrasp.langgrasp.model.visual_encoder import build_visual_encoder


class DetrEncoderLayer(nn.Module):
    """DETR's post-norm encoder layer, written from its published form (models/transformer.py):
    packed `nn.MultiheadAttention`, sequence-first tensors."""

    def __init__(self, d: int, nhead: int, ff: int):
        super().__init__()
        self.self_attn = nn.MultiheadAttention(d, nhead)
        self.linear1, self.linear2 = nn.Linear(d, ff), nn.Linear(ff, d)
        self.norm1, self.norm2 = nn.LayerNorm(d), nn.LayerNorm(d)

    def forward(self, src, pos):  # (HW, B, D)
        q = k = src + pos
        src = self.norm1(src + self.self_attn(q, k, value=src)[0])
        return self.norm2(src + self.linear2(F.relu(self.linear1(src))))


def detr_positions(h: int, w: int, feats: int) -> torch.Tensor:
    """DETR's PositionEmbeddingSine(normalize=True) on an unpadded map → (H·W, 2·feats)."""
    not_mask = torch.ones(1, h, w)
    y = not_mask.cumsum(1)
    x = not_mask.cumsum(2)
    y = y / (y[:, -1:, :] + 1e-6) * 2 * math.pi
    x = x / (x[:, :, -1:] + 1e-6) * 2 * math.pi
    dim_t = 10000 ** (2 * (torch.arange(feats) // 2) / feats)
    px, py = x[..., None] / dim_t, y[..., None] / dim_t
    px = torch.stack((px[..., 0::2].sin(), px[..., 1::2].cos()), dim=4).flatten(3)
    py = torch.stack((py[..., 0::2].sin(), py[..., 1::2].cos()), dim=4).flatten(3)
    return torch.cat((py, px), dim=3)[0].flatten(0, 1)


def _jitter(module: nn.Module, gen: torch.Generator) -> None:
    """Non-default values everywhere (norm scales, biases, running stats), so a tensor that
    lands in the wrong place changes the output."""
    with torch.no_grad():
        for name, t in list(module.named_parameters()) + list(module.named_buffers()):
            if name.endswith("running_var"):
                t.copy_(1 + 0.2 * torch.rand(t.shape, generator=gen))
            elif t.dim() == 1:
                t.add_(0.1 * torch.randn(t.shape, generator=gen))


def detr_checkpoint(backbone: str = "resnet50", d: int = 256, layers: int = 6,
                    ff: int = 2048, seed: int = 0) -> dict:
    """`{"model": state}` in DETR's layout; also the reference modules and the DETR-only keys."""
    gen = torch.Generator().manual_seed(seed)
    torch.manual_seed(seed)
    resnet = getattr(torchvision.models, backbone)(
        weights=None, norm_layer=torchvision.ops.FrozenBatchNorm2d)
    resnet.fc = nn.Identity()
    body = nn.Sequential(*list(resnet.children())[:-2])  # conv1 … layer4
    channels = 512 if backbone in ("resnet18", "resnet34") else 2048
    proj = nn.Conv2d(channels, d, 1)
    enc = nn.ModuleList(DetrEncoderLayer(d, 8, ff) for _ in range(layers))
    for m in (body, proj, enc):
        _jitter(m, gen)
    state = {f"backbone.0.body.{k}": v for k, v in resnet.state_dict().items()}
    state.update({f"input_proj.{k}": v for k, v in proj.state_dict().items()})
    state.update({f"transformer.encoder.layers.{k}": v for k, v in enc.state_dict().items()})
    only = {"query_embed.weight": (100, d), "class_embed.weight": (92, d),
            "class_embed.bias": (92,), "transformer.decoder.norm.weight": (d,),
            "transformer.decoder.norm.bias": (d,)}
    for j, shape in enumerate([(d, d), (d, d), (4, d)]):
        only[f"bbox_embed.layers.{j}.weight"] = shape
        only[f"bbox_embed.layers.{j}.bias"] = shape[:1]
    for i in range(layers):
        p = f"transformer.decoder.layers.{i}."
        for att in ("self_attn", "multihead_attn"):
            only.update({p + f"{att}.in_proj_weight": (3 * d, d), p + f"{att}.in_proj_bias":
                         (3 * d,), p + f"{att}.out_proj.weight": (d, d),
                         p + f"{att}.out_proj.bias": (d,)})
        only.update({p + "linear1.weight": (ff, d), p + "linear1.bias": (ff,),
                     p + "linear2.weight": (d, ff), p + "linear2.bias": (d,)})
        only.update({p + f"norm{n}.{w}": (d,) for n in (1, 2, 3) for w in ("weight", "bias")})
    state.update({k: torch.randn(s, generator=gen) for k, s in only.items()})
    return {"file": {"model": state}, "body": body.eval(), "proj": proj.eval(),
            "layers": enc.eval(), "detr_only": set(only)}


@pytest.fixture(scope="module")
def r50(tmp_path_factory):
    ckpt = detr_checkpoint()
    path = tmp_path_factory.mktemp("detr") / "detr-r50-e632da11.pth"
    torch.save(ckpt["file"], path)
    return ckpt, path


def _paper_visual(num_layers: int = 4):
    return build_visual_encoder("resnet50", 256, num_layers, 8, 2048, 0.1, "frozen_bn").eval()


def test_r50_mapping_is_complete_and_copies_every_tensor(r50):
    ckpt, path = r50
    visual = _paper_visual()
    report = load_detr_weights(visual, path)
    state = ckpt["file"]["model"]
    deeper = {k for k in state if k.startswith(("transformer.encoder.layers.4.",
                                                "transformer.encoder.layers.5."))}
    assert report.missing == [] and report.unexpected == []
    assert set(report.skipped) == ckpt["detr_only"] | deeper
    ours = visual.state_dict()
    assert set(report.loaded) == set(ours)
    checked = 0
    for key, value in state.items():
        if key in report.skipped:
            continue
        for target, third in detr_targets(key):
            src = value if third is None else value.chunk(3)[third]
            assert torch.equal(ours[target], src), (key, target)
            checked += 1
    assert checked == len(ours)
    assert visual.position.offset == 1.0
    assert "loaded" in report.summary() and str(path) in report.summary()


def test_loaded_encoder_computes_detrs_encoder(r50):
    ckpt, path = r50
    visual = _paper_visual()
    images = torch.randn(2, 3, 96, 128)
    before = visual(images)["tokens"]
    load_detr_weights(visual, path)
    with torch.no_grad():
        out = visual(images)
        src = ckpt["proj"](ckpt["body"](images))  # (B, D, 3, 4)
        B, D, h, w = src.shape
        src = src.flatten(2).permute(2, 0, 1)  # (HW, B, D), DETR's layout
        pos = detr_positions(h, w, D // 2)[:, None].expand(-1, B, -1)
        for layer in ckpt["layers"][:4]:
            src = layer(src, pos)
    assert out["grid"] == (3, 4)
    torch.testing.assert_close(out["pos"][0], detr_positions(h, w, D // 2), atol=1e-5,
                               rtol=0)
    torch.testing.assert_close(out["tokens"], src.transpose(0, 1), atol=1e-4, rtol=1e-4)
    assert not torch.allclose(before, out["tokens"], atol=1e-2)


def test_positions_offset_reproduces_detr_and_default_is_unchanged():
    detr = detr_positions(5, 7, 32)
    ours = PositionEmbeddingSine(32, offset=1.0)(1, 5, 7)[0]
    torch.testing.assert_close(ours, detr, atol=1e-5, rtol=0)
    centre = PositionEmbeddingSine(32)(1, 5, 7)[0]
    assert (centre - detr).abs().max() > 0.1  # our default (cell centres) differs from DETR


def test_unfit_files_are_clear_errors(r50, tmp_path):
    ckpt, path = r50
    with pytest.raises(DetrImportError, match="missing.pth: DETR checkpoint not found"):
        read_detr_state(tmp_path / "missing.pth")
    junk = tmp_path / "junk.pth"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(DetrImportError, match="junk.pth: not a weights-only"):
        read_detr_state(junk)
    # DETR's training checkpoints also pickle `args` (a Namespace): refused, not executed.
    training = tmp_path / "checkpoint.pth"
    torch.save({"model": {}, "args": argparse.Namespace(lr=1e-4)}, training)
    with pytest.raises(DetrImportError, match="checkpoint.pth: not a weights-only"):
        read_detr_state(training)
    other = tmp_path / "resnet.pth"
    torch.save(torchvision.models.resnet18(weights=None).state_dict(), other)
    with pytest.raises(DetrImportError, match="resnet.pth: no backbone.0.body"):
        read_detr_state(other)
    narrow = build_visual_encoder("resnet50", 128, 1, 8, 256, 0.1, "frozen_bn")
    with pytest.raises(DetrImportError, match="shapes differ.*input_proj.weight"):
        load_detr_weights(narrow, path)


def test_keys_without_a_place_are_reported_and_strict_refuses(r50, tmp_path):
    ckpt, _ = r50
    state = dict(ckpt["file"]["model"])
    extra = "backbone.0.body.layer3.6.conv1.weight"  # a ResNet-101 block in a ResNet-50
    state[extra] = torch.zeros(256, 1024, 1, 1)
    path = tmp_path / "r101ish.pth"
    torch.save({"model": state}, path)
    visual = _paper_visual()
    before = visual.state_dict()["input_proj.weight"].clone()
    with pytest.raises(DetrImportError, match="unexpected: " + extra.replace(".", r"\.")):
        load_detr_weights(visual, path)
    assert torch.equal(visual.state_dict()["input_proj.weight"], before)  # nothing changed
    report = load_detr_weights(visual, path, strict=False)
    assert report.unexpected == [extra] and report.missing == []


def test_deeper_encoder_keeps_detr_layers_and_starts_the_rest_fresh(tmp_path):
    ckpt = detr_checkpoint("resnet18", d=64, layers=2, ff=128, seed=1)
    path = tmp_path / "small.pth"
    torch.save(ckpt["file"], path)
    visual = build_visual_encoder("resnet18", 64, 3, 8, 128, 0.1, "frozen_bn")
    report = load_detr_weights(visual, path)
    assert report.missing and all(k.startswith("layers.2.") for k in report.missing)
    assert report.unexpected == [] and not any(k.startswith("layers.2.") for k in report.loaded)


def test_build_language_grasp_honours_visual_detr_path(tmp_path):
    ckpt = detr_checkpoint("resnet18", d=64, layers=2, ff=128, seed=2)
    path = tmp_path / "small.pth"
    torch.save(ckpt["file"], path)
    visual_cfg = dict(backbone="resnet18", norm="frozen_bn", num_layers=2, nhead=4,
                      dim_feedforward=128)
    cfg = ModelConfig(d_model=64, text=TextConfig(freeze=True),
                      visual=VisualConfig(**visual_cfg, detr_path=str(path)))
    net = build_language_grasp(cfg)
    state = ckpt["file"]["model"]
    ours = net.visual_encoder.state_dict()
    q = state["transformer.encoder.layers.1.self_attn.in_proj_weight"].chunk(3)[0]
    assert torch.equal(ours["layers.1.self_attn.attn.q.weight"], q)
    assert torch.equal(ours["backbone.body.7.1.bn2.running_var"],
                       state["backbone.0.body.layer4.1.bn2.running_var"])
    plain = build_language_grasp(ModelConfig(d_model=64, text=TextConfig(freeze=True),
                                             visual=VisualConfig(**visual_cfg)))
    assert not torch.equal(plain.visual_encoder.state_dict()["input_proj.weight"],
                           state["input_proj.weight"])
    assert plain.visual_encoder.position.offset == 0.5
    with pytest.raises(DetrImportError, match="nowhere.pth"):
        build_language_grasp(ModelConfig(d_model=64, text=TextConfig(freeze=True), visual=
                                         VisualConfig(**visual_cfg, detr_path="nowhere.pth")))
