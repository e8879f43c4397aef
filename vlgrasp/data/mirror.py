"""Mirror augmentation of referring data: the image flipped left–right and the sentence's
left/right words swapped, so that image and sentence still pick out the same object.

Only the horizontal flip is safe for language: "front" and "back" are the image's rows as the
robot sees them, and a vertical flip would also have to swap "behind" with "in front of", which
are phrases, not words.  Everything else our expressions say (colours, types, sizes, "between",
"in the middle", ordinals counted from a side) is mirror-invariant once the side is swapped.
"""

from __future__ import annotations

import re

import numpy as np

from vlgrasp.data.grasp.augment import horizontal_flip, transform_rects

_SWAP = {"left": "right", "right": "left", "leftmost": "rightmost", "rightmost": "leftmost"}
_WORD = re.compile(r"\b(" + "|".join(_SWAP) + r")\b", re.IGNORECASE)


def mirror_sentence(text: str) -> str:
    """Swap the side words of `text`, keeping each word's capitalisation."""
    def swap(m: re.Match) -> str:
        word = m.group(0)
        new = _SWAP[word.lower()]
        return new.capitalize() if word[0].isupper() else new

    return _WORD.sub(swap, text)


def mirror_query(query: dict, width: int) -> dict:
    """One query of an image `width` px wide, mirrored: sentence, normalised cxcywh `box`,
    COCO `box_xywh` (pixel edges: x → W − x − w) and `grasps` (N, 5) (pixel centres:
    x → W − 1 − x, θ → −θ)."""
    box = np.array(query["box"], dtype=np.float64)
    box[0] = 1.0 - box[0]
    xywh = np.array(query["box_xywh"], dtype=np.float64)
    xywh[0] = width - xywh[0] - xywh[2]
    grasps = np.asarray(query["grasps"], dtype=np.float64).reshape(-1, 5)
    if len(grasps):
        grasps = transform_rects(grasps, horizontal_flip(width))
    return {**query, "sentence": mirror_sentence(query["sentence"]), "box": box,
            "box_xywh": xywh, "grasps": grasps}


def mirror_item(item: dict) -> dict:
    """An image item of `SceneQueryDataset` mirrored: `image` (3, H, W), `depth` (1, H, W) or
    None, its `objects` and every query.  The input is not modified."""
    width = item["image"].shape[-1]
    depth = item["depth"]
    objects = item.get("objects")
    if objects is not None:  # (M, 7) rows whose first four are a COCO box
        objects = objects.copy()
        objects[:, 0] = width - objects[:, 0] - objects[:, 2]
    return {**item, "image": item["image"].flip(-1), "objects": objects,
            "depth": None if depth is None else depth.flip(-1),
            "queries": [mirror_query(q, width) for q in item["queries"]]}
