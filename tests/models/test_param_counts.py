"""The paper-size models (configs/paper_r50.yaml, paper_r101.yaml with a bert-base-shaped text
branch) instantiate with the parameter counts that their parts' published shapes give,
computed here independently: torchvision's ResNets, BERT-base's shape arithmetic, and the
layer formulas of Language-Grasp's transformer parts."""

from __future__ import annotations

from pathlib import Path

import pytest
import torchvision
from torch import nn

from vlgrasp.langgrasp.param_count import paper_model, parameter_counts

ROOT = Path(__file__).resolve().parents[2]


def linear(i: int, o: int) -> int:
    return i * o + o


def attention_sublayer(d: int) -> int:
    return 4 * linear(d, d) + 2 * d  # q, k, v, out + LayerNorm


def feed_forward(d: int, f: int) -> int:
    return linear(d, f) + linear(f, d) + 2 * d


def bert_base_without_pooler(vocab=30522, hidden=768, layers=12, inter=3072, pos=512,
                             types=2) -> int:
    embeddings = (vocab + pos + types) * hidden + 2 * hidden
    layer = 4 * linear(hidden, hidden) + linear(hidden, inter) + linear(inter, hidden)
    return embeddings + layers * (layer + 4 * hidden)


def resnet_split(name: str) -> tuple[int, int]:
    """(conv weights, batch-norm scale+shift) of torchvision's ResNet without its fc."""
    net = getattr(torchvision.models, name)(weights=None)
    conv = sum(m.weight.numel() for m in net.modules() if isinstance(m, nn.Conv2d))
    bn = sum(m.weight.numel() * 2 for m in net.modules() if isinstance(m, nn.BatchNorm2d))
    fc = net.fc.weight.numel() + net.fc.bias.numel()
    assert conv + bn + fc == sum(p.numel() for p in net.parameters())
    return conv, bn


def conv_bn(i: int, o: int) -> int:
    return i * o * 9 + 2 * o  # 3×3 conv without bias, BatchNorm


def grasp_decoder(widths=(32, 64), d=128, layers=6, ff=512) -> int:
    chans = [2, *widths, d]
    stem = sum(conv_bn(a, b) for a, b in zip(chans[:-1], chans[1:], strict=True))
    ups = [d, *reversed(widths)]
    laterals = sum(linear(w, c) for w, c in zip(reversed(widths), ups[:-1], strict=True))
    up = sum(conv_bn(c, w) for c, w in zip(ups[:-1], ups[1:], strict=True))
    encoder = layers * (attention_sublayer(d) + feed_forward(d, ff))
    return stem + encoder + linear(d * layers, d) + laterals + up + linear(widths[0], 4)


def expected(backbone: str) -> dict[str, int]:
    d = 256
    conv, bn = resnet_split(backbone)
    fusion_block = 3 * attention_sublayer(d) + feed_forward(d, 2048) + feed_forward(d, 512)
    parts = {"bert": bert_base_without_pooler(), "text_proj": linear(768, d) + 2 * d,
             "backbone": conv,
             "visual_transformer": linear(2048, d) + 4 * (attention_sublayer(d) +
                                                          feed_forward(d, 2048)),
             "fusion": 6 * fusion_block,
             "box_head": linear(d, 256) + linear(256, 256) + linear(256, 5),
             "grasp_decoder": grasp_decoder(), "other": 0}
    parts["total"] = parts["trainable"] = sum(parts.values())
    parts["frozen_bn_affine"] = bn
    return parts


@pytest.mark.slow
@pytest.mark.parametrize("name,backbone", [("paper_r50", "resnet50"),
                                           ("paper_r101", "resnet101")])
def test_paper_models_have_the_expected_parameter_counts(name, backbone):
    counts = parameter_counts(paper_model(ROOT / "configs" / f"{name}.yaml"))
    assert counts == expected(backbone)
    # The whole ResNet without fc, as torchvision counts it: conv weights + frozen BN affine.
    tv = getattr(torchvision.models, backbone)(weights=None)
    without_fc = sum(p.numel() for n, p in tv.named_parameters() if not n.startswith("fc."))
    assert counts["backbone"] + counts["frozen_bn_affine"] == without_fc
    assert counts["bert"] == 109_482_240 - linear(768, 768)  # BERT-base minus its pooler
