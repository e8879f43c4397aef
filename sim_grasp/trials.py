"""Simulated Panda grasp trials of 002 Table I: a planner callable against seeded scenes.

    python -m sim_grasp.trials --planner oracle|random|neural [--ckpt C] --trials 20 \
        --category seen|unseen|clutter|unseen_pose|all --seed 0 [--workers 2] [--out O]

Each trial (vgn's `clutter_removal.run(grasp_plan_fn)`): build scene `<category>/<seed>/<i>`,
render the top-down RGB-D observation, ask the planner for a grasp on the command, execute it on
the Panda, and record the outcome.  A trial is a pure function of its scene id and the planner,
so results do not depend on `workers` or on the order the trials finish.  Bad input — an unknown
scene id, a planner that raises, a grasp outside the image or on a NaN depth pixel — fails that
trial with its reason; the run goes on and its log stays valid.

Writes `<out>/trials.jsonl` (one record a trial, atomically rewritten), `<out>/summary.json`
and `<out>/contact_sheet.png`; prints the summary as JSON on stdout, progress on stderr.
"""

from __future__ import annotations

import multiprocessing as mp
import pickle
import sys
import time
import traceback
from pathlib import Path

import numpy as np
from tqdm import tqdm

from sim_grasp import report
from sim_grasp.engine import Engine
from sim_grasp.executor import (
    SUCCESS,
    GraspExecutor,
    ImageGrasp,
    TrialFailure,
    grasp_pose,
)
from sim_grasp.panda import PandaBody, PandaKinematics
from sim_grasp.planners import PLANNERS, Planner, make_planner
from sim_grasp.scene import CATEGORIES, UnknownSceneError, load_scene, scene_id
from vlgrasp.cli import OneLineParser
from vlgrasp.data.synthetic.scene import CameraSpec, TableScene
from vlgrasp.io import atomic_write_json, dumps_json

# A second, oblique camera for the "after" frame: a lifted object is invisible from above.
AFTER_CAMERA = CameraSpec(width=224, height=224, fov_y_deg=55.0, eye=(0.62, -0.75, 0.42),
                          target=(0.5, 0.0, 0.1), up=(0.0, 0.0, 1.0))
DEFAULT_OUT = Path("runs/trials")


class TrialContext:
    """One process's simulator: a PyBullet client, the table scene and the Panda model."""

    def __init__(self):
        self.engine = Engine()
        self.table = TableScene(self.engine.client)
        self.kin = PandaKinematics()
        self.after_camera = AFTER_CAMERA.camera()


def _failed(record: dict, reason: str, detail: str) -> dict:
    record.update(outcome=reason, success=False, detail=detail)
    return record


def run_trial(ctx: TrialContext, planner: Planner, trial: int, sid: str):
    """One trial → (record, before frame, after frame); never raises for bad input."""
    start = time.perf_counter()
    record: dict = {"trial": trial, "scene_id": sid, "category": None, "text": None,
                    "target": None, "n_objects": 0, "grasp": None, "outcome": None,
                    "success": False, "detail": "", "lift_m": 0.0, "sim_s": 0.0}
    blank = np.full((report.FRAME_PX, report.FRAME_PX, 3), 200, np.uint8)
    before = after = blank
    scene = None
    try:
        scene = load_scene(ctx.table, sid)
    except UnknownSceneError as e:
        _failed(record, "unknown_scene", str(e))
    except Exception as e:  # e.g. no usable layout in MAX_TRIES draws
        _failed(record, "error", f"scene {sid!r}: {type(e).__name__}: {e}")
    if scene is not None:
        target = scene.world.objects[scene.target]
        record.update(category=scene.category, text=scene.text, n_objects=len(scene.bodies),
                      target={"id": target.id, "type": target.type, "color": target.color,
                              "size": target.size})
        try:
            _attempt(ctx, planner, scene, record)
        except Exception as e:  # a bug must not end the run: log it with where it happened
            _failed(record, "error", f"{type(e).__name__}: {e}")
            record["traceback"] = "".join(traceback.format_tb(e.__traceback__)[-3:])
        before = report.before_frame(scene.rgb, record["grasp"], target.bbox)
        after = report.fit(ctx.table.render(ctx.after_camera)[0])
    record["seconds"] = round(time.perf_counter() - start, 3)
    return record, before, after


def _attempt(ctx: TrialContext, planner: Planner, scene, record: dict) -> None:
    """Plan, convert and execute; fills `record` (outcome, grasp, lift, …)."""
    if hasattr(planner, "set_truth"):
        planner.set_truth(scene)
    try:
        raw = planner(scene.rgb.copy(), scene.depth.copy(), scene.text, scene.camera)
    except Exception as e:
        _failed(record, "planner_error", f"{type(e).__name__}: {e}")
        return
    try:
        grasp = ImageGrasp.parse(raw)
        extras = raw if isinstance(raw, dict) else {}
        record["grasp"] = {k: _plain(v) for k, v in {**extras, **grasp.as_dict()}.items()}
        pose = grasp_pose(grasp, scene.depth, scene.camera)
    except TrialFailure as e:
        _failed(record, e.reason, e.detail)
        return
    record["grasp_world"] = {"position": np.round(pose.T_world_grasp[:3, 3], 5).tolist(),
                             "axis": np.round(pose.T_world_grasp[:3, 1], 5).tolist(),
                             "opening_m": round(pose.opening, 5)}
    ctx.engine.configure()
    ctx.engine.reset_clock()
    robot = PandaBody(ctx.engine, ctx.kin)
    bodies = scene.bodies
    others = [b for i, b in enumerate(bodies) if i != scene.target]
    names = {b: o.id for b, o in zip(bodies, scene.world.objects, strict=True)}
    result = GraspExecutor(ctx.engine, robot, ctx.kin).execute(pose, bodies[scene.target],
                                                               others, names)
    record.update(outcome=result.outcome, success=result.outcome == SUCCESS,
                  detail=result.detail, lift_m=round(result.lift_m, 4),
                  sim_s=round(result.sim_s, 3), grip_opening_m=round(result.grip_opening, 4))


def _plain(v):
    """A JSON-able copy of a planner's value: numpy scalars → Python, NaN/inf and anything
    else → its text (the log must stay valid JSON whatever a planner returns)."""
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not np.isfinite(v):
        return str(v)
    return v if isinstance(v, (int, float, str, bool)) or v is None else str(v)


# ---------------------------------------------------------------------------- parallel runner
_CTX: TrialContext | None = None
_PLANNER: Planner | None = None


def _init_worker(planner: Planner) -> None:
    global _CTX, _PLANNER
    _CTX, _PLANNER = TrialContext(), planner


def _work(task: tuple[int, str]):
    assert _CTX is not None and _PLANNER is not None
    return run_trial(_CTX, _PLANNER, *task)


def _picklable(obj) -> bool:
    try:
        pickle.dumps(obj)
        return True
    except Exception:
        return False


def _results(planner: Planner, tasks: list[tuple[int, str]], workers: int):
    """Yield trial results as they finish, in this process or in `workers` spawned ones."""
    if workers <= 1 or len(tasks) <= 1:
        _init_worker(planner)
        for task in tasks:
            yield _work(task)
        return
    # spawn: every worker opens its own PyBullet client and loads its own model copy.
    with mp.get_context("spawn").Pool(workers, _init_worker, (planner,)) as pool:
        yield from pool.imap_unordered(_work, tasks, chunksize=1)


def run_trials(planner_fn: Planner, category: str, trials: int = 20, seed: int = 0,
               workers: int = 1, out: str | Path | None = None, *, name: str | None = None,
               scene_ids: list[str] | None = None, progress: bool = True) -> dict:
    """Run `trials` trials of `category` (scene ids `<category>/<seed>/<i>`, or `scene_ids`)
    with `planner_fn`; write the log, summary and contact sheet under `out`; return the summary.

    `planner_fn` must be picklable for `workers > 1` (registry planners are); otherwise the
    trials run in this process.
    """
    if category not in CATEGORIES:
        raise ValueError(f"unknown category {category!r}; known: {', '.join(CATEGORIES)}")
    name = name or getattr(planner_fn, "name", type(planner_fn).__name__)
    sids = scene_ids if scene_ids is not None else [scene_id(category, seed, i)
                                                    for i in range(trials)]
    out = Path(out) if out is not None else DEFAULT_OUT / f"{name}_{category}_s{seed}"
    if workers > 1 and not _picklable(planner_fn):
        print("sim_grasp.trials: the planner cannot be pickled; running in one process",
              file=sys.stderr)
        workers = 1
    start = time.perf_counter()
    records, tiles = {}, {}
    bar = tqdm(total=len(sids), desc=f"trials {category}", unit="trial", disable=not progress,
               dynamic_ncols=True, file=sys.stderr)
    for record, before, after in _results(planner_fn, list(enumerate(sids)), workers):
        records[record["trial"]] = record
        tiles[record["trial"]] = report.tile(record, before, after)
        report.write_log(out / "trials.jsonl", list(records.values()))
        bar.update()
        bar.set_postfix(success=sum(r["success"] for r in records.values()))
    bar.close()
    ordered = [records[i] for i in sorted(records)]
    sheet = report.write_sheet(out / "contact_sheet.png", [tiles[i] for i in sorted(tiles)])
    summary = {"planner": name, "category": category,
               "description": CATEGORIES[category].description, "seed": seed,
               **report.summarize(ordered), "workers": workers,
               "wall_s": round(time.perf_counter() - start, 2),
               "paper_table_i": CATEGORIES[category].paper,
               "log": str(out / "trials.jsonl"), "contact_sheet": str(sheet) if sheet else None}
    atomic_write_json(out / "summary.json", summary, indent=2)
    return summary


# ------------------------------------------------------------------------------------- CLI
def build_parser() -> OneLineParser:
    p = OneLineParser(prog="python -m sim_grasp.trials", description=__doc__.split("\n")[0])
    p.add_argument("--planner", required=True, choices=sorted(PLANNERS))
    p.add_argument("--ckpt", help="model checkpoint (the neural planner)")
    p.add_argument("--trials", type=int, default=20, help="trials per category (default 20)")
    p.add_argument("--category", default="seen", choices=[*CATEGORIES, "all"])
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=1, help="trial processes (default 1)")
    p.add_argument("--out", type=Path, help=f"output folder (default {DEFAULT_OUT}/…)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.trials < 1:
        parser.error("--trials must be at least 1")
    if args.planner == "neural":
        if not args.ckpt:
            parser.error("--planner neural needs --ckpt")
        if not Path(args.ckpt).is_file():
            parser.error(f"--ckpt {args.ckpt}: no such file")
    kwargs = {"ckpt": args.ckpt} if args.planner == "neural" else {}
    planner = make_planner(args.planner, **kwargs)
    if hasattr(planner, "load"):
        try:
            planner.load()  # a broken checkpoint fails here, once, not in every trial
        except Exception as e:
            parser.exit(1, f"{parser.prog}: error: cannot load --ckpt {args.ckpt}: "
                           f"{type(e).__name__}: {e}\n")
    categories = list(CATEGORIES) if args.category == "all" else [args.category]
    summaries = {}
    for category in categories:
        out = args.out / category if args.out and len(categories) > 1 else args.out
        summaries[category] = run_trials(planner, category, args.trials, args.seed,
                                         args.workers, out, name=args.planner,
                                         progress=not args.no_progress)
    if len(categories) == 1:
        print(dumps_json(summaries[categories[0]], indent=2), end="")
    else:
        print(dumps_json(_overall(args.planner, summaries), indent=2), end="")
    return 0


def _overall(planner: str, summaries: dict) -> dict:
    """The per-category summaries and their pooled success rate."""
    n = sum(s["n"] for s in summaries.values())
    k = sum(s["successes"] for s in summaries.values())
    lo, hi = report.wilson_interval(k, n)
    failures: dict[str, int] = {}
    for s in summaries.values():
        for reason, count in s["failures"].items():
            failures[reason] = failures.get(reason, 0) + count
    seconds = sum(s["seconds_per_trial"] * s["n"] for s in summaries.values()) / max(n, 1)
    return {"planner": planner, "n": n, "successes": k,
            "success_rate": round(k / n, 4) if n else 0.0, "ci95": [round(lo, 4), round(hi, 4)],
            "failures": dict(sorted(failures.items())), "seconds_per_trial": round(seconds, 3),
            "categories": summaries}


if __name__ == "__main__":
    sys.exit(main())
