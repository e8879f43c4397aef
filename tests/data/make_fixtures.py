"""Writers of tiny benchmark roots in the exact on-disk layouts (torchgeo's ``tests/data`` idea).

Each ``write_*`` function fills a folder through the package's own writers and returns what it
wrote, so tests compare a read-back against known values. Run as a script to look at them:
``python tests/data/make_fixtures.py OUT``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.data.cornell import write_cornell_sample
from vlgrasp.data.image_io import write_depth, write_rgb
from vlgrasp.data.jacquard import write_jacquard_sample
from vlgrasp.data.refcoco import REAL_IMAGE_DIR, write_refer_dataset
from vlgrasp.io import atomic_write_bytes, atomic_write_json

IMAGE_SIZE = (24, 32)  # (height, width) of the RefCOCO fixture images


def _sentence(sent_id: int, text: str) -> dict:
    return {"sent_id": sent_id, "sent": text, "raw": text.capitalize() + ".",
            "tokens": text.split()}


def _ref(ref_id, ann_id, image_id, category_id, split, file_name, sentences) -> dict:
    return {"ref_id": ref_id, "ann_id": ann_id, "image_id": image_id,
            "category_id": category_id, "split": split, "file_name": file_name,
            "sent_ids": [s["sent_id"] for s in sentences], "sentences": sentences}


def refcoco_content(layout: str) -> tuple[list[dict], dict]:
    """Refs and instances of the RefCOCO fixture: 2 images, 3 refs, train and testA splits."""
    real = layout == "real"
    names = ([f"COCO_train2014_{i:012d}.jpg" for i in (1, 2)] if real
             else [f"scene_{i:06d}.png" for i in (1, 2)])
    height, width = IMAGE_SIZE
    images = [{"id": i + 1, "file_name": n, "height": height, "width": width}
              for i, n in enumerate(names)]
    annotations = [
        {"id": 11, "image_id": 1, "category_id": 1, "bbox": [2.0, 3.0, 10.0, 8.0],
         "area": 80.0, "iscrowd": 0, "grasps": [[7.0, 7.0, 0.3, 12.0, 4.0]], "object_id": "obj1"},
        {"id": 12, "image_id": 1, "category_id": 2, "bbox": [15.5, 5.0, 9.0, 9.25],
         "area": 83.25, "iscrowd": 0},
        {"id": 21, "image_id": 2, "category_id": 1, "bbox": [4.0, 4.0, 20.0, 10.0],
         "area": 200.0, "iscrowd": 0, "object_id": "obj0",
         "grasps": [[14.0, 9.0, -1.2, 15.0, 5.0], [10.0, 8.0, 1.5, 9.5, 4.5]]},
    ]
    categories = [{"id": 1, "name": "cube", "supercategory": "primitive"},
                  {"id": 2, "name": "mug", "supercategory": "household"}]
    # The released refs name the image file with an _<ann_id> suffix; loaders must not use it.
    ref_name = [n.replace(".", f"_{a}.") for n, a in ((names[0], 11), (names[0], 12),
                                                      (names[1], 21))]
    refs = [
        _ref(1, 11, 1, 1, "train", ref_name[0],
             [_sentence(101, "the red cube"), _sentence(102, "cube on the left")]),
        _ref(2, 12, 1, 2, "testA", ref_name[1], [_sentence(201, "the white mug")]),
        _ref(3, 21, 2, 1, "train", ref_name[2], [_sentence(301, "big cube")]),
    ]
    instances = {"info": {"description": "vlgrasp test fixture"}, "images": images,
                 "annotations": annotations, "categories": categories}
    return refs, instances


def _image(seed: int) -> np.ndarray:
    return np.random.default_rng(seed).integers(0, 256, (*IMAGE_SIZE, 3), dtype=np.uint8)


def write_refcoco_fixture(root, layout: str = "synthetic") -> dict:
    """Write a RefCOCO-layout root; ``layout`` is ``"synthetic"`` (dataset ``synthetic``, PNG
    images in ``images/``, depth TIFFs and world JSONs) or ``"real"`` (dataset ``refcoco``, JPEG
    images in ``images/mscoco/images/train2014/``). Returns the written content."""
    root = Path(root)
    dataset = "refcoco" if layout == "real" else "synthetic"
    refs, instances = refcoco_content(layout)
    write_refer_dataset(root, dataset, "unc", refs, instances)
    rgb = {}
    for seed, image in enumerate(instances["images"]):
        rgb[image["id"]] = _image(seed)
        stem = Path(image["file_name"]).stem
        if layout == "real":
            ok, jpeg = cv2.imencode(".jpg", rgb[image["id"]][..., ::-1].copy())
            assert ok
            atomic_write_bytes(root / REAL_IMAGE_DIR / image["file_name"], jpeg.tobytes())
            continue
        write_rgb(root / "images" / image["file_name"], rgb[image["id"]])
        write_depth(root / "depth" / f"{stem}.tiff",
                    np.full(IMAGE_SIZE, 0.5 + image["id"], dtype=np.float32))
        atomic_write_json(root / "worlds" / f"{stem}.json",
                          {"schema": "vlgrasp.world/1", "time": 0.0, "objects": []})
    return {"root": root, "dataset": dataset, "split_by": "unc", "refs": refs,
            "instances": instances, "rgb": rgb}


def write_jacquard_fixture(root) -> dict:
    """Write a Jacquard root with 2 objects (samples 0 and 10 of one, 1 of the other).

    Returns ``{(obj, n): grasps (N, 5)}`` in the package convention.
    """
    rng = np.random.default_rng(7)
    written = {}
    for obj, n in (("b7e1f0", 10), ("b7e1f0", 0), ("3c9a2d", 1)):
        k = int(rng.integers(1, 5))
        grasps = np.column_stack([rng.uniform(0, 16, (k, 2)), rng.uniform(-1.5, 1.5, k),
                                  rng.uniform(2, 10, (k, 2))])
        rgb = rng.integers(0, 256, (16, 16, 3), dtype=np.uint8)
        depth = rng.uniform(0.4, 0.9, (16, 16)).astype(np.float32)
        mask = (rng.uniform(size=(16, 16)) > 0.5).astype(np.uint8) * 255
        write_jacquard_sample(root, obj, n, rgb, depth, mask, grasps)
        written[(obj, n)] = grasps
    return written


def _cornell_sample(rng, j: int, with_nan: bool) -> dict:
    rgb = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    index = np.sort(rng.choice(480 * 640, size=200, replace=False))
    points = np.column_stack([rng.uniform(-0.2, 0.2, (200, 2)), rng.uniform(0.5, 0.8, 200)])
    pos = np.array([[320.0, 240.0, 0.4, 60.0, 20.0], [100.5, 50.25, -1.0, 33.0, 15.0]])
    if with_nan:
        pos = np.vstack([pos[:1], [np.nan, 240.0, 0.0, 40.0, 10.0], pos[1:]])
    neg = np.array([[300.0, 200.0, 1.2, 80.0, 25.0]])
    return {"j": j, "rgb": rgb, "points": points, "index": index, "pos": pos, "neg": neg}


def write_cornell_fixture(root) -> dict:
    """Write a Cornell root with samples j=0 (``01/pcd0100``, one NaN positive rectangle) and
    j=101 (``02/pcd0201``). Returns ``{j: {rgb, points, index, pos, neg}}`` as written."""
    rng = np.random.default_rng(3)
    written = {}
    for j, with_nan in ((101, False), (0, True)):
        sample = _cornell_sample(rng, j, with_nan)
        write_cornell_sample(root, j, sample["rgb"], sample["points"], sample["index"],
                             sample["pos"], sample["neg"])
        written[j] = sample
    return written


def main() -> None:
    parser = argparse.ArgumentParser(description="Write the benchmark test fixtures to OUT.")
    parser.add_argument("out", type=Path)
    out = parser.parse_args().out
    write_refcoco_fixture(out / "refcoco_synthetic", "synthetic")
    write_refcoco_fixture(out / "refcoco_real", "real")
    write_jacquard_fixture(out / "jacquard")
    write_cornell_fixture(out / "cornell")
    print(f"fixtures written under {out}")


if __name__ == "__main__":
    main()
