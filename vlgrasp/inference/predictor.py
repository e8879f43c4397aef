"""Inference with a trained Language-Grasp checkpoint: image + depth + instruction → box, grasp.

`answer(module, batch)` is the one query path — ground → refine → grasp → decode → verify — that
validation, evaluation, the pictures, the grasp benchmarks, the `Predictor` and the simulator's
planners all run.  `load_predictor(ckpt)` reads a Lightning checkpoint safely
(`torch.load(weights_only=True)`: the module stores its hyper-parameters as plain values),
rebuilds the model from them and returns a `Predictor`; `Predictor.predict(rgb, depth, text)`
answers one query and `Predictor.grasps_in_box` grasps in a given box.  Used by `vlgrasp
predict`, the simulator's neural and DCG planners and the neural resolver.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from vlgrasp.inference.confidence import GroundingConfidence, peak_mass

CONFIDENCE_KEY = "grounding_confidence"  # the checkpoint entry LanguageGraspModule writes


class CheckpointError(ValueError):
    """A checkpoint file is missing, unreadable or not a Language-Grasp checkpoint."""


def load_module(ckpt: str | Path, map_location: str = "cpu"):
    """The `LanguageGraspModule` of a checkpoint, weights loaded, in eval mode."""
    from vlgrasp.lit.module import LanguageGraspModule

    path = Path(ckpt)
    if not path.is_file():
        raise CheckpointError(f"{path}: checkpoint not found")
    try:
        state = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as exc:  # unpickling errors of every kind: report, never execute
        raise CheckpointError(f"{path}: not a loadable checkpoint ({exc})") from None
    if not isinstance(state, dict) or "state_dict" not in state or \
            "hyper_parameters" not in state or "model" not in state["hyper_parameters"]:
        raise CheckpointError(f"{path}: not a Language-Grasp checkpoint "
                              "(no state_dict / hyper_parameters.model)")
    try:
        module = LanguageGraspModule(**state["hyper_parameters"])
    except (TypeError, ValueError) as exc:  # keys of another version, values out of range
        raise CheckpointError(f"{path}: its hyper_parameters describe a model this version "
                              f"cannot build ({exc})") from None
    missing, unexpected = module.load_state_dict(state["state_dict"], strict=False)
    if missing or unexpected:
        raise CheckpointError(f"{path}: weights do not fit the model it describes: "
                              f"missing {missing[:5]}, unexpected {unexpected[:5]}")
    module.confidence = GroundingConfidence.from_dict(state.get(CONFIDENCE_KEY))
    return module.eval()


@torch.no_grad()
def answer(module, batch: dict, boxes: torch.Tensor | None = None, grasps: bool = True,
           need_attention: bool = False, keep_maps: bool = False) -> dict:
    """The one query path of a `LanguageGraspModule` on a collated batch of queries.

    `batch` holds `images` (B, 3, H, W), `sentences` (Q), `image_index` (Q,) and `depth`
    (B, 1, H, W) normalised or None (`vlgrasp.data.datamodules.QueryCollator`,
    `vlgrasp.data.query_batch.rgb_batch`).  Without `boxes` the sentences are grounded (and
    the boxes refined, when the model has a refiner): the result has `out` (the grounding
    outputs: `pred_boxes` (Q, 4) normalised cxcywh, attention, `grid`) and `box_xywh`
    (Q, 4) px clamped to the image, and `peak_mass` (Q,) (`vlgrasp.inference.confidence`).
    With `boxes` (Q, 4) normalised cxcywh the grounding is
    skipped (only `depth` and `image_index` are read): grasps in given boxes.  With depth and
    `grasps`, `grasps` is a (N, 6) tensor (x, y, θ, w, h, quality) per query, best first —
    the decoder's maps in each box, decoded by `module.grasp_post` and re-angled by
    `module.verify_post` — and, with `keep_maps`, `maps` the decoder's (Q, 1, H, W) maps.
    """
    result = {}
    if boxes is None:
        out = module.ground(batch, need_attention)
        H, W = batch["images"].shape[-2:]
        sizes = torch.tensor([[W, H]] * len(out["pred_boxes"]), device=module.device)
        result["box_xywh"] = module.box_post(out["pred_boxes"].float(), sizes)
        result["peak_mass"] = peak_mass(out["box_attention"], out["grid"])  # (Q,)
        result["out"] = out
        boxes = out["pred_boxes"].float()
    if grasps and batch["depth"] is not None:
        depth = batch["depth"][batch["image_index"]]  # (Q, 1, H, W)
        maps = module.net.grasp(depth, boxes)
        peaks = module.grasp_post(maps["quality"], maps["cos2"], maps["sin2"], maps["width"])
        result["grasps"] = module.verify_post(depth, boxes, peaks)
        if keep_maps:
            result["maps"] = maps
    return result


class Predictor:
    """Answers single queries with a module in eval mode (bf16 autocast on request)."""

    def __init__(self, module, bf16: bool = False):
        self.module = module.eval()
        self.bf16 = bf16
        self.confidence = getattr(module, "confidence", None) or GroundingConfidence()

    @torch.no_grad()
    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, text: str,
                top_n: int = 1) -> dict:
        """`rgb` (H, W, 3) uint8, `depth` (H, W) float32 m or None, `text` the instruction.

        Returns `box` [x, y, w, h] px, `confidence` in [0, 1] and `confident` (with
        `peak_mass`, `known_words`, `unknown_words`, `calibrated`: see
        `vlgrasp.inference.confidence`), `grasp` {x, y, theta, width, quality} (None without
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
        from vlgrasp.data.query_batch import rgb_batch
        from vlgrasp.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh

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
