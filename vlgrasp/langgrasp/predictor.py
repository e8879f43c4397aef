"""Inference with a trained Language-Grasp checkpoint: image + depth + instruction → box, grasp.

`load_predictor(ckpt)` reads a Lightning checkpoint safely, with no Lightning
(`vlgrasp.langgrasp.checkpoint.load_module`: `torch.load(weights_only=True)`, the model built
from its hyper-parameters) and returns a `Predictor`; `Predictor.predict(rgb, depth, text)`
answers one query and `Predictor.grasps_in_box` grasps in a given box, both through the one
query path `vlgrasp.langgrasp.query.answer`, its confidence with the type-presence factor
where the model has a catalogue attribute head (`confidence.AnswerTypes`).  Used by
`vlgrasp predict`, the simulator's neural and DCG planners and the neural resolver, so all of
them get the same confidence and refusal.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from vlgrasp.langgrasp.checkpoint import CONFIDENCE_KEY, CheckpointError, load_module
from vlgrasp.langgrasp.confidence import AnswerTypes, GroundingConfidence
from vlgrasp.langgrasp.query import QueryModel, answer

# Where callers have always found them: the query path and the checkpoint reader.
__all__ = ["CONFIDENCE_KEY", "CheckpointError", "Predictor", "QueryModel", "answer",
           "load_module", "load_predictor"]


class Predictor:
    """Answers single queries with a `QueryModel` (or anything `answer` runs) in eval mode
    (bf16 autocast on request).  `presence` False leaves the type-presence factor out of the
    confidence (the answers of before it existed, for comparison); it is out anyway where
    the model has no catalogue attribute head (`AnswerTypes.of`)."""

    def __init__(self, module: QueryModel, bf16: bool = False, presence: bool = True):
        self.module = module.eval()
        self.bf16 = bf16
        self.confidence = getattr(module, "confidence", None) or GroundingConfidence()
        self.types = AnswerTypes.of(self) if presence else None

    @torch.no_grad()
    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, text: str,
                top_n: int = 1, region: np.ndarray | None = None,
                digits: int | None = 2) -> dict:
        """`rgb` (H, W, 3) uint8, `depth` (H, W) float32 m or None, `text` the instruction,
        `region` (H, W) bool or None: where grasps may lie (e.g. the workspace).

        Returns `box` [x, y, w, h] px, `confidence` in [0, 1] and `confident` (with
        `peak_mass`, `known_words`, `unknown_words`, `calibrated` and, with `self.types`,
        `named_type` and `type_presence`: see `vlgrasp.langgrasp.confidence`; where the
        module normalises its sentences (`vlgrasp.langgrasp.normalise`), `lexicon` {word as
        typed: lexicon path} of the rewritten words, `model_sentence` what the model read
        and `unknown` the words nothing knows, which leave the answer unconfident), `refusal` (a
        sentence for people, only when unconfident for a known reason; the box and grasps
        stay, as the model's answer that is not trusted), `grasp` {x, y, theta, width,
        quality} (None without depth), `grasps` (top_n of them), all inside `box` (and
        `region`), `no_grasp` (None, or with depth a sentence saying that no grasp was found
        inside the box), `inpainted` depth pixels and `ms`.  Values are rounded to `digits`
        (None: not rounded).
        """
        from vlgrasp.data.query_batch import rgb_batch

        start = time.perf_counter()
        batch = rgb_batch(rgb, depth, [text])
        if region is not None:
            if region.shape != rgb.shape[:2]:
                raise ValueError(f"region is {region.shape[1]}x{region.shape[0]} but the image "
                                 f"is {rgb.shape[1]}x{rgb.shape[0]}: they must match")
            batch["region"] = torch.from_numpy(np.asarray(region, dtype=bool))[None, None]
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            res = answer(self.module, batch)
            box = [float(v) for v in res["box_xywh"][0]]
            # The attribute head at the unrounded box, so every caller's digits give one answer.
            probs = None if self.types is None else self.types(rgb, box)
            read = res["normalised"][0] if "normalised" in res else None
            said = text if read is None else read.text  # the words the model read
            unplaced = None if read is None else read.unknown
            result = {"box": box if digits is None else [round(v, digits) for v in box],
                      **self.confidence(said, float(res["peak_mass"][0]), probs, unplaced),
                      "grasp": None, "grasps": [], "no_grasp": None}
            if read is not None:
                result.update(lexicon=dict(read.lexicon), model_sentence=read.text)
            if depth is not None:
                grasps = res["grasps"][0]
                result["grasps"] = [_grasp_dict(g, digits)
                                    for g in grasps[:max(top_n, 1)].tolist()]
                result["grasp"] = result["grasps"][0] if result["grasps"] else None
                if not result["grasps"]:
                    where = " and the given region" if region is not None else ""
                    result["no_grasp"] = (f"no grasp found inside the box "
                                          f"{[round(v, 2) for v in box]}{where}")
        result["inpainted"] = int(batch["inpainted"])
        result["ms"] = round((time.perf_counter() - start) * 1000.0, 2)
        return result

    @torch.no_grad()
    def grasps_in_box(self, rgb: np.ndarray, depth: np.ndarray, box_xywh, top_n: int = 1
                      ) -> list[dict]:
        """The best `top_n` grasps {x, y, theta, width, quality} inside a given box [x, y, w,
        h] px of the (H, W) `depth` (m; `rgb` (H, W, 3) is checked against it, not read):
        the query path without grounding, for resolvers that choose the object themselves."""
        from vlgrasp.core.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh
        from vlgrasp.data.query_batch import rgb_batch

        batch = rgb_batch(rgb, depth, [""])
        H, W = depth.shape[:2]
        box = normalize_cxcywh(xyxy_to_cxcywh(xywh_to_xyxy(box_xywh)), W, H)
        boxes = torch.tensor(box, dtype=torch.float32)[None]  # (1, 4)
        grasps = answer(self.module, batch, boxes=boxes)["grasps"][0]
        return [_grasp_dict(g, digits=None) for g in grasps[:max(top_n, 1)].tolist()]


def _grasp_dict(g: list[float], digits: int | None = 2) -> dict:
    """A (x, y, θ, w, h, quality) row → the planners' grasp mapping, rounded (px to `digits`,
    angle and quality to `digits` + 2) unless `digits` is None."""
    x, y, theta, w, _h, q = g[:6]
    if digits is None:
        return {"x": x, "y": y, "theta": theta, "width": w, "quality": q}
    return {"x": round(x, digits), "y": round(y, digits), "theta": round(theta, digits + 2),
            "width": round(w, digits), "quality": round(q, digits + 2)}


def load_predictor(ckpt: str | Path, bf16: bool = False, presence: bool = True,
                   normalise: bool = True) -> Predictor:
    """A `Predictor` for a checkpoint file (see `load_module` and `Predictor`; `normalise`
    False: its sentences reach the model as typed)."""
    return Predictor(load_module(ckpt, normalise=normalise), bf16=bf16, presence=presence)
