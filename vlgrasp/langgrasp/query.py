"""The one query path — ground → refine → grasp → decode → verify — shared by validation
(`vlgrasp.langgrasp.lit.module`), evaluation, the pictures, the grasp benchmarks, the
`vlgrasp.langgrasp.predictor.Predictor` and the simulator's planners; no Lightning.

`answer(module, batch)` runs it on anything that holds a `LanguageGrasp` as `net`, its
post-processors (`box_post`, `grasp_post`, `verify_post`, `vlgrasp.langgrasp.postprocess`), a
`ground(batch, need_attention)` and a `device`: the `LanguageGraspModule` in training, a
`QueryModel` (what `vlgrasp.langgrasp.checkpoint.load_module` builds) everywhere else.

Before the text branch reads them, the sentences pass through the module's `normaliser`
(`vlgrasp.langgrasp.normalise`: a person's words → the generator's words) where it has one: the
`QueryModel`s of `load_module` do, unless built with `normalise=False`; the training module
does not (its validation reads the generator's own sentences).  This is the one place that
rewrites them, so evaluation, `vlgrasp predict`, the resolvers and the simulator's planners
read a sentence alike; a caller that runs `answer` on another module gets the rewrite by
giving that module a `normaliser` attribute.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch
from torch import nn

from vlgrasp.langgrasp.confidence import GroundingConfidence, peak_mass
from vlgrasp.langgrasp.model.language_grasp import LanguageGrasp
from vlgrasp.langgrasp.postprocess import (
    BoxPostProcessor,
    GraspPostProcessor,
    VerifierPostProcessor,
    box_pixels,
)
from vlgrasp.langgrasp.text_cache import TextFeatureCache

if TYPE_CHECKING:
    from vlgrasp.langgrasp.normalise import SentenceNormaliser


def object_rows(batch: dict) -> tuple[list[int], list[int]]:
    """(`rows`, `inverse`): the first query about each referred object of a batch (one image
    and one true box) and, for every query, the position of its object's row in `rows`."""
    keys = [(image, tuple(box)) for image, box in zip(batch["image_index"].tolist(),
                                                       batch["boxes"].tolist(), strict=True)]
    first: dict[tuple, int] = {}
    for i, key in enumerate(keys):
        first.setdefault(key, i)
    rows = sorted(first.values())
    position = {q: j for j, q in enumerate(rows)}
    return rows, [position[first[key]] for key in keys]


@torch.no_grad()
def answer(module, batch: dict, boxes: torch.Tensor | None = None, grasps: bool = True,
           need_attention: bool = False, keep_maps: bool = False) -> dict:
    """The one query path of a module (see the module docstring) on a collated batch.

    `batch` holds `images` (B, 3, H, W), `sentences` (Q), `image_index` (Q,) and `depth`
    (B, 1, H, W) normalised or None (`vlgrasp.data.datamodules.QueryCollator`,
    `vlgrasp.data.query_batch.rgb_batch`).  Without `boxes` the sentences are grounded (and
    the boxes refined, when the model has a refiner): the result has `out` (the grounding
    outputs: `pred_boxes` (Q, 4) normalised cxcywh, attention, `grid`) and `box_xywh`
    (Q, 4) px clamped to the image, and `peak_mass` (Q,) (`vlgrasp.langgrasp.confidence`).
    With `boxes` (Q, 4) normalised cxcywh the grounding is
    skipped (only `depth` and `image_index` are read): grasps in given boxes.  With depth and
    `grasps`, `grasps` is a (N, 6) tensor (x, y, θ, w, h, quality) per query, best first —
    the decoder's maps in each box, decoded by `module.grasp_post` and re-angled by
    `module.verify_post` — and, with `keep_maps`, `maps` the decoder's (Q, 1, H, W) maps.
    Every grasp lies inside its query's box (`box_pixels`: the `box_xywh` reported) and, when
    the batch holds a `region` (B, 1, H, W) bool (e.g. a workspace mask), inside it; a query
    with no peak there has no grasp (a (0, 6) tensor).  With a `module.normaliser`, the
    sentences are read through it first and `normalised` holds each one's `Normalised` (the
    text the model read, the rewritten words' lexicon paths, the words nothing knows).
    """
    result = {}
    if boxes is None:
        normaliser = getattr(module, "normaliser", None)
        if normaliser is not None:
            result["normalised"] = [normaliser(s) for s in batch["sentences"]]
            batch = {**batch, "sentences": [n.text for n in result["normalised"]]}
        out = module.ground(batch, need_attention)
        H, W = batch["images"].shape[-2:]
        sizes = torch.tensor([[W, H]] * len(out["pred_boxes"]), device=module.device)
        result["box_xywh"] = module.box_post(out["pred_boxes"].float(), sizes)  # (Q, 4)
        result["peak_mass"] = peak_mass(out["box_attention"], out["grid"])  # (Q,)
        result["out"] = out
        boxes = out["pred_boxes"].float()
    if grasps and batch["depth"] is not None:
        depth = batch["depth"][batch["image_index"]]  # (Q, 1, H, W)
        maps = module.net.grasp(depth, boxes)
        region = box_pixels(boxes, depth.shape[-2], depth.shape[-1])  # (Q, 1, H, W)
        if batch.get("region") is not None:
            region = region & batch["region"][batch["image_index"]].to(region.device)
        peaks = module.grasp_post(maps["quality"], maps["cos2"], maps["sin2"], maps["width"],
                                  region)
        result["grasps"] = module.verify_post(depth, boxes, peaks)
        if keep_maps:
            result["maps"] = maps
    return result


@torch.no_grad()
def evaluate_batch(module, batch: dict, grasps: bool = True, need_attention: bool = False
                   ) -> dict:
    """Predicted boxes `box_xywh` (Q, 4) px, their `peak_mass` (Q,), the grounding outputs
    `out` and, with depth and `grasps`, grasps (lists of (N, 6)) in the ground-truth box
    (`grasps_gt_box`) and in the predicted box (`grasps_pred_box`), for a collated batch
    with true `boxes` (Q, 4): `answer` on the sentences and on the true boxes."""
    res = answer(module, batch, grasps=grasps, need_attention=need_attention)
    result = {"box_xywh": res["box_xywh"], "out": res["out"], "peak_mass": res["peak_mass"]}
    if "normalised" in res:
        result["normalised"] = res["normalised"]
    if "grasps" in res:
        # The true box is the same for every sentence about one object: decode it once.
        rows, inverse = object_rows(batch)
        objects = {"depth": batch["depth"], "image_index": batch["image_index"][rows]}
        once = answer(module, objects, boxes=batch["boxes"][rows])["grasps"]
        result["grasps_gt_box"] = [once[j] for j in inverse]
        result["grasps_pred_box"] = res["grasps"]
    return result


class QueryModel(nn.Module):
    """A trained `LanguageGrasp` with its post-processors and grounding confidence: what
    `answer` runs, with no Lightning (the state dict is the `LanguageGraspModule`'s:
    `net.*`).

    Args:
        net: the model.
        text_cache: frozen-BERT features kept per sentence (a frozen text branch only), or
            None: BERT runs on every call.
        confidence: the grounding confidence of the checkpoint (None: uncalibrated).
        normalise: read each sentence into the generator's words before the model does
            (`vlgrasp.langgrasp.normalise`); False: the sentences as typed.
        normaliser: the normaliser to use (None: `build_normaliser()`, the package's
            lexicon with WordNet, loaded once per process); unused without `normalise`.
    """

    def __init__(self, net: LanguageGrasp, text_cache: TextFeatureCache | None = None,
                 confidence: GroundingConfidence | None = None, normalise: bool = True,
                 normaliser: SentenceNormaliser | None = None):
        super().__init__()
        self.net = net
        self.text_cache = text_cache
        if normalise and normaliser is None:
            from vlgrasp.langgrasp.normalise import build_normaliser
            normaliser = build_normaliser()
        self.normaliser = normaliser if normalise else None
        self.box_post = BoxPostProcessor()
        self.grasp_post = GraspPostProcessor()
        self.verify_post = VerifierPostProcessor(net.grasp_verifier)
        self.confidence = confidence or GroundingConfidence()

    @property
    def device(self) -> torch.device:
        return self.net.device

    def ground(self, batch: dict, need_attention: bool = False) -> dict:
        """`LanguageGrasp.ground` on a collated batch (`answer`'s `batch`)."""
        return self.net.ground(batch["images"], batch["sentences"], batch["image_index"],
                               batch.get("depth"), need_attention, self.text_cache)

    def evaluate_batch(self, batch: dict, grasps: bool = True,
                       need_attention: bool = False) -> dict:
        """`evaluate_batch` of this model (see there)."""
        return evaluate_batch(self, batch, grasps, need_attention)
