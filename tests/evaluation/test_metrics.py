"""Hand-computed cases for the rectangle metric, J@k, referring accuracy and the meters."""

import math

import numpy as np
import pytest
import torch

from vlgrasp.langgrasp.evaluate.metrics import (
    GraspMeter,
    GroundingMeter,
    grasp_hits,
    grounding_hit,
    grounding_iou,
    passes,
    rectangle_match,
)

SQUARE = np.array([50.0, 50.0, 0.0, 20.0, 20.0])
# Two 10 x 10 squares 6 px apart: overlap 4 x 10 = 40, union 160 → IoU exactly 0.25.
QUARTER_PRED = np.array([5.0, 5.0, 0.0, 10.0, 10.0])
QUARTER_GT = np.array([[11.0, 5.0, 0.0, 10.0, 10.0]])


def _turned(rect, degrees):
    r = np.array(rect, dtype=float)
    r[2] = math.radians(degrees)
    return r


def test_iou_edge_strict_and_non_strict():
    assert not rectangle_match(QUARTER_PRED, QUARTER_GT)  # default: IoU > 0.25
    assert rectangle_match(QUARTER_PRED, QUARTER_GT, iou_strict=False)  # IoU ≥ 0.25
    closer = QUARTER_GT - [0.5, 0, 0, 0, 0]  # overlap 45 / 155 ≈ 0.29
    assert rectangle_match(QUARTER_PRED, closer)
    farther = QUARTER_GT + [0.5, 0, 0, 0, 0]  # overlap 35 / 165 ≈ 0.21
    assert not rectangle_match(QUARTER_PRED, farther, iou_strict=False)


def test_angle_edge_strict_and_non_strict():
    gt = _turned(SQUARE, 30)[None]  # a square turned 30° about its centre: IoU ≈ 0.73
    assert not rectangle_match(SQUARE, gt)  # default: diff < 30°
    assert rectangle_match(SQUARE, gt, angle_strict=False)  # diff ≤ 30°
    assert rectangle_match(SQUARE, _turned(SQUARE, 29.9)[None])
    assert not rectangle_match(SQUARE, _turned(SQUARE, 30.1)[None], angle_strict=False)
    assert rectangle_match(SQUARE, _turned(SQUARE, 45)[None], angle_threshold_deg=50)


def test_angle_is_pi_periodic():
    # -80° and +85° grasp axes are 15° apart.
    assert rectangle_match(_turned(SQUARE, -80), _turned(SQUARE, 85)[None])
    assert not rectangle_match(_turned(SQUARE, -80), _turned(SQUARE, 40)[None])


def test_both_tests_must_pass_against_the_same_ground_truth():
    angle_only = _turned(SQUARE, 10) + [40, 0, 0, 0, 0]  # angle fine, no overlap
    overlap_only = _turned(SQUARE, 60)  # IoU fine, angle 60° off
    assert not rectangle_match(SQUARE, np.stack([angle_only, overlap_only]))
    assert rectangle_match(SQUARE, np.stack([angle_only, overlap_only, _turned(SQUARE, 10)]))
    assert not rectangle_match(SQUARE, np.zeros((0, 5)))
    assert not rectangle_match(SQUARE, [])
    assert rectangle_match(torch.tensor(SQUARE), torch.tensor(SQUARE[None]))


@pytest.mark.parametrize("iou_strict", [True, False])
@pytest.mark.parametrize("angle_strict", [True, False])
def test_each_flag_switches_only_its_own_edge(iou_strict, angle_strict):
    kw = {"iou_strict": iou_strict, "angle_strict": angle_strict}
    # IoU exactly 0.25, angle 0° off: decided by iou_strict alone.
    assert rectangle_match(QUARTER_PRED, QUARTER_GT, **kw) is (not iou_strict)
    # Angle exactly 30° off, IoU ≈ 0.73: decided by angle_strict alone.
    assert rectangle_match(SQUARE, _turned(SQUARE, 30)[None], **kw) is (not angle_strict)


def test_passes_treats_rounding_as_a_tie():
    assert not passes(0.25 + 1e-12, 0.25, strict=True, above=True)
    assert passes(0.25 - 1e-12, 0.25, strict=False, above=True)
    assert passes(0.2500001, 0.25, strict=True, above=True)
    assert passes(0.1, 0.25, strict=True, above=False)


def test_grasp_hits_top_k():
    gts = SQUARE[None]
    miss = SQUARE + [60, 0, 0, 0, 0]
    preds = np.stack([miss, miss, SQUARE, miss, miss, miss])
    preds = np.column_stack([preds, np.linspace(1, 0, 6)])  # a score column is ignored
    assert grasp_hits(preds, gts) == {"j1": False, "j5": True}
    assert grasp_hits(preds[[2, 0]], gts) == {"j1": True, "j5": True}
    assert grasp_hits(preds[[0, 1, 3, 4, 5, 2]], gts) == {"j1": False, "j5": False}
    assert grasp_hits(np.zeros((0, 6)), gts) == {"j1": False, "j5": False}
    assert grasp_hits(torch.tensor(preds[:1]), gts, k=(1, 3)) == {"j1": False, "j3": False}
    assert grasp_hits(QUARTER_PRED[None], QUARTER_GT, iou_strict=False)["j1"]


def test_grounding_hit_edge_and_iou():
    gt = [0.0, 0.0, 10.0, 10.0]
    half = [0.0, 0.0, 10.0, 5.0]  # IoU exactly 0.5
    assert grounding_hit(half, gt)  # default IoU ≥ 0.5
    assert not grounding_hit(half, gt, strict=True)  # the Language-Grasp paper's "exceeds"
    assert not grounding_hit([0.0, 0.0, 10.0, 4.9], gt)
    assert grounding_iou(half, gt) == pytest.approx(0.5)
    np.testing.assert_allclose(grounding_iou([half, gt], [gt, gt]), [0.5, 1.0])
    with pytest.raises(ValueError, match="shapes"):
        grounding_iou([half, gt], gt)


def test_grounding_meter_accumulates_merges_and_sums_states():
    gt = np.array([[0.0, 0.0, 10.0, 10.0]] * 3)
    preds = np.array([[0.0, 0.0, 10.0, 10.0], [0.0, 0.0, 10.0, 5.0], [20.0, 20.0, 5.0, 5.0]])
    a = GroundingMeter()
    np.testing.assert_allclose(a.update(preds[:2], gt[:2]), [1.0, 0.5])
    b = GroundingMeter()
    b.update(preds[2], gt[2])
    summed = {k: a.state()[k] + b.state()[k] for k in a.state()}
    merged = GroundingMeter.from_state(summed)
    assert a.merge(b).compute() == merged.compute() == {"acc": 2 / 3, "miou": 0.5, "n": 3}
    strict = GroundingMeter(strict=True)
    strict.update(preds, gt)
    assert strict.compute()["acc"] == pytest.approx(1 / 3)
    with pytest.raises(ValueError, match="settings"):
        a.merge(strict)
    empty = GroundingMeter().compute()
    assert empty["n"] == 0 and math.isnan(empty["acc"])


def test_grasp_meter_accumulates_merges_and_sums_states():
    gts = SQUARE[None]
    miss = SQUARE + [60, 0, 0, 0, 0]
    a, b = GraspMeter(), GraspMeter()
    assert a.update(np.stack([SQUARE, miss]), gts) == {"j1": True, "j5": True}
    a.update(np.stack([miss, SQUARE]), gts)
    b.update(np.stack([miss]), gts)
    b.update(np.zeros((0, 5)), gts)
    summed = {k: a.state()[k] + b.state()[k] for k in a.state()}
    assert GraspMeter.from_state(summed).compute() == {"j1": 0.25, "j5": 0.5, "n": 4}
    assert a.merge(b).compute() == {"j1": 0.25, "j5": 0.5, "n": 4}
    loose = GraspMeter(iou_strict=False)
    loose.update(QUARTER_PRED[None], QUARTER_GT)
    assert loose.compute()["j1"] == 1.0
    with pytest.raises(ValueError, match="settings"):
        a.merge(loose)
