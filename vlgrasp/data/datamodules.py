"""Training data for Language-Grasp: grounding splits grouped by image.

Queries come from one of three sources (`load_queries`): the refer layout of RefCOCO /
RefCOCO+ / RefCOCOg and the synthetic export (`source="native"`), the Flickr30K Entities
layout (`dataset="flickr30k"`, `source="native"`), or TransVG / ReSC `<ds>_<split>.pth`
indices of any of them (`source="pth"`).

An item is one image (RGB, depth) with all the queries that refer into it (sentence, referred
box, the referred object's grasp rectangles).  The collate function samples up to
`queries_per_image` queries per image, so a batch holds B images and Q queries and the visual
branch runs once per image.  Images of different sizes (COCO, Flickr) are padded at the bottom
and right to the batch's largest, rounded up to a multiple of `PAD_MULTIPLE` (zeros, i.e. the
mean colour and the median depth after normalisation): pixel coordinates are unchanged, so
boxes and grasps stay in the file's pixels and normalised boxes are taken relative to the
padded size.  Images are decoded once and kept
in memory (the synthetic splits are a few hundred MB at most).
"""

from __future__ import annotations

from collections import OrderedDict
from pathlib import Path

import lightning as L
import numpy as np
import torch
from torch.utils.data import DataLoader, Dataset

from vlgrasp.core.distributed import evaluation_sampler
from vlgrasp.core.geometry import normalize_cxcywh, xywh_to_xyxy, xyxy_to_cxcywh
from vlgrasp.data.datasets.flickr30k import Flickr30kDataset
from vlgrasp.data.datasets.image_io import read_depth, read_rgb
from vlgrasp.data.datasets.pth_index import PthIndexDataset
from vlgrasp.data.datasets.refcoco import ReferDataset
from vlgrasp.data.lexicon_augment import LexiconAugment, build_lexicon_augment
from vlgrasp.data.mirror import mirror_item
from vlgrasp.data.scene_objects import ObjectTable
from vlgrasp.data.text_augment import TextAugment
from vlgrasp.data.transforms import depth_to_tensor, rgb_to_tensor

SOURCES = ("native", "pth")
PAD_MULTIPLE = 32  # the backbone's stride; the grasp decoder needs multiples of 16


def box_to_model(box_xywh, width: int, height: int) -> np.ndarray:
    """COCO [x, y, w, h] px → normalised (cx, cy, w, h)."""
    return normalize_cxcywh(xyxy_to_cxcywh(xywh_to_xyxy(box_xywh)), width, height)


def load_queries(data_root, dataset: str = "synthetic", split_by: str = "unc",
                 split: str = "train", image_root=None, source: str = "native",
                 index_root=None):
    """The per-query samples of one split (the dicts `ReferDataset` documents).

    `source="native"`: refer files (`refcoco`, `refcoco+`, `refcocog`, `synthetic`) or the
    Flickr30K Entities files (`flickr30k`, `split_by` ignored); `source="pth"`: TransVG
    indices under `index_root` (default `data_root`). ValueError for an unknown source;
    the loaders raise FileNotFoundError naming what is missing and where it was looked for.
    """
    if source == "pth":
        return PthIndexDataset(data_root, dataset, split_by, split, index_root, image_root)
    if source != "native":
        raise ValueError(f"unknown source {source!r}; known: {', '.join(SOURCES)}")
    if dataset == "flickr30k":
        return Flickr30kDataset(data_root, split, image_root)
    return ReferDataset(data_root, dataset, split_by, split, image_root)


class SceneQueryDataset(Dataset):
    """Images of one split with their queries; `self[i]` is a dict:
    `image` (3, H, W), `depth` (1, H, W) or None, `queries`: list of dicts with `sentence`,
    `box` (4,) normalised cxcywh (by this image's size), `box_xywh`, `grasps` (N, 5) px,
    `ref_id`, `sent_id`, `category` (the referred object's name, or None); `objects` (M, 7)
    every annotated object of the image (a refer layout; None otherwise, see
    `vlgrasp.data.scene_objects`). The other arguments are those of
    `load_queries`; `self.refer` is its result. `cache_images` keeps decoded images in memory
    (off for COCO-sized splits, whose tensors would not fit). An image whose size differs from
    the width / height its annotation records is a ValueError naming the file.
    """

    def __init__(self, data_root: str | Path, dataset: str = "synthetic", split_by: str = "unc",
                 split: str = "train", image_root: str | Path | None = None,
                 source: str = "native", index_root: str | Path | None = None,
                 cache_images: bool = True):
        self.refer = load_queries(data_root, dataset, split_by, split, image_root, source,
                                  index_root)
        groups: OrderedDict[int, list[dict]] = OrderedDict()
        for i in range(len(self.refer)):
            s = self.refer[i]
            groups.setdefault(s["image_id"], []).append(s)
        self.groups = list(groups.values())
        self.cache_images = cache_images
        # Every annotated object per image (refer layouts only), for the attribute head.
        self.objects = (ObjectTable(self.refer.refer) if isinstance(self.refer, ReferDataset)
                        else None)
        self._cache: dict[int, tuple] = {}
        self._counted: set[int] = set()
        self.inpainted = 0

    def __len__(self) -> int:
        return len(self.groups)

    def _decode(self, i: int) -> tuple:
        first = self.groups[i][0]
        rgb = read_rgb(first["image_path"])
        _check_size(first, rgb.shape[:2])
        depth = None
        if first["depth_path"] is not None:
            depth, n_bad = depth_to_tensor(read_depth(first["depth_path"]))
            if i not in self._counted:  # each image's inpainting counted once
                self._counted.add(i)
                self.inpainted += n_bad
        return rgb_to_tensor(rgb), depth

    def _pixels(self, i: int):
        if i in self._cache:
            return self._cache[i]
        pixels = self._decode(i)
        if self.cache_images:
            self._cache[i] = pixels
        return pixels

    def __getitem__(self, i: int) -> dict:
        image, depth = self._pixels(i)
        height, width = image.shape[-2:]
        queries = [{"sentence": s["sentence"], "box_xywh": s["box_xywh"],
                    "box": box_to_model(s["box_xywh"], width, height),
                    "grasps": s["grasps"], "ref_id": s["ref_id"], "sent_id": s["sent_id"],
                    "category": s.get("category")}
                   for s in self.groups[i]]
        first = self.groups[i][0]
        objects = (None if self.objects is None else
                   self.objects.objects(first["image_id"], first.get("world_path")))
        return {"image": image, "depth": depth, "queries": queries, "objects": objects,
                "image_id": first["image_id"], "image_path": first["image_path"],
                "depth_path": first["depth_path"]}


def _check_size(sample: dict, shape: tuple[int, int]) -> None:
    recorded = (sample.get("height"), sample.get("width"))
    if None not in recorded and tuple(recorded) != tuple(shape):
        raise ValueError(f"{sample['image_path']}: image is {shape[1]}x{shape[0]}, its "
                         f"annotation says {recorded[1]}x{recorded[0]}")


def _round_up(n: int, multiple: int) -> int:
    return -(-n // multiple) * multiple


def pad_stack(tensors: list[torch.Tensor], multiple: int = PAD_MULTIPLE) -> torch.Tensor:
    """(C, H_i, W_i) tensors → (B, C, H, W), zero-padded at the bottom and right; H and W are
    the largest H_i and W_i rounded up to a multiple of `multiple`."""
    H = _round_up(max(t.shape[-2] for t in tensors), multiple)
    W = _round_up(max(t.shape[-1] for t in tensors), multiple)
    out = tensors[0].new_zeros((len(tensors), tensors[0].shape[0], H, W))
    for b, t in enumerate(tensors):
        out[b, :, :t.shape[-2], :t.shape[-1]] = t
    return out


class QueryCollator:
    """Batch images and (a sample of) their queries; `queries_per_image` None keeps all.

    Output: `images` (B, 3, H, W) (padded, see the module docstring), `depth` (B, 1, H, W) or
    None, `sentences` list (Q), `image_index` (Q,) long, `boxes` (Q, 4) normalised by the
    padded (W, H), `box_xywh` (Q, 4) px, `grasps` list of (N, 5) arrays, `ref_ids`,
    `sent_ids`, `categories` (Q names or None), `image_ids`.  With `mirror_prob` > 0 each
    image is mirrored, its sentences' left/right swapped (`vlgrasp.data.mirror`), with that
    probability; a `text_augment` (`vlgrasp.data.text_augment.TextAugment`) rewrites each
    sentence after that.
    """

    def __init__(self, queries_per_image: int | None = None, seed: int = 0,
                 mirror_prob: float = 0.0, text_augment: TextAugment | None = None):
        if not 0.0 <= mirror_prob <= 1.0:
            raise ValueError(f"mirror_prob must be in [0, 1], got {mirror_prob}")
        self.queries_per_image = queries_per_image
        self.mirror_prob = mirror_prob
        self.text_augment = text_augment if text_augment and text_augment.active else None
        self.rng = np.random.default_rng(seed)

    def _pick(self, queries: list[dict]) -> list[dict]:
        k = self.queries_per_image
        if k is None or len(queries) <= k:
            return queries
        return [queries[j] for j in sorted(self.rng.choice(len(queries), k, replace=False))]

    def __call__(self, items: list[dict]) -> dict:
        if self.mirror_prob > 0:
            items = [mirror_item(it) if self.rng.random() < self.mirror_prob else it
                     for it in items]
        picked = [self._pick(it["queries"]) for it in items]
        flat = [q for qs in picked for q in qs]
        sentences = [q["sentence"] for q in flat]
        if self.text_augment is not None:
            sentences = [self.text_augment(t, self.rng) for t in sentences]
        has_depth = all(it["depth"] is not None for it in items)
        images = pad_stack([it["image"] for it in items])
        height, width = images.shape[-2:]
        return {
            "images": images,
            "depth": pad_stack([it["depth"] for it in items]) if has_depth else None,
            "sentences": sentences,
            "image_index": torch.tensor([b for b, qs in enumerate(picked) for _ in qs]),
            "boxes": torch.tensor(np.stack([box_to_model(q["box_xywh"], width, height)
                                            for q in flat]), dtype=torch.float32),
            "box_xywh": torch.tensor(np.stack([q["box_xywh"] for q in flat]),
                                     dtype=torch.float32),
            "grasps": [q["grasps"] for q in flat],
            "ref_ids": [q["ref_id"] for q in flat],
            "sent_ids": [q["sent_id"] for q in flat],
            "categories": [q.get("category") for q in flat],
            "image_ids": [it["image_id"] for it in items],
            "objects": [it.get("objects") for it in items],
            "image_paths": [it["image_path"] for it in items],
            "depth_paths": [it["depth_path"] for it in items],
        }


class ReferDataModule(L.LightningDataModule):
    """Grounding data: the synthetic export, a refer download, Flickr30K Entities, or
    TransVG indices of these.

    Args:
        data_root: folder holding `<dataset>/refs(<split_by>).p` and `<dataset>/instances.json`
            (refer layout), or `Annotations/`, `Sentences/`, `flickr30k-images/` and
            `<split>.txt` (flickr30k), or the images of the `pth` source.
        dataset: `synthetic`, `refcoco`, `refcoco+`, `refcocog` or `flickr30k`.
        split_by: `unc`, `umd` or `google` (ignored for flickr30k).
        source: `native` (the dataset's own files) or `pth` (TransVG / ReSC
            `<index_root>/<ds>/<ds>_<split>.pth` indices, `ds` one of unc, unc+, gref,
            gref_umd, flickr).
        index_root: folder of the `pth` indices (default: `data_root`).
        image_root: explicit image folder (default: the layout's own).
        train_split / val_split / test_split: split names of the dataset.
        batch_images: images per batch; queries_per_image: sentences sampled per image in
            training (all of them in validation and test).
        num_workers: DataLoader workers (0 keeps the decoded-image cache in this process).
        cache_images: keep decoded images in memory (turn off for COCO / Flickr splits).
        mirror_prob: probability of mirroring a training image with its sentences' sides
            (`vlgrasp.data.mirror`).
        text_word_dropout / text_synonym_prob: training sentences' word dropout and synonym
            swap probabilities (`vlgrasp.data.text_augment`; 0: off).
        lexicon_augment: probability that a training sentence has one catalogue word swapped
            for a WordNet lemma the lexicon places on the same symbol
            (`vlgrasp.data.lexicon_augment`), drawn per (seed, epoch, sentence id) when the
            batch reaches the module; 0: off (nothing is loaded).
    """

    def __init__(self, data_root: str = "data/generated/demo/refcoco",
                 dataset: str = "synthetic", split_by: str = "unc", train_split: str = "train",
                 val_split: str = "val", test_split: str = "testA", batch_images: int = 8,
                 queries_per_image: int = 4, eval_batch_images: int = 8, num_workers: int = 0,
                 seed: int = 0, source: str = "native", index_root: str | None = None,
                 image_root: str | None = None, cache_images: bool = True,
                 mirror_prob: float = 0.0, text_word_dropout: float = 0.0,
                 text_synonym_prob: float = 0.0, lexicon_augment: float = 0.0):
        super().__init__()
        TextAugment(text_word_dropout, text_synonym_prob)  # bad probabilities fail here
        if not 0.0 <= lexicon_augment <= 1.0:
            raise ValueError(f"lexicon_augment must be in [0, 1], got {lexicon_augment}")
        self.save_hyperparameters()
        self._sets: dict[str, SceneQueryDataset] = {}

    @property
    def lexicon_augment(self) -> LexiconAugment | None:
        """The training sentences' lexicon swap (None when `lexicon_augment` is 0)."""
        return build_lexicon_augment(float(self.hparams.get("lexicon_augment", 0.0)),
                                     int(self.hparams.seed))

    def sentence_variants(self, sentences: list[str]) -> list[str]:
        """Every sentence the lexicon swap may write for `sentences` (none when off): what a
        text-feature cache fills before the fit."""
        augment = self.lexicon_augment
        return [] if augment is None else augment.variants(sentences)

    def on_before_batch_transfer(self, batch, dataloader_idx: int):
        """Training batches: the lexicon swap on each sentence, seeded by (seed, epoch,
        sentence id) — here rather than in the collator because only the trainer knows the
        epoch, and workers would not see it change."""
        augment = self.lexicon_augment
        trainer = getattr(self, "trainer", None)
        if augment is None or trainer is None or not trainer.training:
            return batch
        epoch = int(trainer.current_epoch)
        batch["sentences"] = [augment(s, epoch, int(i))
                              for s, i in zip(batch["sentences"], batch["sent_ids"],
                                              strict=True)]
        return batch

    def split(self, name: str) -> SceneQueryDataset:
        if name not in self._sets:
            h = self.hparams
            self._sets[name] = SceneQueryDataset(h.data_root, h.dataset, h.split_by, name,
                                                 h.image_root, h.source, h.index_root,
                                                 h.cache_images)
        return self._sets[name]

    def _loader(self, name: str, train: bool) -> DataLoader:
        h = self.hparams
        augment = TextAugment(h.text_word_dropout, h.text_synonym_prob)
        collate = (QueryCollator(h.queries_per_image, h.seed, h.mirror_prob, augment) if train
                   else QueryCollator(None))
        data = self.split(name)
        # Training: Lightning swaps in its DistributedSampler under DDP.  Evaluation: disjoint
        # unpadded shards instead, so no image is scored twice (vlgrasp.core.distributed).
        sampler = None if train else evaluation_sampler(data)
        return DataLoader(data, batch_size=h.batch_images if train else h.eval_batch_images,
                          shuffle=train, sampler=sampler, collate_fn=collate,
                          num_workers=h.num_workers, persistent_workers=h.num_workers > 0)

    def train_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.train_split, True)

    def val_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.val_split, False)

    def test_dataloader(self) -> DataLoader:
        return self._loader(self.hparams.test_split, False)
