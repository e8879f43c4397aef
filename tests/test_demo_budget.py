"""The demo's budget planner: full schedule where it fits, even cuts where it does not."""

from __future__ import annotations

import pytest

from demo.budget import MIN_EVAL_FRACTION, MIN_TRAIN_FRACTION, plan_schedule

FULL = {"attributes": 12, "grounding": 8, "grasp": 4, "joint": 0}
EPOCH_S = {"attributes": 20.0, "grounding": 60.0, "grasp": 40.0}


def train_s(epochs):
    return sum(n * EPOCH_S[s] for s, n in epochs.items() if n)


def test_full_schedule_when_it_fits():
    s = plan_schedule(FULL, EPOCH_S, eval_s=100, trial_s=1, full_trials=20, available_s=1e4)
    assert s.full and not s.cuts
    assert s.epochs == FULL and s.train_fraction == 1.0 and s.trials == 20
    assert s.estimate_s["train_s"] == train_s(FULL)


def test_epochs_cut_evenly_and_within_budget():
    available = 0.5 * (train_s(FULL) + 100 + 80)
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, available)
    assert not s.full and s.epochs["joint"] == 0
    assert all(s.epochs[k] >= 1 for k in ("attributes", "grounding", "grasp"))
    assert sum(s.estimate_s.values()) <= available
    shares = [s.epochs[k] / FULL[k] for k in ("attributes", "grounding", "grasp")]
    assert max(shares) - min(shares) <= 0.5  # no stage starved while another keeps all
    assert s.train_fraction == 1.0 and s.trials == 20
    assert "epochs 12+8+4+0 ->" in s.cuts[0]


def test_scenes_then_trials_cut_when_one_epoch_each_is_too_long():
    one_each = train_s({"attributes": 1, "grounding": 1, "grasp": 1})
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, 100 + 80 + 0.5 * one_each)
    assert s.epochs == {"attributes": 1, "grounding": 1, "grasp": 1, "joint": 0}
    assert MIN_TRAIN_FRACTION <= s.train_fraction <= 0.5
    assert s.trials == 20
    tiny = plan_schedule(FULL, EPOCH_S, 100, 1, 20, 100 + 0.2 * one_each)
    assert tiny.train_fraction == MIN_TRAIN_FRACTION
    assert tiny.trials < 20 and any("trials" in c for c in tiny.cuts)
    assert MIN_EVAL_FRACTION <= tiny.eval_fraction < 1.0
    assert sum(tiny.estimate_s.values()) <= 100 + 0.2 * one_each + 1e-6


def test_impossible_budget_says_so():
    s = plan_schedule(FULL, EPOCH_S, 1000, 10, 20, 50)
    assert any("below the smallest demo" in c for c in s.cuts)
    with pytest.raises(ValueError, match="no time left"):
        plan_schedule(FULL, EPOCH_S, 100, 1, 20, 0)


def test_describe_names_the_cut():
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, 100 + 80 + 0.3 * train_s(FULL))
    text = s.describe()
    assert "epochs (attributes/grounding/grasp/joint)" in text and "20 trials" in text


@pytest.mark.parametrize("stage", ["grounding", "grasp"])
def test_stage_module_starts_in_its_stage_and_times_real_steps(tiny_synthetic, stage):
    from helpers import tiny_config

    from demo.budget import stage_module, step_seconds
    from vlgrasp.data.datamodules import ReferDataModule
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    module = LanguageGraspModule(model=tiny_config(), attribute_epochs=0, grounding_epochs=3,
                                 grasp_epochs=2)
    copy = stage_module(module, stage)
    assert copy.stage_of(0) == stage and copy is not module
    assert module.stage_of(0) == "grounding"  # the original keeps its schedule
    dm = ReferDataModule(data_root=str(tiny_synthetic / "refcoco"), batch_images=2,
                         queries_per_image=2, num_workers=0)
    seconds = step_seconds(module, dm, "32-true", 0.5, stage, steps=2, warmup=1)
    assert 0 < seconds < 60


def test_category_start_up_counts_once_per_category():
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, 1e4, trial_categories=4, category_s=10)
    assert s.estimate_s["trials_s"] == 4 * (10 + 20 * 1)


def test_a_plan_without_trials_cuts_training_and_scoring_only():
    """The peer-baseline benchmark plans with no trials: nothing to cut there, no division by
    a trial's zero seconds; the share of test images goes instead."""
    one_each = train_s({"attributes": 1, "grounding": 1, "grasp": 1})
    s = plan_schedule(FULL, EPOCH_S, 100, 0.0, 0, 100 + 0.1 * one_each, trial_categories=0)
    assert s.trials == 0 and not any("trials" in c for c in s.cuts)
    assert s.train_fraction == MIN_TRAIN_FRACTION
    assert MIN_EVAL_FRACTION <= s.eval_fraction < 1.0
    assert s.estimate_s["trials_s"] == 0.0


def test_measure_epochs_probes_a_few_steps_and_scales_them_to_an_epoch(tiny_synthetic,
                                                                        monkeypatch):
    from helpers import ROOT

    import demo.__main__ as demo

    probed = []

    def fake_step_seconds(module, dm, precision, clip, stage, steps):
        probed.append((stage, steps))  # the probe's length, not an epoch's
        return 0.5

    monkeypatch.setattr(demo, "step_seconds", fake_step_seconds)
    m = demo.measure_epochs(ROOT / "configs" / "demo.yaml", tiny_synthetic / "refcoco",
                            ["grounding", "grasp"], steps=5)
    assert probed == [("grounding", 5), ("grasp", 5)]
    assert m["steps_per_epoch"] >= 1
    assert m["epoch_s"] == {"grounding": 0.5 * m["steps_per_epoch"],
                            "grasp": 0.5 * m["steps_per_epoch"]}
