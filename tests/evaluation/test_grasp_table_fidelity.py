"""The grasp benchmark tables say which edge their angle test took: ``< 30°`` (ours, the
default) or ``<= 30°`` (GR-ConvNet's), and the metric answers the exactly-30° case by it."""

from __future__ import annotations

import math

import pytest

from vlgrasp.langgrasp.evaluate.metrics import rectangle_match
from vlgrasp.langgrasp.evaluate.tables import cornell_table, jacquard_table

OURS = {"j1": 0.75, "j5": 0.875, "n": 8, "ms_per_image": 10.0, "mode": "label-free",
        "uses_labels_at_test_time": False}
STRICT = {"angle_threshold_deg": 30.0, "iou_threshold": 0.25, "angle_strict": True,
          "iou_strict": True}


def _metric_notes(table) -> list[str]:
    return [n for n in table.notes if "angle difference" in n]


@pytest.mark.parametrize("make", [lambda o: cornell_table(o, "image", "image-wise fold 0"),
                                  lambda o: jacquard_table(o, "object-wise holdout")])
def test_tables_name_the_angle_edge(make):
    (strict,) = _metric_notes(make({**OURS, "thresholds": STRICT}))
    assert "angle difference < 30°" in strict and "GR-ConvNet counts <= 30°" in strict
    assert "IoU > 0.25" in strict
    (default,) = _metric_notes(make(OURS))  # a result without thresholds used the defaults
    assert default == strict
    (inclusive,) = _metric_notes(make({**OURS, "thresholds": {**STRICT,
                                                              "angle_strict": False}}))
    assert "angle difference <= 30°" in inclusive and "GR-ConvNet's edge" in inclusive


def test_exactly_30_degrees_answers_by_the_edge():
    gt = [[100.0, 100.0, 0.0, 40.0, 20.0]]
    pred = [100.0, 100.0, math.radians(30.0), 40.0, 20.0]
    assert not rectangle_match(pred, gt, angle_strict=True)
    assert rectangle_match(pred, gt, angle_strict=False)
