"""A contact sheet of a generated dataset, read back through the RefCOCO loader.

Each tile is one referring expression: the image, the referred box (green), the object's grasp
rectangles (red, jaws yellow) and the sentence — a look at what the loaders hand a model.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlgrasp.data.datasets.image_io import write_rgb
from vlgrasp.data.datasets.refcoco import ReferDataset
from vlgrasp.data.synthetic.export import DATASET, SPLIT_BY
from vlgrasp.data.visualize import caption, contact_sheet, draw_box, draw_grasps


def write_preview(out: Path, path: Path, per_split: int = 2,
                  splits=("train", "testA", "testB", "novel")) -> Path | None:
    """Write `path` (PNG) with `per_split` expressions from each split; None if no refs."""
    tiles = []
    for split in splits:
        ds = ReferDataset(out / "refcoco", DATASET, SPLIT_BY, split)
        step = max(1, len(ds) // max(per_split, 1))
        for i in list(range(0, len(ds), step))[:per_split]:
            s = ds.load_sample(i)
            img = draw_grasps(draw_box(s["image"], s["box_xywh"]), s["grasps"][:6])
            img = np.kron(img, np.ones((2, 2, 1), dtype=np.uint8))  # 2× for legibility
            tiles.append(caption(img, [f"[{split}] {s['sentence']}"]))
    if not tiles:
        return None
    write_rgb(path, contact_sheet(tiles, columns=4))
    return path
