"""RefCOCO / RefCOCO+ / RefCOCOg in the refer layout with every literature split, COCO image
paths, padded batches of different-sized images, and errors that name what is missing."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest
import torch
from helpers import make_fixtures

from vlgrasp.data.datamodules import (
    QueryCollator,
    ReferDataModule,
    SceneQueryDataset,
    load_queries,
    pad_stack,
)
from vlgrasp.data.datasets.refcoco import (
    ReferDataset,
    refer_paths,
    valid_splits,
    write_refer_dataset,
)
from vlgrasp.data.transforms import rgb_to_tensor

COMBOS = [(d, s, split) for (d, s), splits in make_fixtures.BENCHMARK_SPLITS.items()
          for split in splits]


@pytest.mark.parametrize(("dataset", "split_by"), list(make_fixtures.BENCHMARK_SPLITS))
def test_literature_split_names(dataset, split_by):
    assert valid_splits(dataset, split_by) == make_fixtures.BENCHMARK_SPLITS[(dataset, split_by)]


@pytest.mark.parametrize(("dataset", "split_by", "split"), COMBOS)
def test_every_split_reads_with_coco_image_paths(refer_benchmarks, dataset, split_by, split):
    root, written = refer_benchmarks
    data = ReferDataset(root, dataset, split_by, split)
    (ref,) = [r for r in written[(dataset, split_by)] if r["split"] == split]
    assert [s["sentence"] for s in data] == [s["sent"] for s in ref["sentences"]]
    image_id = ref["image_id"]
    expected = root / "images/mscoco/images/train2014" / f"COCO_train2014_{image_id:012d}.jpg"
    assert Path(data[0]["image_path"]) == expected  # the image's name, not the ref's _<ann_id>
    ann = next(a for a in written["instances"]["annotations"] if a["id"] == ref["ann_id"])
    np.testing.assert_array_equal(data[0]["box_xywh"], ann["bbox"])
    assert data.load_sample(0)["image"].shape == written["rgb"][image_id].shape


def test_refcocog_split_bys_are_separate_files(refer_benchmarks):
    root, _ = refer_benchmarks
    assert refer_paths(root, "refcocog", "umd")[0].name == "refs(umd).p"
    with pytest.raises(ValueError, match=r"unknown split 'test' for 'refcocog' split by "
                                         r"'google'; valid: train, val"):
        ReferDataset(root, "refcocog", "google", "test")
    with pytest.raises(ValueError, match=r"unknown split 'testA' .* valid: train, val, test"):
        ReferDataset(root, "refcocog", "umd", "testA")


def test_missing_refs_names_file_folder_and_expected_layout(refer_benchmarks):
    root, _ = refer_benchmarks
    with pytest.raises(FileNotFoundError) as info:
        ReferDataset(root, "refcoco+", "google", "val")
    message = str(info.value)
    assert message.startswith(f"refs(google).p not found in {root / 'refcoco+'} (expected "
                              "<root>/<dataset>/refs(<split_by>).p")
    assert "holds ['refs(unc).p']" in message  # what is there instead


def test_root_pointing_at_the_dataset_folder_is_explained(refer_benchmarks):
    root, _ = refer_benchmarks
    with pytest.raises(FileNotFoundError, match=r"refcoco/refcoco \(expected .*refcoco itself "
                                                r"holds refs\(unc\)\.p: pass its parent"):
        ReferDataset(root / "refcoco", "refcoco", "unc", "val")


def test_missing_root_and_dataset_folder(tmp_path, refer_benchmarks):
    root, _ = refer_benchmarks
    with pytest.raises(FileNotFoundError, match=r"nowhere does not exist"):
        ReferDataset(tmp_path / "nowhere", "refcoco", "unc", "val")
    with pytest.raises(FileNotFoundError, match=r"holds \['images', 'refcoco', 'refcoco\+', "
                                                r"'refcocog'\]"):
        ReferDataset(root, "refclef", "unc", "val")


def test_missing_instances_json(refer_benchmarks):
    root, _ = refer_benchmarks
    (root / "refcoco" / "instances.json").unlink()
    with pytest.raises(FileNotFoundError, match=r"instances\.json not found in .*refcoco "
                                                r"\(expected <root>/<dataset>/instances\.json"):
        load_queries(root, "refcoco", "unc", "val")


def test_unknown_source(refer_benchmarks):
    with pytest.raises(ValueError, match="unknown source 'hdf5'; known: native, pth"):
        load_queries(refer_benchmarks[0], "refcoco", "unc", "val", source="hdf5")


def test_batch_of_different_sizes_is_padded(refer_benchmarks):
    root, written = refer_benchmarks
    items = [SceneQueryDataset(root, "refcoco", "unc", s)[0] for s in ("train", "val", "testA")]
    assert [tuple(it["image"].shape[-2:]) for it in items] == [(24, 32), (30, 20), (28, 36)]
    batch = QueryCollator()(items)
    assert batch["images"].shape == (3, 3, 32, 64)  # 30 x 36 rounded up to multiples of 32
    # Each image sits unchanged at the top-left; the rest is zero (the mean colour).
    np.testing.assert_array_equal(batch["images"][1, :, :30, :20], items[1]["image"])
    assert torch.all(batch["images"][1, :, :, 20:] == 0)
    assert torch.all(batch["images"][1, :, 30:] == 0)
    assert batch["box_xywh"][0].tolist() == [1.0, 2.0, 6.0, 5.0]  # pixels: unchanged
    # Normalised boxes are relative to the padded 64x32, so the model's pixels are the file's.
    np.testing.assert_allclose(batch["boxes"][0].numpy(), [4 / 64, 4.5 / 32, 6 / 64, 5 / 32],
                               rtol=1e-6)
    np.testing.assert_allclose(items[0]["queries"][0]["box"], [4 / 32, 4.5 / 24, 6 / 32,
                                                               5 / 24])
    assert np.array_equal(rgb_to_tensor(written["rgb"][25]).shape, (3, 30, 20))


def test_pad_stack_keeps_equal_sizes_on_the_multiple():
    a, b = torch.ones(1, 64, 32), torch.full((1, 64, 32), 2.0)
    assert torch.equal(pad_stack([a, b]), torch.stack([a, b]))
    padded = pad_stack([torch.ones(2, 5, 17)], multiple=16)
    assert padded.shape == (1, 2, 16, 32) and padded.sum() == 2 * 5 * 17


def test_image_size_differing_from_instances_is_refused(refer_benchmarks):
    root, written = refer_benchmarks
    refs = pickle.loads(pickle.dumps(written[("refcoco", "unc")]))
    instances = pickle.loads(pickle.dumps(written["instances"]))
    instances["images"][1]["width"] = 21
    write_refer_dataset(root, "refcoco", "unc", refs, instances)
    ds = SceneQueryDataset(root, "refcoco", "unc", "val")
    with pytest.raises(ValueError, match=r"COCO_train2014_000000000025\.jpg: image is 20x30, "
                                         r"its annotation says 21x30"):
        ds[0]


def test_uncached_dataset_decodes_again(refer_benchmarks):
    root, _ = refer_benchmarks
    ds = SceneQueryDataset(root, "refcoco", "unc", "train", cache_images=False)
    first = ds[0]["image"]
    assert not ds._cache and torch.equal(ds[0]["image"], first)


@pytest.mark.parametrize("source", ["native", "pth"])
def test_datamodule_sources(refer_benchmarks, source):
    root, written = refer_benchmarks
    if source == "pth":
        refs = {k: v for k, v in written.items() if isinstance(k, tuple)}
        make_fixtures.write_pth_indices(root / "idx", refs, written["instances"])
    dm = ReferDataModule(str(root), "refcocog", "umd", test_split="test", batch_images=2,
                         queries_per_image=1, source=source,
                         index_root=str(root / "idx") if source == "pth" else None,
                         cache_images=False)
    batch = next(iter(dm.train_dataloader()))  # one image, 1 of its 2 sentences sampled
    assert batch["images"].shape[0] == 1 and len(batch["sentences"]) == 1
    assert batch["sentences"][0] in ("refcocog train 0", "left train one")
    test = next(iter(dm.test_dataloader()))
    assert test["sentences"] == ["refcocog test 2"]
