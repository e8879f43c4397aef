"""002's grasp tables — Table VI (Cornell) and Table VII (Jacquard) — with our row beside them.

Published numbers are copied as printed in 002 (seed text ``002_cbbdfb17e729b112.txt``), with
002's reference numbers. Two facts about them that a reader comparing rows needs:

* 002's Table VI has ONE accuracy column and does not say whether it is image-wise or
  object-wise, so its rows sit in the column ``002 (split not stated)``. GR-ConvNet is not a row
  of Table VI; its Cornell numbers (RGB-D, image-wise 97.7, object-wise 96.6) are quoted from its
  own paper (Kumra et al., IROS 2020) in a separate row. 97.7 is also the accuracy 002 prints
  for Zhou [63] FCGN.
* Table VII lists GR-ConvNet as D 93.7 and RGB 91.8; its RGB-D 94.6 comes from GR-ConvNet's
  own paper, not from 002.

Our row is one test fold (or a holdout) of one checkpoint; published k-fold numbers are means
over k separately trained models. Each table also says which edge its angle test took: ours
counts a grasp correct when the angle differs by ``< 30°`` (the default), GR-ConvNet's metric by
``<= 30°`` (``evaluate.py grasp --angle-inclusive``); GR-ConvNet's IoU is rasterised, ours exact.
"""

from __future__ import annotations

from vlgrasp.results_table import ResultsTable

__all__ = ["CORNELL_002", "JACQUARD_002", "GRCONVNET_PAPER", "cornell_table", "jacquard_table",
           "metric_note"]

PRINTED = "002 (split not stated)"
CORNELL_COLUMNS = ["image-wise", "object-wise", PRINTED]
GRCONVNET_SOURCE = "Kumra et al. IROS 2020 (GR-ConvNet paper; not a row of 002)"

# (authors [ref], algorithm, accuracy %) — 002 Table VI, in its order.
CORNELL_002 = [
    ("Jiang [59]", "Fast Search", 60.5), ("Lenz [16]", "SAE, struct. reg.", 73.9),
    ("Redmon [60]", "AlexNet, MultiGrasp", 88.0), ("Wang [14]", "Two-stage closed-loop", 85.3),
    ("Asif [61]", "STEM-CaRFs", 88.2), ("Kumra [39]", "ResNet-50x2", 89.2),
    ("Morrison [62]", "GG-CNN", 73.0), ("Guo [17]", "ZF-net", 93.2),
    ("Zhou [63]", "FCGN, ResNet-101", 97.7), ("Karaoguz [64]", "GRPN", 88.7),
    ("Asif [38]", "GraspNet", 90.2), ("002 (Our)", "GraspDecoder", 98.74),
]

# (authors [ref], method, input, accuracy %) — 002 Table VII, in its order.
JACQUARD_002 = [
    ("Depierre [35]", "Jacquard", "RGB-D", 74.2), ("Morrison [62]", "GG-CNN2", "D", 84.0),
    ("Zhou [63]", "FCGN, ResNet-101", "RGB", 91.8), ("Alexandre [65]", "GQ-STN", "D", 70.8),
    ("Zhang [66]", "ROI-GD", "RGB", 90.4), ("Stefan [15]", "Det Seg", "RGB", 92.59),
    ("Stefan [15]", "Det Seg Refine", "RGB", 92.95), ("Kumra [67]", "GR-ConvNet", "D", 93.7),
    ("Kumra [67]", "GR-ConvNet", "RGB", 91.8), ("Wang [18]", "TF-Grasp", "D", 93.1),
    ("002 (Ours)", "GraspDecoder", "D", 94.5),
]

# GR-ConvNet's own RGB-D results: Cornell image-wise / object-wise, Jacquard.
GRCONVNET_PAPER = {"cornell_image": 97.7, "cornell_object": 96.6, "jacquard": 94.6}


_GRCONVNET_NOTE = ("the GR-ConvNet (RGB-D) row is quoted from GR-ConvNet's own paper, not from "
                   "002; 002's rows are copied as printed")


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
    """Table VI: 002's rows as printed, GR-ConvNet's paper row, and ours (J@1 in %) in the
    ``image-wise`` or ``object-wise`` column named by ``split_mode``."""
    table = ResultsTable("Table VI (002): grasping accuracy (%) on the Cornell dataset",
                         list(CORNELL_COLUMNS))
    for authors, algorithm, acc in CORNELL_002:
        table.add(f"{authors} {algorithm}", "002 Table VI", **{PRINTED: acc})
    table.add("Kumra GR-ConvNet (RGB-D)", GRCONVNET_SOURCE,
              **{"image-wise": GRCONVNET_PAPER["cornell_image"],
                 "object-wise": GRCONVNET_PAPER["cornell_object"]})
    column = {"image": "image-wise", "object": "object-wise"}[split_mode]
    table.add("Language-Grasp decoder (D)", f"ours ({split_desc})",
              **{column: _pct(ours["j1"])})
    table.notes += ["002 prints one accuracy per method without saying image- or object-wise",
                    _GRCONVNET_NOTE, *_protocol_notes(ours)]
    return table


def jacquard_table(ours: dict, split_desc: str) -> ResultsTable:
    """Table VII: 002's rows as printed (method and input), GR-ConvNet's RGB-D paper row, and
    ours (J@1 in %)."""
    table = ResultsTable("Table VII (002): grasping accuracy (%) on the Jacquard dataset",
                         ["accuracy"])
    for authors, method, modality, acc in JACQUARD_002:
        table.add(f"{authors} {method} ({modality})", "002 Table VII", accuracy=acc)
    table.add("Kumra GR-ConvNet (RGB-D)", GRCONVNET_SOURCE,
              accuracy=GRCONVNET_PAPER["jacquard"])
    table.add("Language-Grasp decoder (D)", f"ours ({split_desc})", accuracy=_pct(ours["j1"]))
    table.notes += [_GRCONVNET_NOTE, *_protocol_notes(ours)]
    return table
