"""`make demo`: the package's main job on a fresh machine, end to end.

1. generate the default synthetic dataset into `data/generated/demo/` (resumed when present);
2. train `configs/demo.yaml` (Lightning; resumed from `last.ckpt` when present);
3. evaluate on testA, testB and the novel-objects split (grounding, the decoder on true boxes,
   referring grasp) with pictures;
4. run 20 simulated Panda trials per category of the Language-Grasp paper's Table I with the trained
   model, and the temporal trials on a small LG-TAP episode (`demo.temporal`: `trials.temporal`);
5. hold a short teaching session: two names, a category and a composite action taught at run
   time, the action executed on the simulated Panda (`demo.teaching`: `teaching`).

The demo fits a time budget (`--budget-min`, or `DEMO_BUDGET_MIN`; default 30 minutes): after
the dataset it measures this machine (a few training steps of each stage, one evaluation batch,
one simulated trial) and keeps the config's full schedule where it fits in all but a small
margin of the budget, or fewer epochs where they cost least accuracy (then fewer scenes per
epoch, trials and test images) where it does not; after each stage it re-plans the stages still
to come from the rate the training really ran at.  It prints the plan and every re-plan and
records them in `run/plan.json` (what a resumed demo continues) and the summary (`schedule`,
with the budget used; the precision chosen in `precision`).  `--budget-min 0` runs the config's
schedule unmeasured; `--schedule 12,8,4,0` fixes the epochs.

Every part fills its key of `runs/demo/summary.json` (layout: docs/design.md) once it is done;
a part not reached is absent, never zero.
"""

from __future__ import annotations

import argparse
import inspect
import math
import os
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from demo.budget import (
    MIN_TRIALS,
    BudgetProgress,
    DemoClock,
    PlanCosts,
    Replanner,
    Schedule,
    eval_seconds,
    minutes,
    step_seconds,
    trial_seconds,
    worker_start_seconds,
)
from demo.teaching import ESTIMATE_S as TEACHING_S
from demo.teaching import teaching_session
from demo.temporal import MAX_TRIALS as TEMPORAL_TRIALS
from demo.temporal import RECORD_S as TEMPORAL_RECORD_S
from demo.temporal import TRIAL_S as TEMPORAL_TRIAL_S
from demo.temporal import temporal_trials
from vlgrasp.core.io import atomic_write_json, atomic_write_text, read_json
from vlgrasp.data.synthetic.dataset import generate_dataset
from vlgrasp.data.synthetic.export import format_summary
from vlgrasp.data.synthetic.generate import GeneratorConfig
from vlgrasp.data.synthetic.preview import write_preview

DEMO_DATA = Path("data/generated/demo")
DEMO_RUN = Path("runs/demo")
DEMO_DATASET_CONFIG = Path("configs/dataset_demo.yaml")
DEMO_TRAIN_CONFIG = Path("configs/demo.yaml")
EVAL_SPLITS = ("testA", "testB", "novel")
TRIAL_CATEGORIES = ("seen", "unseen", "clutter", "unseen_pose")
# The module's stage lengths, in training order (LanguageGraspModule's arguments).
STAGE_KEYS = {"attributes": "attribute_epochs", "grounding": "grounding_epochs",
              "grasp": "grasp_epochs", "joint": "joint_epochs"}
# What the plan keeps for the temporal trials: their longest run, the episode's recording and
# every trial (`demo.temporal` cuts itself to the time left).
TEMPORAL_S = TEMPORAL_RECORD_S + TEMPORAL_TRIALS * TEMPORAL_TRIAL_S


def load_generator_config(path: Path, scenes: int | None = None) -> GeneratorConfig:
    """The generator settings of a YAML file (safe loading); unknown keys name the file."""
    with open(path, encoding="utf-8") as f:
        values = yaml.safe_load(f) or {}
    if not isinstance(values, dict):
        raise ValueError(f"{path}: expected a mapping of generator settings")
    known = set(GeneratorConfig().to_dict())
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"{path}: unknown generator keys {unknown}; known: {sorted(known)}")
    if scenes is not None:
        values["scenes"] = scenes
    return GeneratorConfig(**values)


def dataset_part(summary: dict) -> dict:
    """The `dataset` part of the demo summary (docs/design.md keys)."""
    keys = ("dir", "scenes", "objects", "expressions", "grasps", "splits")
    return {k: summary[k] for k in keys}


class Summary:
    """`runs/demo/summary.json`, rewritten atomically after every part."""

    def __init__(self, path: Path):
        self.path = path
        self.data = read_json(path) if path.exists() else {}
        self.data.setdefault("timing", {})

    def put(self, part: str, value, seconds_key: str | None = None,
            seconds: float | None = None) -> None:
        self.data[part] = value
        if seconds_key is not None:
            self.data["timing"][seconds_key] = round(seconds, 1)
        atomic_write_json(self.path, self.data, indent=2)


def _checkpoint(train_dir: Path) -> Path | None:
    last = train_dir / "checkpoints" / "last.ckpt"
    return last if last.is_file() else None


def config_epochs(config: Path) -> dict[str, int]:
    """The epochs per stage of a training config (the module's defaults where it is silent)."""
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    with open(config, encoding="utf-8") as f:
        model = (yaml.safe_load(f) or {}).get("model") or {}
    defaults = inspect.signature(LanguageGraspModule.__init__).parameters
    return {stage: int(model.get(key, defaults[key].default))
            for stage, key in STAGE_KEYS.items()}


def schedule_args(schedule: Schedule) -> list[str]:
    """LightningCLI overrides that run `schedule` (epochs per stage, their sum, the share of
    train batches)."""
    args = []
    for stage, key in STAGE_KEYS.items():
        args += [f"--model.{key}", str(schedule.epochs[stage])]
    args += ["--trainer.max_epochs", str(sum(schedule.epochs.values()))]
    if schedule.train_fraction < 1.0:  # a float: the share of batches (an int would count)
        args += ["--trainer.limit_train_batches", str(float(schedule.train_fraction))]
    return args


def rebased_config(config: Path, run: Path) -> Path:
    """`config`, or, for a run folder other than `runs/demo`, a copy under `run/` whose
    `runs/demo/...` paths (root dir, logs, checkpoints) point into `run` instead."""
    if run.resolve() == DEMO_RUN.resolve():
        return config
    text = config.read_text(encoding="utf-8").replace(f"{DEMO_RUN.as_posix()}/",
                                                       f"{run.as_posix()}/")
    out = run / f"{config.stem}.rebased.yaml"
    atomic_write_text(out, text)
    return out


def _build_cli(config: Path, data_root: Path, extra: list[str] | None = None):
    from vlgrasp.cli.train import build_cli as cli_main

    return cli_main(["--config", str(config), "--data.data_root", str(data_root),
                     *(extra or [])], run=False)


def measure_epochs(config: Path, data_root: Path, stages: list[str], steps: int = 3) -> dict:
    """Seconds of one full epoch of each of `stages` on this machine, at the precision the
    trainer chooses, from `steps` real steps each (after a warm-up step); with samples/s and
    the precision choice."""
    t = time.perf_counter()
    cli = _build_cli(config, data_root)
    build_s = time.perf_counter() - t
    dm = cli.datamodule
    dm.setup("fit")
    per_epoch = len(dm.train_dataloader())
    precision = cli.trainer.precision_choice
    clip = cli.trainer.gradient_clip_val
    step_s = {s: step_seconds(cli.model, dm, precision.precision, clip, s, steps)
              for s in stages}
    per_step = dm.hparams.batch_images * dm.hparams.queries_per_image  # at most
    return {"epoch_s": {s: step_s[s] * per_epoch for s in stages}, "step_s": step_s,
            "steps_per_epoch": per_epoch, "queries_per_step": per_step, "build_s": build_s,
            "precision": precision, "module": cli.model}


@dataclass
class Plan:
    """What `plan` decided: the `schedule` to train, the `costs` it was fitted from (None for a
    fixed or unbudgeted schedule: nothing to re-plan), and `planned_s`, the demo's elapsed
    seconds at which the plan expects it to end (None without a budget)."""

    schedule: Schedule
    costs: PlanCosts | None = None
    planned_s: float | None = None


def after_trials_s(skip) -> float:
    """Seconds a plan keeps for the parts after the trials that it does not cut: the temporal
    trials (their recording and every trial) unless `trials` is skipped, the teaching part
    unless `teaching` is."""
    return ((0.0 if "trials" in skip else TEMPORAL_S)
            + (0.0 if "teaching" in skip else TEACHING_S))


def plan(args, clock: DemoClock, data_root: Path, summary: Summary) -> Plan:
    """The stored plan when resuming a training run (re-plans included), a fixed `--schedule`,
    the config's own without a budget, or the budget's plan (written to `run/plan.json`)."""
    plan_path = args.run / "plan.json"
    full = config_epochs(args.train_config)
    if _checkpoint(args.run / "train") is not None and plan_path.is_file():
        stored = read_json(plan_path)
        print(f"[demo] resuming the planned schedule of {plan_path} (make clean-demo "
              "to plan anew)", flush=True)
        costs = PlanCosts(**stored["costs"]) if "costs" in stored else None
        return Plan(Schedule(**stored["schedule"]), costs, stored.get("planned_s"))
    if args.schedule is not None:
        epochs = dict(zip(STAGE_KEYS, args.schedule + [0] * (4 - len(args.schedule)),
                          strict=True))
        schedule = Schedule(epochs=epochs, trials=args.trials, full=epochs == full,
                            cuts=[] if epochs == full else ["--schedule given"])
        return Plan(schedule)
    if clock.budget_s is None:
        return Plan(Schedule(epochs=full, trials=args.trials))
    stages = [s for s, n in full.items() if n > 0]
    print(f"[demo] measuring this machine for the {minutes(clock.budget_s)} budget "
          f"(a few steps of {', '.join(stages)}, one evaluation batch, one trial) ...",
          flush=True)
    m = measure_epochs(args.train_config, data_root, stages)
    ev, per_query = eval_seconds(m.pop("module"), data_root, EVAL_SPLITS)
    # A neural trial: the simulated grasp plus one query.
    trial = trial_seconds() + per_query
    # Each category's trial workers load the model as this process just did.
    category_s = worker_start_seconds(m["build_s"], args.workers)

    def costs_with(after_s: float) -> PlanCosts:
        return PlanCosts(full, m["epoch_s"], ev, trial, args.trials, len(TRIAL_CATEGORIES),
                         category_s, after_s)

    # The teaching part runs after the trials: its time is kept aside unless even the
    # smallest schedule would not fit beside it (then the part skips itself at the end).
    costs, left = costs_with(after_trials_s(args.skip)), clock.left()
    schedule = costs.fit(left)
    if "teaching" not in args.skip and sum(schedule.estimate_s.values()) > \
            costs.available_s(left):
        costs = costs_with(after_trials_s([*args.skip, "teaching"]))
        schedule = costs.fit(left)
        print(f"[demo] the budget leaves no {minutes(TEACHING_S)} for the teaching part: "
              "it runs only if time is left at the end", flush=True)
    precision = m["precision"]
    rates = ", ".join(f"{s} {m['queries_per_step'] / m['step_s'][s]:.1f}" for s in stages)
    print(f"[demo] this machine: {precision.cpu.model if precision.cpu else 'GPU'}, "
          f"precision {precision.precision} ({precision.reason}); train samples/s: {rates}",
          flush=True)
    estimate = sum(schedule.estimate_s.values())
    planned_s = clock.elapsed() + estimate + costs.after_s
    verdict = "fit" if schedule.full else "fit (reduced: " + "; ".join(schedule.cuts) + ")"
    print(f"[demo] plan: {schedule.describe()} {verdict} in ~{minutes(estimate)} "
          f"of the {minutes(left)} left, {minutes(costs.after_s)} kept for the temporal "
          f"trials and teaching: the demo ends at ~{minutes(planned_s)} of "
          f"{minutes(clock.budget_s)} (full schedule: {'+'.join(map(str, full.values()))} "
          "epochs)", flush=True)
    epoch_s = {s: round(v, 2) for s, v in m["epoch_s"].items()}
    atomic_write_json(plan_path, {"schedule": schedule.to_dict(), "costs": costs.to_dict(),
                                  "planned_s": round(planned_s, 1), "epoch_s": epoch_s,
                                  "step_s": m["step_s"], "evaluate_s": ev, "trial_s": trial,
                                  "trial_category_s": category_s,
                                  "precision": precision.to_dict()}, indent=2)
    summary.put("precision", precision.to_dict())
    return Plan(schedule, costs, planned_s)


def store_schedule(plan_path: Path, schedule: Schedule) -> None:
    """`plan_path` (atomically) with `schedule` in place of its stored one, so that a resumed
    demo continues the re-planned schedule."""
    stored = read_json(plan_path) if plan_path.is_file() else {}
    atomic_write_json(plan_path, {**stored, "schedule": schedule.to_dict()}, indent=2)


def schedule_part(schedule: Schedule, budget_min: float | None, planned_s: float | None,
                  elapsed_s: float | None = None) -> dict:
    """The `schedule` part of the demo summary: the plan as trained (its re-plans in
    `replans`), the budget (`budget_min`, None without one), the elapsed seconds at which the
    plan expected the demo to end (`planned_s`) and, once it has, the demo's own (`elapsed_s`,
    this run's clock)."""
    part = {**schedule.to_dict(), "budget_min": budget_min or None, "planned_s":
            None if planned_s is None else round(planned_s, 1)}
    if elapsed_s is not None:
        part["elapsed_s"] = round(elapsed_s, 1)
    return part


def train(config: Path, train_dir: Path, data_root: Path, schedule: Schedule,
          callbacks=()) -> tuple:
    """Fit the demo config with `schedule` (resuming an interrupted fit); return the last
    checkpoint, checked to hold the last epoch of the schedule the module ended with (a
    `Replanner` among `callbacks` may have changed the later stages) and that schedule's stage
    epochs in its hyper-parameters: what is evaluated must be what was trained.  `callbacks`:
    extra callbacks, in order (the budget's re-plan, then its remaining-time line)."""
    from vlgrasp.langgrasp.checkpoint import epochs_trained, read_checkpoint
    from vlgrasp.langgrasp.lit.stages import StageSchedule

    cli = _build_cli(config, data_root, schedule_args(schedule))
    cli.trainer.callbacks.extend(callbacks)
    cli.trainer.fit(cli.model, datamodule=cli.datamodule, ckpt_path=_checkpoint(train_dir))
    ckpt = _checkpoint(train_dir)
    if ckpt is None:
        raise RuntimeError(f"training wrote no checkpoint under {train_dir}")
    final = StageSchedule(cli.model.hparams)
    planned, done = final.total_epochs, epochs_trained(ckpt)
    if done != planned:
        raise RuntimeError(f"{ckpt} holds {done} of the plan's {planned} epochs: the config's "
                           "last-checkpoint callback must save at every epoch end "
                           "(save_on_train_epoch_end: true)")
    stored = StageSchedule(read_checkpoint(ckpt)["hyper_parameters"])
    if stored.edges.tolist() != final.edges.tolist():
        raise RuntimeError(f"{ckpt}: its stages end at epochs {stored.edges[1:].tolist()}, "
                           f"those trained at {final.edges[1:].tolist()}")
    return ckpt, cli.trainer.precision_choice


def _group_lines(groups: dict, kind: str) -> list[str]:
    """One line per group of `evaluate_refer`'s `by_category` or `by_expression` (`kind`
    names which): queries, grounding accuracy, decoder J@1 in the true box, referring-grasp
    accuracy."""
    def fmt(v: dict, key: str, stat: str) -> str:
        return f"{v[key][stat]:.3f}" if key in v else "-"

    return [f"{kind:10s} {c:10s} n {v['grounding']['n']:4d}  "
            f"grounding {fmt(v, 'grounding', 'acc')}  grasp {fmt(v, 'grasp', 'j1')}  "
            f"refgrasp {fmt(v, 'refgrasp', 'acc')}"
            for c, v in groups.items()]


def _first_images(data_root: Path, split: str, fraction: float,
                  max_queries: float | None = None) -> int | None:
    """How many of `split`'s first images a run scores (None: all): `fraction` of them, and,
    with `max_queries`, no more than hold that many sentences (at least one image)."""
    if fraction >= 1.0 and max_queries is None:
        return None
    from vlgrasp.data.datamodules import SceneQueryDataset

    groups = SceneQueryDataset(data_root, "synthetic", "unc", split).groups
    n = len(groups) if fraction >= 1.0 else max(1, math.ceil(fraction * len(groups)))
    if max_queries is not None:
        sentences = np.cumsum([len(g) for g in groups[:n]])
        n = max(1, min(n, int(np.searchsorted(sentences, max_queries, side="right"))))
    return None if n >= len(groups) else n


def evaluate(ckpt: Path, data_root: Path, out: Path, fraction: float = 1.0,
             clock: DemoClock | None = None, reserve_s: float = 0.0) -> dict:
    """Grounding / grasp / refgrasp metrics per split, pictures under `out/<split>/`;
    `fraction` < 1 scores only that share of each split's images (a budget cut).  With a
    budgeted `clock`, each split after the first scores no more sentences than the time left
    (less `reserve_s` for the trials) allows at the pace measured on the splits before."""
    from vlgrasp.langgrasp.evaluate.metrics import GraspMeter
    from vlgrasp.langgrasp.evaluate.pictures import draw_queries
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer
    from vlgrasp.langgrasp.predictor import load_module

    module = load_module(ckpt)
    results, grasp_state, scored_images = {}, None, {}
    spent, scored = 0.0, 0
    for k, split in enumerate(EVAL_SPLITS):
        allowed = None
        if clock is not None and clock.budget_s is not None and scored:
            pace = spent / scored  # seconds a sentence, pictures included
            allowed = max(0.0, clock.left() - reserve_s) / (len(EVAL_SPLITS) - k) / pace
        images = _first_images(data_root, split, fraction, allowed)
        if allowed is not None and images is not None:
            print(f"[demo] {split}: the first {images} images to stay in the budget",
                  flush=True)
        t = time.perf_counter()
        metrics, samples = evaluate_refer(module, data_root, "synthetic", "unc", split,
                                          pictures=6, max_images=images)
        if samples:
            metrics["pictures"] = str(draw_queries(module, samples, out / split / "queries.png"))
        atomic_write_json(out / split / "metrics.json", metrics, indent=2)
        spent, scored = spent + time.perf_counter() - t, scored + metrics["grounding"]["n"]
        results[split] = metrics
        print(f"[demo] {split}: {metrics['grounding']}  refgrasp {metrics.get('refgrasp')}",
              flush=True)
        for kind in ("category", "expression"):
            for line in _group_lines(metrics.get(f"by_{kind}", {}), kind):
                print(f"[demo]   {line}", flush=True)
        if split != "novel" and "grasp" in metrics:
            m = GraspMeter.from_state(_grasp_state(metrics["grasp"]))
            grasp_state = m if grasp_state is None else grasp_state.merge(m)
        scored_images[split] = images
    heldout = evaluate_heldout(module, data_root, out / "heldout_phrasing", scored_images,
                               clock, reserve_s, spent / max(scored, 1))
    return {"per_split": results, "grasp": grasp_state.compute() if grasp_state else None,
            "heldout": heldout}


def evaluate_heldout(module, data_root: Path, out: Path, images: dict,
                     clock: DemoClock | None = None, reserve_s: float = 0.0,
                     pace_s: float = 0.0) -> dict:
    """Grounding on the same test images and referents as the template evaluation, the
    sentences written in the held-out grammar (`vlgrasp.data.synthetic.rephrase`, under
    `out`; no depth, so no grasps); a budgeted `clock` cuts each split to the sentences the
    time left (less `reserve_s`) allows at `pace_s` seconds a sentence."""
    from vlgrasp.data.synthetic.rephrase import rephrase_dataset
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer

    rephrase_dataset(data_root.parent, out, "heldout", linked=("images", "masks", "worlds"))
    results = {}
    for k, split in enumerate(EVAL_SPLITS):
        n = images.get(split)  # the template evaluation's images (None: all of them)
        if clock is not None and clock.budget_s is not None and pace_s > 0:
            allowed = max(0.0, clock.left() - reserve_s) / (len(EVAL_SPLITS) - k) / pace_s
            cap = _first_images(out / "refcoco", split, 1.0, allowed)  # None: all fit
            n = cap if n is None else n if cap is None else min(n, cap)
        metrics, _ = evaluate_refer(module, out / "refcoco", "synthetic", "unc", split,
                                    max_images=n)
        atomic_write_json(out / split / "metrics.json", metrics, indent=2)
        results[split] = metrics["grounding"]
        print(f"[demo] {split} (held-out phrasing): {metrics['grounding']}", flush=True)
    return results


def _grasp_state(g: dict) -> dict:
    n = g["n"]
    return {"n": n, "j1": round(g["j1"] * n), "j5": round(g["j5"] * n)}


def trials(ckpt: Path, out: Path, workers: int, n: int, clock: DemoClock | None = None
           ) -> dict:
    """`n` neural trials per category of the Language-Grasp paper's Table I; with a budgeted
    `clock`, each category after the first runs only as many as the time left allows at the pace
    measured so far (at least `MIN_TRIALS`), and says so."""
    from sim_grasp.trials.planners import make_planner
    from sim_grasp.trials.run import run_trials

    planner = make_planner("neural", ckpt=str(ckpt))
    results, spent, done = {}, 0.0, 0
    for k, category in enumerate(TRIAL_CATEGORIES):
        count = n
        if clock is not None and clock.budget_s is not None and done:
            pace = spent / done  # seconds a trial, the runs' start-up included
            share = clock.left() / (len(TRIAL_CATEGORIES) - k)
            count = max(MIN_TRIALS, min(n, int(share / pace)))
            if count < n:
                print(f"[demo] trials: {count} of {n} for {category} to stay in the budget "
                      f"({pace:.1f} s a trial)", flush=True)
        t = time.perf_counter()
        s = run_trials(planner, category, count, 0, workers, out / category, name="neural")
        spent, done = spent + time.perf_counter() - t, done + count
        results[category] = {"success_rate": s["success_rate"], "n": s["n"],
                             "ci95": s.get("ci95"), "failures": s.get("failures")}
        print(f"[demo] trials {category}: {s['successes']}/{s['n']}", flush=True)
    return results


def _schedule_list(text: str) -> list[int]:
    try:
        epochs = [int(v) for v in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated epochs, got {text!r}") \
            from None
    if not 1 <= len(epochs) <= 4 or min(epochs) < 0 or sum(epochs) == 0:
        raise argparse.ArgumentTypeError("1-4 epoch counts >= 0 (attributes,grounding,grasp"
                                         f",joint), not all 0; got {text!r}")
    return epochs


def _budget(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected minutes, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"the budget must be >= 0 minutes, got {value:g}")
    return value


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset-config", type=Path, default=DEMO_DATASET_CONFIG)
    p.add_argument("--train-config", type=Path, default=DEMO_TRAIN_CONFIG)
    p.add_argument("--scenes", type=int, default=None, help="override the dataset size")
    p.add_argument("--workers", type=int, default=2, help="generator / trial processes")
    p.add_argument("--trials", type=int, default=20, help="simulated trials per category")
    p.add_argument("--data", type=Path, default=DEMO_DATA, help="dataset folder")
    p.add_argument("--run", type=Path, default=DEMO_RUN, help="run folder (summary.json)")
    p.add_argument("--budget-min", type=_budget,
                   default=_budget(os.environ.get("DEMO_BUDGET_MIN") or "30"),
                   help="minutes the whole demo may take (default: $DEMO_BUDGET_MIN or 30); "
                        "0 = the config's schedule, unmeasured")
    p.add_argument("--schedule", type=_schedule_list, default=None,
                   help="fixed epochs per stage, e.g. 12,8,4,0 (attributes, grounding, grasp,"
                        " joint): no measuring, no budget cuts")
    p.add_argument("--skip", nargs="*", default=[],
                   choices=("train", "evaluate", "trials", "teaching"),
                   help="parts to leave out")
    args = p.parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    import transformers  # the text branch is built several times: one load report is enough

    transformers.logging.set_verbosity_error()
    transformers.logging.disable_progress_bar()
    clock = DemoClock(args.budget_min * 60.0 if args.budget_min > 0 else None)
    args.run.mkdir(parents=True, exist_ok=True)
    summary = Summary(args.run / "summary.json")

    args.train_config = rebased_config(args.train_config, args.run)
    cfg = load_generator_config(args.dataset_config, args.scenes)
    print(f"[demo] synthetic dataset: {cfg.scenes} scenes into {args.data}", flush=True)
    t = time.perf_counter()
    data = generate_dataset(cfg, args.data, workers=args.workers, resume=True)
    print(format_summary(data))
    write_preview(args.data, args.run / "dataset_preview.png")
    summary.put("dataset", dataset_part(data), "generate_s", time.perf_counter() - t)
    clock.report("dataset ready")
    data_root = args.data / "refcoco"

    trials_n, eval_fraction, trials_reserve = args.trials, 1.0, 0.0
    if "train" not in args.skip:
        decided = plan(args, clock, data_root, summary)
        schedule, costs, planned_s = decided.schedule, decided.costs, decided.planned_s
        plan_path, budget_min = args.run / "plan.json", args.budget_min or None

        def record(replanned: Schedule) -> None:
            store_schedule(plan_path, replanned)
            summary.put("schedule", schedule_part(replanned, budget_min, planned_s))

        summary.put("schedule", schedule_part(schedule, budget_min, planned_s))
        replanner, callbacks = None, []
        if costs is not None and clock.budget_s is not None:  # nothing to fit unbudgeted
            replanner = Replanner(clock, schedule, costs, record)
            callbacks.append(replanner)  # first: the remaining-time line then follows it
        if costs is not None:
            callbacks.append(BudgetProgress(clock, schedule, costs.epoch_s, costs.after_s))
        t = time.perf_counter()
        ckpt, precision = train(args.train_config, args.run / "train", data_root, schedule,
                                callbacks)
        schedule = replanner.schedule if replanner is not None else schedule
        summary.put("schedule", schedule_part(schedule, budget_min, planned_s))
        trials_n, eval_fraction = schedule.trials, schedule.eval_fraction
        # The evaluation leaves the trials and the parts after them their planned time.
        trials_reserve = (schedule.estimate_s.get("trials_s", 0.0)
                          + (costs.after_s if costs is not None else 0.0))
        summary.put("precision", precision.to_dict())
        summary.put("checkpoint", str(ckpt), "train_s", time.perf_counter() - t)
        clock.report("training done")
    ckpt = _checkpoint(args.run / "train")
    if ckpt is not None and "evaluate" not in args.skip:
        t = time.perf_counter()
        ev = evaluate(ckpt, data_root, args.run / "eval", eval_fraction, clock,
                      reserve_s=trials_reserve)
        per = ev["per_split"]
        summary.put("grounding", {s: {k: per[s]["grounding"][k] for k in ("acc", "miou")}
                                  for s in per})
        summary.put("grounding_heldout_phrasing",
                    {s: {k: g[k] for k in ("acc", "miou", "n")} for s, g in ev["heldout"].items()})
        if ev["grasp"] is not None:
            summary.put("grasp", {"j1": ev["grasp"]["j1"], "j5": ev["grasp"]["j5"]})
            summary.put("refgrasp", {s: {"acc": per[s]["refgrasp"]["acc"]} for s in per
                                     if "refgrasp" in per[s]})
        summary.data["timing"]["evaluate_s"] = round(time.perf_counter() - t, 1)
        clock.report("evaluation done")
    if ckpt is not None and "trials" not in args.skip:
        t = time.perf_counter()
        summary.put("trials", trials(ckpt, args.run / "trials", args.workers, trials_n, clock),
                    "trials_s", time.perf_counter() - t)
        clock.report("trials done")
    if "trials" not in args.skip:  # LG-TAP needs no checkpoint
        t = time.perf_counter()
        part = temporal_trials(args.run / "temporal", clock)
        summary.put("trials", {**summary.data.get("trials", {}), "temporal": part},
                    "temporal_s", time.perf_counter() - t)
        print(f"[demo] trials temporal: {part.get('skipped') or part.get('success_rate')}"
              + (f" ({part['budget_cut']})" if "budget_cut" in part else ""), flush=True)
        clock.report("temporal trials done")
    if "teaching" not in args.skip:  # the appearance network is its own; the model optional
        t = time.perf_counter()
        part = teaching_session(args.run / "teaching", clock, ckpt)
        summary.put("teaching", part, "teaching_s", time.perf_counter() - t)
        print("[demo] teaching: " + (part.get("skipped") or
                                     f"composite {part['steps_succeeded']} of {part['steps']} "
                                     f"steps succeeded"), flush=True)
        clock.report("teaching done")
    if "schedule" in summary.data:  # the budget used: planned against elapsed
        summary.data["schedule"]["elapsed_s"] = round(clock.elapsed(), 1)
    summary.put("timing", {**summary.data["timing"], "wall_s": round(clock.elapsed(), 1)})
    print(f"[demo] summary: {summary.path}  (wall {summary.data['timing']['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
