"""Simulated Panda grasp trials of the Language-Grasp paper's Table I and vgn's clutter removal:
a planner callable against seeded scenes.

    python -m sim_grasp.trials --planner oracle|random|neural|dcg [--ckpt C] --trials 20 \
        --category seen|unseen|clutter|unseen_pose|new_commands|all --seed 0 [--workers 2]
    python -m sim_grasp.trials --planner lgtap|oracle|random --category temporal \
        --episode DIR [--trials 12]
    python -m sim_grasp.trials --task clutter-removal --scene pile|packed --objects 5 \
        --rounds 100 --planner oracle|random|neural [--ckpt C]

(`python -m sim_grasp.trials --help` lists the sensor-noise, video, trajectory, `--scene-id`
and `--gui` flags; they are parsed in `sim_grasp/trials/__main__.py`.)

Each trial (vgn's `clutter_removal.run(grasp_plan_fn)`): build scene `<category>/<seed>/<i>`,
render the top-down RGB-D observation, ask the planner for a grasp on the command, execute it on
the Panda, and record the outcome.  A trial is a pure function of its scene id and the planner,
so results do not depend on `workers` or on the order the trials finish.  Bad input — an unknown
scene id, a planner that raises, a grasp outside the image or on a NaN depth pixel — fails that
trial with its reason; the run goes on and its log stays valid.  A planner that declines is not
an error: a resolver's refusal (`planners.Refusal`) ends the trial `refused`, with the sentence
as the record's `refusal`; every grasp colliding (`planners.NoClearGrasp`) ends it
`no_clear_grasp`; nothing moves in either, and the summary counts each.

Writes `<out>/finished/<trial>.json` and `.png` (each trial's record and tile, atomically, as
it finishes: `sim_grasp.trials.run_dir`; with `resume` a run keeps the finished trials there and
runs the rest), `<out>/trials.jsonl` (one record a trial, atomically rewritten; `rounds.jsonl`
for clutter removal), `<out>/summary.json` and the contact sheets `<out>/contact_sheet.png`,
`contact_sheet_2.png`, … (`report.MAX_SHEET_TRIALS` a page); prints the summary as JSON on
stdout, progress on stderr.  Clutter-removal rounds: `sim_grasp.trials.clutter`; temporal trials (an
LG-TAP episode's final scene, scene ids `temporal/<i>`): `sim_grasp.trials.temporal`.
"""

from __future__ import annotations

import sys
import time
import traceback
from collections import Counter
from dataclasses import replace
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sim_grasp.robot.grasp_executor import (
    INPUT_FAILURES,
    SUCCESS,
    GraspExecutor,
    ImageGrasp,
    TrialFailure,
    grasp_pose,
)
from sim_grasp.robot.motion import PlanningError
from sim_grasp.robot.panda import PandaBody
from sim_grasp.scenes.trial_scene import (
    CATEGORIES,
    UnknownSceneError,
    load_scene,
    noisy_view,
    scene_id,
)
from sim_grasp.trials import report, run_dir
from sim_grasp.trials.clutter import (
    DEFAULT_PROMPT,
    NO_CLEAR_GRASP,
    SCENES,
    round_id,
    run_round,
    summarize_rounds,
)
from sim_grasp.trials.place_task import add_place, place_held
from sim_grasp.trials.planners import NoClearGrasp, Planner, Refusal
from sim_grasp.trials.runner import AFTER_CAMERA, RunOptions, TrialContext, picklable, results
from sim_grasp.trials.temporal import CATEGORY as TEMPORAL_CATEGORY
from sim_grasp.trials.temporal import (
    TEMPORAL,
    context_scene,
    is_temporal,
    single_expressions,
    temporal_scene_id,
)
from sim_grasp.trials.wrist import label_bbox, wrist_view
from vlgrasp.core.io import atomic_write_json
from vlgrasp.langgrasp.evaluate.metrics import grounding_iou

DEFAULT_OUT = Path("runs/trials")
GROUNDED_IOU = 0.5  # the planner's box against the referred object's: the field's threshold
REFUSED = "refused"  # the resolver's refusal: no object named, nothing moved
DECLINED = (REFUSED, NO_CLEAR_GRASP)  # the planner's own "no", each counted in the summary
__all__ = ["AFTER_CAMERA", "TrialContext", "run_clutter_removal", "run_trial", "run_trials"]


def _failed(record: dict, reason: str, detail: str) -> dict:
    record.update(outcome=reason, success=False, detail=detail)
    return record


def run_trial(ctx: TrialContext, planner: Planner, trial: int, sid: str,
              options: RunOptions | None = None):
    """One trial → (record, before frame, after frame); never raises for bad input."""
    options = options or RunOptions()
    start = time.perf_counter()
    record: dict = {"trial": trial, "scene_id": sid, "category": None, "text": None,
                    "target": None, "n_objects": 0, "grasp": None, "outcome": None,
                    "success": False, "detail": "", "lift_m": 0.0, "sim_s": 0.0}
    blank = np.full((report.FRAME_PX, report.FRAME_PX, 3), 200, np.uint8)
    before = after = blank
    scene = None
    try:
        scene = (context_scene(ctx, sid, options.episode) if is_temporal(sid)
                 else load_scene(ctx.table, sid))
        if options.view == "fixed":  # a wrist view is taken, and corrupted, by `_attempt`
            scene = noisy_view(ctx.table, scene, options.noise)
    except UnknownSceneError as e:
        _failed(record, "unknown_scene", str(e))
    except Exception as e:  # e.g. no usable layout in MAX_TRIES draws
        _failed(record, "error", f"scene {sid!r}: {type(e).__name__}: {e}")
    if scene is not None:
        target = scene.world.objects[scene.target]
        record.update(category=scene.category, text=scene.text, n_objects=len(scene.bodies),
                      target={"id": target.id, "type": target.type, "color": target.color,
                              "size": target.size})
        seen = scene
        try:
            seen = _attempt(ctx, planner, scene, record, options)
        except Exception as e:  # a bug must not end the run: log it with where it happened
            _failed(record, "error", f"{type(e).__name__}: {e}")
            record["traceback"] = "".join(traceback.format_tb(e.__traceback__)[-3:])
        before = report.before_frame(seen.rgb, record["grasp"], _target_box(seen, options))
        after = report.fit(ctx.table.render(ctx.after_camera)[0])
    record["cause"] = cause(record)
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record, before, after


def _attempt(ctx: TrialContext, planner: Planner, scene, record: dict, options: RunOptions):
    """Observe (the wrist view, when asked), plan, convert, execute and place; fills `record`
    (outcome, grasp, lift, …); returns the scene as the planner saw it."""
    ctx.engine.configure()
    ctx.engine.reset_clock()
    robot = PandaBody(ctx.engine, ctx.kin)
    if options.view == "wrist":
        try:
            scene = noisy_view(ctx.table, wrist_view(ctx, robot, scene, options.wrist_height),
                               options.noise)
        except PlanningError as e:
            _failed(record, e.reason, f"wrist view: {e.detail}")
            return scene
    if hasattr(planner, "set_truth"):
        planner.set_truth(scene)
    try:
        raw = planner(scene.rgb.copy(), scene.depth.copy(), scene.text, scene.camera)
    except Refusal as e:
        _failed(record, REFUSED, e.sentence)
        record["refusal"] = e.sentence
        return scene
    except NoClearGrasp as e:
        _failed(record, NO_CLEAR_GRASP, str(e))
        return scene
    except Exception as e:
        _failed(record, "planner_error", f"{type(e).__name__}: {e}")
        return scene
    try:
        grasp = ImageGrasp.parse(raw)
        extras = dict(raw) if isinstance(raw, dict) else {}
        box = extras.pop("box", None)  # a planner's referred box: scored, not executed
        record["grasp"] = {k: _plain(v) for k, v in {**extras, **grasp.as_dict()}.items()}
        if box is not None:
            record.update(_grounding(box, scene, options))
        pose = grasp_pose(grasp, scene.depth, scene.camera)
    except TrialFailure as e:
        _failed(record, e.reason, e.detail)
        return scene
    record["grasp_world"] = {"position": np.round(pose.T_world_grasp[:3, 3], 5).tolist(),
                             "axis": np.round(pose.T_world_grasp[:3, 1], 5).tolist(),
                             "opening_m": round(pose.opening, 5)}
    tray = add_place(ctx, options.place)
    bodies = scene.bodies
    others = [b for i, b in enumerate(bodies) if i != scene.target]
    names = {b: o.id for b, o in zip(bodies, scene.world.objects, strict=True)}
    with options.recorder(ctx, robot) as recorder:
        result = GraspExecutor(ctx.engine, robot, ctx.kin).execute(pose, bodies[scene.target],
                                                                   others, names)
        record.update(outcome=result.outcome, success=result.outcome == SUCCESS,
                      detail=result.detail, lift_m=round(result.lift_m, 4),
                      grip_opening_m=round(result.grip_opening, 4))
        if options.place is not None:
            record["grasped"] = record["success"]
            if record["success"]:
                placed = place_held(ctx, robot, scene, options.place, tray)
                record.update(outcome=placed.outcome, success=placed.outcome == SUCCESS,
                              detail=f"{result.detail}; {placed.detail}")
    record.update(options.save(recorder, f"{record['trial']:04d}"))
    record["sim_s"] = round(ctx.engine.t, 3)
    return scene


def _plain(v):
    """A JSON-able copy of a planner's value: numpy scalars → Python, NaN/inf and anything
    else → its text (the log must stay valid JSON whatever a planner returns)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v if isinstance(v, (int, float, str, bool)) or v is None else str(v)


def _trial_work(ctx, planner, options, trial, sid):
    return run_trial(ctx, planner, trial, sid, options)


def _round_work(ctx, planner, options, index, rid, budget, prompt):
    start = time.perf_counter()
    record, before, after = run_round(ctx, planner, options, index, rid, budget, prompt)
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record, before, after


def _usable_workers(planner_fn: Planner, workers: int, options: RunOptions) -> int:
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if options.gui:
        return 1  # one window
    if workers > 1 and not picklable(planner_fn):
        print("sim_grasp.trials: the planner cannot be pickled; running in one process",
              file=sys.stderr)
        return 1
    return workers


def _run_tasks(work, planner_fn, options: RunOptions, tasks: list[tuple], workers: int,
               out: Path, log_name: str, desc: str, progress: bool, score: str,
               resume: bool = False):
    """Run `tasks` ((index, id, …) each), keeping each finished one under `<out>/finished/`
    and rewriting `<out>/<log_name>` after each; with `resume` the tasks finished there by an
    earlier run of the same identity are kept, not run.  → (records, tiles, resumed) in
    index order, `resumed` the number of tasks kept."""
    if not resume:
        run_dir.clear_finished(out)
    done = run_dir.load_finished(out, tasks) if resume else {}
    records = {i: record for i, (record, _) in done.items()}
    tiles = {i: tile for i, (_, tile) in done.items()}
    todo = [t for t in tasks if t[0] not in done]
    bar = tqdm(total=len(tasks), initial=len(done), desc=desc, unit=desc.split()[0],
               disable=not progress, dynamic_ncols=True, file=sys.stderr)
    for record, before, after in results(work, planner_fn, options, todo, workers):
        records[record["trial"]] = record
        tiles[record["trial"]] = report.tile(record, before, after)
        run_dir.save_finished(out, record, tiles[record["trial"]])
        report.write_log(out / log_name, list(records.values()))
        bar.update()
        bar.set_postfix({score: sum(r[score] for r in records.values())})
    bar.close()
    if not todo:  # all kept: the log is still this run's
        report.write_log(out / log_name, list(records.values()))
    order = sorted(records)
    return [records[i] for i in order], [tiles[i] for i in order], len(done)


def run_trials(planner_fn: Planner, category: str, trials: int = 20, seed: int = 0,
               workers: int = 1, out: str | Path | None = None, *, name: str | None = None,
               scene_ids: list[str] | None = None, first_index: int = 0,
               progress: bool = True, options: RunOptions | None = None,
               provenance: dict | None = None, resume: bool = False) -> dict:
    """Run `trials` trials of `category` (scene ids `<category>/<seed>/<i>`, or `scene_ids`)
    with `planner_fn`; write the log, summary and contact sheets under `out`; return the
    summary (with `provenance` when given; `resumed`: the trials an earlier run finished).

    `planner_fn` must be picklable for `workers > 1` (registry planners are); otherwise the
    trials run in this process.  `options`: noise, trajectories, video, window.  Trials are
    numbered from `first_index` (a re-run of one trial keeps its number).  `resume` keeps the
    trials an earlier run of the same identity finished under `out` (the caller has checked
    that identity: `sim_grasp.trials.run_dir.prepare_run_dir`).
    """
    known = {**CATEGORIES, TEMPORAL: TEMPORAL_CATEGORY}
    if category not in known:
        raise ValueError(f"unknown category {category!r}; known: {', '.join(known)}")
    name = name or getattr(planner_fn, "name", type(planner_fn).__name__)
    sids = scene_ids if scene_ids is not None else _scene_ids(category, seed, trials, options)
    out = Path(out) if out is not None else DEFAULT_OUT / f"{name}_{category}_s{seed}"
    options = replace(options or RunOptions(), out=out)
    workers = _usable_workers(planner_fn, workers, options)
    start = time.perf_counter()
    tasks = list(enumerate(sids, start=first_index))
    ordered, tiles, resumed = _run_tasks(_trial_work, planner_fn, options, tasks, workers,
                                         out, "trials.jsonl", f"trials {category}", progress,
                                         "success", resume)
    summary = {"planner": name, "category": category,
               "description": known[category].description, "seed": seed,
               **report.summarize(ordered), **_declined(ordered),
               **_view_and_place(ordered, options),
               "workers": workers, "resumed": resumed,
               "wall_s": round(time.perf_counter() - start, 2),
               "paper_table_i": known[category].paper}
    if category == TEMPORAL:
        summary["episode"] = str(options.episode)
    return _finish(summary, out, "trials.jsonl", tiles, options, provenance)


def _target_box(scene, options: RunOptions):
    """The referred object's [x, y, w, h] px in the view the planner saw: the world's box for
    the fixed camera, its labelled pixels' box for the wrist view (None when unseen)."""
    if options.view == "fixed":
        return scene.world.objects[scene.target].bbox
    return label_bbox(scene.labels, scene.target)


def _grounding(box, scene, options: RunOptions) -> dict:
    """The planner's box [x, y, w, h] px and its IoU with the referred object's box in the
    view the planner saw (`GROUNDED_IOU` or more: the grounding was right)."""
    truth = _target_box(scene, options)
    try:
        values = [float(v) for v in box]
        iou = float(grounding_iou(values, truth)) if truth is not None else 0.0
    except (TypeError, ValueError) as e:
        raise TrialFailure("invalid_grasp", f"the planner's box {box!r:.60} is not "
                           "[x, y, w, h]") from e
    return {"box": [round(v, 2) for v in values], "grounding_iou": round(iou, 4)}


def cause(record: dict) -> str | None:
    """Why a failed trial failed, by stage: ``grounding`` (the planner's box missed the
    referred object), ``approach`` (no motion, or a collision on the way down), ``grasp``
    (the fingers closed on the right object's box but did not lift and hold it), ``place``
    (held, then not put down there), ``input`` (nothing executed), ``refused`` and
    ``no_clear_grasp`` (the planner declined: `DECLINED`); None for a success."""
    if record["success"]:
        return None
    if record["outcome"] in DECLINED:
        return record["outcome"]
    if record.get("grounding_iou") is not None and record["grounding_iou"] < GROUNDED_IOU:
        return "grounding"
    outcome = record["outcome"]
    if record.get("grasped"):
        return "place"
    if outcome in ("ik_failed", "unreachable", "collision_on_approach"):
        return "approach"
    return "input" if outcome in INPUT_FAILURES else "grasp"


def _declined(records: list[dict]) -> dict:
    """How many trials ended in each of the planner's declines (`DECLINED`), zeros kept so
    that runs compare key by key."""
    return {outcome: sum(1 for r in records if r["outcome"] == outcome) for outcome in DECLINED}


def _view_and_place(records: list[dict], options: RunOptions) -> dict:
    """The summary's `view` and, with a place, the place and how many grasps held."""
    extra: dict = {"view": options.view if options.view == "fixed"
                   else f"wrist at {options.wrist_height:g} m"}
    causes = Counter(cause(r) for r in records if not r["success"])
    extra["causes"] = dict(sorted(causes.items()))
    if options.place is not None:
        extra.update(place=options.place,
                     grasped=sum(1 for r in records if r.get("grasped")))
    return extra


def _scene_ids(category: str, seed: int, trials: int, options: RunOptions | None) -> list:
    """The run's scene ids: `trials` fresh scenes, or, for `temporal`, the first `trials`
    single-answer expressions of the run's episode (fewer when it has fewer)."""
    if category != TEMPORAL:
        return [scene_id(category, seed, i) for i in range(trials)]
    if options is None or options.episode is None:
        raise ValueError("the temporal category needs an episode folder (RunOptions.episode)")
    count = min(trials, len(single_expressions(options.episode)))
    return [temporal_scene_id(i) for i in range(count)]


def _finish(summary: dict, out: Path, log_name: str, tiles: list, options: RunOptions,
            provenance: dict | None) -> dict:
    """Write the contact sheets and `summary.json` (with the noise, the log's and sheets'
    paths and the provenance); return the summary."""
    sheets = report.write_sheets(out / "contact_sheet.png", tiles)
    summary.update(noise=options.noise.as_dict() if options.noise.active else None,
                   log=str(out / log_name), contact_sheet=str(sheets[0]) if sheets else None,
                   contact_sheets=[str(p) for p in sheets])
    if provenance is not None:
        summary["provenance"] = provenance
    atomic_write_json(out / "summary.json", summary, indent=2)
    return summary


def run_clutter_removal(planner_fn: Planner, scene: str = "pile", objects: int = 5,
                        rounds: int = 10, seed: int = 0, workers: int = 1,
                        out: str | Path | None = None, *, budget: int | None = None,
                        prompt: str = DEFAULT_PROMPT, name: str | None = None,
                        round_ids: list[str] | None = None, first_index: int = 0,
                        progress: bool = True, options: RunOptions | None = None,
                        provenance: dict | None = None, resume: bool = False) -> dict:
    """`rounds` clutter-removal rounds (`sim_grasp.trials.clutter`) of `scene` with `objects`
    objects; at most `budget` grasps a round (default twice the objects).  Writes
    `<out>/rounds.jsonl`, `summary.json` and the contact sheets; returns the summary.
    `resume`: as `run_trials`'s, for rounds."""
    if scene not in SCENES:
        raise ValueError(f"unknown clutter scene {scene!r}; known: {', '.join(SCENES)}")
    if objects < 1 or rounds < 1:
        raise ValueError(f"objects and rounds must be at least 1, got {objects}, {rounds}")
    budget = 2 * objects if budget is None else budget
    if budget < 1:
        raise ValueError(f"budget must be at least 1, got {budget}")
    name = name or getattr(planner_fn, "name", type(planner_fn).__name__)
    rids = round_ids if round_ids is not None else [round_id(scene, objects, seed, i)
                                                    for i in range(rounds)]
    out = Path(out) if out is not None else DEFAULT_OUT / f"{name}_{scene}{objects}_s{seed}"
    options = replace(options or RunOptions(), out=out)
    workers = _usable_workers(planner_fn, workers, options)
    start = time.perf_counter()
    tasks = [(i, rid, budget, prompt) for i, rid in enumerate(rids, start=first_index)]
    ordered, tiles, resumed = _run_tasks(_round_work, planner_fn, options, tasks, workers,
                                         out, "rounds.jsonl", f"rounds {scene}", progress,
                                         "removed", resume)
    summary = {"task": "clutter-removal", "planner": name, "scene": scene,
               "objects_per_round": objects, "budget": budget, "prompt": prompt, "seed": seed,
               **summarize_rounds(ordered),
               "per_round": [{k: r[k] for k in ("scene_id", "objects", "attempts",
                                                "successes", "removed", "end")}
                             for r in ordered],
               "workers": workers, "resumed": resumed,
               "wall_s": round(time.perf_counter() - start, 2)}
    return _finish(summary, out, "rounds.jsonl", tiles, options, provenance)
