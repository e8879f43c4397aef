"""Inference with a trained Language-Grasp checkpoint: image + depth + instruction → box, grasp.

`load_predictor(ckpt)` reads a Lightning checkpoint safely (`torch.load(weights_only=True)`:
the module stores its hyper-parameters as plain values), rebuilds the model from them and
returns a `Predictor`; `Predictor.predict(rgb, depth, text)` answers one query.  Used by
`vlgrasp predict`, the simulator's neural planner and the neural resolver.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch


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
    return module.eval()


class Predictor:
    """Answers single queries with a module in eval mode (bf16 autocast on request)."""

    def __init__(self, module, bf16: bool = False):
        self.module = module.eval()
        self.bf16 = bf16

    @torch.no_grad()
    def predict(self, rgb: np.ndarray, depth: np.ndarray | None, text: str,
                top_n: int = 1) -> dict:
        """`rgb` (H, W, 3) uint8, `depth` (H, W) float32 m or None, `text` the instruction.

        Returns `box` [x, y, w, h] px, `grasp` {x, y, theta, width, quality} (None without
        depth), `grasps` (top_n of them), `inpainted` depth pixels and `ms`.
        """
        from vlgrasp.data.query_batch import rgb_batch

        start = time.perf_counter()
        batch = rgb_batch(rgb, depth, [text])
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=self.bf16):
            out = self.module.ground(batch)
            H, W = rgb.shape[:2]
            box = self.module.box_post(out["pred_boxes"].float(), torch.tensor([[W, H]]))[0]
            result = {"box": [round(float(v), 2) for v in box], "grasp": None, "grasps": []}
            if depth is not None:
                grasps = self.module.grasps_in(batch["depth"], out["pred_boxes"].float())[0]
                result["grasps"] = [_grasp_dict(g) for g in grasps[:max(top_n, 1)].tolist()]
                result["grasp"] = result["grasps"][0] if result["grasps"] else None
        result["inpainted"] = int(batch["inpainted"])
        result["ms"] = round((time.perf_counter() - start) * 1000.0, 2)
        return result


def _grasp_dict(g: list[float]) -> dict:
    x, y, theta, w, _h, q = g[:6]
    return {"x": round(x, 2), "y": round(y, 2), "theta": round(theta, 4),
            "width": round(w, 2), "quality": round(q, 4)}


def load_predictor(ckpt: str | Path, bf16: bool = False) -> Predictor:
    """A `Predictor` for a checkpoint file (see `load_module`)."""
    return Predictor(load_module(ckpt), bf16=bf16)
