"""Parameter counts of Language-Grasp, per part, and the paper-size models built without any
weight file (BERT from a `transformers.BertConfig`, DETR import off) so they can be counted
on any machine: `python -m vlgrasp.langgrasp configs/paper_r50.yaml`."""

from __future__ import annotations

from pathlib import Path

import yaml
from torch import nn

from vlgrasp.langgrasp.model.backbones import FrozenBatchNorm2d
from vlgrasp.langgrasp.model.config import build_language_grasp, normalize_config
from vlgrasp.langgrasp.model.language_grasp import LanguageGrasp
from vlgrasp.langgrasp.model.text_encoder import TextEncoder, default_bert_path


def _params(module: nn.Module) -> int:
    return sum(p.numel() for p in module.parameters())


def _frozen_affine(module: nn.Module) -> int:
    """Scale and shift of frozen batch norms: fixed weights kept as buffers, not parameters."""
    return sum(m.weight.numel() + m.bias.numel() for m in module.modules()
               if isinstance(m, FrozenBatchNorm2d))


def parameter_counts(net: LanguageGrasp) -> dict[str, int]:
    """Parameters per part (`bert`, `text_proj`, `backbone`, `visual_transformer` = input
    projection + encoder layers, `fusion`, `box_head`, `grasp_decoder`, and `other` for any
    further part such as a training-only head), the model's `total`, the `trainable` ones, and
    `frozen_bn_affine` (weights held as buffers, not in `total`)."""
    text, visual = net.text_encoder, net.visual_encoder
    parts = {"bert": _params(text.bert), "text_proj": _params(text.proj),
             "backbone": _params(visual.backbone),
             "visual_transformer": _params(visual.input_proj) + _params(visual.layers),
             "fusion": _params(net.fusion), "box_head": _params(net.box_head),
             "grasp_decoder": _params(net.grasp_decoder)}
    parts["other"] = _params(net) - sum(parts.values())
    parts["total"] = _params(net)
    parts["trainable"] = sum(p.numel() for p in net.parameters() if p.requires_grad)
    parts["frozen_bn_affine"] = _frozen_affine(net)
    return parts


def bert_from_config(out_dim: int, bert_config=None, max_len: int = 40,
                     freeze: bool = False) -> TextEncoder:
    """A text branch whose BERT is built from `bert_config` (default `BertConfig()`, i.e.
    bert-base-uncased's shape) with random weights; the tokenizer is the shipped one (an
    uncased word-piece vocabulary; it holds no parameters)."""
    from transformers import BertConfig, BertModel, BertTokenizerFast

    bert = BertModel(bert_config or BertConfig(), add_pooling_layer=False)
    tokenizer = BertTokenizerFast.from_pretrained(str(default_bert_path()),
                                                  local_files_only=True)
    return TextEncoder(bert, tokenizer, out_dim, max_len, freeze=freeze)


def paper_model(config_path: str | Path, bert_config=None) -> LanguageGrasp:
    """The model of a training YAML (`model.model`), with BERT from `bert_config` and no
    weight files read (`visual.detr_path` / `weights_path` ignored)."""
    model = yaml.safe_load(Path(config_path).read_text())["model"]["model"]
    cfg = normalize_config(model)
    cfg.visual.detr_path = cfg.visual.weights_path = None
    text = bert_from_config(cfg.d_model, bert_config, cfg.text.max_len, cfg.text.freeze)
    return build_language_grasp(cfg, text_encoder=text)

