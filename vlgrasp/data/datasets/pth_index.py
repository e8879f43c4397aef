"""TransVG / ReSC pre-parsed grounding indices (``<ds>_<split>.pth``) as a sample source.

Each file is a ``torch.save``'d list of tuples, one per (image, phrase):

* refcoco (``unc``), refcoco+ (``unc+``), refcocog (``gref`` = google, ``gref_umd`` = umd):
  ``(img_file, mask_or_None, bbox, phrase, attri)`` with ``bbox`` COCO ``[x, y, w, h]`` px;
* ReferItGame (``referit``): ``(img_file, mask_file, bbox, phrase, attri)`` with ``bbox``
  ``[x1, y1, x2, y2]`` px;
* Flickr30K Entities (``flickr``): ``(img_file, bbox, phrase)`` with ``bbox``
  ``[x1, y1, x2, y2]`` px (TransVG's ``pull_item`` converts only the refcoco family's boxes).

Each folder also holds a ``corpus.pth``: TransVG's LSTM vocabulary (a pickled
``utils.word_utils.Corpus`` object), not an index; loading it is refused with an error that
says so.

Layout (TransVG's ``data/<ds>/`` folders placed under ``index_root``, which defaults to the
data root): ``<index_root>/<ds>/<ds>_<split>.pth``. Images are looked up under ``image_root``
or, in order, the TransVG ``ln_data`` and the refer / Entities layouts:
``<root>/other/images/mscoco/images/train2014/`` then ``<root>/images/mscoco/images/train2014/``
(refcoco family), ``<root>/referit/images/`` (ReferItGame), ``<root>/Flickr30k/flickr30k_images/``
then ``<root>/flickr30k-images/``. ``check_images=False`` reads an index without its images.

Files are read with ``torch.load(weights_only=True)``: plain lists, tuples, strings, numbers
and tensors load, and — because released indices hold boxes as numpy arrays or scalars, which
TransVG's plain ``torch.load`` reads — numeric numpy arrays, scalars and dtypes
(``NUMPY_SAFE_GLOBALS``, under both the numpy 1 ``numpy.core`` and the numpy 2 ``numpy._core``
names). Anything else (object arrays, any other class or function) is refused with an error
naming the file.

Box protocols (``box_protocol``): ``"transvg"`` (the default) casts the stored box to integers
as TransVG's ``pull_item`` does (``np.array(bbox, dtype=int)``: truncation toward zero) before
its corners are formed — ``x2 = int(x) + int(w)`` for the refcoco family, ``int(x2)`` for
flickr — so Acc@0.5 is scored against the boxes TransVG scores against; ``"exact"`` keeps the
stored float box (what the native refer / Entities loaders give). The two differ by under one
pixel per side, which moves the IoU of small boxes near the 0.5 edge.
"""

from __future__ import annotations

import io
import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import torch

from vlgrasp.core.io import atomic_write_bytes, safe_join

# (dataset, split_by) → TransVG's index name; flickr30k and referit have no split_by.
INDEX_NAMES = {("refcoco", "unc"): "unc", ("refcoco+", "unc"): "unc+",
               ("refcocog", "google"): "gref", ("refcocog", "umd"): "gref_umd",
               ("referit", None): "referit", ("flickr30k", None): "flickr"}
NO_SPLIT_BY = ("flickr30k", "referit")
INDEX_SPLITS = {"unc": ("train", "val", "testA", "testB"),
                "unc+": ("train", "val", "testA", "testB"),
                "gref": ("train", "val"), "gref_umd": ("train", "val", "test"),
                "referit": ("train", "val", "trainval", "test"),
                "flickr": ("train", "val", "test")}
CORNER_BOXES = ("referit", "flickr")  # indices whose boxes are x1y1x2y2 (pull_item's branch)
COCO_IMAGE_DIRS = (Path("other", "images", "mscoco", "images", "train2014"),
                   Path("images", "mscoco", "images", "train2014"))
FLICKR_IMAGE_DIRS = (Path("Flickr30k", "flickr30k_images"), Path("flickr30k-images"))
REFERIT_IMAGE_DIRS = (Path("referit", "images"),)
BOX_PROTOCOLS = ("transvg", "exact")
_REFUSED_GLOBAL = re.compile(r"Unsupported global: GLOBAL (\S+)")
_ANSI = re.compile(r"\x1b\[[0-9;]*m")


def _numpy_safe_globals() -> list:
    """What numeric numpy arrays and scalars unpickle through, and nothing more: the array and
    scalar reconstructors (also under the ``numpy.core`` name numpy 1 wrote), ``ndarray``,
    ``dtype`` and the dtype classes of booleans, integers and floats (no object dtype)."""
    from numpy._core import multiarray

    dtype_classes = sorted({type(np.dtype(code)) for code in "?bhilqBHILQefd"}, key=str)
    return [multiarray._reconstruct, multiarray.scalar,
            (multiarray._reconstruct, "numpy.core.multiarray._reconstruct"),
            (multiarray.scalar, "numpy.core.multiarray.scalar"),
            np.ndarray, np.dtype, *dtype_classes]


NUMPY_SAFE_GLOBALS = _numpy_safe_globals()


def index_name(dataset: str, split_by: str | None) -> str:
    """TransVG's name of ``dataset`` split by ``split_by`` (ignored for flickr30k and referit).

    Raises ValueError listing the known combinations.
    """
    key = (dataset, None if dataset in NO_SPLIT_BY else split_by)
    if key not in INDEX_NAMES:
        known = ", ".join(f"{d}/{s}" if s else d for d, s in INDEX_NAMES)
        raise ValueError(f"no TransVG index for dataset {dataset!r} split by {split_by!r}; "
                         f"known: {known}")
    return INDEX_NAMES[key]


def index_path(index_root, name: str, split: str) -> Path:
    """``<index_root>/<name>/<name>_<split>.pth``."""
    return Path(index_root, name, f"{name}_{split}.pth")


def load_index(path) -> list:
    """The entries of one ``.pth`` index, loaded with ``weights_only=True`` and the numeric numpy
    types of ``NUMPY_SAFE_GLOBALS`` allowed (for this load only).

    Raises FileNotFoundError naming the path and the expected layout, ValueError naming the file
    when torch refuses or cannot read it (the class it refused, and for ``corpus.pth`` that it
    is a vocabulary), or when it is not a list.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path.name} not found in {path.parent} (expected "
                                f"<index_root>/<ds>/<ds>_<split>.pth: {path})")
    try:
        with torch.serialization.safe_globals(NUMPY_SAFE_GLOBALS):
            entries = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # refused globals and corrupt streams alike: report, never run
        raise ValueError(f"{path}: not a loadable TransVG index ({_load_error(err)})"
                         f"{_corpus_hint(path)}") from None
    if not isinstance(entries, list):
        raise ValueError(f"{path}: expected a list of tuples, got {type(entries).__name__}")
    return entries


def _load_error(err: Exception) -> str:
    """The useful part of a refused load: the class torch would not unpickle, else the error's
    first line (torch's own messages carry terminal colour codes, dropped here)."""
    text = _ANSI.sub("", str(err))
    refused = _REFUSED_GLOBAL.search(text)
    if refused:
        return f"weights_only load refused the class {refused.group(1)}"
    first = text.strip().splitlines()[0] if text.strip() else ""
    return f"weights_only load: {type(err).__name__}: {first}"


def _corpus_hint(path: Path) -> str:
    if path.name != "corpus.pth":
        return ""
    return ("; corpus.pth is TransVG's LSTM vocabulary, not a split index: pass "
            f"{path.parent.name}_<split>.pth from the same folder")


def _box(value, where: str) -> np.ndarray:
    if isinstance(value, torch.Tensor):
        value = value.tolist()
    try:
        box = np.asarray(value, dtype=np.float64).reshape(4)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: bbox must be 4 numbers, got {value!r}") from None
    if not np.all(np.isfinite(box)):
        raise ValueError(f"{where}: bbox has a non-finite value {box.tolist()}")
    return box


def parse_entry(entry, name: str, where: str,
                box_protocol: str = "exact") -> tuple[str, np.ndarray, str]:
    """``(img_file, box_xywh, phrase)`` of one entry of the TransVG index ``name`` (``unc``,
    ``referit``, ``flickr``, ...); ValueError naming ``where``.

    ``box_protocol="transvg"`` truncates the stored numbers to integers before the corners
    are formed (TransVG's ``pull_item``); ``"exact"`` keeps them.
    """
    flickr = name == "flickr"
    size = 3 if flickr else 5
    if not isinstance(entry, (tuple, list)) or len(entry) != size:
        raise ValueError(f"{where}: expected a {size}-tuple, got {type(entry).__name__} "
                         f"of length {len(entry) if isinstance(entry, (tuple, list)) else '-'}")
    img_file, bbox, phrase = (entry[0], entry[1], entry[2]) if flickr else \
        (entry[0], entry[2], entry[3])
    if not isinstance(img_file, str) or not isinstance(phrase, str):
        raise ValueError(f"{where}: img_file and phrase must be strings")
    box = _box(bbox, where)
    if box_protocol == "transvg":
        box = np.trunc(box)  # numpy's int cast, as np.array(bbox, dtype=int) does
    if name in CORNER_BOXES:  # x1y1x2y2 → xywh
        box = np.array([box[0], box[1], box[2] - box[0], box[3] - box[1]])
    if box[2] <= 0 or box[3] <= 0:
        raise ValueError(f"{where}: empty bbox {box.tolist()} (xywh)")
    return img_file, box, phrase


def _image_dir(data_root: Path, image_root, name: str, required: bool = True) -> Path:
    """``image_root``, else the first existing TransVG / native image folder of index ``name``
    (with ``required=False`` and none existing: the first place looked at)."""
    if image_root is not None:
        return Path(image_root)
    dirs = {"flickr": FLICKR_IMAGE_DIRS, "referit": REFERIT_IMAGE_DIRS}.get(name, COCO_IMAGE_DIRS)
    candidates = [data_root / d for d in dirs]
    for folder in candidates:
        if folder.is_dir():
            return folder
    if not required:
        return candidates[0]
    raise FileNotFoundError("image folder not found; looked for "
                            + " and ".join(str(c) for c in candidates))


class PthIndexDataset(Sequence):
    """One sample per index entry, the same dicts as ``ReferDataset`` gives.

    ``self[i]``: ``image_path``, ``image_id`` (the image file name), ``ref_id`` / ``sent_id``
    (the entry's position), ``ann_id`` None, ``sentence`` (the phrase), ``box_xywh`` (4,),
    ``category`` None, ``width`` / ``height`` None (read from the image when needed),
    ``grasps`` (0, 5), ``object_id`` / ``depth_path`` / ``world_path`` None.
    Image files are checked to exist when the dataset is built, unless ``check_images`` is
    False (to read or count an index without its images). ``box_protocol``: see the module
    docstring (``"transvg"``, the default, or ``"exact"``).
    """

    def __init__(self, data_root, dataset: str, split_by: str | None = "unc",
                 split: str = "train", index_root=None, image_root=None,
                 box_protocol: str = "transvg", check_images: bool = True):
        if box_protocol not in BOX_PROTOCOLS:
            raise ValueError(f"box_protocol must be one of {', '.join(BOX_PROTOCOLS)}, "
                             f"got {box_protocol!r}")
        self.box_protocol = box_protocol
        name = index_name(dataset, split_by)
        if split not in INDEX_SPLITS[name]:
            raise ValueError(f"unknown split {split!r} for the {name!r} index; "
                             f"valid: {', '.join(INDEX_SPLITS[name])}")
        data_root = Path(data_root)
        self.path = index_path(data_root if index_root is None else index_root, name, split)
        entries = load_index(self.path)
        image_dir = _image_dir(data_root, image_root, name, required=check_images)
        self.samples = [self._sample(i, e, name, image_dir) for i, e in enumerate(entries)]
        if check_images:
            self._check_images(image_dir)

    def _sample(self, i: int, entry, name: str, image_dir: Path) -> dict:
        img_file, box, phrase = parse_entry(entry, name, f"{self.path}: entry #{i}",
                                            self.box_protocol)
        image_path = safe_join(image_dir, img_file)
        return {"image_path": str(image_path), "image_id": img_file, "ref_id": i, "ann_id": None,
                "sent_id": i, "sentence": phrase, "box_xywh": box, "category": None,
                "width": None, "height": None, "grasps": np.zeros((0, 5)), "object_id": None,
                "depth_path": None, "world_path": None}

    def _check_images(self, image_dir: Path) -> None:
        """FileNotFoundError naming the first entry whose image is missing (each image once)."""
        seen: set[str] = set()
        for i, sample in enumerate(self.samples):
            if sample["image_path"] in seen:
                continue
            if not Path(sample["image_path"]).is_file():
                raise FileNotFoundError(f"{self.path}: entry #{i}: image "
                                        f"{sample['image_id']!r} not found in {image_dir}")
            seen.add(sample["image_path"])

    def __len__(self) -> int:
        return len(self.samples)

    def __getitem__(self, i: int) -> dict:
        sample = self.samples[i]
        return {k: v.copy() if isinstance(v, np.ndarray) else v for k, v in sample.items()}


def write_index(path, entries: list[tuple]) -> Path:
    """``torch.save`` ``entries`` as given, atomically (the writer the test fixtures use)."""
    buffer = io.BytesIO()
    torch.save(entries, buffer)
    return atomic_write_bytes(path, buffer.getvalue())
