"""Results tables in the layout of a paper's table: our rows beside published ones.

A table is a title, column names and rows; each row names its method, says where its numbers
come from (`ours` or a citation) and holds one value per column (None = not reported).  It is
written twice, as Markdown for people and as JSON for scripts, both atomically.

The module holds the table type (`ResultsTable`, `write_table`), then the Language-Grasp paper's
grounding tables (`record_result`, `published_table`) and its grasp tables (`cornell_table`,
`jacquard_table`).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, field
from pathlib import Path

from vlgrasp.core.io import atomic_write_json, atomic_write_text


@dataclass
class ResultRow:
    method: str
    source: str  # "ours", or the paper the numbers are quoted from
    values: dict[str, float | None] = field(default_factory=dict)


@dataclass
class ResultsTable:
    title: str
    columns: list[str]
    rows: list[ResultRow] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    def add(self, method: str, source: str, **values: float | None) -> ResultsTable:
        unknown = sorted(set(values) - set(self.columns))
        if unknown:
            raise ValueError(f"table {self.title!r} has no columns {unknown}; "
                             f"columns: {self.columns}")
        self.rows.append(ResultRow(method, source, dict(values)))
        return self

    def to_markdown(self, digits: int = 1) -> str:
        def cell(v):
            return "–" if v is None else f"{v:.{digits}f}"

        head = ["method", "source", *self.columns]
        lines = [f"### {self.title}", "", "| " + " | ".join(head) + " |",
                 "| " + " | ".join("---" for _ in head) + " |"]
        for r in self.rows:
            vals = [cell(r.values.get(c)) for c in self.columns]
            lines.append("| " + " | ".join([r.method, r.source, *vals]) + " |")
        lines += [""] + [f"- {n}" for n in self.notes]
        return "\n".join(lines).rstrip() + "\n"

    def to_json(self) -> dict:
        return {"title": self.title, "columns": self.columns,
                "rows": [asdict(r) for r in self.rows], "notes": self.notes}


def write_table(table: ResultsTable, out_dir: str | Path, stem: str,
                digits: int = 1) -> tuple[Path, Path]:
    """Write `<out_dir>/<stem>.md` and `<out_dir>/<stem>.json`; returns both paths."""
    out_dir = Path(out_dir)
    md = atomic_write_text(out_dir / f"{stem}.md", table.to_markdown(digits))
    js = atomic_write_json(out_dir / f"{stem}.json", table.to_json(), indent=2)
    return md, js


# ----------------------------------------------------------------------------- grounding tables
# The Language-Grasp paper's visual-grounding tables (II: RefCOCO / RefCOCO+ / RefCOCOg, III:
# Flickr30K Entities) with their published rows beside ours.
#
# The published numbers are those the paper prints (accuracy %, IoU > 0.5), transcribed as printed:
# '–' (not reported) is None, and VC's RefCOCO+ testB stays `5.318` (a misplaced decimal point
# in the paper; no number is corrected here). Our row is one per checkpoint; each
# `python evaluate.py grounding` run fills the one cell of its (dataset, split_by, split), and
# runs with the same checkpoint and `--out` accumulate into the same row.

TABLE_II_COLUMNS = ["RefCOCO val", "RefCOCO testA", "RefCOCO testB", "RefCOCO+ val",
                    "RefCOCO+ testA", "RefCOCO+ testB", "RefCOCOg val-g", "RefCOCOg val-u",
                    "RefCOCOg test-u"]
TABLE_III_COLUMNS = ["Flickr30K test"]
# (dataset, split_by, split) → column; RefCOCOg "-g" is the google split, "-u" umd.
CELLS = {("refcoco", "unc", "val"): "RefCOCO val", ("refcoco", "unc", "testA"): "RefCOCO testA",
         ("refcoco", "unc", "testB"): "RefCOCO testB", ("refcoco+", "unc", "val"): "RefCOCO+ val",
         ("refcoco+", "unc", "testA"): "RefCOCO+ testA",
         ("refcoco+", "unc", "testB"): "RefCOCO+ testB",
         ("refcocog", "google", "val"): "RefCOCOg val-g",
         ("refcocog", "umd", "val"): "RefCOCOg val-u",
         ("refcocog", "umd", "test"): "RefCOCOg test-u",
         ("flickr30k", None, "test"): "Flickr30K test"}
_ = None
# The paper's Table II: (method [ref], backbone, venue, values in TABLE_II_COLUMNS order).
TABLE_II_PUBLISHED = [
    ("CMN [42]", "VGG16", "CVPR'17", [_, 71.03, 65.77, _, 54.32, 47.76, 57.47, _, _]),
    ("VC [25]", "VGG16", "CVPR'18", [_, 73.33, 67.44, _, 58.40, 5.318, 62.30, _, _]),
    ("ParalAttn [26]", "VGG16", "CVPR'18", [_, 75.31, 65.52, _, 61.34, 50.86, 58.03, _, _]),
    ("MAttNet [29]", "ResNet-101", "CVPR'18",
     [76.65, 81.14, 69.99, 65.33, 71.62, 56.02, _, 66.58, 67.27]),
    ("LGRANs [23]", "VGG16", "CVPR'19", [_, 76.60, 66.40, _, 64.00, 53.40, 61.78, _, _]),
    ("DGA [43]", "VGG16", "ICCV'19", [_, 78.42, 65.53, _, 69.07, 51.99, _, _, 63.28]),
    ("RvG-Tree [44]", "ResNet-101", "TPAMI'19",
     [75.06, 78.61, 69.85, 63.51, 67.45, 56.66, _, 66.95, 66.51]),
    ("NMTree [45]", "ResNet-101", "ICCV'19",
     [76.41, 81.21, 70.09, 66.46, 72.02, 57.52, 64.62, 65.87, 66.44]),
    ("Ref-NMS [46]", "ResNet-101", "AAAI'21",
     [80.70, 84.00, 76.04, 68.25, 73.68, 59.42, _, 70.55, 70.62]),
    ("CMRE [47]", "ResNet-101", "TPAMI'21", [_, 82.53, 68.58, _, 75.76, 57.27, _, _, 67.38]),
    ("CM-A-E [48]", "ResNet-101", "CVPR'19",
     [78.35, 83.14, 71.32, 68.09, 73.65, 58.03, _, 67.99, 68.67]),
    ("SSG [30]", "DarkNet-53", "arXiv'18", [_, 76.51, 67.50, _, 62.14, 49.27, 47.47, 58.80, _]),
    ("FAOA [32]", "DarkNet-53", "ICCV'19",
     [72.54, 74.35, 68.50, 56.81, 60.23, 49.60, 56.12, 61.33, 60.36]),
    ("RCCF [49]", "DLA-34", "CVPR'20", [_, 81.06, 71.85, _, 70.35, 56.32, _, _, 65.73]),
    ("ReSC-Large [50]", "DarkNet-53", "ECCV'20",
     [77.63, 80.45, 72.30, 63.59, 68.36, 56.81, 63.12, 67.30, 67.20]),
    ("LBYL-Net [31]", "DarkNet-53", "CVPR'21",
     [79.67, 82.91, 74.15, 68.64, 73.38, 59.49, 62.70, _, _]),
    ("VGTR [51]", "ResNet-101", "ICME'22",
     [79.30, 82.16, 74.38, 64.40, 70.85, 55.84, 64.05, 66.83, 67.28]),
    ("Refformer [52]", "ResNet-101", "NeurIPS'21",
     [82.23, 85.59, 76.57, 71.58, 75.96, 62.16, _, 69.41, 69.40]),
    ("TransVG [53]", "ResNet-101", "ICCV'21",
     [81.02, 82.72, 78.35, 64.82, 70.70, 56.94, 67.02, 68.67, 67.73]),
    ("Language-Grasp", "ResNet-50", "Wang et al.",
     [84.19, 87.31, 79.42, 74.20, 79.50, 64.86, 71.88, 73.53, 73.90]),
    ("Language-Grasp", "ResNet-101", "Wang et al.",
     [84.55, 88.34, 80.36, 75.04, 79.54, 65.72, 72.72, 74.26, 74.09]),
]
# The paper's Table III: (method [ref], backbone, Flickr30K test accuracy %).
TABLE_III_PUBLISHED = [
    ("Similarity Net [54]", "ResNet-101", 60.89), ("CITE [24]", "ResNet-101", 61.33),
    ("PIRC [55]", "ResNet-101", 72.83), ("DDPN [56]", "ResNet-101", 73.30),
    ("LCMCG [57]", "ResNet-101", 76.74), ("ZSGNet [58]", "ResNet-50", 63.39),
    ("FAOA [32]", "DarkNet-53", 68.71), ("ReSC-Large [50]", "DarkNet-53", 69.28),
    ("TransVG [53]", "ResNet-50", 78.47), ("TransVG [53]", "ResNet-101", 79.10),
    ("Language-Grasp", "ResNet-50", 79.41), ("Language-Grasp", "ResNet-101", 80.12),
]
NOTES = ["accuracy (%): a box is correct when its IoU with the true box is ≥ 0.5 (the "
         "Language-Grasp paper says 'exceeds 0.5': evaluate.py --strict); published rows as "
         "printed there"]


def cell_of(dataset: str, split_by: str | None, split: str) -> tuple[str, str] | None:
    """``(table stem, column)`` of a result, or None when the paper reports no such cell.

    The synthetic export (not in the paper) gets its own table ``grounding_synthetic``, one column
    per split.
    """
    if dataset == "synthetic":
        return "grounding_synthetic", split
    key = (dataset, None if dataset == "flickr30k" else split_by, split)
    if key not in CELLS:
        return None
    return ("table_iii" if dataset == "flickr30k" else "table_ii"), CELLS[key]


def published_table(stem: str) -> ResultsTable:
    """The empty-of-ours table ``stem`` (``table_ii``, ``table_iii``, ``grounding_synthetic``)."""
    if stem == "table_ii":
        table = ResultsTable("Language-Grasp Table II: accuracy on RefCOCO / RefCOCO+ / RefCOCOg",
                             list(TABLE_II_COLUMNS), notes=list(NOTES))
        for method, backbone, venue, values in TABLE_II_PUBLISHED:
            table.add(f"{method} ({backbone}, {venue})", "Language-Grasp Table II",
                      **dict(zip(TABLE_II_COLUMNS, values, strict=True)))
        return table
    if stem == "table_iii":
        table = ResultsTable("Language-Grasp Table III: accuracy on Flickr30K Entities",
                             list(TABLE_III_COLUMNS), notes=list(NOTES))
        for method, backbone, value in TABLE_III_PUBLISHED:
            table.add(f"{method} ({backbone})", "Language-Grasp Table III",
                      **{TABLE_III_COLUMNS[0]: value})
        return table
    if stem == "grounding_synthetic":
        from vlgrasp.data.datasets.refcoco import SYNTHETIC_SPLITS

        return ResultsTable("Grounding accuracy on the synthetic export (not in the Language-Grasp "
                            "paper)",
                            list(SYNTHETIC_SPLITS), notes=list(NOTES))
    raise ValueError(f"unknown grounding table {stem!r}")


def _our_rows(path: Path) -> list[ResultRow]:
    """The ``ours`` rows of a table written before (none when the file is absent)."""
    if not path.is_file():
        return []
    try:
        rows = json.loads(path.read_text(encoding="utf-8"))["rows"]
        return [ResultRow(r["method"], r["source"], dict(r["values"])) for r in rows
                if str(r["source"]).startswith("ours")]
    except (ValueError, KeyError, TypeError) as err:
        raise ValueError(f"{path}: not a results table written by evaluate.py ({err}); "
                         "remove it or choose another --out") from None


def record_result(out_dir, dataset: str, split_by: str | None, split: str, accuracy: float,
                  checkpoint: str) -> tuple[Path, Path] | None:
    """Put ``accuracy`` (a fraction) into our row of its table under ``out_dir``; rewrite the
    table's ``.md`` and ``.json``. Returns their paths, or None when the cell is not in the
    paper's layout (e.g. a train split)."""
    cell = cell_of(dataset, split_by, split)
    if cell is None:
        return None
    stem, column = cell
    table = published_table(stem)
    ours = _our_rows(Path(out_dir) / f"{stem}.json")
    source = f"ours ({checkpoint})"
    row = next((r for r in ours if r.source == source), None)
    if row is None:
        row = ResultRow("vlgrasp", source, {})
        ours.append(row)
    row.values[column] = round(100.0 * float(accuracy), 2)
    table.rows += [ResultRow(r.method, r.source, {c: r.values.get(c) for c in table.columns})
                   for r in ours]
    return write_table(table, out_dir, stem, digits=2)


# --------------------------------------------------------------------------------- grasp tables
# The Language-Grasp paper's grasp tables — Table VI (Cornell) and Table VII (Jacquard) — with
# our row beside them.
#
# Published numbers are copied as printed in the paper (seed text ``002_cbbdfb17e729b112.txt``),
# with its reference numbers. Two facts about them that a reader comparing rows needs:
#
# * The paper's Table VI has ONE accuracy column and does not say whether it is image-wise or
#   object-wise, so its rows sit in the column ``Language-Grasp paper (split not stated)``.
#   GR-ConvNet is not a row of Table VI; its Cornell numbers (RGB-D, image-wise 97.7, object-wise
#   96.6) are quoted from its own paper (Kumra et al., IROS 2020) in a separate row. 97.7 is also
#   the accuracy the Language-Grasp paper prints for Zhou [63] FCGN.
# * Table VII lists GR-ConvNet as D 93.7 and RGB 91.8; its RGB-D 94.6 comes from GR-ConvNet's
#   own paper, not from the Language-Grasp paper.
#
# Our row is one test fold (or a holdout) of one checkpoint; published k-fold numbers are means
# over k separately trained models. Each table also says which edge its angle test took: ours
# counts a grasp correct when the angle differs by ``< 30°`` (the default), GR-ConvNet's metric by
# ``<= 30°`` (``evaluate.py grasp --angle-inclusive``); GR-ConvNet's IoU is rasterised, ours exact.

PRINTED = "Language-Grasp paper (split not stated)"
CORNELL_COLUMNS = ["image-wise", "object-wise", PRINTED]
GRCONVNET_SOURCE = "Kumra et al. IROS 2020 (GR-ConvNet paper; not a row of Language-Grasp's)"

# (authors [ref], algorithm, accuracy %) — the paper's Table VI, in its order.
CORNELL_002 = [
    ("Jiang [59]", "Fast Search", 60.5), ("Lenz [16]", "SAE, struct. reg.", 73.9),
    ("Redmon [60]", "AlexNet, MultiGrasp", 88.0), ("Wang [14]", "Two-stage closed-loop", 85.3),
    ("Asif [61]", "STEM-CaRFs", 88.2), ("Kumra [39]", "ResNet-50x2", 89.2),
    ("Morrison [62]", "GG-CNN", 73.0), ("Guo [17]", "ZF-net", 93.2),
    ("Zhou [63]", "FCGN, ResNet-101", 97.7), ("Karaoguz [64]", "GRPN", 88.7),
    ("Asif [38]", "GraspNet", 90.2), ("Language-Grasp (Our)", "GraspDecoder", 98.74),
]

# (authors [ref], method, input, accuracy %) — the paper's Table VII, in its order.
JACQUARD_002 = [
    ("Depierre [35]", "Jacquard", "RGB-D", 74.2), ("Morrison [62]", "GG-CNN2", "D", 84.0),
    ("Zhou [63]", "FCGN, ResNet-101", "RGB", 91.8), ("Alexandre [65]", "GQ-STN", "D", 70.8),
    ("Zhang [66]", "ROI-GD", "RGB", 90.4), ("Stefan [15]", "Det Seg", "RGB", 92.59),
    ("Stefan [15]", "Det Seg Refine", "RGB", 92.95), ("Kumra [67]", "GR-ConvNet", "D", 93.7),
    ("Kumra [67]", "GR-ConvNet", "RGB", 91.8), ("Wang [18]", "TF-Grasp", "D", 93.1),
    ("Language-Grasp (Ours)", "GraspDecoder", "D", 94.5),
]

# GR-ConvNet's own RGB-D results: Cornell image-wise / object-wise, Jacquard.
GRCONVNET_PAPER = {"cornell_image": 97.7, "cornell_object": 96.6, "jacquard": 94.6}


_GRCONVNET_NOTE = ("the GR-ConvNet (RGB-D) row is quoted from GR-ConvNet's own paper, not from "
                   "the Language-Grasp paper; that paper's rows are copied as printed")


def _pct(value) -> float | None:
    # An empty meter gives NaN, which is no number to print: "not measured".
    if value is None or value != value:
        return None
    return round(100.0 * float(value), 2)


def metric_note(thresholds: dict | None) -> str:
    """The rectangle metric as scored, with its angle edge: ``< 30°`` (strict, ours by default)
    or ``<= 30°`` (GR-ConvNet's); ``thresholds`` are the ``rectangle_match`` options used."""
    t = {"angle_threshold_deg": 30.0, "iou_threshold": 0.25, "angle_strict": True,
         "iou_strict": True, **(thresholds or {})}
    angle = f"{'<' if t['angle_strict'] else '<='} {t['angle_threshold_deg']:g}°"
    iou = f"{'>' if t['iou_strict'] else '>='} {t['iou_threshold']:g}"
    whose = ("ours; GR-ConvNet counts <= 30°, evaluate.py --angle-inclusive"
             if t["angle_strict"] else "GR-ConvNet's edge; our default is < 30°")
    return f"ours: correct = angle difference {angle} ({whose}) and rectangle IoU {iou}"


def _protocol_notes(ours: dict) -> list[str]:
    labels = ("USES the ground-truth grasps at test time to place the crop"
              if ours.get("uses_labels_at_test_time") else "uses no label at test time")
    return [metric_note(ours.get("thresholds")),
            f"ours: input mode {ours.get('mode')} ({labels}); J@1 = accuracy, "
            f"J@5 = {_pct(ours.get('j5'))}, n = {ours.get('n')} test images, "
            f"{ours.get('ms_per_image')} ms per image",
            "ours is one test fold of one checkpoint; published k-fold numbers average k "
            "separately trained models"]


def cornell_table(ours: dict, split_mode: str, split_desc: str) -> ResultsTable:
    """Table VI: the Language-Grasp paper's rows as printed, GR-ConvNet's paper row, and ours (J@1
    in %) in the ``image-wise`` or ``object-wise`` column named by ``split_mode``."""
    table = ResultsTable("Table VI (Language-Grasp): grasping accuracy (%) on the Cornell dataset",
                         list(CORNELL_COLUMNS))
    for authors, algorithm, acc in CORNELL_002:
        table.add(f"{authors} {algorithm}", "Language-Grasp Table VI", **{PRINTED: acc})
    table.add("Kumra GR-ConvNet (RGB-D)", GRCONVNET_SOURCE,
              **{"image-wise": GRCONVNET_PAPER["cornell_image"],
                 "object-wise": GRCONVNET_PAPER["cornell_object"]})
    column = {"image": "image-wise", "object": "object-wise"}[split_mode]
    table.add("Language-Grasp decoder (D)", f"ours ({split_desc})",
              **{column: _pct(ours["j1"])})
    table.notes += ["the Language-Grasp paper prints one accuracy per method without saying "
                    "image- or object-wise",
                    _GRCONVNET_NOTE, *_protocol_notes(ours)]
    return table


def jacquard_table(ours: dict, split_desc: str) -> ResultsTable:
    """Table VII: the Language-Grasp paper's rows as printed (method and input), GR-ConvNet's RGB-D
    paper row, and ours (J@1 in %)."""
    table = ResultsTable("Table VII (Language-Grasp): grasping accuracy (%) on the Jacquard "
                         "dataset", ["accuracy"])
    for authors, method, modality, acc in JACQUARD_002:
        table.add(f"{authors} {method} ({modality})", "Language-Grasp Table VII",
                  accuracy=acc)
    table.add("Kumra GR-ConvNet (RGB-D)", GRCONVNET_SOURCE,
              accuracy=GRCONVNET_PAPER["jacquard"])
    table.add("Language-Grasp decoder (D)", f"ours ({split_desc})", accuracy=_pct(ours["j1"]))
    table.notes += [_GRCONVNET_NOTE, *_protocol_notes(ours)]
    return table
