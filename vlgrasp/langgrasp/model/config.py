"""Typed configuration of the model parts, the shape LightningCLI YAML takes.

The parts that hold pretrained weights (BERT, a DETR backbone) are loaded from disk by their
`build_*` factories, so YAML names paths and sizes and the factories build the modules; the
modules themselves keep explicit constructor arguments and are buildable without any config.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass, field

from torch import nn

from vlgrasp.langgrasp.baselines.ggcnn import build_ggcnn
from vlgrasp.langgrasp.baselines.grconvnet import build_grconvnet
from vlgrasp.langgrasp.baselines.transvg import build_reg_box_head, build_transvg_fusion
from vlgrasp.langgrasp.detr_import import load_detr_weights
from vlgrasp.langgrasp.model.attribute_head import build_attribute_head
from vlgrasp.langgrasp.model.box_head import build_box_head
from vlgrasp.langgrasp.model.fusion import build_fusion
from vlgrasp.langgrasp.model.grasp_decoder import build_grasp_decoder
from vlgrasp.langgrasp.model.language_grasp import REGION_MARGIN, LanguageGrasp
from vlgrasp.langgrasp.model.text_encoder import TextEncoder, build_text_encoder
from vlgrasp.langgrasp.model.visual_encoder import build_visual_encoder
from vlgrasp.langgrasp.refinement.box_refiner import build_box_refiner
from vlgrasp.langgrasp.refinement.grasp_verifier import build_grasp_verifier
from vlgrasp.langgrasp.refinement.grasp_window import build_grasp_window

_log = logging.getLogger(__name__)


@dataclass
class TextConfig:
    """Text branch. `bert_path` None = the shipped MiniLM-L6-H384 (a local BERT directory
    such as bert-base-uncased for the paper configs).  `freeze` keeps BERT's weights fixed;
    with `train_layers` k > 0 its top k transformer layers still train (at `lr_text`)."""

    bert_path: str | None = None
    max_len: int = 40
    max_segments: int = 16
    freeze: bool = False
    train_layers: int = 0


@dataclass
class VisualConfig:
    """Visual branch: `backbone` tiny | resnet18 | resnet34 | resnet50 | resnet101.

    `weights_path`: a local torchvision ResNet state dict for the backbone.  `detr_path`: a
    local official DETR checkpoint (`detr-r50-e632da11.pth`, `detr-r101-2c7b67e5.pth`) for the
    backbone, input projection and encoder layers (overrides `weights_path`; see
    `vlgrasp.langgrasp.detr_import`)."""

    backbone: str = "tiny"
    num_layers: int = 4
    nhead: int = 8
    dim_feedforward: int = 2048
    norm: str | None = None
    dilation: bool = False
    widths: list[int] | None = None
    weights_path: str | None = None
    detr_path: str | None = None

    def __post_init__(self):
        # A command line cannot say null for a path: LightningCLI hands "" over as "None".
        for name in ("weights_path", "detr_path"):
            if getattr(self, name) in ("", "None"):
                setattr(self, name, None)


FUSION_KINDS = ("dual", "transvg")
DECODER_KINDS = ("language_grasp", "grconvnet", "ggcnn")


@dataclass
class FusionConfig:
    """The grounding's fusion: `kind` dual = the paper's stacked dual cross-attention
    (`vlgrasp.langgrasp.model.fusion`) with the pooled box head; transvg = one joint encoder over
    visual, text and [REG] tokens with the box regressed from [REG]
    (`vlgrasp.langgrasp.baselines.transvg`: `num_blocks` layers, `nhead` heads, feed-forward width
    `ffn_visual`; `ffn_text` and `visual_self_attention` unused)."""

    kind: str = "dual"
    num_blocks: int = 6
    nhead: int = 8
    ffn_text: int = 512
    ffn_visual: int = 2048
    visual_self_attention: bool = True


@dataclass
class DecoderConfig:
    """The grasp network: `kind` language_grasp = the paper's decoder
    (`vlgrasp.langgrasp.model.grasp_decoder`: `widths`, `d_model`, `num_layers`, `nhead`,
    `dim_feedforward`); grconvnet = GR-ConvNet (`vlgrasp.langgrasp.baselines.grconvnet`: `channels`
    C, `residual_blocks`); ggcnn = GG-CNN (`vlgrasp.langgrasp.baselines.ggcnn`: `filters`).  Each
    kind reads only its own fields."""

    kind: str = "language_grasp"
    widths: list[int] = field(default_factory=lambda: [16, 32])
    d_model: int = 64
    num_layers: int = 6
    nhead: int = 4
    dim_feedforward: int = 256
    channels: int = 32
    residual_blocks: int = 5
    filters: list[int] = field(default_factory=lambda: [32, 16, 8])


@dataclass
class RefinerConfig:
    """Box refiner (`vlgrasp.langgrasp.refinement.box_refiner`): crop side in cells, window scale
    and least side in px, conv width and MLP width."""

    crop: int = 48
    scale: float = 2.5
    min_px: float = 40.0
    width: int = 32
    hidden: int = 256


@dataclass
class GraspWindowConfig:
    """Grasp window (`vlgrasp.langgrasp.refinement.grasp_window`): crop side in px, window scale
    and least side in px, the training jitter (turn in rad, scale factor, shift as a share of the
    side), and the turned windows averaged in evaluation (1: none)."""

    size: int = 96
    scale: float = 2.0
    min_px: float = 48.0
    max_turn: float = math.pi
    jitter_scale: float = 1.2
    jitter_shift: float = 0.1
    test_turns: int = 1


@dataclass
class VerifierConfig:
    """Grasp verifier (`vlgrasp.langgrasp.refinement.grasp_verifier`): patch side in cells, patch
    scale (× the box's longer side) and least side in px, conv channels, MLP width; at inference
    `angles` tried at each of the first `peaks` Q peaks."""

    patch: int = 32
    scale: float = 1.5
    min_px: float = 24.0
    widths: list[int] = field(default_factory=lambda: [16, 32, 64, 64])
    hidden: int = 128
    angles: int = 24
    peaks: int = 1


@dataclass
class ModelConfig:
    """The whole model; `d_model` is the fusion width shared by both branches."""

    d_model: int = 256
    dropout: float = 0.1
    text: TextConfig = field(default_factory=TextConfig)
    visual: VisualConfig = field(default_factory=VisualConfig)
    fusion: FusionConfig = field(default_factory=FusionConfig)
    decoder: DecoderConfig = field(default_factory=DecoderConfig)
    box_hidden: int = 256
    # Evaluation-mode box pooling over the (2k+1)² tokens around the top score; None = all.
    box_window: int | None = 2
    # Auxiliary token attribute head (training only; see vlgrasp.langgrasp.model.attribute_head):
    # classes per attribute, e.g. {category: 12, color: 8, size: 2}; None = off.
    attributes: dict[str, int] | None = None
    # Box refiner from a full-resolution crop around the box head's box; None = off.
    refiner: RefinerConfig | None = None
    # The grasp decoder run on a zoomed window around the box; None = on the whole image.
    grasp_window: GraspWindowConfig | None = None
    # A verifier that re-angles the decoder's peaks (post-processing); None = off.
    verifier: VerifierConfig | None = None


def _as(cls, value):
    return value if isinstance(value, cls) else cls(**(value or {}))


def normalize_config(cfg: ModelConfig | dict) -> ModelConfig:
    """A `ModelConfig` from itself or from a plain dict (as stored in checkpoints)."""
    if isinstance(cfg, dict):
        cfg = dict(cfg)
        parts = {"text": TextConfig, "visual": VisualConfig, "fusion": FusionConfig,
                 "decoder": DecoderConfig}
        for key, cls in parts.items():
            cfg[key] = _as(cls, cfg.get(key))
        if cfg.get("refiner") is not None:
            cfg["refiner"] = _as(RefinerConfig, cfg["refiner"])
        if cfg.get("grasp_window") is not None:
            cfg["grasp_window"] = _as(GraspWindowConfig, cfg["grasp_window"])
        if cfg.get("verifier") is not None:
            cfg["verifier"] = _as(VerifierConfig, cfg["verifier"])
        return ModelConfig(**cfg)
    return cfg


def build_grounding(cfg: ModelConfig) -> tuple[nn.Module, nn.Module]:
    """(fusion, box head) of `cfg.fusion.kind` (see `FusionConfig`)."""
    d, f = cfg.d_model, cfg.fusion
    if f.kind == "dual":
        return (build_fusion(d, f.num_blocks, f.nhead, f.ffn_text, f.ffn_visual, cfg.dropout,
                             f.visual_self_attention),
                build_box_head(d, cfg.box_hidden, cfg.box_window))
    if f.kind == "transvg":
        return (build_transvg_fusion(d, f.num_blocks, f.nhead, f.ffn_visual, cfg.dropout),
                build_reg_box_head(d, cfg.box_hidden))
    raise ValueError(f"model.fusion.kind must be one of {FUSION_KINDS}, got {f.kind!r}")


def build_grasp_network(g: DecoderConfig, dropout: float = 0.1) -> nn.Module:
    """The grasp network of `g.kind` (see `DecoderConfig`) on depth + region (2 channels)."""
    if g.kind == "language_grasp":
        return build_grasp_decoder(2, tuple(g.widths), g.d_model, g.num_layers, g.nhead,
                                   g.dim_feedforward, dropout)
    if g.kind == "grconvnet":
        return build_grconvnet(2, g.channels, g.residual_blocks, dropout)
    if g.kind == "ggcnn":
        return build_ggcnn(2, tuple(g.filters))
    raise ValueError(f"model.decoder.kind must be one of {DECODER_KINDS}, got {g.kind!r}")


def build_language_grasp(cfg: ModelConfig | dict,
                         text_encoder: TextEncoder | None = None) -> LanguageGrasp:
    """Build every part from `cfg` (loads BERT from its local directory and, when
    `visual.detr_path` is set, DETR's weights into the visual branch).  `text_encoder`: a
    ready text branch used instead of loading `text.bert_path` (e.g. BERT built from a
    `BertConfig` without weights, to count parameters)."""
    cfg = normalize_config(cfg)
    d = cfg.d_model
    t, v, g = cfg.text, cfg.visual, cfg.decoder
    text = text_encoder if text_encoder is not None else build_text_encoder(
        t.bert_path, d, t.max_len, t.max_segments, t.freeze, t.train_layers)
    visual = build_visual_encoder(v.backbone, d, v.num_layers, v.nhead, v.dim_feedforward,
                                  cfg.dropout, v.norm, v.dilation,
                                  tuple(v.widths) if v.widths else None, v.weights_path)
    if v.detr_path:
        _log.info(load_detr_weights(visual, v.detr_path).summary())
    fusion, box_head = build_grounding(cfg)
    decoder = build_grasp_network(g, cfg.dropout)
    attributes = build_attribute_head(d, cfg.attributes)
    r = cfg.refiner
    refiner = None if r is None else build_box_refiner(r.crop, r.scale, r.min_px, r.width,
                                                       r.hidden)
    window = None
    if cfg.grasp_window is not None:  # a dict when a ModelConfig was built by hand
        w = _as(GraspWindowConfig, cfg.grasp_window)
        window = build_grasp_window(w.size, w.scale, w.min_px, w.max_turn, w.jitter_scale,
                                    w.jitter_shift, w.test_turns)
    verifier = None
    if cfg.verifier is not None:
        c = _as(VerifierConfig, cfg.verifier)
        verifier = build_grasp_verifier(c.patch, c.scale, c.min_px, tuple(c.widths), c.hidden,
                                        c.angles, c.peaks, REGION_MARGIN)
    return LanguageGrasp(text, visual, fusion, box_head, decoder, attributes, refiner, window,
                         verifier)
