"""Every annotated object of an image, and the per-token labels they give the visual branch.

Language-Grasp starts its visual branch from a DETR trained to detect COCO objects, so its visual
tokens already know what and where the objects are before any sentence is seen.  Trained from
scratch, ours gets that knowledge from an auxiliary dense loss instead (`TokenAttributeHead`): each
visual token is labelled with the category (and, where the layout records them, the colour and size)
of the object it lies on, from every object of the image, not only the referred one.

An object row is `(x, y, w, h, category, color, size)`: the COCO box in pixels, then class
indices, −1 where unknown.  Categories are indexed by the sorted category ids of
`instances.json`; colours and sizes by the world schema's vocabulary (docs/design.md).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

COLORS = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")
SIZES = ("small", "large")
IGNORE = -100  # cross-entropy's ignore_index


class ObjectTable:
    """`objects(image_id, world_path)` → (M, 7) float rows of one image's annotated objects.

    Built from a loaded refer layout (`vlgrasp.data.datasets.refcoco.Refer`); the colour and size
    come from the image's world file (the synthetic layout) and are −1 without one.  Each image's
    rows are built (and its world file read) once; callers get a copy.
    """

    def __init__(self, refer):
        self.category_ids = sorted(refer.categories)
        self._index = {c: i for i, c in enumerate(self.category_ids)}
        self._by_image: dict = {}
        self._rows: dict = {}
        for ann in refer.annotations.values():
            self._by_image.setdefault(ann["image_id"], []).append(ann)

    @property
    def num_categories(self) -> int:
        return len(self.category_ids)

    def objects(self, image_id, world_path: str | None = None) -> np.ndarray:
        if image_id not in self._rows:
            self._rows[image_id] = self._build(image_id, world_path)
        return self._rows[image_id].copy()

    def _build(self, image_id, world_path: str | None) -> np.ndarray:
        world = _world_objects(world_path)
        rows = []
        for ann in self._by_image.get(image_id, []):
            attrs = world.get(ann.get("object_id"), {})
            rows.append([*np.asarray(ann["bbox"], dtype=np.float64).reshape(4),
                         self._index[ann["category_id"]], _vocab(COLORS, attrs.get("color")),
                         _vocab(SIZES, attrs.get("size"))])
        return np.asarray(rows, dtype=np.float64).reshape(-1, 7)


def _vocab(words: tuple[str, ...], word) -> int:
    return words.index(word) if word in words else -1


def _world_objects(world_path: str | None) -> dict:
    if world_path is None or not Path(world_path).is_file():
        return {}
    try:
        world = json.loads(Path(world_path).read_text())
        return {o["id"]: o for o in world["objects"]}
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{world_path}: not a vlgrasp.world/1 file ({err})") from None


def token_labels(objects: np.ndarray, grid: tuple[int, int], size: tuple[int, int],
                 num_categories: int) -> np.ndarray:
    """Per-token labels (3, Hz·Wz) int64 — category, colour, size — of one image.

    A token (a cell of the Hz×Wz grid over an image of `size` = (H, W) px) lies on an object
    when its cell centre is inside the object's box, or when the box centre is in the cell (so a
    small object still gets a token); the smallest such object wins.  A token on no object is
    category `num_categories` (background) and IGNORE for colour and size.
    """
    Hz, Wz = grid
    H, W = size
    ys = (np.arange(Hz) + 0.5) * H / Hz
    xs = (np.arange(Wz) + 0.5) * W / Wz
    cy, cx = np.meshgrid(ys, xs, indexing="ij")  # (Hz, Wz) cell centres, px
    labels = np.full((3, Hz, Wz), IGNORE, dtype=np.int64)
    labels[0] = num_categories
    # Paint the largest first so that smaller objects overwrite them.
    for x, y, w, h, *attrs in sorted(objects, key=lambda o: -o[2] * o[3]):
        inside = (cx >= x) & (cx <= x + w) & (cy >= y) & (cy <= y + h)
        row = min(int((y + h / 2) * Hz / H), Hz - 1)
        col = min(int((x + w / 2) * Wz / W), Wz - 1)
        inside[max(row, 0), max(col, 0)] = True
        for k, value in enumerate(attrs):
            labels[k][inside] = int(value) if value >= 0 else IGNORE
    return labels.reshape(3, Hz * Wz)
