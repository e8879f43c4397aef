"""The demo's budget planner: full schedule where it fits, cuts where they cost least accuracy
where it does not, about nine tenths of the time left filled, and the stages still to come
re-planned after each stage from the measured rate."""

from __future__ import annotations

import pytest

from demo.budget import (
    MIN_EVAL_FRACTION,
    MIN_TRAIN_FRACTION,
    PLAN_FIXED_S,
    PLAN_MARGIN,
    PlanCosts,
    plan_schedule,
    plan_seconds,
)

FULL = {"attributes": 12, "grounding": 8, "grasp": 4, "joint": 0}
EPOCH_S = {"attributes": 20.0, "grounding": 60.0, "grasp": 40.0}


def train_s(epochs):
    return sum(n * EPOCH_S[s] for s, n in epochs.items() if n)


def test_full_schedule_when_it_fits():
    s = plan_schedule(FULL, EPOCH_S, eval_s=100, trial_s=1, full_trials=20, available_s=1e4)
    assert s.full and not s.cuts
    assert s.epochs == FULL and s.train_fraction == 1.0 and s.trials == 20
    assert s.estimate_s["train_s"] == train_s(FULL)


def test_mild_cuts_take_grasp_epochs_beyond_one_then_half_the_attributes():
    over = 150  # more than the 3 grasp epochs beyond one (120 s), less than 6 attribute more
    available = train_s(FULL) + 100 + 80 - over
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, available)
    assert s.epochs == {"attributes": 10, "grounding": 8, "grasp": 1, "joint": 0}
    assert sum(s.estimate_s.values()) <= available
    assert s.cuts == ["epochs 12+8+4+0 -> 10+8+1+0"]


def test_tight_cuts_keep_grounding_longest_and_fill_the_budget():
    available = 0.5 * (train_s(FULL) + 100 + 80)
    s = plan_schedule(FULL, EPOCH_S, 100, 1, 20, available)
    assert not s.full and s.epochs["joint"] == 0
    assert all(s.epochs[k] >= 1 for k in ("attributes", "grounding", "grasp"))
    assert sum(s.estimate_s.values()) <= available
    # Nothing cheaper than the cheapest epoch is left unused.
    assert sum(s.estimate_s.values()) > available - min(EPOCH_S.values())
    share = {k: s.epochs[k] / FULL[k] for k in ("attributes", "grounding", "grasp")}
    assert share["grounding"] > share["attributes"] and share["grounding"] > share["grasp"]
    assert s.epochs["grasp"] == 1 and s.epochs["attributes"] > 1  # not starved either
    assert s.train_fraction == 1.0 and s.trials == 20
    assert "epochs 12+8+4+0 ->" in s.cuts[0]


# This machine's demo as measured: seconds of an epoch per stage, the evaluation, a trial, each
# category's start-up, and what is kept after the trials (temporal trials, teaching).
MACHINE = {"full_epochs": FULL, "epoch_s": {"attributes": 21.0, "grounding": 135.0,
                                            "grasp": 83.0},
           "eval_s": 250.0, "trial_s": 1.0, "full_trials": 20, "trial_categories": 4,
           "category_s": 3.0, "after_s": 149.0}


@pytest.mark.parametrize("left_s", [1000.0, 1300.0, 1624.0, 2000.0])
def test_the_plan_fills_about_nine_tenths_of_the_time_left(left_s):
    costs = PlanCosts(**MACHINE)
    s = costs.fit(left_s)
    assert not s.full  # every case needs cuts: the full demo takes ~36 min here
    planned = sum(s.estimate_s.values()) + costs.after_s
    assert 0.85 * left_s <= planned <= 0.95 * left_s
    assert sum(s.estimate_s.values()) <= costs.available_s(left_s)


def test_a_thirty_minute_demo_is_planned_to_end_at_about_27_minutes():
    budget, elapsed = 1800.0, 176.0  # the plan starts after the dataset and the probes
    costs = PlanCosts(**MACHINE)
    s = costs.fit(budget - elapsed)
    end = elapsed + sum(s.estimate_s.values()) + costs.after_s
    assert 0.85 * budget <= end <= 0.95 * budget
    assert s.epochs["grasp"] == 1 and s.epochs["grounding"] >= 6


def test_plan_seconds_keeps_a_small_margin_and_a_second_while_time_is_left():
    assert plan_seconds(1000.0) == pytest.approx(1000.0 * (1 - PLAN_MARGIN) - PLAN_FIXED_S)
    assert plan_seconds(1000.0, after_s=100.0) == pytest.approx(plan_seconds(1000.0) - 100.0)
    assert plan_seconds(10.0) == 1.0  # the smallest schedule, its cuts saying so
    assert plan_seconds(0.0) <= 0  # the clock is spent: plan_schedule refuses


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


# -- re-planning after each stage ---------------------------------------------------------------

class FakeClock:
    """A demo clock whose time the test sets (`t`), recording the remaining-time lines."""

    def __init__(self, budget_s: float):
        self.budget_s, self.t, self.lines = budget_s, 0.0, []

    def elapsed(self) -> float:
        return self.t

    def left(self) -> float:
        return self.budget_s - self.t

    def report(self, label: str, remaining_s: float | None = None) -> None:
        self.lines.append((label, remaining_s))


def machine_plan(left_s: float = 1624.0):
    costs = PlanCosts(**MACHINE)
    return costs, costs.fit(left_s)


def test_a_slower_rate_takes_epochs_from_later_stages_only():
    from demo.budget import replan

    costs, s = machine_plan()
    spent = s.epochs["attributes"] * costs.epoch_s["attributes"]
    slow = replan(s, costs, "attributes", 1.4, 1624.0 - 1.4 * spent)
    assert slow.epochs["attributes"] == s.epochs["attributes"]  # trained: never changed
    assert slow.epochs["grounding"] < s.epochs["grounding"]
    assert slow.epochs["grasp"] >= 1
    later_s = sum(1.4 * costs.epoch_s[k] * slow.epochs[k] for k in ("grounding", "grasp"))
    assert later_s + s.estimate_s["evaluate_s"] + s.estimate_s["trials_s"] <= \
        costs.available_s(1624.0 - 1.4 * spent)
    assert (slow.trials, slow.eval_fraction, slow.train_fraction) == \
        (s.trials, s.eval_fraction, s.train_fraction)
    assert slow.cuts[0] == "epochs 12+8+4+0 -> " + "+".join(
        str(slow.epochs[k]) for k in FULL)
    assert s.epochs["grounding"] == 6  # the input schedule is left as it was


def test_a_faster_rate_gives_epochs_back_up_to_the_full_count():
    from demo.budget import replan

    costs, s = machine_plan()
    spent = s.epochs["attributes"] * costs.epoch_s["attributes"]
    fast = replan(s, costs, "attributes", 0.7, 1624.0 - 0.7 * spent)
    assert fast.epochs["attributes"] == s.epochs["attributes"]
    assert fast.epochs["grounding"] > s.epochs["grounding"]
    assert sum(fast.epochs.values()) > sum(s.epochs.values())
    much = replan(s, costs, "attributes", 0.01, 1624.0)  # everything later fits
    assert much.epochs == {**FULL, "attributes": s.epochs["attributes"]}  # never beyond
    after_grounding = replan(s, costs, "grounding", 0.01, 1624.0)
    assert after_grounding.epochs == {**s.epochs, "grasp": FULL["grasp"]}


def test_a_replan_with_the_time_spent_keeps_one_epoch_a_stage():
    from demo.budget import replan

    costs, s = machine_plan()
    late = replan(s, costs, "attributes", 3.0, 30.0)
    assert late.epochs == {**s.epochs, "grounding": 1, "grasp": 1}


def fake_fit(epochs: dict, max_epochs: int | None = None):
    """A trainer and a module as the budget callbacks read them."""
    from types import SimpleNamespace

    from vlgrasp.langgrasp.lit.stages import StageSchedule

    hparams = {"attribute_epochs": epochs["attributes"], "grounding_epochs":
               epochs["grounding"], "grasp_epochs": epochs["grasp"],
               "joint_epochs": epochs["joint"]}
    module = SimpleNamespace(hparams=hparams, schedule=StageSchedule(hparams))
    total = module.schedule.total_epochs
    trainer = SimpleNamespace(current_epoch=0, is_global_zero=True,
                              fit_loop=SimpleNamespace(max_epochs=max_epochs or total))
    return trainer, module


def run_epochs(callbacks, trainer, module, clock, epochs, seconds_each):
    """`epochs` epoch ends, each `seconds_each` after the last (the module's stage table
    rebuilt from its hyper-parameters, as its `schedule` property does)."""
    from vlgrasp.langgrasp.lit.stages import StageSchedule

    for epoch in epochs:
        clock.t += seconds_each(epoch)
        trainer.current_epoch = epoch
        for cb in callbacks:
            cb.on_train_epoch_end(trainer, module)
        module.schedule = StageSchedule(module.hparams)


def test_the_replanner_sets_the_later_stages_and_max_epochs(capsys):
    from demo.budget import BudgetProgress, Replanner

    costs, s = machine_plan()
    clock = FakeClock(1800.0)
    clock.t = 176.0
    recorded = []
    replanner = Replanner(clock, s, costs, recorded.append)
    progress = BudgetProgress(clock, s, costs.epoch_s, costs.after_s)
    trainer, module = fake_fit(s.epochs)
    replanner.on_train_start(trainer, module)
    progress.on_train_start(trainer, module)
    n_attr = s.epochs["attributes"]
    slow = 1.5 * costs.epoch_s["attributes"]
    run_epochs([replanner, progress], trainer, module, clock, range(n_attr - 1),
               lambda e: slow)
    assert not recorded and module.hparams["grounding_epochs"] == s.epochs["grounding"]
    run_epochs([replanner, progress], trainer, module, clock, [n_attr - 1], lambda e: slow)
    assert len(recorded) == 1 and replanner.schedule is recorded[0]
    new = recorded[0]
    assert new.epochs["attributes"] == n_attr
    assert new.epochs["grounding"] < s.epochs["grounding"]
    assert module.hparams["grounding_epochs"] == new.epochs["grounding"]
    assert module.hparams["grasp_epochs"] == new.epochs["grasp"]
    assert module.hparams["attribute_epochs"] == n_attr
    assert trainer.fit_loop.max_epochs == sum(new.epochs.values())
    entry = new.replans[-1]
    assert entry["after"] == "attributes" and entry["epoch"] == n_attr
    assert entry["rate"] == pytest.approx(1.5)
    assert entry["from"] == s.epochs and entry["to"] == new.epochs
    out = capsys.readouterr().out
    assert "[demo] re-plan after attributes:" in out
    assert f"grounding {s.epochs['grounding']} -> {new.epochs['grounding']}" in out
    # The remaining-time line of that epoch already counts the re-planned epochs.
    label, remaining = clock.lines[-1]
    assert label == f"epoch {n_attr}/{sum(new.epochs.values())} [attributes]"
    later = sum(costs.epoch_s[k] * new.epochs[k] for k in ("grounding", "grasp"))
    after = s.estimate_s["evaluate_s"] + s.estimate_s["trials_s"] + costs.after_s
    assert remaining == pytest.approx(later * 1.5 + after)


def test_the_replanner_leaves_the_last_stage_and_the_middle_of_stages_alone():
    from demo.budget import Replanner

    costs, s = machine_plan()
    clock = FakeClock(1800.0)
    recorded = []
    replanner = Replanner(clock, s, costs, recorded.append)
    trainer, module = fake_fit(s.epochs)
    replanner.on_train_start(trainer, module)
    epoch = 0
    while epoch < trainer.fit_loop.max_epochs:  # as the fit loop: to the re-planned end
        run_epochs([replanner], trainer, module, clock, [epoch], lambda e: 1.0)
        epoch += 1
    # Fast epochs: a re-plan after attributes and after grounding, none after grasp.
    assert [r["after"] for r in replanner.schedule.replans] == ["attributes", "grounding"]
    assert [r["epoch"] for r in replanner.schedule.replans] == \
        [s.epochs["attributes"], s.epochs["attributes"] + FULL["grounding"]]
    assert len(recorded) == 2
    assert replanner.schedule.epochs["attributes"] == s.epochs["attributes"]
    assert all(replanner.schedule.epochs[k] <= FULL[k] for k in FULL)
    assert trainer.fit_loop.max_epochs == sum(replanner.schedule.epochs.values())


def test_last_ckpt_written_at_a_replanned_epoch_holds_the_new_stages(tmp_path):
    """A real fit, the budget callbacks appended after the trainer was built (as the demo's
    `train` does): Lightning saves checkpoints after the other callbacks' epoch ends, so the
    re-plan is in the last.ckpt of that epoch and the fit stops at the re-planned end."""
    import lightning as L
    import torch
    from lightning.pytorch.callbacks import ModelCheckpoint

    from demo.budget import BudgetProgress, Replanner
    from vlgrasp.langgrasp.lit.stages import StageSchedule

    class Staged(L.LightningModule):
        def __init__(self, attribute_epochs=1, grounding_epochs=3, grasp_epochs=0,
                     joint_epochs=0):
            super().__init__()
            self.save_hyperparameters()
            self.layer = torch.nn.Linear(2, 1)

        @property
        def schedule(self):
            return StageSchedule(self.hparams)

        def training_step(self, batch, batch_idx):
            return self.layer(batch).pow(2).mean()

        def configure_optimizers(self):
            return torch.optim.SGD(self.parameters(), lr=0.1)

        def train_dataloader(self):
            return torch.utils.data.DataLoader(torch.randn(4, 2), batch_size=2)

    full = {"attributes": 1, "grounding": 3, "grasp": 0, "joint": 0}
    costs = PlanCosts(full, {"attributes": 1.0, "grounding": 1.0}, eval_s=1.0, trial_s=0.0,
                      full_trials=0, trial_categories=0)
    schedule = costs.fit(1e4)
    assert schedule.epochs == full
    clock = FakeClock(20.0)  # the re-plan finds the time spent: grounding down to 1 epoch
    clock.elapsed = lambda: setattr(clock, "t", clock.t + 1.0) or clock.t  # 1 s a look
    recorded = []
    replanner = Replanner(clock, schedule, costs, recorded.append)
    trainer = L.Trainer(accelerator="cpu", devices=1, max_epochs=4, logger=False,
                        enable_progress_bar=False, enable_model_summary=False,
                        callbacks=[ModelCheckpoint(dirpath=tmp_path, save_last=True,
                                                   save_top_k=0,
                                                   save_on_train_epoch_end=True)])
    trainer.callbacks.extend([replanner, BudgetProgress(clock, schedule, costs.epoch_s)])
    module = Staged()
    trainer.fit(module)
    assert [r["to"] for r in replanner.schedule.replans] == [{**full, "grounding": 1}]
    assert module.hparams["grounding_epochs"] == 1 and trainer.current_epoch == 2
    last = torch.load(tmp_path / "last.ckpt", weights_only=True)
    assert last["hyper_parameters"]["grounding_epochs"] == 1
    assert last["loops"]["fit_loop"]["epoch_progress"]["current"]["processed"] == 2
    assert len(recorded) == 1


def test_a_resumed_demo_continues_the_replanned_schedule(tmp_path):
    from types import SimpleNamespace

    from helpers import ROOT

    import demo.__main__ as demo
    from demo.budget import DemoClock, replan

    costs, s = machine_plan()
    run = tmp_path / "run"
    (run / "train" / "checkpoints").mkdir(parents=True)
    (run / "train" / "checkpoints" / "last.ckpt").write_bytes(b"")  # a fit to resume
    from vlgrasp.core.io import atomic_write_json

    atomic_write_json(run / "plan.json", {"schedule": s.to_dict(), "costs": costs.to_dict(),
                                          "planned_s": 1600.0})
    new = replan(s, costs, "attributes", 0.5, 1500.0)
    new.replans.append({"after": "attributes"})
    demo.store_schedule(run / "plan.json", new)
    args = SimpleNamespace(run=run, train_config=ROOT / "configs" / "demo.yaml",
                           schedule=None, trials=20, skip=[])
    resumed = demo.plan(args, DemoClock(1800.0), tmp_path / "no-data", None)
    assert resumed.schedule == new and resumed.schedule != s
    assert resumed.costs == costs and resumed.planned_s == 1600.0
    part = demo.schedule_part(resumed.schedule, 30.0, resumed.planned_s, 1650.04)
    assert part["epochs"] == new.epochs and part["replans"] == [{"after": "attributes"}]
    assert (part["budget_min"], part["planned_s"], part["elapsed_s"]) == (30.0, 1600.0, 1650.0)
