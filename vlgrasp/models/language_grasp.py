"""Language-Grasp (002): text and visual branches → fusion → referred box; depth + box region
→ grasp decoder → Q, Θ, W maps.

Queries and images are decoupled: a batch holds B images and Q ≥ B queries (sentences), with
`image_index` (Q,) naming each query's image, so the visual branch runs once per image however
many sentences refer into it.

The model holds the parts and their small compositions (`ground`, `refine`, `grasp`); it has no
`forward`: a query is composed once, by `vlgrasp.inference.predictor.answer` (ground → refine →
grasp → decode → verify), and training by `vlgrasp.lit.module.LanguageGraspModule`'s stage steps.
"""

from __future__ import annotations

import torch
from torch import nn

from vlgrasp.models.attribute_head import TokenAttributeHead
from vlgrasp.models.box_head import PooledBoxHead
from vlgrasp.models.box_refiner import BoxRefiner
from vlgrasp.models.fusion import Fusion
from vlgrasp.models.grasp_decoder import GraspDecoder
from vlgrasp.models.grasp_verifier import GraspVerifier
from vlgrasp.models.grasp_window import GraspWindow
from vlgrasp.models.text_encoder import TextEncoder
from vlgrasp.models.visual_encoder import VisualEncoder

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
    (`vlgrasp.models.attribute_head`); inference never calls it.  `box_refiner`, when given,
    re-frames the box head's box from a full-resolution crop (`vlgrasp.models.box_refiner`).
    `grasp_verifier`, when given, judges candidate grasps (`vlgrasp.models.grasp_verifier`):
    post-processing re-angles the decoder's peaks with it
    (`vlgrasp.models.postprocess.VerifierPostProcessor`)."""

    def __init__(self, text_encoder: TextEncoder, visual_encoder: VisualEncoder, fusion: Fusion,
                 box_head: PooledBoxHead, grasp_decoder: GraspDecoder,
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

    def ground(self, visual: dict, text: dict, image_index: torch.Tensor | None = None,
               need_attention: bool = False) -> dict:
        """Fuse per query. `visual` from the visual encoder (B images), `text` from the text
        encoder (Q queries); returns `pred_boxes` (Q, 4), `box_attention` (Q, N) and, when
        asked, `text_attention` (Q, N)."""
        tokens, pos = visual["tokens"], visual["pos"]
        if image_index is not None:
            tokens, pos = tokens[image_index], pos[image_index]  # (Q, N, D)
        fused = self.fusion(tokens, pos, text["features"], text["mask"], need_attention)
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
            images = images[image_index]
            depth = None if depth is None else depth[image_index]
        return self.box_refiner(images, depth, boxes)

    def answer_refined(self, out: dict, images: torch.Tensor, depth: torch.Tensor | None,
                       image_index: torch.Tensor | None = None) -> dict:
        """`out` of `ground` with `pred_boxes` refined and the box head's kept as
        `pred_boxes_coarse` (in place; unchanged without a refiner)."""
        if self.box_refiner is not None:
            out["pred_boxes_coarse"] = out["pred_boxes"]
            out["pred_boxes"] = self.refine(images, depth, out["pred_boxes"], image_index)
        return out

    def grasp(self, depth: torch.Tensor, boxes: torch.Tensor) -> dict:
        """Grasp maps for each query: `depth` (Q, 1, H, W) normalised, `boxes` (Q, 4)."""
        region = box_region(boxes, depth.shape[-2], depth.shape[-1]).to(depth.dtype)
        if self.grasp_window is not None:
            return self.grasp_window(self.grasp_decoder, depth, region, boxes)
        return self.grasp_decoder(depth, region)
