"""Import an official DETR checkpoint (`detr-r50-e632da11.pth`, `detr-r101-2c7b67e5.pth`, or
the DC5 variants) into the visual branch: ResNet body, 1×1 input projection and the first
encoder layers (Language-Grasp §3.2.1 starts its visual branch from DETR).

DETR's file is `{"model": state_dict}` with keys (facebookresearch/detr `models/`):

    backbone.0.body.{conv1,bn1,layer1..4}.*          torchvision ResNet, frozen batch norm
    input_proj.{weight,bias}                         Conv2d(2048, 256, 1)
    transformer.encoder.layers.{i}.self_attn.in_proj_weight / in_proj_bias   q, k, v packed
    transformer.encoder.layers.{i}.self_attn.out_proj.{weight,bias}
    transformer.encoder.layers.{i}.{linear1,linear2,norm1,norm2}.*
    transformer.decoder.*, query_embed.*, class_embed.*, bbox_embed.*   (no counterpart here)

DETR's layer is post-norm `norm1(x + attn(x + pos, x + pos, x))`, then
`norm2(x + linear2(relu(linear1(x))))` — the same computation as our `EncoderLayer`, whose
attention keeps q, k, v as three Linear layers, so `in_proj_*` is split in thirds (q, k, v
in that order, as `nn.MultiheadAttention` packs them).  DETR's encoder was trained with its own
sine positions, `(index + 1) / size` (cumulative sum, normalised), so loading also switches the
encoder's positions to that offset.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import torch
from torch import nn

DETR_ONLY_PREFIXES = ("transformer.decoder.", "transformer.encoder.norm.", "query_embed.",
                      "class_embed.", "bbox_embed.")
DETR_POSITION_OFFSET = 1.0
# DETR's IntermediateLayerGetter keeps torchvision's names; our body is an nn.Sequential.
_BODY_INDEX = {"conv1": "0", "bn1": "1", "layer1": "4", "layer2": "5", "layer3": "6",
               "layer4": "7"}
_LAYER_PARTS = {"self_attn.out_proj": "self_attn.attn.out", "norm1": "self_attn.norm",
                "linear1": "ffn.net.0", "linear2": "ffn.net.3", "norm2": "ffn.norm"}
_QKV = ("q", "k", "v")
_BACKBONE = re.compile(r"backbone\.0\.body\.(conv1|bn1|layer[1-4])\.(.+)")
_ENCODER = re.compile(r"transformer\.encoder\.layers\.(\d+)\.(.+)")


class DetrImportError(ValueError):
    """A DETR file that cannot be read or does not fit the visual branch (names the file)."""


@dataclass
class DetrImportReport:
    """What `load_detr_weights` did.  Each of our keys is `loaded` or `missing` (batch-norm
    step counters aside); each DETR key fills `loaded` keys or is `skipped` or `unexpected`.

    `loaded`: our keys filled from the file.  `missing`: our keys the file did not fill.
    `skipped`: DETR keys of parts we do not have (decoder, heads, queries, encoder layers
    deeper than ours).  `unexpected`: DETR keys that should have a counterpart and have none
    (e.g. ResNet-101 layers loaded into a ResNet-50).
    """

    path: str
    loaded: list[str] = field(default_factory=list)
    missing: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    unexpected: list[str] = field(default_factory=list)

    def summary(self) -> str:
        text = (f"{self.path}: loaded {len(self.loaded)} tensors, skipped "
                f"{len(self.skipped)} DETR-only, missing {len(self.missing)}, unexpected "
                f"{len(self.unexpected)}")
        for name in ("missing", "unexpected"):
            keys = getattr(self, name)
            if keys:
                text += f"\n  {name}: " + ", ".join(keys[:8]) + (" …" if len(keys) > 8 else "")
        return text


def read_detr_state(path: str | Path) -> dict[str, torch.Tensor]:
    """DETR's state dict from `path` (`{"model": …}` or a bare state dict), loaded with
    `weights_only=True`; raises `DetrImportError` naming the file when it is not one."""
    path = Path(path)
    if not path.is_file():
        raise DetrImportError(f"{path}: DETR checkpoint not found")
    try:
        obj = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # unpickling, zip and EOF errors alike: say which file
        raise DetrImportError(f"{path}: not a weights-only torch checkpoint ({err})") from err
    state = obj.get("model", obj) if isinstance(obj, dict) else None
    if not isinstance(state, dict) or not all(isinstance(v, torch.Tensor)
                                              for v in state.values()):
        raise DetrImportError(f"{path}: expected DETR's {{'model': state_dict}} layout")
    if not any(k.startswith("backbone.0.body.") for k in state):
        raise DetrImportError(f"{path}: no backbone.0.body.* keys; not a DETR checkpoint")
    return state


def _encoder_targets(i: str, rest: str) -> list[tuple[str, int | None]]:
    for kind in ("weight", "bias"):
        if rest == f"self_attn.in_proj_{kind}":
            return [(f"layers.{i}.self_attn.attn.{p}.{kind}", j) for j, p in enumerate(_QKV)]
    for theirs, ours in _LAYER_PARTS.items():
        if rest.startswith(theirs + "."):
            return [(f"layers.{i}.{ours}{rest[len(theirs):]}", None)]
    return []


def detr_targets(key: str) -> list[tuple[str, int | None]]:
    """Our `VisualEncoder` keys that DETR key `key` fills, each with the third of the tensor it
    takes (0 q, 1 k, 2 v for a packed projection; None for the whole); [] for no counterpart."""
    if m := _BACKBONE.fullmatch(key):
        return [(f"backbone.body.{_BODY_INDEX[m[1]]}.{m[2]}", None)]
    if key.startswith("input_proj."):
        return [(key, None)]
    if m := _ENCODER.fullmatch(key):
        return _encoder_targets(m[1], m[2])
    return []


def map_detr_state(state: dict[str, torch.Tensor], ours: dict[str, torch.Tensor],
                   num_layers: int, path: str = "<state>"
                   ) -> tuple[dict[str, torch.Tensor], DetrImportReport]:
    """DETR tensors renamed (and split) to our keys, and the report against `ours` (our
    state dict); raises `DetrImportError` when a mapped tensor's shape differs from ours."""
    report, mapped, bad = DetrImportReport(str(path)), {}, []
    for key, value in state.items():
        layer = _ENCODER.fullmatch(key)
        if key.startswith(DETR_ONLY_PREFIXES) or (layer and int(layer[1]) >= num_layers):
            report.skipped.append(key)
            continue
        targets = detr_targets(key)
        if not targets or any(t not in ours for t, _ in targets):
            report.unexpected.append(key)
            continue
        for target, third in targets:
            tensor = value if third is None else value.chunk(3, dim=0)[third]
            if tensor.shape != ours[target].shape:
                bad.append(f"{key} {tuple(tensor.shape)} → {target} {tuple(ours[target].shape)}")
            mapped[target] = tensor
    if bad:
        raise DetrImportError(f"{path}: shapes differ from the visual branch (d_model 256 and "
                              f"a ResNet-50/101 backbone are DETR's): " + "; ".join(bad[:5]))
    report.loaded = sorted(mapped)
    report.missing = sorted(k for k in ours if k not in mapped
                            and not k.endswith("num_batches_tracked"))
    return mapped, report


def load_detr_weights(visual_encoder: nn.Module, path: str | Path,
                      strict: bool = True) -> DetrImportReport:
    """Fill `visual_encoder` (a `VisualEncoder` over a torchvision ResNet) from DETR's file.

    Returns the report of every matched and unmatched key.  With `strict`, raises
    `DetrImportError` (before changing anything) when a DETR key that should fit has no place,
    or one of our keys stays unfilled — except whole encoder layers deeper than the file's
    (an 8-layer ablation keeps DETR's 6 and starts 2 fresh; they are listed as `missing`).
    Also sets the encoder's positions to DETR's offset.
    """
    state = read_detr_state(path)
    ours = visual_encoder.state_dict()
    mapped, report = map_detr_state(state, ours, len(visual_encoder.layers), str(path))
    depth = len({m[1] for k in state if (m := _ENCODER.fullmatch(k))})
    blocking = [k for k in report.missing
                if not (k.startswith("layers.") and int(k.split(".")[1]) >= depth)]
    if strict and (blocking or report.unexpected):
        raise DetrImportError("DETR weights do not cover the visual branch — " +
                              report.summary())
    with torch.no_grad():
        for key, tensor in mapped.items():
            ours[key].copy_(tensor)  # state_dict() tensors share storage with the module
    visual_encoder.position.offset = DETR_POSITION_OFFSET
    return report
