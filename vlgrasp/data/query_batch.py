"""The query batch of raw arrays: one RGB(-D) image and its sentences in the layout of a collated
batch (`vlgrasp.data.datamodules.QueryCollator`), for the query path on a single observation."""

from __future__ import annotations

import numpy as np
import torch

from vlgrasp.data.transforms import check_pair, depth_to_tensor, rgb_to_tensor


def rgb_batch(rgb: np.ndarray, depth: np.ndarray | None, sentences: list[str]) -> dict:
    """A one-image batch for `module.evaluate_batch` from raw arrays; `inpainted` counts the
    depth pixels that had to be filled (0 without depth)."""
    batch = {"images": rgb_to_tensor(rgb)[None], "sentences": sentences,
             "image_index": torch.zeros(len(sentences), dtype=torch.long), "depth": None,
             "inpainted": 0}
    if depth is not None:
        check_pair(rgb, depth)
        d, batch["inpainted"] = depth_to_tensor(depth)
        batch["depth"] = d[None]
    return batch
