"""The demo's time budget: measure this machine, fit the training schedule to the budget, and
re-plan the stages still to come after each stage from the rate the training really runs at.

`make demo` takes `DEMO_BUDGET_MIN` (default 30).  After the dataset exists, `measure_costs`
times a few real training steps of every stage (Lightning, the chosen precision, the real
data), one evaluation batch and one simulated trial; `plan_schedule` (pure) then keeps the
full schedule where it fits and otherwise removes epochs where they cost least accuracy
(`STAGE_CUTS`; each stage keeps at least one), then cuts the scenes seen per epoch
(`limit_train_batches`) and the trials per category — printing and recording what it cut,
never silently.  The plan fills all but a small margin of the time left (`plan_seconds`):
`Replanner` corrects the training estimate after every stage, so the margin need not cover it
being off.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import math
import statistics
import time
import warnings
from dataclasses import asdict, dataclass, field, replace

import lightning as L

from vlgrasp.langgrasp.lit.stages import STAGES, StageSchedule

# What a plan keeps aside of the time left for what it cannot measure ahead: a small share and
# a fixed few tens of seconds.  In a budgeted 30-minute demo the probes' estimates held (the plan
# said ~17:18 for training, evaluation and trials; they took ~16:40) and a flat quarter of the
# time left kept aside ended the demo at 19:44; the training estimate, the largest, is also
# corrected after each stage (`Replanner`).  So the share covers only the drift within a stage
# and in the parts after training, and the fixed seconds what no probe sees and costs about the
# same at any budget: building the model for the fit and for the evaluation, checkpoint writes,
# the validation epochs before the first re-plan.  Together they end a 30-minute demo at ~27.
PLAN_MARGIN = 0.06
PLAN_FIXED_S = 45.0
# The flat share of the time left kept aside by a planner that plans once and never corrects
# (benchmarks/peer_baselines.py): set above how much longer than their probes the parts took in
# budgeted demo runs (docs/experiments.md, "The demo on an AVX2-only CPU").
MARGIN = 0.25
MIN_TRAIN_FRACTION = 0.15  # below this share of the scenes an epoch learns too little
MIN_TRIALS = 5             # trials per category a reduced demo still runs
MIN_EVAL_FRACTION = 0.25   # share of each test split's images a reduced demo still scores


@dataclass(frozen=True)
class StageCut:
    """How `plan_schedule` cuts one stage's epochs.

    Attributes:
        keep: the share of its full count the first cuts leave it (they take epochs from the
            stages above this share first; 1.0: the first cuts pass the stage by; 0.0: down to
            one epoch).
        weight: how strongly the even cuts after them hold its share of its full count: the
            stage with the largest share / weight loses the next epoch (higher: cut later).
    """

    keep: float
    weight: float


# The order of cuts: where an epoch less costs the demo's accuracy least.
STAGE_CUTS = {
    # Visual pre-training: cheap epochs that matter moderately (10 of 12 cost testB grounding
    # 0.913 -> 0.890: docs/experiments.md); half of them go first.
    "attributes": StageCut(keep=0.5, weight=1.0),
    # Grounding accuracy is what a short demo runs short of: never in the first cuts, and in the
    # even ones it keeps twice the share of the others.
    "grounding": StageCut(keep=1.0, weight=2.0),
    # One grasp epoch already gives nearly the full grasp quality: the epochs beyond it go first.
    "grasp": StageCut(keep=0.0, weight=1.0),
    # Everything together (0 epochs in the demo config): no measurement says otherwise, so it
    # is cut like the pre-training.
    "joint": StageCut(keep=0.5, weight=1.0),
}
DEFAULT_CUT = StageCut(keep=1.0, weight=1.0)  # a stage the table does not name: even cuts only


@dataclass
class Schedule:
    """Epochs per stage, the share of train scenes per epoch, trials per category, the share
    of each test split's images scored, and the first plan's estimate (seconds) of each part;
    `full` when nothing was cut; `replans` records each re-plan after a stage (`Replanner`)."""

    epochs: dict[str, int]
    train_fraction: float = 1.0
    trials: int = 20
    eval_fraction: float = 1.0
    full: bool = True
    cuts: list[str] = field(default_factory=list)
    estimate_s: dict[str, float] = field(default_factory=dict)
    replans: list[dict] = field(default_factory=list)

    def to_dict(self) -> dict:
        return asdict(self)

    def describe(self) -> str:
        epochs = "+".join(str(n) for n in self.epochs.values())
        names = "/".join(self.epochs)
        text = f"{epochs} epochs ({names})"
        if self.train_fraction < 1.0:
            text += f" on {self.train_fraction:.0%} of the train scenes per epoch"
        text += f", {self.trials} trials per category"
        if self.eval_fraction < 1.0:
            text += f", {self.eval_fraction:.0%} of each test split scored"
        return text


def _train_seconds(epochs: dict[str, int], epoch_s: dict[str, float], fraction: float) -> float:
    return sum(n * epoch_s[s] * fraction for s, n in epochs.items())


def _cut_key(stage: str, n: int, full_n: int, epoch_s: float) -> tuple:
    """Where the `n`-th of `full_n` epochs of `stage` stands in the order of cuts (the largest
    key is cut first): above its `StageCut.keep` floor, by how far above it (a share of its
    full count); at or below it, by its share per weight (the lighter weight on a tie); then
    the costlier epoch."""
    rule = STAGE_CUTS.get(stage, DEFAULT_CUT)
    floor = max(1, math.ceil(rule.keep * full_n))
    if n > floor:
        return (1, (n - floor) / full_n, -rule.weight, epoch_s)
    return (0, n / full_n / rule.weight, -rule.weight, epoch_s)


def _epochs_cut(full_epochs: dict[str, int], epochs: dict[str, int]) -> str | None:
    """The cut line of `epochs` against `full_epochs` (None: none cut)."""
    if all(epochs.get(s, 0) == n for s, n in full_epochs.items()):
        return None
    return ("epochs " + "+".join(map(str, full_epochs.values())) + " -> "
            + "+".join(str(epochs.get(s, 0)) for s in full_epochs))


def plan_schedule(full_epochs: dict[str, int], epoch_s: dict[str, float], eval_s: float,
                  trial_s: float, full_trials: int, available_s: float,
                  trial_categories: int = 4, category_s: float = 0.0) -> Schedule:
    """The schedule that fits `available_s` seconds.

    `full_epochs` is the config's epochs per stage (stages with 0 epochs stay 0), `epoch_s`
    the measured seconds of one full epoch of each stage, `eval_s` the evaluation's,
    `trial_s` one trial's seconds and `category_s` the start-up of each category's trial run
    (its worker processes loading the model).  Order of cuts: epochs, one at a time in the
    order of `STAGE_CUTS` (first down to each stage's `keep` share, then by share per weight;
    each keeps >= 1), and then, where the last epoch cut left room, epochs of other stages
    given back in the reverse order while they fit; then the share of train scenes per epoch
    (down to `MIN_TRAIN_FRACTION`); then trials per category (down to `MIN_TRIALS`); then the
    share of test images scored (down to `MIN_EVAL_FRACTION`).  When even that does not fit,
    the smallest schedule is returned with a cut saying so.
    """
    if available_s <= 0:
        raise ValueError(f"no time left for training (available {available_s:.0f} s)")
    epochs = {s: n for s, n in full_epochs.items() if n > 0}
    cuts: list[str] = []
    trials, scored = full_trials, 1.0

    def trials_seconds(n_trials: int) -> float:
        return trial_categories * (category_s + n_trials * trial_s)

    def total(fraction: float, n_trials: int) -> float:
        return (_train_seconds(epochs, epoch_s, fraction) + eval_s * scored
                + trials_seconds(n_trials))

    def key(stage: str, n: int) -> tuple:
        return _cut_key(stage, n, full_epochs[stage], epoch_s[stage])

    while total(1.0, trials) > available_s and any(n > 1 for n in epochs.values()):
        stage = max((s for s in epochs if epochs[s] > 1), key=lambda s: key(s, epochs[s]))
        epochs[stage] -= 1
    room = available_s - total(1.0, trials)
    while room > 0:  # the last cut may have freed more than it had to: cheaper epochs back
        fits = [s for s in epochs if epochs[s] < full_epochs[s] and epoch_s[s] <= room]
        if not fits:
            break
        stage = min(fits, key=lambda s: key(s, epochs[s] + 1))
        epochs[stage] += 1
        room -= epoch_s[stage]
    cut = _epochs_cut(full_epochs, epochs)
    if cut is not None:
        cuts.append(cut)
    fraction = 1.0
    if total(1.0, trials) > available_s:
        room = available_s - eval_s - trials_seconds(trials)
        fraction = max(MIN_TRAIN_FRACTION,
                       min(1.0, room / max(_train_seconds(epochs, epoch_s, 1.0), 1e-9)))
        fraction = math.floor(fraction * 100) / 100
        cuts.append(f"train scenes per epoch -> {fraction:.0%}")
    if full_trials and total(fraction, trials) > available_s:  # no trials: nothing to cut
        room = available_s - eval_s - _train_seconds(epochs, epoch_s, fraction)
        per_trial = trial_categories * trial_s
        trials = max(MIN_TRIALS, min(trials, int((room - trial_categories * category_s)
                                                 / per_trial)))
        cuts.append(f"trials per category {full_trials} -> {trials}")
    if total(fraction, trials) > available_s:
        room = available_s - _train_seconds(epochs, epoch_s, fraction) - trials_seconds(trials)
        scored = max(MIN_EVAL_FRACTION, min(1.0, math.floor(room / eval_s * 100) / 100))
        cuts.append(f"test images scored -> {scored:.0%}")
    if total(fraction, trials) > available_s:
        cuts.append(f"still ~{total(fraction, trials) / 60:.0f} min: the budget is below "
                    "the smallest demo on this machine")
    schedule = Schedule(epochs={s: epochs.get(s, 0) for s in full_epochs},
                        train_fraction=fraction, trials=trials, eval_fraction=scored,
                        full=not cuts, cuts=cuts)
    schedule.estimate_s = {"train_s": round(_train_seconds(epochs, epoch_s, fraction), 1),
                           "evaluate_s": round(eval_s * scored, 1),
                           "trials_s": round(trials_seconds(trials), 1)}
    return schedule


def plan_seconds(left_s: float, after_s: float = 0.0) -> float:
    """The seconds a plan may fill when `left_s` are left on the demo's clock and `after_s` are
    kept for the parts after the trials: all but `PLAN_MARGIN` of the time left and
    `PLAN_FIXED_S`; while any time is left, at least a second (`plan_schedule` then returns
    the smallest schedule, its cuts saying so)."""
    available = left_s * (1.0 - PLAN_MARGIN) - PLAN_FIXED_S - after_s
    return available if available > 0 or left_s <= 0 else min(left_s, 1.0)


@dataclass(frozen=True)
class PlanCosts:
    """What a plan is fitted from: the config's full epochs per stage and this machine's
    measured seconds (one full epoch of each stage, the evaluation, one trial, each trial
    category's start-up), the trials per category asked for, and `after_s`, the seconds kept
    for the parts after the trials that the plan does not cut (the temporal trials, the
    teaching part)."""

    full_epochs: dict[str, int]
    epoch_s: dict[str, float]
    eval_s: float
    trial_s: float
    full_trials: int
    trial_categories: int = 4
    category_s: float = 0.0
    after_s: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)

    def available_s(self, left_s: float) -> float:
        """What a plan made with `left_s` left may fill (`plan_seconds`)."""
        return plan_seconds(left_s, self.after_s)

    def fit(self, left_s: float) -> Schedule:
        """The schedule that fits the time `left_s` leaves (`plan_schedule`)."""
        return plan_schedule(self.full_epochs, self.epoch_s, self.eval_s, self.trial_s,
                             self.full_trials, self.available_s(left_s),
                             self.trial_categories, self.category_s)


def replan(schedule: Schedule, costs: PlanCosts, after: str, rate: float,
           left_s: float) -> Schedule:
    """`schedule` re-fitted once stage `after` is trained, with `left_s` seconds left.

    The stages up to `after` keep their epochs; the later ones are planned anew by
    `plan_schedule` from their full counts in `costs` (so each gains up to it, or loses down to
    1), their epochs estimated at `costs.epoch_s` times `rate` (how much longer than estimated
    this run's epochs took) and the schedule's share of train scenes.  The share of train
    scenes, the trials and the share of test images scored stay as `schedule` has them (they
    are reserved, not re-cut); `estimate_s` stays the first plan's.  Pure: recording the
    re-plan is the caller's.
    """
    names = list(schedule.epochs)
    if after not in names:
        raise ValueError(f"no stage {after!r} in the schedule {names}")
    later = [s for s in names[names.index(after) + 1:]
             if costs.full_epochs.get(s, 0) > 0 and s in costs.epoch_s]
    if not later:
        return copy.deepcopy(schedule)
    full = {s: costs.full_epochs[s] if s in later else 0 for s in names}
    epoch_s = {s: costs.epoch_s[s] * rate * schedule.train_fraction for s in later}
    fitted = plan_schedule(full, epoch_s, costs.eval_s * schedule.eval_fraction, costs.trial_s,
                           schedule.trials, costs.available_s(left_s),
                           costs.trial_categories, costs.category_s)
    epochs = {s: fitted.epochs[s] if s in later else n for s, n in schedule.epochs.items()}
    cuts = [c for c in schedule.cuts if not c.startswith("epochs ")]
    cut = _epochs_cut(costs.full_epochs, epochs)
    if cut is not None:
        cuts.insert(0, cut)
    return replace(schedule, epochs=epochs, cuts=cuts, full=not cuts,
                   estimate_s=dict(schedule.estimate_s), replans=list(schedule.replans))


def minutes(seconds: float) -> str:
    """`m:ss` of a duration in seconds."""
    seconds = max(0, round(seconds))
    return f"{seconds // 60}:{seconds % 60:02d}"


class DemoClock:
    """The demo's wall clock against its budget: `report(label, remaining_s)` prints the
    elapsed time, the remaining estimate and the budget on one line."""

    def __init__(self, budget_s: float | None):
        self.start = time.perf_counter()
        self.budget_s = budget_s

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def left(self) -> float:
        """Seconds of the budget left (inf without a budget)."""
        return math.inf if self.budget_s is None else self.budget_s - self.elapsed()

    def report(self, label: str, remaining_s: float | None = None) -> None:
        parts = [f"[demo] {label}: elapsed {minutes(self.elapsed())}"]
        if remaining_s is not None:
            parts.append(f"remaining ~{minutes(remaining_s)}")
        if self.budget_s is not None:
            parts.append(f"budget {minutes(self.budget_s)}")
        print(", ".join(parts), flush=True)


class _StepTimer(L.Callback):
    """Wall time of each training step (batch start to batch end, optimiser included)."""

    def __init__(self):
        self.times: list[float] = []
        self._t = 0.0

    def on_train_batch_start(self, trainer, pl_module, batch, batch_idx) -> None:
        self._t = time.perf_counter()

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        self.times.append(time.perf_counter() - self._t)


def stage_module(module, stage: str):
    """A fresh copy of `module`'s class whose first epoch is `stage` (the other stages 0)."""
    stages = ("attribute_epochs", "grounding_epochs", "grasp_epochs", "joint_epochs")
    key = {"attributes": "attribute_epochs"}.get(stage, f"{stage}_epochs")
    hparams = {**copy.deepcopy(dict(module.hparams)), **{k: 0 for k in stages}, key: 1}
    return type(module)(**hparams)


@contextlib.contextmanager
def _quiet():
    """Lightning's start-up lines and warnings of a throw-away probe fit, silenced (the real
    fit prints them once)."""
    logger = logging.getLogger("lightning.pytorch")
    level = logger.level
    logger.setLevel(logging.WARNING)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            yield
    finally:
        logger.setLevel(level)


def step_seconds(module, datamodule, precision: str, gradient_clip_val, stage: str,
                 steps: int = 3, warmup: int = 1) -> float:
    """Median seconds of a training step of `stage`, from `warmup + steps` real steps of a
    Lightning fit of a copy of `module` (no logger, checkpoint or validation)."""
    timer = _StepTimer()
    probe_fit(stage_module(module, stage), datamodule, precision, gradient_clip_val,
              warmup + steps, [timer])
    return statistics.median(timer.times[warmup:] or timer.times)


def probe_fit(module, datamodule, precision: str, gradient_clip_val, steps: int,
              callbacks: list) -> None:
    """`steps` real training steps of `module` in a quiet Lightning fit on the CPU (no
    logger, checkpoint or validation), with `callbacks` watching them."""
    with _quiet():
        trainer = L.Trainer(accelerator="cpu", devices=1, precision=precision,
                            max_steps=steps, limit_val_batches=0, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False,
                            enable_model_summary=False, num_sanity_val_steps=0,
                            gradient_clip_val=gradient_clip_val, callbacks=callbacks)
        trainer.fit(module, datamodule=datamodule)


def eval_seconds(module, data_root, splits: tuple[str, ...],
                 batch_images: int = 8) -> tuple[float, float]:
    """(seconds of the demo's evaluation of `splits`, seconds per query): a val batch of
    `batch_images` images loaded and evaluated (after a warm-up batch), timed whole and
    scaled by queries — the test splits hold more sentences per image than val."""
    import torch

    from vlgrasp.data.datamodules import QueryCollator, SceneQueryDataset

    val = SceneQueryDataset(data_root, "synthetic", "unc", "val", cache_images=False)
    collate = QueryCollator(None)
    module = module.eval()

    def load(start: int) -> dict:
        return collate([val[i] for i in range(start, min(start + batch_images, len(val)))])

    with torch.no_grad():
        module.evaluate_batch(load(0), grasps=True, need_attention=True)  # warm-up
        t = time.perf_counter()
        batch = load(batch_images)
        module.evaluate_batch(batch, grasps=True, need_attention=True)
        per_query = (time.perf_counter() - t) / max(len(batch["sentences"]), 1)
    module.train()
    queries = sum(len(SceneQueryDataset(data_root, "synthetic", "unc", s).refer)
                  for s in splits)
    return per_query * queries, per_query


def trial_seconds() -> float:
    """Seconds of one simulated trial: one oracle trial (scene, render, grasp, lift) timed
    whole.  Not divided among the trial workers: on a small machine torch's own threads
    already share its cores, so more workers do not finish proportionally sooner (measured in
    docs/experiments.md, "The demo on an AVX2-only CPU")."""
    import tempfile

    from sim_grasp.trials.planners import make_planner
    from sim_grasp.trials.run import run_trials

    with tempfile.TemporaryDirectory() as tmp:
        t = time.perf_counter()
        run_trials(make_planner("oracle"), "seen", 1, 0, 1, tmp, progress=False)
        return time.perf_counter() - t


def worker_start_seconds(build_s: float, workers: int) -> float:
    """Start-up of one trial run's worker pool: a fresh Python importing the simulator and
    the model stack (timed here), plus building the model (`build_s`); workers beyond the
    cores wait for them."""
    import os
    import subprocess
    import sys

    t = time.perf_counter()
    subprocess.run([sys.executable, "-c",
                    "import sim_grasp.trials.run, vlgrasp.langgrasp.lit.module"],
                   check=True, capture_output=True)
    one = time.perf_counter() - t + build_s
    return one * max(1.0, workers / max(1, os.cpu_count() or 1))  # more workers than cores


class BudgetProgress(L.Callback):
    """After every training epoch: elapsed time of the whole demo and the remaining estimate:
    the plan's epoch times of the epochs still to come, as the module's stage epochs have them
    now (so a `Replanner` placed before this callback is followed at once), corrected by how
    fast this fit's epochs really went, plus the evaluation and trials estimates and `after_s`
    (the parts after the trials).  Times are the demo clock's (`clock.elapsed()`)."""

    def __init__(self, clock, schedule: Schedule, epoch_s: dict[str, float],
                 after_s: float = 0.0):
        self.clock = clock
        self.schedule = schedule
        self.epoch_s = epoch_s
        self.after_s = (schedule.estimate_s["evaluate_s"] + schedule.estimate_s["trials_s"]
                        + after_s)
        self._start = clock.elapsed()
        self._planned_done = 0.0

    def on_train_start(self, trainer, pl_module) -> None:
        self._start = self.clock.elapsed()  # the fit's own time: not the model's build

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        epoch = trainer.current_epoch
        table = StageSchedule(pl_module.hparams)
        stages = [STAGES[table.index_of(e)].name for e in range(table.total_epochs)]
        share = self.schedule.train_fraction
        self._planned_done += self.epoch_s[stages[epoch]] * share if epoch < len(stages) else 0
        ratio = (self.clock.elapsed() - self._start) / max(self._planned_done, 1e-9)
        left = sum(self.epoch_s[s] * share for s in stages[epoch + 1:]) * ratio
        if trainer.is_global_zero:
            stage = stages[min(epoch, len(stages) - 1)]
            self.clock.report(f"epoch {epoch + 1}/{len(stages)} [{stage}]", left + self.after_s)


class Replanner(L.Callback):
    """At the end of each stage's last epoch (the last stage's excepted), the stages still to
    come re-planned (`replan`) from the rate this fit's epochs really ran at.

    The rate is the demo clock's seconds since the fit started against `costs.epoch_s` of the
    epochs trained since (times the share of train scenes), so the validation epochs and
    checkpoint writes between them count.  The new epochs go into `pl_module.hparams` (the
    module's `schedule` follows them) and `trainer.fit_loop.max_epochs`; the stages trained so
    far never change.  Lightning calls the checkpoint callbacks' `on_train_epoch_end` after
    every other callback's and the module's (`_FitLoop.on_advance_end`, whatever the order of
    `trainer.callbacks`), so the `last.ckpt` written at that epoch's end holds the new epochs.

    Each re-plan prints one `[demo] re-plan after <stage>: ...` line, is appended to the new
    schedule's `replans` and, on rank zero, handed to `record(schedule)`; `self.schedule` is
    the latest.  Meant for single-process fits (the demo's): ranks timing their epochs apart
    would plan apart.
    """

    def __init__(self, clock, schedule: Schedule, costs: PlanCosts, record=None):
        self.clock = clock
        self.schedule = schedule
        self.costs = costs
        self.record = record
        self._start: float | None = None
        self._planned = 0.0

    def on_train_start(self, trainer, pl_module) -> None:
        self._start, self._planned = self.clock.elapsed(), 0.0

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        epoch = trainer.current_epoch
        table = pl_module.schedule
        index = table.index_of(epoch)
        stage = STAGES[index].name
        self._planned += self.costs.epoch_s.get(stage, 0.0) * self.schedule.train_fraction
        end = table.bounds(epoch)[1]
        if epoch + 1 != end or end >= table.total_epochs:
            return  # within a stage, or the last one: nothing later to plan
        if self._start is None:  # driven without `on_train_start`: the clock's whole time
            self._start = 0.0
        rate = (self.clock.elapsed() - self._start) / self._planned if self._planned else 1.0
        before = replace(self.schedule, epochs={s.name: int(pl_module.hparams.get(s.epochs_arg)
                                                            or 0) for s in STAGES})
        left = self.clock.left()
        new = replan(before, self.costs, stage, rate, left)
        for s in STAGES[index + 1:]:
            pl_module.hparams[s.epochs_arg] = new.epochs[s.name]
        trainer.fit_loop.max_epochs = StageSchedule(pl_module.hparams).total_epochs
        later = [s.name for s in STAGES[index + 1:] if new.epochs[s.name] > 0]
        train_s = sum(self.costs.epoch_s[s] * rate * new.train_fraction * new.epochs[s]
                      for s in later)
        new.replans.append({"after": stage, "epoch": epoch + 1, "rate": round(rate, 3),
                            "elapsed_s": round(self.clock.elapsed(), 1),
                            "left_s": round(left, 1), "from": dict(before.epochs),
                            "to": dict(new.epochs), "train_left_s": round(train_s, 1)})
        self.schedule = new
        if getattr(trainer, "is_global_zero", True):
            changes = ", ".join(f"{s} {before.epochs[s]}" + (f" -> {new.epochs[s]}"
                                if new.epochs[s] != before.epochs[s] else "") for s in later)
            same = " (unchanged)" if new.epochs == before.epochs else ""
            print(f"[demo] re-plan after {stage}: this fit's epochs took {rate:.2f}x their "
                  f"estimate; "
                  f"{changes}{same}: ~{minutes(train_s)} more training, "
                  f"{minutes(left)} left", flush=True)
            if self.record is not None:
                self.record(new)
