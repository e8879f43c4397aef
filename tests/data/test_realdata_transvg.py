"""The released TransVG / ReSC split indices (``../shared/realdata/transvg``) through
``PthIndexDataset``: entry counts as published, and entries read back exactly.

The reader loads with ``torch.load(weights_only=True)``. The tests check it against the raw files
loaded independently and just as safely: a ``pickle.Unpickler`` that resolves only the numeric
numpy reconstructors (and ``_codecs.encode``, which numpy's protocol-2 pickles use for the array
bytes) and refuses every other class, walking torch's legacy serialisation (magic number,
protocol, system info, the object, the storage keys) itself.
"""

from __future__ import annotations

import codecs
import functools
import pickle

import numpy as np
import pytest
from numpy._core import multiarray
from realdata_paths import realdata

from vlgrasp.data.datasets.pth_index import PthIndexDataset, load_index

LEGACY_MAGIC = 0x1950A86A20F9469CFC6C  # torch.save's legacy (non-zip) format
SAFE = {("numpy.core.multiarray", "_reconstruct"): multiarray._reconstruct,
        ("numpy._core.multiarray", "_reconstruct"): multiarray._reconstruct,
        ("numpy.core.multiarray", "scalar"): multiarray.scalar,
        ("numpy._core.multiarray", "scalar"): multiarray.scalar,
        ("numpy", "ndarray"): np.ndarray, ("numpy", "dtype"): np.dtype,
        ("_codecs", "encode"): codecs.encode}

# Published sizes of the splits (RefCOCO / RefCOCO+ UNC, RefCOCOg UMD, ReferItGame as TransVG
# splits it, Flickr30K Entities): (dataset, split_by, split, TransVG file) → entries.
PUBLISHED = {("refcoco", "unc", "val", "unc/unc_val.pth"): 10834,
             ("refcoco", "unc", "testA", "unc/unc_testA.pth"): 5657,
             ("refcoco", "unc", "testB", "unc/unc_testB.pth"): 5095,
             ("refcoco+", "unc", "val", "unc+/unc+_val.pth"): 10758,
             ("refcoco+", "unc", "testA", "unc+/unc+_testA.pth"): 5726,
             ("refcoco+", "unc", "testB", "unc+/unc+_testB.pth"): 4889,
             ("refcocog", "umd", "val", "gref_umd/gref_umd_val.pth"): 4896,
             ("referit", None, "val", "referit/referit_val.pth"): 5842,
             ("flickr30k", None, "val", "flickr/flickr_val.pth"): 14433,
             ("flickr30k", None, "test", "flickr/flickr_test.pth"): 14481}
CORNER_BOXES = ("referit", "flickr30k")  # TransVG's pull_item keeps these boxes as x1y1x2y2


class NumericUnpickler(pickle.Unpickler):
    """Resolves only ``SAFE``; no tensor storages are expected in an index."""

    def find_class(self, module, name):
        try:
            return SAFE[(module, name)]
        except KeyError:
            raise pickle.UnpicklingError(f"refused global {module}.{name}") from None

    def persistent_load(self, pid):
        raise pickle.UnpicklingError(f"unexpected tensor storage {pid!r}")


@functools.cache
def raw_index(path) -> list:
    """The object a legacy ``torch.save`` file holds, read with :class:`NumericUnpickler`."""
    with open(path, "rb") as f:
        assert NumericUnpickler(f).load() == LEGACY_MAGIC, f"{path}: not torch's legacy format"
        NumericUnpickler(f).load()  # protocol version
        NumericUnpickler(f).load()  # system info
        obj = NumericUnpickler(f).load()
        assert NumericUnpickler(f).load() == [], f"{path}: holds tensor storages"
    return obj


def raw_fields(entry, dataset: str) -> tuple[str, list[float], str]:
    """(image file, stored box, phrase) of a raw entry, as TransVG's ``pull_item`` unpacks it."""
    if dataset == "flickr30k":
        img_file, bbox, phrase = entry
    else:
        img_file, _, bbox, phrase, _ = entry
    return img_file, [float(v) for v in np.asarray(bbox).reshape(4)], phrase


def transvg_xyxy(bbox, dataset: str) -> list[int]:
    """TransVG's ``pull_item`` box: cast to int, then x2 = x + w for the refcoco family."""
    box = np.array(bbox, dtype=int)
    if dataset not in CORNER_BOXES:
        box[2], box[3] = box[0] + box[2], box[1] + box[3]
    return box.tolist()


def picked(n: int) -> list[int]:
    """The entries checked one by one: both ends, the middle, and a seeded handful."""
    rng = np.random.default_rng(0)
    return sorted({0, 1, n // 2, n - 1, *rng.integers(0, n, 5).tolist()})


@functools.cache
def dataset(key: tuple, box_protocol: str) -> PthIndexDataset:
    name, split_by, split, _ = key
    return PthIndexDataset(realdata("transvg").parent / "no-images", name, split_by, split,
                           index_root=realdata("transvg"), box_protocol=box_protocol,
                           check_images=False)


@pytest.mark.parametrize("key", list(PUBLISHED), ids=lambda k: k[3])
def test_entry_count_is_the_published_one(key):
    raw = raw_index(realdata("transvg") / key[3])
    ds = dataset(key, "exact")
    assert len(ds) == len(raw) == PUBLISHED[key]


@pytest.mark.parametrize("key", list(PUBLISHED), ids=lambda k: k[3])
def test_entries_read_back_exactly(key):
    raw = raw_index(realdata("transvg") / key[3])
    ds = dataset(key, "exact")
    for i in picked(len(raw)):
        img_file, bbox, phrase = raw_fields(raw[i], key[0])
        sample = ds[i]
        assert sample["image_id"] == img_file and sample["sentence"] == phrase
        assert sample["image_path"].endswith("/" + img_file)
        x, y, w, h = sample["box_xywh"].tolist()
        if key[0] in CORNER_BOXES:  # x2 = x1 + (x2 - x1) up to one rounding of the sum
            np.testing.assert_allclose([x, y, x + w, y + h], bbox, rtol=0, atol=1e-9)
        else:
            assert [x, y, w, h] == bbox
    assert [s["image_id"] for s in ds.samples] == [raw_fields(e, key[0])[0] for e in raw]
    assert [s["sentence"] for s in ds.samples] == [raw_fields(e, key[0])[2] for e in raw]


# One index per box layout: refcoco family (xywh, five fields), ReferIt, Flickr30K (corners).
LAYOUTS = [k for k in PUBLISHED if k[3] in ("unc/unc_val.pth", "referit/referit_val.pth",
                                            "flickr/flickr_val.pth")]


@pytest.mark.parametrize("key", LAYOUTS, ids=lambda k: k[3])
def test_transvg_boxes_are_pull_items(key):
    """The default box protocol gives the integer corners TransVG scores against."""
    raw = raw_index(realdata("transvg") / key[3])
    ds = dataset(key, "transvg")
    for i in picked(len(raw)):
        x, y, w, h = ds[i]["box_xywh"].tolist()
        assert [x, y, x + w, y + h] == transvg_xyxy(raw_fields(raw[i], key[0])[1], key[0])


def test_referit_boxes_are_corners():
    """Every ReferIt box has x2 > x1 and y2 > y1: the corner reading the reader applies."""
    raw = raw_index(realdata("transvg") / "referit" / "referit_val.pth")
    boxes = np.array([raw_fields(e, "referit")[1] for e in raw])  # (N, 4)
    assert (boxes[:, 2] > boxes[:, 0]).all() and (boxes[:, 3] > boxes[:, 1]).all()


@pytest.mark.parametrize("folder", ["unc", "unc+", "gref", "gref_umd", "referit", "flickr"])
def test_corpus_is_refused_as_a_vocabulary(folder):
    path = realdata("transvg") / folder / "corpus.pth"
    with pytest.raises(pickle.UnpicklingError, match="utils.word_utils.Corpus"):
        raw_index(path)  # independently: a class, not a list of entries
    with pytest.raises(ValueError) as err:
        load_index(path)
    message = str(err.value)
    assert "utils.word_utils.Corpus" in message and "vocabulary" in message
    assert f"{folder}_<split>.pth" in message and "\x1b" not in message


def test_cli_counts_an_index_without_images(capsys):
    from vlgrasp.data.datasets import __main__ as datasets_command

    root = realdata("transvg")
    raw = raw_index(root / "unc" / "unc_testB.pth")
    argv = ["transvg", "--index-root", str(root), "--dataset", "refcoco", "--split", "testB",
            "--show", "1"]
    assert datasets_command.main(argv) == 0
    out = capsys.readouterr().out
    assert f"unc_testB.pth: {len(raw)} entries, {len({e[0] for e in raw})} images" in out
    assert repr(raw_fields(raw[0], "refcoco")[2]) in out
    # RefCOCOg's google split ships only its vocabulary here: a one-line error naming the file.
    argv = ["transvg", "--index-root", str(root), "--dataset", "refcocog", "--split-by", "google"]
    assert datasets_command.main(argv) == 1
    assert "gref_val.pth not found" in capsys.readouterr().err
