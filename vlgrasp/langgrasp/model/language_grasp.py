"""Language-Grasp: text and visual branches → fusion → referred box; depth + box region
→ grasp decoder → Q, Θ, W maps.

Queries and images are decoupled: a batch holds B images and Q ≥ B queries (sentences), with
`image_index` (Q,) naming each query's image, so the visual branch runs once per image however
many sentences refer into it.

The model holds the parts and every forward piece (as DETR's model does): `encode_text`,
`ground` (visual branch, text, fusion, box head, the refiner's box), `grasp`, and the training
aid `classify_tokens`.  It has no `forward`: a query is composed once, by
`vlgrasp.langgrasp.query.answer` (ground → grasp → post-processing), and training by
`vlgrasp.langgrasp.lit.module.LanguageGraspModule`'s stage steps; both call these methods.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.langgrasp.baselines.ggcnn import GGCNN
from vlgrasp.langgrasp.baselines.grconvnet import GRConvNet
from vlgrasp.langgrasp.baselines.transvg import RegBoxHead, TransVGFusion
from vlgrasp.langgrasp.model.attribute_head import TokenAttributeHead
from vlgrasp.langgrasp.model.box_head import PooledBoxHead
from vlgrasp.langgrasp.model.fusion import Fusion
from vlgrasp.langgrasp.model.grasp_decoder import GraspDecoder
from vlgrasp.langgrasp.model.text_encoder import TextEncoder
from vlgrasp.langgrasp.model.visual_encoder import VisualEncoder
from vlgrasp.langgrasp.refinement.box_refiner import BoxRefiner, refiner_inputs
from vlgrasp.langgrasp.refinement.grasp_verifier import GraspVerifier
from vlgrasp.langgrasp.refinement.grasp_window import GraspWindow
from vlgrasp.langgrasp.text_cache import TextFeatureCache

REGION_MARGIN = 0.1  # the coarse region: the box grown by 10 % of its size on each side


def box_region(boxes: torch.Tensor, height: int, width: int,
               margin: float = REGION_MARGIN) -> torch.Tensor:
    """Normalised (cx, cy, w, h) boxes (Q, 4) → region masks (Q, 1, H, W) in {0, 1}."""
    boxes = boxes.detach().float()
    cx, cy, w, h = boxes.unbind(-1)
    w, h = w * (1 + 2 * margin), h * (1 + 2 * margin)
    xs = (torch.arange(width, device=boxes.device) + 0.5) / width  # (W,)
    ys = (torch.arange(height, device=boxes.device) + 0.5) / height  # (H,)
    inside_x = (xs[None] - cx[:, None]).abs() <= w[:, None] / 2  # (Q, W)
    inside_y = (ys[None] - cy[:, None]).abs() <= h[:, None] / 2  # (Q, H)
    return (inside_y[:, :, None] & inside_x[:, None, :]).unsqueeze(1).float()  # (Q, 1, H, W)


class LanguageGrasp(nn.Module):
    """The whole model; each part is an explicit argument (see `build_language_grasp`).
    `attribute_head`, when given, is the auxiliary token classifier that training uses
    (`vlgrasp.langgrasp.model.attribute_head`); inference never calls it.  `box_refiner`, when
    given, re-frames the box head's box from a full-resolution crop
    (`vlgrasp.langgrasp.refinement.box_refiner`).  `grasp_verifier`, when given, judges
    candidate grasps (`vlgrasp.langgrasp.refinement.grasp_verifier`): post-processing re-angles
    the decoder's peaks with it (`vlgrasp.langgrasp.postprocess.VerifierPostProcessor`).

    The methods follow the module's mode: in training `ground` adds the attribute head's
    logits and trains the refiner from moved true boxes; in evaluation the refiner's box is
    the answer."""

    def __init__(self, text_encoder: TextEncoder, visual_encoder: VisualEncoder,
                 fusion: Fusion | TransVGFusion, box_head: PooledBoxHead | RegBoxHead,
                 grasp_decoder: GraspDecoder | GRConvNet | GGCNN,
                 attribute_head: TokenAttributeHead | None = None,
                 box_refiner: BoxRefiner | None = None,
                 grasp_window: GraspWindow | None = None,
                 grasp_verifier: GraspVerifier | None = None):
        super().__init__()
        self.grasp_verifier = grasp_verifier
        self.grasp_window = grasp_window
        self.attribute_head = attribute_head  # training aid only (None: off)
        self.box_refiner = box_refiner
        self.text_encoder = text_encoder
        self.visual_encoder = visual_encoder
        self.fusion = fusion
        self.box_head = box_head
        self.grasp_decoder = grasp_decoder
        self.channels_last = False  # images go channels-last to the backbone (`speed_up`)

    @property
    def device(self) -> torch.device:
        """Where the parameters are (the inputs are moved there by the caller)."""
        return next(self.parameters()).device

    def speed_up(self, channels_last: bool = False, compile_parts: bool = False) -> None:
        """GPU speed-ups that leave the state dict's keys and values as they are:
        `channels_last` puts the CNN backbone's weights (and, in `ground`, the images) in
        channels-last memory order; `compile_parts` `torch.compile`s the visual encoder and
        the fusion in place."""
        if channels_last:  # parameters keep the format through .to(device) and checkpoints
            self.visual_encoder.backbone.to(memory_format=torch.channels_last)
            self.channels_last = True
        if compile_parts:  # nn.Module.compile: in place, so state dict keys stay the same
            self.visual_encoder.compile()
            self.fusion.compile()

    def encode_text(self, sentences: list[str], cache: TextFeatureCache | None = None) -> dict:
        """`sentences` (Q) → `features` (Q, L, D) and `mask` (Q, L) (True at real tokens);
        BERT's hidden states come from `cache` when given (a frozen text branch only)."""
        enc = self.text_encoder
        if cache is not None:
            return cache(enc, sentences, self.device)
        tok = enc.tokenize(sentences)
        return enc(tok["input_ids"].to(self.device), tok["attention_mask"].to(self.device))

    def ground(self, images: torch.Tensor, sentences: list[str], image_index: torch.Tensor,
               depth: torch.Tensor | None = None, need_attention: bool = False,
               text_cache: TextFeatureCache | None = None,
               true_boxes: torch.Tensor | None = None,
               generator: torch.Generator | None = None) -> dict:
        """Ground `sentences` (Q) in `images` (B, 3, H, W), query q in image `image_index[q]`
        (`depth` (B, 1, H, W) normalised or None feeds the refiner).

        Returns `pred_boxes` (Q, 4) normalised cxcywh, the box head's other outputs
        (`box_logits` (Q, N), `pred_boxes_local` (Q, 4) for the pooled head),
        `box_attention` (Q, N), `grid` (Hz, Wz) of the N = Hz·Wz visual tokens and, when asked,
        `text_attention` (Q, N).  In training, also the attribute head's `attr_<name>`
        (B, N, classes) and the refiner's `pred_boxes_refined` (Q, 4), refined from
        `refiner_inputs` of the box head's box and `true_boxes` (Q, 4), drawn from
        `generator` (both needed then).  In evaluation the refiner's box replaces
        `pred_boxes`, the box head's staying as `pred_boxes_coarse` (Q, 4).
        """
        if self.channels_last:
            images = images.contiguous(memory_format=torch.channels_last)
        visual = self.visual_encoder(images)
        out = self.fuse(visual, self.encode_text(sentences, text_cache), image_index,
                        need_attention)
        out["grid"] = visual["grid"]
        if self.attribute_head is not None and self.training:
            out.update(self.attribute_head(visual["tokens"]))  # (B, N, classes) each
        if self.box_refiner is not None:
            if self.training:
                out["pred_boxes_refined"] = self._refine_from_truth(
                    out, images, depth, image_index, true_boxes, generator)
            else:
                self.answer_refined(out, images, depth, image_index)
        return out

    def _refine_from_truth(self, out: dict, images: torch.Tensor, depth: torch.Tensor | None,
                           image_index: torch.Tensor, true_boxes: torch.Tensor | None,
                           generator: torch.Generator | None) -> torch.Tensor:
        """The refiner's training box (Q, 4): from the evaluation-mode box where it lands on
        the true object, from a moved true box elsewhere (`refiner_inputs`)."""
        if true_boxes is None or generator is None:
            raise ValueError("training the box refiner needs true_boxes and a generator")
        coarse = refiner_inputs(out.get("pred_boxes_local", out["pred_boxes"]),
                                true_boxes.to(self.device), generator)  # (Q, 4)
        return self.refine(images, depth, coarse, image_index)

    def fuse(self, visual: dict, text: dict, image_index: torch.Tensor | None = None,
             need_attention: bool = False) -> dict:
        """Fuse per query. `visual` from the visual encoder (B images), `text` from
        `encode_text` (Q queries); returns the box head's outputs (`pred_boxes` (Q, 4)),
        `box_attention` (Q, N) and, when asked, `text_attention` (Q, N)."""
        tokens, pos = visual["tokens"], visual["pos"]
        if image_index is not None:
            tokens, pos = tokens[image_index], pos[image_index]  # (Q, N, D)
        fused = self.fusion(tokens, pos, text["features"], text["mask"], need_attention)
        if "reg" in fused:  # a joint encoder's [REG] token (TransVG): the box from it alone
            out = self.box_head(fused["reg"])
            out["box_attention"] = fused["box_attention"]
        else:
            out = self.box_head(fused["visual"], visual["grid"])
        if "text_attention" in fused:
            out["text_attention"] = fused["text_attention"]
        return out

    def refine(self, images: torch.Tensor, depth: torch.Tensor | None, boxes: torch.Tensor,
               image_index: torch.Tensor | None = None) -> torch.Tensor:
        """Refined boxes (Q, 4) from coarse `boxes` (Q, 4) in `images` (B, 3, H, W) and
        `depth` (B, 1, H, W) or None, query q in image `image_index[q]`; `boxes` unchanged
        without a refiner."""
        if self.box_refiner is None:
            return boxes
        if image_index is not None:
            images = images[image_index]  # (Q, 3, H, W)
            depth = None if depth is None else depth[image_index]  # (Q, 1, H, W)
        return self.box_refiner(images, depth, boxes)

    def answer_refined(self, out: dict, images: torch.Tensor, depth: torch.Tensor | None,
                       image_index: torch.Tensor | None = None) -> dict:
        """`out` of `fuse` with `pred_boxes` refined and the box head's kept as
        `pred_boxes_coarse` (in place; unchanged without a refiner)."""
        if self.box_refiner is not None:
            out["pred_boxes_coarse"] = out["pred_boxes"]
            out["pred_boxes"] = self.refine(images, depth, out["pred_boxes"], image_index)
        return out

    def grasp(self, depth: torch.Tensor, boxes: torch.Tensor) -> dict:
        """Grasp maps for each query from `depth` (Q, 1, H, W) normalised and `boxes` (Q, 4)
        normalised cxcywh: `quality`, `cos2`, `sin2`, `width`, each (Q, 1, H, W)."""
        region = box_region(boxes, depth.shape[-2], depth.shape[-1]).to(depth.dtype)
        if self.grasp_window is not None:
            return self.grasp_window(self.grasp_decoder, depth, region, boxes)
        return self.grasp_decoder(depth, region)

    def token_grid(self, height: int, width: int) -> tuple[int, int]:
        """(Hz, Wz): the visual tokens' grid for (height, width) images."""
        stride = self.visual_encoder.backbone.stride
        return -(-height // stride), -(-width // stride)

    def classify_tokens(self, images: torch.Tensor) -> dict:
        """The attribute head on the visual tokens of `images` (B, 3, H, W): `attr_<name>`
        (B, N, classes) each, and `grid` (Hz, Wz); no sentence, no fusion (the visual
        pre-training stage and its validation)."""
        visual = self.visual_encoder(images)
        out = self.attribute_head(visual["tokens"])  # (B, N, classes) each
        out["grid"] = visual["grid"]
        return out
