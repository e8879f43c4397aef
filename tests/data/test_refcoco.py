"""RefCOCO-layout files: write → read round trips, both image layouts, refused and corrupt input."""

from __future__ import annotations

import collections
import pickle
from pathlib import Path

import numpy as np
import pytest

from vlgrasp.core.pickle_safe import RestrictedUnpickler, load_pickle
from vlgrasp.data.datasets import __main__ as datasets_command
from vlgrasp.data.datasets import refcoco
from vlgrasp.data.datasets.refcoco import (
    ReferDataset,
    load_refer,
    valid_splits,
    write_refer_dataset,
)


def _refs_path(fx) -> Path:
    return refcoco.refer_paths(fx["root"], fx["dataset"], fx["split_by"])[0]


class Opaque:
    """Stands for any class a malicious pickle could name."""


def test_load_refer_round_trips_refs_and_tables(refcoco_synthetic):
    fx = refcoco_synthetic
    refer = load_refer(fx["root"], fx["dataset"], "unc")
    assert refer.refs == fx["refs"]
    assert set(refer.images) == {1, 2} and set(refer.annotations) == {11, 12, 21}
    assert refer.categories[2]["name"] == "mug"
    assert refer.annotations[12]["bbox"] == [15.5, 5.0, 9.0, 9.25]


def test_written_files_are_protocol_2_and_deterministic(refcoco_synthetic, tmp_path):
    fx = refcoco_synthetic
    refs_path, instances_path = refcoco.refer_paths(fx["root"], fx["dataset"], "unc")
    # A deep copy gives equal values with different object identities: bytes must not change.
    refs, instances = _copy_content(fx)
    other = write_refer_dataset(tmp_path / "again", fx["dataset"], "unc", refs, instances)
    assert refs_path.read_bytes()[:2] == b"\x80\x02"
    assert other[0].read_bytes() == refs_path.read_bytes()
    assert other[1].read_bytes() == instances_path.read_bytes()
    assert b": " not in instances_path.read_bytes()  # compact separators


def _copy_content(fx) -> tuple[list, dict]:
    return pickle.loads(pickle.dumps((fx["refs"], fx["instances"])))


def test_writer_converts_numpy_values(refcoco_synthetic, tmp_path):
    refs, instances = _copy_content(refcoco_synthetic)
    refs[0]["ref_id"] = np.int64(1)
    instances["annotations"][0]["bbox"] = np.array([2.0, 3.0, 10.0, 8.0])
    write_refer_dataset(tmp_path, "synthetic", "unc", refs, instances)
    refer = load_refer(tmp_path, "synthetic", "unc")
    assert type(refer.refs[0]["ref_id"]) is int
    assert refer.annotations[11]["bbox"] == [2.0, 3.0, 10.0, 8.0]


def test_synthetic_layout_samples(refcoco_synthetic):
    fx = refcoco_synthetic
    train = ReferDataset(fx["root"], "synthetic", "unc", "train")
    assert len(train) == 3 and len(train.refs) == 2 and train.image_ids == [1, 2]
    first = train[0]
    assert first["sentence"] == "the red cube" and first["sent_id"] == 101
    assert (first["ref_id"], first["ann_id"], first["image_id"]) == (1, 11, 1)
    assert first["category"] == "cube" and first["object_id"] == "obj1"
    np.testing.assert_array_equal(first["box_xywh"], [2.0, 3.0, 10.0, 8.0])
    np.testing.assert_allclose(first["grasps"], [[7.0, 7.0, 0.3, 12.0, 4.0]])
    assert Path(first["image_path"]) == fx["root"] / "images" / "scene_000001.png"
    assert Path(first["depth_path"]) == fx["root"] / "depth" / "scene_000001.tiff"
    assert Path(first["world_path"]) == fx["root"] / "worlds" / "scene_000001.json"
    assert train[2]["grasps"].shape == (2, 5)
    loaded = train.load_sample(2)
    np.testing.assert_array_equal(loaded["image"], fx["rgb"][2])
    assert loaded["depth"].dtype == np.float32 and np.all(loaded["depth"] == 2.5)


def test_sample_without_grasps_or_object_id(refcoco_synthetic):
    test_a = ReferDataset(refcoco_synthetic["root"], "synthetic", split="testA")
    assert len(test_a) == 1
    assert test_a[0]["grasps"].shape == (0, 5) and test_a[0]["object_id"] is None
    test_a[0]["box_xywh"][0] = -1.0  # samples are copies: the dataset is not changed
    assert test_a[0]["box_xywh"][0] == 15.5


def test_real_layout_images(refcoco_real):
    fx = refcoco_real
    data = ReferDataset(fx["root"], "refcoco", "unc", "train")
    expected = fx["root"] / "images/mscoco/images/train2014/COCO_train2014_000000000001.jpg"
    assert Path(data[0]["image_path"]) == expected
    assert data[0]["depth_path"] is None and data[0]["world_path"] is None
    loaded = data.load_sample(0)
    assert loaded["image"].shape == (24, 32, 3) and loaded["image"].dtype == np.uint8
    assert "depth" not in loaded


def test_explicit_image_root(refcoco_real):
    fx = refcoco_real
    image_root = fx["root"] / "images/mscoco/images/train2014"
    data = ReferDataset(fx["root"], "refcoco", split="testA", image_root=image_root)
    assert Path(data[0]["image_path"]).parent == image_root
    with pytest.raises(FileNotFoundError, match="COCO_train2014_000000000001.jpg"):
        ReferDataset(fx["root"], "refcoco", split="testA", image_root=fx["root"])


def test_split_tables():
    assert valid_splits("refcoco+", "unc") == ("train", "val", "testA", "testB")
    assert valid_splits("refcocog", "umd") == ("train", "val", "test")
    assert valid_splits("refcocog", "google") == ("train", "val")
    assert "novel" in valid_splits("synthetic", "unc")
    with pytest.raises(ValueError, match="split_by 'nope'"):
        valid_splits("refcoco", "nope")


def test_unknown_split_is_named(refcoco_real):
    with pytest.raises(ValueError, match=r"unknown split 'novel'.*testA"):
        ReferDataset(refcoco_real["root"], "refcoco", "unc", "novel")


def test_missing_instances_json_is_named(refcoco_synthetic):
    fx = refcoco_synthetic
    instances = fx["root"] / "synthetic" / "instances.json"
    instances.unlink()
    with pytest.raises(FileNotFoundError, match=r"synthetic/instances\.json"):
        ReferDataset(fx["root"], "synthetic")


def test_missing_dataset_folder_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"refcoco\+/refs\(unc\)\.p"):
        load_refer(tmp_path, "refcoco+", "unc")


def test_missing_image_names_both_places(refcoco_real):
    fx = refcoco_real
    (fx["root"] / refcoco.REAL_IMAGE_DIR / "COCO_train2014_000000000002.jpg").unlink()
    with pytest.raises(FileNotFoundError, match=r"images/COCO.*and.*train2014/COCO"):
        ReferDataset(fx["root"], "refcoco", split="train")


def test_non_pickle_refs_file(refcoco_synthetic):
    path = _refs_path(refcoco_synthetic)
    path.write_text("this is not a pickle\n")
    with pytest.raises(ValueError, match=r"refs\(unc\)\.p: not a pickle"):
        load_refer(refcoco_synthetic["root"], "synthetic", "unc")


def test_truncated_pickle(refcoco_synthetic):
    path = _refs_path(refcoco_synthetic)
    path.write_bytes(path.read_bytes()[:40])
    with pytest.raises(ValueError, match="not a pickle"):
        load_pickle(path)


@pytest.mark.parametrize(("payload", "name"), [
    (collections.OrderedDict(a=1), "collections.OrderedDict"),
    ([Opaque()], "Opaque"),
    (np.int64(3), "numpy"),
])
def test_pickle_of_objects_is_refused(tmp_path, payload, name):
    path = tmp_path / "refs(unc).p"
    path.write_bytes(pickle.dumps(payload, protocol=2))
    with pytest.raises(ValueError, match=rf"refs\(unc\)\.p: refused global .*{name}"):
        load_pickle(path)


def test_unpickler_refuses_with_unpickling_error(tmp_path):
    path = tmp_path / "x.p"
    path.write_bytes(pickle.dumps(collections.OrderedDict()))
    with open(path, "rb") as f, pytest.raises(pickle.UnpicklingError, match="OrderedDict"):
        RestrictedUnpickler(f).load()


def test_sets_and_python2_strings_load(tmp_path):
    path = tmp_path / "sets.p"
    path.write_bytes(pickle.dumps([{1, 2}, frozenset({3})], protocol=2))
    assert load_pickle(path) == [{1, 2}, frozenset({3})]
    # Python 2 protocol-2 pickle of [u'caf\xe9', 'abc'] (unicode, then a byte str via U opcode),
    # and a bytes value (SHORT_BINBYTES) that the loader decodes to str.
    path.write_bytes(b"\x80\x02]q\x00(X\x05\x00\x00\x00caf\xc3\xa9U\x03abcC\x02hie.")
    assert load_pickle(path) == ["caf\u00e9", "abc", "hi"]
    path.write_bytes(b"\x80\x02c__builtin__\nset\n]K\x01a\x85R.")
    assert load_pickle(path) == {1}


def test_dangling_ann_id_names_file_and_ref(refcoco_synthetic, tmp_path):
    refs, instances = _copy_content(refcoco_synthetic)
    refs[2]["ann_id"] = 99
    path = _refs_path(refcoco_synthetic)
    path.write_bytes(pickle.dumps(refs, protocol=2))
    with pytest.raises(ValueError, match=r"refs\(unc\)\.p: ref_id 3: ann_id 99"):
        load_refer(refcoco_synthetic["root"], "synthetic", "unc")
    with pytest.raises(ValueError, match="ref_id 3"):
        write_refer_dataset(tmp_path, "synthetic", "unc", refs, instances)


def test_file_name_escaping_root_is_refused(refcoco_synthetic, tmp_path):
    refs, instances = _copy_content(refcoco_synthetic)
    instances["images"][0]["file_name"] = "../../etc/passwd"
    write_refer_dataset(tmp_path, "synthetic", "unc", refs, instances)
    (tmp_path / "images").mkdir()
    with pytest.raises(ValueError, match="escapes"):
        ReferDataset(tmp_path, "synthetic")


def test_cli_prints_counts(refcoco_synthetic, capsys):
    root = str(refcoco_synthetic["root"])
    args = ["refcoco", "--data-root", root, "--dataset", "synthetic"]
    code = datasets_command.main([*args, "--split", "train", "--show", "1"])
    out = capsys.readouterr().out
    assert code == 0 and "2 refs, 3 sentences, 2 images" in out and "the red cube" in out
    assert datasets_command.main([*args, "--split", "x"]) == 1
    assert "unknown split" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        datasets_command.main(["refcoco", "--help"])
    assert exit_info.value.code == 0 and "refs(<split-by>).p" in capsys.readouterr().out


def test_malformed_instances_json_names_file(refcoco_synthetic):
    path = refcoco.refer_paths(refcoco_synthetic["root"], "synthetic", "unc")[1]
    path.write_text('{"images": [')
    with pytest.raises(ValueError, match=r"instances\.json: line 1"):
        load_refer(refcoco_synthetic["root"], "synthetic", "unc")
    path.write_text('{"images": []}')
    with pytest.raises(ValueError, match=r"instances\.json: lacks \['annotations'"):
        load_refer(refcoco_synthetic["root"], "synthetic", "unc")
