"""Training targets built from a collated batch's labels: the grasp decoder's maps, the grasp
verifier's candidates and their labels, and the attribute head's per-token labels."""

from __future__ import annotations

import numpy as np
import torch

from vlgrasp.data.grasp.candidates import candidate_targets, sample_candidates
from vlgrasp.data.grasp.maps import draw_grasp_maps
from vlgrasp.data.scene_objects import token_labels as object_token_labels


def grasp_targets(batch: dict, keep: list[int], device) -> dict:
    """Q / angle / width target maps (each (len(keep), 1, H, W) on `device`) of the queries
    `keep` (their objects' rectangles).

    Each rectangle is drawn with a jaw of at least half its opening — the post-processor's
    h = w / 2 habit (GR-ConvNet) — so that thin jaw labels (a 2 cm Panda finger is ~8 px
    here) still give the heads enough pixels to learn from.
    """
    H, W = batch["depth"].shape[-2:]
    maps = []
    for i in keep:
        rects = np.asarray(batch["grasps"][i], dtype=np.float64).reshape(-1, 5).copy()
        rects[:, 4] = np.maximum(rects[:, 4], rects[:, 3] / 2)
        maps.append(draw_grasp_maps(rects, (H, W)))
    return {k: torch.from_numpy(np.stack([m[k] for m in maps]))[:, None].to(device)
            for k in ("quality", "cos2", "sin2", "width")}


def verifier_candidates(batch: dict, rows: list[int], n: int, rng: np.random.Generator
                        ) -> dict:
    """`n` candidate grasps around the object of each query in `rows`
    (`vlgrasp.data.grasp.candidates`, drawn from `rng`) and their labels: `owner` (K,) the
    query of each candidate, `centres` (K, 2) px, `theta` (K,) rad, `valid` (K,) and
    `width` (K,) px (K = n · len(rows), query by query)."""
    H, W = batch["depth"].shape[-2:]
    centres, theta, valid, width, owner = [], [], [], [], []
    for i in rows:
        rects = np.asarray(batch["grasps"][i], dtype=np.float64).reshape(-1, 5)
        c, t = sample_candidates(rects, batch["boxes"][i].cpu().numpy(), H, W, n, rng)
        v, w = candidate_targets(c, t, rects)
        centres.append(c)
        theta.append(t)
        valid.append(v)
        width.append(w)
        owner += [i] * n
    return {"owner": torch.tensor(owner), "centres": torch.cat(centres),
            "theta": torch.cat(theta), "valid": torch.cat(valid), "width": torch.cat(width)}


def token_labels(batch: dict, grid: tuple[int, int], num_categories: int, device
                 ) -> torch.Tensor | None:
    """(B, 3, Hz·Wz) attribute-head labels on `device` from the batch's `objects` (category,
    colour, size of the object under each token; `num_categories` is the background class);
    None when the layout has no object table."""
    objects = batch.get("objects")
    if not objects or any(o is None for o in objects):
        return None
    size = tuple(batch["images"].shape[-2:])
    labels = [object_token_labels(o, grid, size, num_categories) for o in objects]
    return torch.from_numpy(np.stack(labels)).to(device)
