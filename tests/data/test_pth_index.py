"""TransVG / ReSC ``<ds>_<split>.pth`` indices: parity with the refer and Entities loaders,
the box conventions (xywh for the refcoco family, x1y1x2y2 for flickr), safe loading."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers import make_fixtures

from vlgrasp.data.datamodules import SceneQueryDataset, load_queries
from vlgrasp.data.datasets.flickr30k import Flickr30kDataset
from vlgrasp.data.datasets.pth_index import PthIndexDataset, index_name, index_path, write_index
from vlgrasp.data.datasets.refcoco import REAL_IMAGE_DIR

COMBOS = [(d, s, split) for (d, s), splits in make_fixtures.BENCHMARK_SPLITS.items()
          for split in splits]


class Opaque:
    """Stands for any class a malicious index could name."""


@pytest.fixture
def indexed(refer_benchmarks) -> Path:
    root, written = refer_benchmarks
    refs = {k: v for k, v in written.items() if isinstance(k, tuple)}
    make_fixtures.write_pth_indices(root, refs, written["instances"])
    return root


def _key(sample: dict) -> tuple:
    return sample["image_path"], tuple(sample["box_xywh"]), sample["sentence"]


@pytest.mark.parametrize(("dataset", "split_by", "split"), COMBOS)
def test_pth_samples_equal_refer_samples(indexed, dataset, split_by, split):
    native = load_queries(indexed, dataset, split_by, split)
    pth = load_queries(indexed, dataset, split_by, split, source="pth")
    assert isinstance(pth, PthIndexDataset) and len(pth) == len(native) > 0
    assert [_key(s) for s in pth] == [_key(s) for s in native]
    assert set(native[0]) <= set(pth[0]) | {"caption"}
    assert pth[0]["grasps"].shape == (0, 5) and pth[0]["depth_path"] is None


def test_index_names_and_paths():
    assert [index_name(*k) for k in (("refcoco", "unc"), ("refcoco+", "unc"),
                                     ("refcocog", "umd"), ("refcocog", "google"),
                                     ("flickr30k", "whatever"))] == [
        "unc", "unc+", "gref_umd", "gref", "flickr"]
    assert index_path("/r", "unc+", "testB") == Path("/r/unc+/unc+_testB.pth")
    with pytest.raises(ValueError, match=r"no TransVG index for dataset 'refcoco\+' split by "
                                         r"'umd'; known: refcoco/unc"):
        index_name("refcoco+", "umd")


def test_flickr_index_boxes_are_corners(flickr30k_root, tmp_path):
    entities = Flickr30kDataset(flickr30k_root, "test")
    written = make_fixtures.write_pth_indices(tmp_path, {}, {"images": [], "annotations": []},
                                              entities.samples)
    (entries,) = written.values()
    assert entries[0][1] == [2.0, 1.0, 19.0, 14.0]  # x1, y1, x2, y2 on disk
    pth = PthIndexDataset(flickr30k_root, "flickr30k", None, "test", index_root=tmp_path)
    assert [_key(s) for s in pth] == [_key(s) for s in entities]


def test_transvg_image_layout_and_explicit_roots(indexed, tmp_path):
    shutil.move(indexed / "images", indexed / "other" / "images")
    ds = PthIndexDataset(indexed, "refcoco", "unc", "testA")
    assert Path(ds[0]["image_path"]).parent == indexed / "other" / REAL_IMAGE_DIR
    shutil.move(indexed / "unc", tmp_path / "unc")
    ds = SceneQueryDataset(indexed, "refcoco", "unc", "testA", source="pth",
                           index_root=tmp_path)
    assert ds[0]["image"].shape[0] == 3 and len(ds[0]["queries"]) == 1


def test_missing_index_and_images_are_named(indexed):
    with pytest.raises(FileNotFoundError, match=r"gref_val\.pth not found in .*refer/gref "
                                                r"\(expected <index_root>/<ds>/<ds>_<split>"):
        (indexed / "gref" / "gref_val.pth").unlink()
        PthIndexDataset(indexed, "refcocog", "google", "val")
    with pytest.raises(ValueError, match=r"unknown split 'test' for the 'gref' index"):
        PthIndexDataset(indexed, "refcocog", "google", "test")
    (indexed / REAL_IMAGE_DIR / "COCO_train2014_000000000025.jpg").unlink()
    with pytest.raises(FileNotFoundError, match=r"unc_val\.pth: entry #0: image "
                                                r"'COCO_train2014_000000000025\.jpg' not found"):
        PthIndexDataset(indexed, "refcoco", "unc", "val")
    shutil.rmtree(indexed / "images")
    with pytest.raises(FileNotFoundError, match=r"image folder not found; looked for "
                                                r".*other/images.* and .*refer/images/mscoco"):
        PthIndexDataset(indexed, "refcoco", "unc", "val")


def test_objects_in_an_index_are_refused(tmp_path):
    path = tmp_path / "unc" / "unc_val.pth"
    path.parent.mkdir()
    torch.save([("a.jpg", None, [0, 0, 1, 1], "x", Opaque())], path)
    with pytest.raises(ValueError, match=r"unc_val\.pth: not a loadable TransVG index "
                                         r"\(weights_only"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)
    path.write_bytes(b"PK\x03\x04 truncated")
    with pytest.raises(ValueError, match=r"unc_val\.pth: not a loadable TransVG index"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)
    write_index(path, {"not": "a list"})
    with pytest.raises(ValueError, match="expected a list of tuples, got dict"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)


@pytest.mark.parametrize(("entry", "message"), [
    (("a.jpg", [0, 0, 1, 1], "x"), "expected a 5-tuple, got tuple of length 3"),
    (("a.jpg", None, [0, 0, 1], "x", []), "bbox must be 4 numbers"),
    (("a.jpg", None, [0, 0, 0, 1], "x", []), "empty bbox"),
    (("a.jpg", None, [0, 0, 2, 1], 7, []), "img_file and phrase must be strings")])
def test_malformed_entries_name_file_and_entry(tmp_path, entry, message):
    good = ("a.jpg", None, torch.tensor([1.0, 2.0, 3.0, 4.0]), "ok", [])
    write_index(tmp_path / "unc" / "unc_val.pth", [good, entry])
    with pytest.raises(ValueError, match=rf"unc_val\.pth: entry #1: {message}"):
        PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)


def test_tensor_boxes_load(tmp_path):
    (tmp_path / "a.jpg").write_bytes(b"")
    write_index(tmp_path / "unc" / "unc_val.pth",
                [("a.jpg", None, torch.tensor([1.0, 2.0, 3.0, 4.0]), "ok", [("x", 1)])])
    ds = PthIndexDataset(tmp_path, "refcoco", "unc", "val", image_root=tmp_path)
    np.testing.assert_array_equal(ds[0]["box_xywh"], [1.0, 2.0, 3.0, 4.0])
    ds[0]["box_xywh"][0] = 9.0
    assert ds[0]["box_xywh"][0] == 1.0  # samples are copies
