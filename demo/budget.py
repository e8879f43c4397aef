"""The demo's time budget: measure this machine, then fit the training schedule to the budget.

`make demo` takes `DEMO_BUDGET_MIN` (default 30).  After the dataset exists, `measure_costs`
times a few real training steps of every stage (Lightning, the chosen precision, the real
data), one evaluation batch and one simulated trial; `plan_schedule` (pure) then keeps the
full schedule where it fits and otherwise removes epochs evenly across the stages (each
keeps at least one), then cuts the scenes seen per epoch (`limit_train_batches`) and the trials
per category — printing and recording what it cut, never silently.
"""

from __future__ import annotations

import contextlib
import copy
import logging
import math
import statistics
import time
import warnings
from dataclasses import asdict, dataclass, field

import lightning as L

# What the plan keeps aside for what it cannot measure ahead (building each part, checkpoint
# writes, validation epochs, pictures): a share of the remaining time, set above how much longer
# than their probes the parts took in budgeted demo runs (docs/experiments.md, "The demo on an
# AVX2-only CPU").
MARGIN = 0.25
MIN_TRAIN_FRACTION = 0.15  # below this share of the scenes an epoch learns too little
MIN_TRIALS = 5             # trials per category a reduced demo still runs
MIN_EVAL_FRACTION = 0.25   # share of each test split's images a reduced demo still scores


@dataclass
class Schedule:
    """Epochs per stage, the share of train scenes per epoch, trials per category, the share
    of each test split's images scored, and the estimate (seconds) of each part; `full` when
    nothing was cut."""

    epochs: dict[str, int]
    train_fraction: float = 1.0
    trials: int = 20
    eval_fraction: float = 1.0
    full: bool = True
    cuts: list[str] = field(default_factory=list)
    estimate_s: dict[str, float] = field(default_factory=dict)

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


def plan_schedule(full_epochs: dict[str, int], epoch_s: dict[str, float], eval_s: float,
                  trial_s: float, full_trials: int, available_s: float,
                  trial_categories: int = 4, category_s: float = 0.0) -> Schedule:
    """The schedule that fits `available_s` seconds.

    `full_epochs` is the config's epochs per stage (stages with 0 epochs stay 0), `epoch_s`
    the measured seconds of one full epoch of each stage, `eval_s` the evaluation's,
    `trial_s` one trial's seconds and `category_s` the start-up of each category's trial run
    (its worker processes loading the model).  Order of cuts: epochs, evenly (the stage
    furthest above its share of the full schedule loses one, each keeps >= 1); then the share
    of train scenes per epoch (down to `MIN_TRAIN_FRACTION`); then trials per category (down
    to `MIN_TRIALS`); then the share of test images scored (down to `MIN_EVAL_FRACTION`).  When
    even that does not fit, the smallest schedule is returned with a cut saying so.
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

    while total(1.0, trials) > available_s and any(n > 1 for n in epochs.values()):
        # The stage with the largest share of its full length left loses an epoch.
        stage = max((s for s in epochs if epochs[s] > 1),
                    key=lambda s: (epochs[s] / full_epochs[s], epoch_s[s]))
        epochs[stage] -= 1
    if epochs != {s: n for s, n in full_epochs.items() if n > 0}:
        cuts.append("epochs " + "+".join(map(str, full_epochs.values())) + " -> "
                    + "+".join(str(epochs.get(s, 0)) for s in full_epochs))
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
    with _quiet():
        trainer = L.Trainer(accelerator="cpu", devices=1, precision=precision,
                            max_steps=warmup + steps, limit_val_batches=0, logger=False,
                            enable_checkpointing=False, enable_progress_bar=False,
                            enable_model_summary=False, num_sanity_val_steps=0,
                            gradient_clip_val=gradient_clip_val, callbacks=[timer])
        trainer.fit(stage_module(module, stage), datamodule=datamodule)
    return statistics.median(timer.times[warmup:] or timer.times)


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
    """After every training epoch: elapsed time of the whole demo and the remaining estimate
    (the plan's epoch times, corrected by how fast this run's epochs really went, plus the
    evaluation and trials estimates)."""

    def __init__(self, clock, schedule: Schedule, epoch_s: dict[str, float]):
        self.clock = clock
        self.schedule = schedule
        self.epoch_s = epoch_s
        self.after_s = schedule.estimate_s["evaluate_s"] + schedule.estimate_s["trials_s"]
        self._start = time.perf_counter()
        self._planned_done = 0.0

    def on_train_epoch_end(self, trainer, pl_module) -> None:
        epoch = trainer.current_epoch
        stages = [s for s, n in self.schedule.epochs.items() for _ in range(n)]
        share = self.schedule.train_fraction
        self._planned_done += self.epoch_s[stages[epoch]] * share if epoch < len(stages) else 0
        ratio = (time.perf_counter() - self._start) / max(self._planned_done, 1e-9)
        left = sum(self.epoch_s[s] * share for s in stages[epoch + 1:]) * ratio
        if trainer.is_global_zero:
            stage = stages[min(epoch, len(stages) - 1)]
            self.clock.report(f"epoch {epoch + 1}/{len(stages)} [{stage}]", left + self.after_s)
