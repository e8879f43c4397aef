"""`evaluate_refer` and the loaded model's `evaluate_batch` on a real tiny checkpoint: each true box
decoded once for all its sentences, and the metrics broken down by category and expression."""

from __future__ import annotations

from collections import Counter

import pytest
import torch

from vlgrasp.langgrasp.predictor import answer


@pytest.mark.slow
def test_evaluation_decodes_each_true_box_once_for_all_its_sentences(trained, tiny_synthetic):
    from vlgrasp.data.datamodules import SceneQueryDataset
    from vlgrasp.langgrasp.evaluate.refer import _batches
    from vlgrasp.langgrasp.predictor import load_module
    from vlgrasp.langgrasp.query import object_rows

    module = load_module(trained).eval()
    ds = SceneQueryDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")
    batch = next(_batches(ds, 2))
    rows, inverse = object_rows(batch)
    assert len(rows) < len(batch["sentences"])  # some object has several sentences
    res = module.evaluate_batch(batch)
    assert "pred_boxes_coarse" in res["out"]  # the demo config refines its boxes
    objects = {"depth": batch["depth"], "image_index": batch["image_index"][rows]}
    once = answer(module, objects, boxes=batch["boxes"][rows])["grasps"]
    assert len(res["grasps_gt_box"]) == len(batch["sentences"])
    for i, j in enumerate(inverse):
        assert torch.equal(batch["boxes"][i], batch["boxes"][rows[j]])
        assert torch.equal(res["grasps_gt_box"][i], once[j])


@pytest.fixture(scope="module")
def train_metrics(trained, tiny_synthetic) -> tuple[dict, list[dict]]:
    """`evaluate_refer` on the fixture's train split, and that split's samples."""
    from vlgrasp.data.datasets.refcoco import ReferDataset
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer
    from vlgrasp.langgrasp.predictor import load_module

    root = tiny_synthetic / "refcoco"
    metrics, _ = evaluate_refer(load_module(trained), root, "synthetic", "unc", "train")
    return metrics, list(ReferDataset(root, "synthetic", "unc", "train"))


def _assert_adds_up(metrics: dict, groups: list[dict], figures) -> None:
    """Each overall (key, stat) figure is the query-weighted mean of `groups`' figures."""
    for key, stat in figures:
        hits = sum(v[key][stat] * v[key]["n"] for v in groups if key in v)
        assert hits == pytest.approx(metrics[key][stat] * metrics[key]["n"]), (key, stat)


@pytest.mark.slow
def test_evaluation_breaks_the_metrics_down_by_referred_category(train_metrics):
    metrics, samples = train_metrics
    per = metrics["by_category"]
    assert len(per) > 1  # the fixture refers to several categories
    assert {c: v["grounding"]["n"] for c, v in per.items()} == \
        dict(Counter(s["category"] for s in samples))
    assert {c: v["grasp"]["n"] for c, v in per.items() if "grasp" in v} == \
        dict(Counter(s["category"] for s in samples if len(s["grasps"])))
    _assert_adds_up(metrics, list(per.values()),
                    [("grounding", "acc"), ("grounding", "miou"), ("grasp", "j1"),
                     ("grasp", "j5"), ("refgrasp", "acc")])


@pytest.mark.slow
def test_evaluation_breaks_the_metrics_down_by_expression_group(train_metrics):
    from vlgrasp.data.synthetic.expressions import STRATEGIES, expression_groups

    metrics, samples = train_metrics
    per = metrics["by_expression"]
    assert {g: v["grounding"]["n"] for g, v in per.items()} == \
        dict(Counter(g for s in samples for g in expression_groups(s["sentence"])))
    # the strategies split the sentences: their figures add up to the overall ones
    strategies = [per[g] for g in STRATEGIES if g in per]
    assert len(strategies) > 1
    _assert_adds_up(metrics, strategies,
                    [("grounding", "acc"), ("grasp", "j1"), ("refgrasp", "acc")])


