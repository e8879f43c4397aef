"""Training data for Language-Grasp: RefCOCO-layout splits grouped by image.

An item is one image (RGB, depth) with all the queries that refer into it (sentence, referred
box, the referred object's grasp rectangles).  The collate function samples up to
`queries_per_image` queries per image, so a batch holds B images and Q queries and the visual
branch runs once per image.  Images are decoded once and kept in memory (the synthetic splits
are a few hundred MB at most).
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from vlgrasp.data.image_io import read_depth, read_rgb
from vlgrasp.data.refcoco import ReferDataset
from vlgrasp.data.transforms import depth_to_tensor, rgb_to_tensor
from vlgrasp.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh


def box_to_model(box_xywh, width: int, height: int) -> np.ndarray:
    """COCO [x, y, w, h] px → normalised (cx, cy, w, h)."""
    return normalize_cxcywh(xyxy_to_cxcywh(xywh_to_xyxy(box_xywh)), width, height)


class SceneQueryDataset(Dataset):
    """Images of one split with their queries; `self[i]` is a dict:
    `image` (3, H, W), `depth` (1, H, W) or None, `queries`: list of dicts with `sentence`,
    `box` (4,) normalised cxcywh, `box_xywh`, `grasps` (N, 5) px, `ref_id`, `sent_id`.
    """

    def __init__(self, data_root: str | Path, dataset: str = "synthetic", split_by: str = "unc",
                 split: str = "train", image_root: str | Path | None = None):
        self.refer = ReferDataset(data_root, dataset, split_by, split, image_root)
        groups: OrderedDict[int, list[dict]] = OrderedDict()
        for i in range(len(self.refer)):
            s = self.refer[i]
            groups.setdefault(s["image_id"], []).append(s)
        self.groups = list(groups.values())
        self._cache: dict[int, tuple] = {}
        self.inpainted = 0

    def __len__(self) -> int:
        return len(self.groups)

    def _pixels(self, i: int):
        if i not in self._cache:
            first = self.groups[i][0]
            image = rgb_to_tensor(read_rgb(first["image_path"]))
            depth = None
            if first["depth_path"] is not None:
                depth, n_bad = depth_to_tensor(read_depth(first["depth_path"]))
                self.inpainted += n_bad
            self._cache[i] = (image, depth)
        return self._cache[i]

    def __getitem__(self, i: int) -> dict:
        image, depth = self._pixels(i)
        queries = [{"sentence": s["sentence"], "box_xywh": s["box_xywh"],
                    "box": box_to_model(s["box_xywh"], s["width"], s["height"]),
                    "grasps": s["grasps"], "ref_id": s["ref_id"], "sent_id": s["sent_id"]}
                   for s in self.groups[i]]
        first = self.groups[i][0]
        return {"image": image, "depth": depth, "queries": queries,
                "image_id": first["image_id"], "image_path": first["image_path"],
                "depth_path": first["depth_path"]}


class QueryCollator:
    """Batch images and (a sample of) their queries; `queries_per_image` None keeps all.

    Output: `images` (B, 3, H, W), `depth` (B, 1, H, W) or None, `sentences` list (Q),
    `image_index` (Q,) long, `boxes` (Q, 4), `box_xywh` (Q, 4), `grasps` list of (N, 5) arrays,
    `ref_ids`, `sent_ids`, `image_ids`.
    """

    def __init__(self, queries_per_image: int | None = None, seed: int = 0):
        self.queries_per_image = queries_per_image
        self.rng = np.random.default_rng(seed)

    def _pick(self, queries: list[dict]) -> list[dict]:
        k = self.queries_per_image
        if k is None or len(queries) <= k:
            return queries
        return [queries[j] for j in sorted(self.rng.choice(len(queries), k, replace=False))]

    def __call__(self, items: list[dict]) -> dict:
        picked = [self._pick(it["queries"]) for it in items]
        flat = [q for qs in picked for q in qs]
        has_depth = all(it["depth"] is not None for it in items)
        return {
            "images": torch.stack([it["image"] for it in items]),
            "depth": torch.stack([it["depth"] for it in items]) if has_depth else None,
            "sentences": [q["sentence"] for q in flat],
            "image_index": torch.tensor([b for b, qs in enumerate(picked) for _ in qs]),
            "boxes": torch.tensor(np.stack([q["box"] for q in flat]), dtype=torch.float32),
            "box_xywh": torch.tensor(np.stack([q["box_xywh"] for q in flat]),
                                     dtype=torch.float32),
            "grasps": [q["grasps"] for q in flat],
            "ref_ids": [q["ref_id"] for q in flat],
            "sent_ids": [q["sent_id"] for q in flat],
            "image_ids": [it["image_id"] for it in items],
            "image_paths": [it["image_path"] for it in items],
            "depth_paths": [it["depth_path"] for it in items],
        }


class ReferDataModule(L.LightningDataModule):
    """RefCOCO-layout data (the synthetic export or a real refer download).

    Args:
        data_root: folder holding `<dataset>/refs(<split_by>).p` and `<dataset>/instances.json`.
        dataset: `synthetic`, `refcoco`, `refcoco+` or `refcocog`.
        split_by: `unc`, `umd` or `google`.
        train_split / val_split / test_split: split names of the dataset.
        batch_images: images per batch; queries_per_image: sentences sampled per image in
            training (all of them in validation and test).
        num_workers: DataLoader workers (0 keeps the decoded-image cache in this process).
    """

    def __init__(self, data_root: str = "data/generated/demo/refcoco",
                 dataset: str = "synthetic", split_by: str = "unc", train_split: str = "train",
                 val_split: str = "val", test_split: str = "testA", batch_images: int = 8,
                 queries_per_image: int = 4, eval_batch_images: int = 8, num_workers: int = 0,
                 seed: int = 0):
        super().__init__()
        self.save_hyperparameters()
        self._sets: dict[str, SceneQueryDataset] = {}

    def split(self, name: str) -> SceneQueryDataset:
        if name not in self._sets:
            h = self.hparams
            self._sets[name] = SceneQueryDataset(h.data_root, h.dataset, h.split_by, name)
        return self._sets[name]

    def _loader(self, name: str, train: bool) -> DataLoader:
        h = self.hparams
        collate = QueryCollator(h.queries_per_image if train else None, h.seed)
        return DataLoader(self.split(name), batch_size=h.batch_images if train else
                          h.eval_batch_images, shuffle=train, collate_fn=collate,
                          num_workers=h.num_workers, persistent_workers=h.num_workers > 0)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.train_split, True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.val_split, False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.test_split, False)
