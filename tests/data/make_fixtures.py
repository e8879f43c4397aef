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

from vlgrasp.core.geometry import transform_points
from vlgrasp.core.io import atomic_write_bytes, atomic_write_json, atomic_write_text
from vlgrasp.data.datasets.cornell import write_cornell_sample
from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_T_ROBOT_CAM
from vlgrasp.data.datasets.image_io import write_depth, write_rgb
from vlgrasp.data.datasets.jacquard import write_jacquard_sample
from vlgrasp.data.datasets.pth_index import write_index
from vlgrasp.data.datasets.refcoco import REAL_IMAGE_DIR, write_refer_dataset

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


# -- the three refer benchmarks ---------------------------------------------------------------

# (dataset, split_by) → its splits, as the released refs(<split_by>).p files name them.
BENCHMARK_SPLITS = {("refcoco", "unc"): ("train", "val", "testA", "testB"),
                    ("refcoco+", "unc"): ("train", "val", "testA", "testB"),
                    ("refcocog", "umd"): ("train", "val", "test"),
                    ("refcocog", "google"): ("train", "val")}
# COCO images of different sizes (height, width), so batches must be padded.
BENCHMARK_IMAGES = {9: (24, 32), 25: (30, 20), 139: (28, 36)}


def _write_jpeg(path: Path, rgb: np.ndarray) -> None:
    ok, jpeg = cv2.imencode(".jpg", rgb[..., ::-1].copy())
    assert ok
    atomic_write_bytes(path, jpeg.tobytes())


def benchmark_instances() -> dict:
    """COCO tables shared by the benchmark fixtures: 3 images, one annotation per split."""
    images = [{"id": i, "file_name": f"COCO_train2014_{i:012d}.jpg", "height": h, "width": w}
              for i, (h, w) in BENCHMARK_IMAGES.items()]
    image_ids = list(BENCHMARK_IMAGES)
    annotations = [{"id": 100 + k, "image_id": image_ids[k % 3], "category_id": 1 + k % 2,
                    "bbox": [1.0 + k, 2.0 + k % 3, 6.0 + k % 4, 5.0 + k % 2], "area": 30.0,
                    "iscrowd": 0} for k in range(8)]
    categories = [{"id": 1, "name": "person", "supercategory": "person"},
                  {"id": 2, "name": "dog", "supercategory": "animal"}]
    return {"images": images, "annotations": annotations, "categories": categories}


def benchmark_refs(dataset: str, split_by: str, instances: dict) -> list[dict]:
    """One ref per split (two sentences on the first), ref file names with the _<ann_id>
    suffix of the released files."""
    refs = []
    for k, split in enumerate(BENCHMARK_SPLITS[(dataset, split_by)]):
        ann = instances["annotations"][k]
        name = f"COCO_train2014_{ann['image_id']:012d}_{ann['id']}.jpg"
        texts = [f"{dataset} {split} {k}"] + ([f"left {split} one"] if k == 0 else [])
        sentences = [_sentence(1000 * k + j, t) for j, t in enumerate(texts)]
        refs.append(_ref(10 + k, ann["id"], ann["image_id"], ann["category_id"], split, name,
                         sentences))
    return refs


def write_refer_benchmarks(root) -> dict:
    """RefCOCO / RefCOCO+ (unc), RefCOCOg (umd and google) under one root in the refer layout,
    COCO JPEGs in ``images/mscoco/images/train2014/``. Returns ``{(dataset, split_by): refs}``
    plus ``"instances"`` and ``"rgb"`` (``{image_id: array}``)."""
    root = Path(root)
    instances = benchmark_instances()
    written: dict = {"instances": instances, "rgb": {}}
    for dataset, split_by in BENCHMARK_SPLITS:
        refs = benchmark_refs(dataset, split_by, instances)
        write_refer_dataset(root, dataset, split_by, refs, instances)
        written[(dataset, split_by)] = refs
    for seed, image in enumerate(instances["images"]):
        h, w = image["height"], image["width"]
        rgb = np.random.default_rng(seed).integers(0, 256, (h, w, 3), dtype=np.uint8)
        _write_jpeg(root / REAL_IMAGE_DIR / image["file_name"], rgb)
        written["rgb"][image["id"]] = rgb
    return written


# -- Flickr30K Entities ---------------------------------------------------------------------

FLICKR_IMAGES = {"1000092795": (26, 34), "10002456": (32, 22), "1000268201": (24, 24)}
FLICKR_SPLITS = {"train": ["1000268201"], "val": ["10002456"], "test": ["1000092795",
                                                                       "10002456"]}


def _xml_object(names, box=None, nobndbox=0, scene=0) -> str:
    lines = ["\t<object>"] + [f"\t\t<name>{n}</name>" for n in names]
    if box is None:
        lines += [f"\t\t<nobndbox>{nobndbox}</nobndbox>", f"\t\t<scene>{scene}</scene>"]
    else:
        lines += ["\t\t<bndbox>"] + [f"\t\t\t<{t}>{v}</{t}>" for t, v in
                                      zip(("xmin", "ymin", "xmax", "ymax"), box, strict=True)]
        lines += ["\t\t</bndbox>"]
    return "\n".join(lines + ["\t</object>"])


def flickr_annotation(image_id: str) -> tuple[str, str]:
    """(XML text, sentence text) of one fixture image; 1-based corners as released."""
    h, w = FLICKR_IMAGES[image_id]
    objects = [_xml_object(["11"], (3, 4, 12, 15)),      # man: two boxes → their union
               _xml_object(["11"], (10, 2, 20, 9)),
               _xml_object(["12", "13"], (5, 5, 9, 11)),  # one box named by two entities
               _xml_object(["14"], nobndbox=1),
               _xml_object(["15"], scene=1)]
    xml = "\n".join(["<annotation>", f"\t<filename>{image_id}.jpg</filename>",
                     f"\t<size>\n\t\t<width>{w}</width>\n\t\t<height>{h}</height>"
                     "\n\t\t<depth>3</depth>\n\t</size>", *objects, "</annotation>"]) + "\n"
    sentences = ("[/EN#11/people A man] with [/EN#12/bodyparts pierced ears] holds "
                 "[/EN#13/other/clothing a hat] .\n"
                 "[/EN#11/people The man] stands in [/EN#15/scene a street] beside "
                 "[/EN#14/people his friend] .\n"
                 "\n"
                 "[/EN#0/notvisual Someone] watches [/EN#11/people a guy] .\n")
    return xml, sentences


def write_flickr30k_fixture(root) -> dict:
    """A Flickr30K Entities root: ``Annotations/``, ``Sentences/``, ``flickr30k-images/``,
    ``train.txt`` / ``val.txt`` / ``test.txt``. Returns ``{"rgb": {id: array}}``."""
    root = Path(root)
    rgb = {}
    for seed, (image_id, (h, w)) in enumerate(FLICKR_IMAGES.items()):
        xml, sentences = flickr_annotation(image_id)
        atomic_write_text(root / "Annotations" / f"{image_id}.xml", xml)
        atomic_write_text(root / "Sentences" / f"{image_id}.txt", sentences)
        rgb[image_id] = np.random.default_rng(10 + seed).integers(0, 256, (h, w, 3),
                                                                 dtype=np.uint8)
        _write_jpeg(root / "flickr30k-images" / f"{image_id}.jpg", rgb[image_id])
    for split, ids in FLICKR_SPLITS.items():
        atomic_write_text(root / f"{split}.txt", "\n".join(ids) + "\n")
    return {"root": root, "rgb": rgb}


# -- TransVG / ReSC indices -------------------------------------------------------------------

def write_pth_indices(root, refs_by_dataset: dict, instances: dict,
                      flickr_samples: list[dict] | None = None) -> dict:
    """``<root>/<ds>/<ds>_<split>.pth`` from refer refs (one entry per sentence,
    ``(img_file, None, bbox_xywh, phrase, [])``) and Flickr samples (``(img_file, x1y1x2y2,
    phrase)``). Returns ``{path: entries}``."""
    from vlgrasp.data.datasets.pth_index import index_name, index_path

    images = {i["id"]: i["file_name"] for i in instances["images"]}
    boxes = {a["id"]: a["bbox"] for a in instances["annotations"]}
    written = {}
    for (dataset, split_by), refs in refs_by_dataset.items():
        name = index_name(dataset, split_by)
        for split in BENCHMARK_SPLITS[(dataset, split_by)]:
            entries = [(images[r["image_id"]], None, list(boxes[r["ann_id"]]), s["sent"], [])
                       for r in refs if r["split"] == split for s in r["sentences"]]
            written[write_index(index_path(root, name, split), entries)] = entries
    if flickr_samples is not None:
        entries = [(f"{s['image_id']}.jpg", [float(s["box_xywh"][0]), float(s["box_xywh"][1]),
                    float(s["box_xywh"][0] + s["box_xywh"][2]),
                    float(s["box_xywh"][1] + s["box_xywh"][3])], s["sentence"])
                   for s in flickr_samples]
        written[write_index(index_path(root, "flickr", "test"), entries)] = entries
    return written


def write_pth_numpy_index(path, entries: list[tuple], numpy1_names: bool = True) -> Path:
    """``torch.save`` ``entries`` (numpy arrays and scalars inside) as the released TransVG
    indices were written: torch's legacy (non-zip) format, and with ``numpy1_names`` the
    globals spelt ``numpy.core.multiarray.*`` as numpy 1 wrote them (this numpy writes
    ``numpy._core``; protocol-2 GLOBAL opcodes hold the name as plain text, so the spelling is
    a byte replacement)."""
    import io

    import torch

    buffer = io.BytesIO()
    torch.save(entries, buffer, _use_new_zipfile_serialization=False)
    data = buffer.getvalue()
    if numpy1_names:
        data = data.replace(b"numpy._core.multiarray", b"numpy.core.multiarray")
    return atomic_write_bytes(path, data)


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
    """One sample's content: ``points`` in robot-base-frame metres, as Cornell files hold them;
    ``points_cam`` the same points in the frame of the synthetic export's camera."""
    rgb = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    index = np.sort(rng.choice(480 * 640, size=200, replace=False))
    points_cam = np.column_stack([rng.uniform(-0.2, 0.2, (200, 2)), rng.uniform(0.5, 0.8, 200)])
    points = transform_points(SYNTHETIC_T_ROBOT_CAM, points_cam)
    pos = np.array([[320.0, 240.0, 0.4, 60.0, 20.0], [100.5, 50.25, -1.0, 33.0, 15.0]])
    if with_nan:
        pos = np.vstack([pos[:1], [np.nan, 240.0, 0.0, 40.0, 10.0], pos[1:]])
    neg = np.array([[300.0, 200.0, 1.2, 80.0, 25.0]])
    return {"j": j, "rgb": rgb, "points": points, "points_cam": points_cam, "index": index,
            "pos": pos, "neg": neg}


def write_cornell_fixture(root) -> dict:
    """Write a Cornell root with samples j=0 (``01/pcd0100``, one NaN positive rectangle) and
    j=101 (``02/pcd0201``). Returns ``{j: {rgb, points, points_cam, index, pos, neg}}`` as
    written (``points`` in the robot-base frame)."""
    rng = np.random.default_rng(3)
    written = {}
    for j, with_nan in ((101, False), (0, True)):
        sample = _cornell_sample(rng, j, with_nan)
        write_cornell_sample(root, j, sample["rgb"], sample["points"], sample["index"],
                             sample["pos"], sample["neg"])
        written[j] = sample
    return written


# Lines as the released Cornell files hold them: the header of 01/pcd0100.txt (ten lines, no
# VERSION), its first four point lines, and 01/pcd0132cpos.txt verbatim (trailing spaces on
# three lines of four, "NaN NaN" corners).
REAL_PCD_HEADER = ("# .PCD v.7 - Point Cloud Data file format\n"
                   "FIELDS x y z rgb index\n"
                   "SIZE 4 4 4 4 4\n"
                   "TYPE F F F F U\n"
                   "COUNT 1 1 1 1 1\n"
                   "WIDTH {n}\n"
                   "HEIGHT 1\n"
                   "VIEWPOINT 0 0 0 1 0 0 0\n"
                   "POINTS {n}\n"
                   "DATA ascii\n")
REAL_PCD_POINTS = ("1924.064 -647.111 -119.4176 0 25547\n"
                   "1924.412 -649.678 -119.7147 0 25548\n"
                   "1919.929 -650.5591 -116.9839 0 25549\n"
                   "1920.276 -653.1166 -117.2799 0 25550\n")
REAL_CPOS_0132 = ("283 286.999 \n284 315 \n313 314 \n312 285.999\n"
                  "270 288.92 \n271 314 \n296 313 \n295 287.92\n"
                  "NaN NaN \n256 313 \n277 313 \nNaN NaN\n"
                  "NaN NaN \n236 314 \n259 314 \nNaN NaN\n"
                  "233 289.772 \n236 316 \n262 313 \n259 286.772\n")


def write_cornell_real_format_fixture(root) -> dict:
    """Sample ``01/pcd0100`` written line by line in the released files' exact text (not
    through the package's writer): the real header, the real first point lines plus two more
    with a trailing space, ``pcd0132cpos.txt``'s rectangles as its cpos, one cneg rectangle,
    a grey 640x480 ``r.png`` and no ``d.tiff``. Returns ``{"points": (N, 5) table}``."""
    root = Path(root)
    extra = "1921.5 -655.25 -117.5 0 26187 \n1922.75 -650.5 -118.25 0 26188 \n"
    points = REAL_PCD_POINTS + extra
    n = len(points.splitlines())
    atomic_write_text(root / "01" / "pcd0100.txt", REAL_PCD_HEADER.format(n=n) + points)
    atomic_write_text(root / "01" / "pcd0100cpos.txt", REAL_CPOS_0132)
    atomic_write_text(root / "01" / "pcd0100cneg.txt",
                      "250 290 \n300 290 \n300 270 \n250 270\n")
    write_rgb(root / "01" / "pcd0100r.png", np.full((480, 640, 3), 128, np.uint8))
    table = np.array([[float(v) for v in line.split()] for line in points.splitlines()])
    return {"points": table}


def write_cornell_objects_fixture(root, objects: int = 3, views: int = 2) -> dict:
    """Write a Cornell root of ``objects * views`` samples (j = 0, 1, ...; view v of object o is
    j = o * views + v) and its ``processedData/z.txt`` (object ids ``10 + o``, every line
    written twice, as the real file repeats lines). Returns ``{number NNNN: object id}``."""
    from vlgrasp.data.grasp.splits import write_cornell_object_map

    rng = np.random.default_rng(11)
    objects_of, rows = {}, []
    for j in range(objects * views):
        sample = _cornell_sample(rng, j, with_nan=False)
        paths = write_cornell_sample(root, j, sample["rgb"], sample["points"], sample["index"],
                                     sample["pos"], sample["neg"])
        number = int(paths["pos"].name[3:7])
        objects_of[number] = str(10 + j // views)
        rows += [(number, objects_of[number], "toy")] * 2
    write_cornell_object_map(Path(root) / "processedData" / "z.txt", rows)
    return objects_of


def main() -> None:
    parser = argparse.ArgumentParser(description="Write the benchmark test fixtures to OUT.")
    parser.add_argument("out", type=Path)
    out = parser.parse_args().out
    write_refcoco_fixture(out / "refcoco_synthetic", "synthetic")
    write_refcoco_fixture(out / "refcoco_real", "real")
    write_jacquard_fixture(out / "jacquard")
    write_cornell_fixture(out / "cornell")
    write_cornell_objects_fixture(out / "cornell_objects")
    benchmarks = write_refer_benchmarks(out / "refer")
    write_flickr30k_fixture(out / "flickr30k")
    write_pth_indices(out / "refer", {k: v for k, v in benchmarks.items()
                                      if isinstance(k, tuple)}, benchmarks["instances"])
    print(f"fixtures written under {out}")


if __name__ == "__main__":
    main()
