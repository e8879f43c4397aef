"""RefCOCO / RefCOCO+ / RefCOCOg (and the synthetic export) in the refer API's on-disk layout.

``<data_root>/<dataset>/refs(<split_by>).p`` is a pickle list of refs, each
``{ref_id, ann_id, image_id, category_id, split, file_name, sent_ids,
sentences: [{sent, raw, tokens, sent_id}]}``; ``<data_root>/<dataset>/instances.json`` holds the
COCO ``images`` / ``annotations`` (``bbox`` ``[x, y, w, h]`` px) / ``categories``. An annotation may
carry ``grasps`` (a list of ``[x, y, theta, w, h]`` in the package convention) and ``object_id``.

Images are looked up by the *image's* ``file_name`` (a ref's own ``file_name`` carries an
``_<ann_id>`` suffix in the released data and names no file): ``image_root`` when given, else
``<data_root>/images/<file_name>`` (synthetic layout), else
``<data_root>/images/mscoco/images/train2014/<file_name>`` (real layout). Depth and world files
exist in the synthetic layout only: ``<data_root>/depth/<stem>.tiff`` and
``<data_root>/worlds/<stem>.json``.
"""

from __future__ import annotations

import io
import json
import pickle
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_bytes, read_json, safe_join
from vlgrasp.core.pickle_safe import load_pickle
from vlgrasp.data.datasets.image_io import read_depth, read_rgb

SPLITS_BY_SPLIT_BY = {
    "unc": ("train", "val", "testA", "testB"),
    "umd": ("train", "val", "test"),
    "google": ("train", "val"),
}
SYNTHETIC_DATASET = "synthetic"
SYNTHETIC_SPLITS = ("train", "val", "testA", "testB", "novel")
REF_KEYS = ("ref_id", "ann_id", "image_id", "category_id", "split", "file_name", "sent_ids",
            "sentences")
SENTENCE_KEYS = ("sent", "raw", "tokens", "sent_id")
REAL_IMAGE_DIR = Path("images", "mscoco", "images", "train2014")


@dataclass(frozen=True)
class Refer:
    """The loaded annotation files: refs in file order and id-keyed COCO tables."""

    refs: list[dict]
    images: dict[int, dict]
    annotations: dict[int, dict]
    categories: dict[int, dict]
    refs_path: Path
    instances_path: Path


def refer_paths(data_root, dataset: str, split_by: str) -> tuple[Path, Path]:
    """``(refs(<split_by>).p, instances.json)`` paths of one dataset under ``data_root``."""
    folder = Path(data_root, dataset)
    return folder / f"refs({split_by}).p", folder / "instances.json"


def valid_splits(dataset: str, split_by: str) -> tuple[str, ...]:
    """Split names of ``dataset`` split by ``split_by``; ValueError for an unknown ``split_by``."""
    if dataset == SYNTHETIC_DATASET:
        return SYNTHETIC_SPLITS
    if split_by not in SPLITS_BY_SPLIT_BY:
        raise ValueError(f"unknown split_by {split_by!r} for {dataset!r}; "
                         f"known: {', '.join(SPLITS_BY_SPLIT_BY)}")
    return SPLITS_BY_SPLIT_BY[split_by]


def _plain(value, where: str):
    """``value`` as plain Python containers and scalars (numpy scalars/arrays converted).

    Raises TypeError naming ``where`` for anything else, so the written pickle never holds an
    object the restricted reader would refuse.
    """
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), where)
    if isinstance(value, np.generic):
        return value.item()
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, dict):
        return {_plain(k, where): _plain(v, where) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v, where) for v in value]
    raise TypeError(f"{where}: cannot store a {type(value).__name__} ({value!r})")


def _index(rows, key: str, path: Path) -> dict[int, dict]:
    """``{row["id"]: row}`` for the ``key`` table of instances.json; ValueError when malformed."""
    if not isinstance(rows, list) or not all(isinstance(r, dict) and "id" in r for r in rows):
        raise ValueError(f"{path}: {key!r} must be a list of objects with an 'id'")
    return {r["id"]: r for r in rows}


def _check_ref(ref, position: int, refer: Refer) -> None:
    """Raise ValueError naming the refs file and ref_id when ``ref`` is malformed or dangling."""
    where = f"{refer.refs_path}: ref #{position}"
    if not isinstance(ref, dict):
        raise ValueError(f"{where} is a {type(ref).__name__}, not a dict")
    missing = [k for k in REF_KEYS if k not in ref]
    if missing:
        raise ValueError(f"{where} (ref_id {ref.get('ref_id')!r}) lacks keys {missing}")
    where = f"{refer.refs_path}: ref_id {ref['ref_id']!r}"
    for key, table, name in (("ann_id", refer.annotations, "annotations"),
                             ("image_id", refer.images, "images"),
                             ("category_id", refer.categories, "categories")):
        if ref[key] not in table:
            raise ValueError(f"{where}: {key} {ref[key]!r} is not in the {name} of "
                             f"{refer.instances_path}")
    for sent in ref["sentences"]:
        if not isinstance(sent, dict) or any(k not in sent for k in SENTENCE_KEYS):
            raise ValueError(f"{where}: a sentence lacks one of {list(SENTENCE_KEYS)}")


def _check_refer(refer: Refer) -> None:
    if not isinstance(refer.refs, list):
        raise ValueError(f"{refer.refs_path}: expected a list of refs, "
                         f"got {type(refer.refs).__name__}")
    for position, ref in enumerate(refer.refs):
        _check_ref(ref, position, refer)


def _tables(instances, path: Path) -> tuple[dict, dict, dict]:
    if not isinstance(instances, dict):
        raise ValueError(f"{path}: expected a JSON object with images/annotations/categories")
    missing = [k for k in ("images", "annotations", "categories") if k not in instances]
    if missing:
        raise ValueError(f"{path}: lacks {missing}")
    return tuple(_index(instances[k], k, path) for k in ("images", "annotations", "categories"))


def write_refer_dataset(data_root, dataset: str, split_by: str, refs: list[dict],
                        instances: dict) -> tuple[Path, Path]:
    """Write ``refs(<split_by>).p`` (pickle protocol 2) and ``instances.json``; return both paths.

    Both writes are atomic and their bytes depend on the values only (pickle memoisation is
    off, JSON keys sorted and compact). Refs and instances are validated like ``load_refer``
    first, so nothing unreadable is written.
    """
    refs_path, instances_path = refer_paths(data_root, dataset, split_by)
    refs = _plain(refs, str(refs_path))
    instances = _plain(instances, str(instances_path))
    _check_refer(Refer(refs, *_tables(instances, instances_path), refs_path, instances_path))
    buffer = io.BytesIO()
    pickler = pickle.Pickler(buffer, protocol=2)
    pickler.fast = True  # no memo: equal values give equal bytes whatever their identity
    pickler.dump(refs)
    text = json.dumps(instances, separators=(",", ":"), sort_keys=True, ensure_ascii=False,
                      allow_nan=False)
    atomic_write_bytes(instances_path, (text + "\n").encode("utf-8"))
    atomic_write_bytes(refs_path, buffer.getvalue())
    return refs_path, instances_path


def _layout_hint(folder: Path, data_root: Path, split_by: str) -> str:
    """What is there instead, when that explains a miss: a root one level too deep, another
    dataset's folders, another split_by's refs file."""
    if folder.is_dir():
        other = sorted(p.name for p in folder.glob("refs(*).p"))
        return f"; {folder} holds {other}" if other else ""
    if not data_root.is_dir():
        return f"; {data_root} does not exist"
    if (data_root / f"refs({split_by}).p").is_file():
        return f"; {data_root} itself holds refs({split_by}).p: pass its parent as the root"
    present = sorted(p.name for p in data_root.iterdir() if p.is_dir())
    return f"; {data_root} holds {present or 'no folders'}"


def _missing_message(path: Path, data_root, dataset: str, split_by: str) -> str:
    """``"<name> not found in <folder> (expected <root>/<dataset>/<name>: <path>)<hint>"``."""
    expected = ("<root>/<dataset>/refs(<split_by>).p" if path.suffix == ".p"
                else "<root>/<dataset>/instances.json")
    return (f"{path.name} not found in {path.parent} (expected {expected}: {path})"
            f"{_layout_hint(path.parent, Path(data_root), split_by)}")


def load_refer(data_root, dataset: str, split_by: str) -> Refer:
    """Read and cross-check one dataset's refs and instances.

    Raises FileNotFoundError naming a missing file, ValueError naming the file (and ref_id) for
    a malformed or refused pickle, malformed JSON, or a ref whose ann/image/category id is absent.
    """
    refs_path, instances_path = refer_paths(data_root, dataset, split_by)
    for path in (refs_path, instances_path):
        if not path.is_file():
            raise FileNotFoundError(_missing_message(path, data_root, dataset, split_by))
    refs = load_pickle(refs_path)
    instances = read_json(instances_path)
    refer = Refer(refs, *_tables(instances, instances_path), refs_path, instances_path)
    _check_refer(refer)
    return refer


def _grasps(annotation: dict, path: Path) -> np.ndarray:
    """The annotation's ``grasps`` as float (N, 5); (0, 5) when absent."""
    grasps = np.asarray(annotation.get("grasps", []), dtype=np.float64)
    if grasps.size == 0:
        return np.zeros((0, 5))
    if grasps.ndim != 2 or grasps.shape[1] != 5:
        raise ValueError(f"{path}: annotation {annotation['id']!r}: grasps must be a list of "
                         f"[x, y, theta, w, h], got shape {grasps.shape}")
    return grasps


class ReferDataset(Sequence):
    """One sample per (ref, sentence) of one split; torch-free, index-able.

    ``self[i]`` is a dict: ``image_path`` (str), ``image_id``, ``ref_id``, ``ann_id``,
    ``sent_id``, ``sentence``, ``box_xywh`` (float (4,)), ``category`` (name), ``width``,
    ``height``, ``grasps`` (float (N, 5), package convention), ``object_id`` (None when absent),
    ``depth_path`` / ``world_path`` (str, or None when the layout has no ``depth/`` / ``worlds/``).
    ``load_sample(i)`` adds ``image`` (RGB uint8) and, when there is a depth path, ``depth``.
    """

    def __init__(self, data_root, dataset: str, split_by: str = "unc", split: str = "train",
                 image_root=None):
        splits = valid_splits(dataset, split_by)
        if split not in splits:
            raise ValueError(f"unknown split {split!r} for {dataset!r} split by {split_by!r}; "
                             f"valid: {', '.join(splits)}")
        self.data_root = Path(data_root)
        self.image_root = None if image_root is None else Path(image_root)
        self.refer = load_refer(data_root, dataset, split_by)
        self.refs = [r for r in self.refer.refs if r["split"] == split]
        self.samples = [s for r in self.refs for s in self._ref_samples(r)]

    def _image_path(self, file_name: str) -> Path:
        """Resolve an image's file by the lookup order of the module docstring."""
        if self.image_root is not None:
            candidates = [safe_join(self.image_root, file_name)]
        else:
            candidates = [safe_join(self.data_root / "images", file_name),
                          safe_join(self.data_root / REAL_IMAGE_DIR, file_name)]
        for path in candidates:
            if path.is_file():
                return path
        raise FileNotFoundError(f"image {file_name!r} not found; looked for "
                                + " and ".join(str(p) for p in candidates))

    def _side_path(self, folder: str, file_name: str, suffix: str) -> str | None:
        if not (self.data_root / folder).is_dir():
            return None
        return str(safe_join(self.data_root / folder, Path(file_name).stem + suffix))

    def _ref_samples(self, ref: dict) -> list[dict]:
        image = self.refer.images[ref["image_id"]]
        annotation = self.refer.annotations[ref["ann_id"]]
        file_name = image["file_name"]
        common = {
            "image_path": str(self._image_path(file_name)),
            "image_id": ref["image_id"],
            "ref_id": ref["ref_id"],
            "ann_id": ref["ann_id"],
            "box_xywh": np.asarray(annotation["bbox"], dtype=np.float64).reshape(4),
            "category": self.refer.categories[ref["category_id"]]["name"],
            "width": image["width"],
            "height": image["height"],
            "grasps": _grasps(annotation, self.refer.instances_path),
            "object_id": annotation.get("object_id"),
            "depth_path": self._side_path("depth", file_name, ".tiff"),
            "world_path": self._side_path("worlds", file_name, ".json"),
        }
        return [{**common, "sent_id": s["sent_id"], "sentence": s["sent"]}
                for s in ref["sentences"]]

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        sample = self.samples[i]
        return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in sample.items()}

    @property
    def image_ids(self) -> list:
        """Distinct image ids of the split, in first-seen order."""
        return list(dict.fromkeys(r["image_id"] for r in self.refs))

    def load_sample(self, i: int) -> dict:
        """``self[i]`` plus ``image`` and (when ``depth_path``) ``depth`` read from disk.

        Raises FileNotFoundError naming a missing depth file and ValueError when the image size
        differs from the ``width``/``height`` recorded in instances.json.
        """
        sample = self[i]
        image = read_rgb(sample["image_path"])
        if image.shape[:2] != (sample["height"], sample["width"]):
            raise ValueError(f"{sample['image_path']}: image is {image.shape[1]}x"
                             f"{image.shape[0]}, instances.json says "
                             f"{sample['width']}x{sample['height']}")
        sample["image"] = image
        if sample["depth_path"] is not None:
            if not Path(sample["depth_path"]).is_file():
                raise FileNotFoundError(f"{sample['depth_path']}: depth file missing")
            sample["depth"] = read_depth(sample["depth_path"])
        return sample
