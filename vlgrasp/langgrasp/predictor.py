"""Inference with a trained Language-Grasp checkpoint: image + depth + instruction → box, grasp.

`load_predictor(ckpt)` reads a Lightning checkpoint safely, with no Lightning
(`vlgrasp.langgrasp.checkpoint.load_module`: `torch.load(weights_only=True)`, the model built
from its hyper-parameters) and returns a `Predictor`; `Predictor.predict(rgb, depth, text)`
answers one query and `Predictor.grasps_in_box` grasps in a given box, both through the one
query path `vlgrasp.langgrasp.query.answer`.  Used by `vlgrasp predict`, the simulator's neural
and DCG planners and the neural resolver.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from vlgrasp.langgrasp.checkpoint import CONFIDENCE_KEY, CheckpointError, load_module
from vlgrasp.langgrasp.confidence import GroundingConfidence
from vlgrasp.langgrasp.query import QueryModel, answer

# Where callers have always found them: the query path and the checkpoint reader.
__all__ = ["CONFIDENCE_KEY", "CheckpointError", "Predictor", "QueryModel", "answer",
           "load_module", "load_predictor"]


class Predictor:
    """Answers single queries with a `QueryModel` (or anything `answer` runs) in eval mode
    (bf16 autocast on request)."""

    def __init__(self, module: QueryModel, bf16: bool = False):
        self.module = module.eval()
        self.bf16 = bf16
        self.confidence = getattr(module, "confidence", None) or GroundingConfidence()

    @torch.no_grad()
    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, text: str,
                top_n: int = 1) -> dict:
        """`rgb` (H, W, 3) uint8, `depth` (H, W) float32 m or None, `text` the instruction.

        Returns `box` [x, y, w, h] px, `confidence` in [0, 1] and `confident` (with
        `peak_mass`, `known_words`, `unknown_words`, `calibrated`: see
        `vlgrasp.langgrasp.confidence`), `grasp` {x, y, theta, width, quality} (None without
        depth), `grasps` (top_n of them), `inpainted` depth pixels and `ms`.
        """
        from vlgrasp.data.query_batch import rgb_batch

        start = time.perf_counter()
        batch = rgb_batch(rgb, depth, [text])
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            res = answer(self.module, batch)
            box = res["box_xywh"][0]
            result = {"box": [round(float(v), 2) for v in box],
                      **self.confidence(text, float(res["peak_mass"][0])),
                      "grasp": None, "grasps": []}
            if depth is not None:
                grasps = res["grasps"][0]
                result["grasps"] = [_grasp_dict(g) for g in grasps[:max(top_n, 1)].tolist()]
                result["grasp"] = result["grasps"][0] if result["grasps"] else None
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


def load_predictor(ckpt: str | Path, bf16: bool = False) -> Predictor:
    """A `Predictor` for a checkpoint file (see `load_module`)."""
    return Predictor(load_module(ckpt), bf16=bf16)
