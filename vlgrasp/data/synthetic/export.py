"""Scene records → the RefCOCO-layout annotation files and the dataset summary.

Records come in scene order, so ids (image = index + 1, annotation = image·100 + object,
ref and sentence ids running) and every byte of the annotation files depend on the seed and the
scene count only — never on how many workers made the scenes or in which order they finished.
"""

from __future__ import annotations

from pathlib import Path

from vlgrasp.data.datasets.refcoco import write_refer_dataset
from vlgrasp.data.synthetic.generate import SPLITS
from vlgrasp.tabletop.catalog import CATEGORY_IDS, SUPERCATEGORY

DATASET = "synthetic"
SPLIT_BY = "unc"


def image_id(record: dict) -> int:
    return record["index"] + 1


def annotation_id(record: dict, object_index: int) -> int:
    return image_id(record) * 100 + object_index


def build_instances(records: list[dict]) -> dict:
    """COCO instances: images, annotations (with `grasps` and `object_id`), categories."""
    images, annotations = [], []
    for rec in records:
        images.append({"id": image_id(rec), "file_name": f"{rec['stem']}.png",
                       "width": rec["width"], "height": rec["height"]})
        for k, obj in enumerate(rec["objects"]):
            annotations.append({
                "id": annotation_id(rec, k), "image_id": image_id(rec),
                "category_id": CATEGORY_IDS[obj["type"]], "bbox": obj["bbox"],
                "area": obj["area"], "iscrowd": 0, "segmentation": obj["segmentation"],
                "object_id": obj["object_id"], "grasps": obj["grasps"]})
    categories = [{"id": i, "name": name, "supercategory": SUPERCATEGORY[name]}
                  for name, i in CATEGORY_IDS.items()]
    return {"info": {"description": "vlgrasp synthetic table-top (PyBullet)"},
            "images": images, "annotations": annotations, "categories": categories}


def build_refs(records: list[dict]) -> list[dict]:
    """Refs exactly as the refer API holds them, one per referred object."""
    refs: list[dict] = []
    sent_id = 0
    for rec in records:
        index_of = {o["object_id"]: k for k, o in enumerate(rec["objects"])}
        for ref in rec["refs"]:
            k = index_of[ref["object_id"]]
            sentences = []
            for sent, raw in ref["sentences"]:
                sentences.append({"tokens": sent.split(), "raw": raw, "sent_id": sent_id,
                                  "sent": sent})
                sent_id += 1
            ann = annotation_id(rec, k)
            refs.append({
                "sent_ids": [s["sent_id"] for s in sentences],
                "file_name": f"{rec['stem']}_{ann}.png", "ann_id": ann, "ref_id": len(refs),
                "image_id": image_id(rec), "split": rec["split"], "sentences": sentences,
                "category_id": CATEGORY_IDS[rec["objects"][k]["type"]]})
    return refs


def export_refcoco(records: list[dict], out: Path) -> None:
    """Write `out/refcoco/synthetic/refs(unc).p` and `instances.json` (atomic)."""
    write_refer_dataset(out / "refcoco", DATASET, SPLIT_BY, build_refs(records),
                        build_instances(records))


def summarize(records: list[dict], out: Path) -> dict:
    """Counts for the whole dataset and per split (scenes, objects, expressions, grasps)."""
    def counts(recs):
        return {"scenes": len(recs),
                "objects": sum(len(r["objects"]) for r in recs),
                "expressions": sum(len(x["sentences"]) for r in recs for x in r["refs"]),
                "grasps": sum(len(o["grasps"]) for r in recs for o in r["objects"])}

    per_split = {s: counts([r for r in records if r["split"] == s]) for s in SPLITS}
    return {"dir": str(out), **counts(records),
            "splits": {s: c["scenes"] for s, c in per_split.items()},
            "per_split": per_split,
            "jacquard": sum(1 for r in records if r.get("jacquard") is not None),
            "cornell": sum(1 for r in records if r.get("cornell") is not None)}


def format_summary(summary: dict) -> str:
    """A small table for the terminal."""
    lines = [f"synthetic dataset in {summary['dir']}",
             f"{'split':<8}{'scenes':>8}{'objects':>9}{'expressions':>13}{'grasps':>9}"]
    for split, c in summary["per_split"].items():
        lines.append(f"{split:<8}{c['scenes']:>8}{c['objects']:>9}{c['expressions']:>13}"
                     f"{c['grasps']:>9}")
    lines.append(f"{'all':<8}{summary['scenes']:>8}{summary['objects']:>9}"
                 f"{summary['expressions']:>13}{summary['grasps']:>9}")
    lines.append(f"jacquard renders: {summary['jacquard']}   cornell samples: "
                 f"{summary['cornell']}")
    return "\n".join(lines)
