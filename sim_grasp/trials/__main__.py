"""`python -m sim_grasp.trials`: the trials' command line, every argument checked up front.

Bad input is refused in one line (exit 2) before any trial runs: counts below 1, a negative
seed, a `--ckpt` that is not a file or that the planner would not use, a noise setting out of
range, a `--scene-id` that names no scene, an output folder that cannot be written, a wrist
camera height the arm cannot reach, `--place` or `--view wrist` with clutter removal, an
output folder holding the results of a run with other arguments (unless `--force`; a rerun
with the same arguments resumes where the last one stopped: `sim_grasp.trials.run_dir`).  A
checkpoint that does not load exits 1, once.  The summary's `provenance` names the checkpoint
(path, SHA-256), the package version and git commit, the seed and every flag; the default
output folder names the planner, the checkpoint, the category (or scene) and the seed.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sim_grasp.media.recording import VIDEO_FORMATS
from sim_grasp.robot.sensors import SensorNoise
from sim_grasp.scenes.trial_scene import CATEGORIES, UnknownSceneError, parse_scene_id, scene_id
from sim_grasp.trials.clutter import DEFAULT_PROMPT, SCENES, parse_round_id, round_id
from sim_grasp.trials.place_task import PLACES
from sim_grasp.trials.planners import (
    CHECKPOINT_PLANNERS,
    CLEARANCE_PLANNERS,
    PLANNERS,
    make_planner,
)
from sim_grasp.trials.provenance import check_out_dir, default_out, provenance
from sim_grasp.trials.run import DEFAULT_OUT, run_clutter_removal, run_trials
from sim_grasp.trials.run_dir import RunDirError, prepare_run_dir, run_identity
from sim_grasp.trials.runner import RunOptions
from sim_grasp.trials.temporal import (
    TEMPORAL,
    parse_temporal_id,
    single_expressions,
    temporal_scene_id,
)
from sim_grasp.trials.wrist import DEFAULT_HEIGHT, HEIGHT_RANGE, VIEWS, check_height
from vlgrasp.core.arguments import OneLineParser
from vlgrasp.core.io import dumps_json

TASKS = ("grasp", "clutter-removal")
CLUTTER_PLANNERS = ("oracle", "random", "neural")  # dcg needs a world model of each view


def build_parser() -> OneLineParser:
    p = OneLineParser(prog="python -m sim_grasp.trials",
                      description="Simulated Panda grasp trials (the Language-Grasp paper's "
                      "Table I) and clutter removal (vgn) with a planner: oracle (labelled "
                      "grasps), random, neural (a checkpoint) or dcg.",
                      formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--task", default="grasp", choices=TASKS,
                   help="grasp: one referred object a trial; clutter-removal: grasp a scene "
                   "clear")
    p.add_argument("--planner", required=True, choices=sorted(PLANNERS))
    p.add_argument("--ckpt", help="model checkpoint (neural; dcg's grasp decoder); neural "
                   "without it: runs/demo/train/checkpoints/last.ckpt when present, else the "
                   "shipped weights")
    p.add_argument("--clearance", choices=("on", "off"), default="on",
                   help="oracle, neural and dcg: choose among grasps by quality × clearance "
                   "from the hand's neighbours (on), or take the best one unchecked (off)")
    p.add_argument("--seed", type=int, default=0, help="scene seed (≥ 0)")
    p.add_argument("--workers", type=int, default=1, help="trial processes (≥ 1)")
    p.add_argument("--out", type=Path,
                   help=f"output folder (default {DEFAULT_OUT}/<planner>[_<ckpt>]_<what>_s<seed>)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--force", action="store_true",
                   help="replace the results another run left in --out (a rerun with the "
                   "same arguments resumes them without it)")
    g = p.add_argument_group("grasp trials")
    g.add_argument("--trials", type=int, default=20, help="trials per category")
    g.add_argument("--category", default="seen", choices=[*CATEGORIES, TEMPORAL, "all"],
                   help=f"all: the categories before {TEMPORAL}; {TEMPORAL}: the single-answer "
                   "expressions of --episode, on its final scene (sim_grasp.trials.temporal)")
    g.add_argument("--episode", type=Path,
                   help=f"{TEMPORAL}: an LG-TAP episode folder (python -m vlgrasp.lgtap.episodes)")
    g.add_argument("--view", default="fixed", choices=list(VIEWS),
                   help="the planner's camera: fixed (the dataset's, above the table) or wrist "
                   "(on the hand, at a pre-grasp observation pose: sim_grasp.trials.wrist)")
    g.add_argument("--wrist-height", type=float, default=DEFAULT_HEIGHT, metavar="M",
                   help=f"--view wrist: the camera's height above the table, within "
                   f"[{HEIGHT_RANGE[0]}, {HEIGHT_RANGE[1]}] m")
    g.add_argument("--place", choices=list(PLACES),
                   help="after the hold, put the object down there (tray: an open tray left "
                   "of the workspace; left / right: the table beside it); success = it rests "
                   "there (sim_grasp.trials.place_task)")
    g = p.add_argument_group("clutter removal")
    g.add_argument("--scene", default="pile", choices=list(SCENES),
                   help="pile: dropped, touching, stacked; packed: upright, close together")
    g.add_argument("--objects", type=int, default=5, help="objects a round")
    g.add_argument("--rounds", type=int, default=10, help="rounds")
    g.add_argument("--budget", type=int, help="grasps a round at most (default 2 × objects)")
    g.add_argument("--prompt", default=DEFAULT_PROMPT, help="the command every grasp is asked")
    g = p.add_argument_group("sensor noise (all off by default; sim_grasp.robot.sensors)")
    g.add_argument("--depth-noise", type=float, default=0.0, metavar="M",
                   help="Gaussian depth noise, std in metres")
    g.add_argument("--edge-dropout", type=float, default=0.0, metavar="P",
                   help="chance a depth-edge pixel is missing (NaN)")
    g.add_argument("--pose-jitter", type=float, default=0.0, metavar="M",
                   help="camera position error, std per axis in metres")
    g.add_argument("--rot-jitter", type=float, default=0.0, metavar="DEG",
                   help="camera rotation error, std per axis in degrees")
    g.add_argument("--intrinsics-error", type=float, default=0.0, metavar="E",
                   help="relative focal-length error (principal point: E × image size)")
    g.add_argument("--noise-seed", type=int, default=0, help="seed of the noise draws")
    g = p.add_argument_group("watching and replaying")
    g.add_argument("--scene-id", metavar="ID",
                   help="re-run one trial (round) exactly: its number N in the run of "
                   "--category/--seed (--scene/--objects/--seed), or its full id")
    g.add_argument("--trajectories", action="store_true",
                   help="log joint and end-effector trajectories (<out>/trajectories/*.npz)")
    g.add_argument("--video", choices=VIDEO_FORMATS,
                   help="a video per trial (round) from the renderer (<out>/videos/)")
    g.add_argument("--gui", action="store_true",
                   help="PyBullet's window (needs a display; one worker)")
    return p


def _check_numbers(parser: OneLineParser, args) -> None:
    for flag, value, low in (("--trials", args.trials, 1), ("--seed", args.seed, 0),
                             ("--workers", args.workers, 1), ("--objects", args.objects, 1),
                             ("--rounds", args.rounds, 1), ("--noise-seed", args.noise_seed, 0)):
        if value < low:
            parser.error(f"{flag} must be at least {low}, got {value}")
    if args.budget is not None and args.budget < 1:
        parser.error(f"--budget must be at least 1, got {args.budget}")
    try:
        check_height(args.wrist_height)
    except ValueError as e:
        parser.error(f"--wrist-height: {e}")


def _check_planner(parser: OneLineParser, args) -> None:
    if args.ckpt and args.planner not in CHECKPOINT_PLANNERS:
        parser.error(f"--ckpt is used by {' and '.join(CHECKPOINT_PLANNERS)} only, not by "
                     f"--planner {args.planner}")
    if args.clearance == "off" and args.planner not in CLEARANCE_PLANNERS:
        parser.error(f"--clearance is a switch of {', '.join(CLEARANCE_PLANNERS)} only, not of "
                     f"--planner {args.planner}")
    if args.planner == "neural" and not args.ckpt:
        from vlgrasp.core.exported.record import WeightsError
        from vlgrasp.weights.resolve import resolve_checkpoint, say_weights
        try:
            ckpt, what = resolve_checkpoint(None)
        except WeightsError as e:
            parser.error(str(e))
        args.ckpt = str(ckpt)
        say_weights(parser.prog, "weights", what)
    if args.ckpt and not Path(args.ckpt).is_file():
        parser.error(f"--ckpt {args.ckpt}: no such file")
    if args.task == "clutter-removal" and args.planner not in CLUTTER_PLANNERS:
        parser.error(f"--task clutter-removal takes --planner {', '.join(CLUTTER_PLANNERS)}")
    if args.task == "clutter-removal" and (args.place or args.view != "fixed"):
        parser.error("--place and --view wrist go with --task grasp")
    _check_temporal(parser, args)


def _check_temporal(parser: OneLineParser, args) -> None:
    temporal = args.task == "grasp" and args.category == TEMPORAL
    if args.planner == "lgtap" and not temporal:
        parser.error(f"--planner lgtap grounds in an episode: give --category {TEMPORAL}")
    if temporal != (args.episode is not None):
        parser.error(f"--episode goes with --category {TEMPORAL}, and it needs one")
    if not temporal:
        return
    if args.planner not in ("lgtap", "oracle", "random"):
        parser.error(f"--category {TEMPORAL} takes --planner lgtap, oracle or random")
    try:
        if not single_expressions(args.episode):
            parser.error(f"--episode {args.episode}: no single-answer expression")
    except (UnknownSceneError, ValueError, OSError) as e:
        parser.error(f"--episode {args.episode}: {e}")


def _scene_ids(parser: OneLineParser, args) -> tuple[list[str] | None, int]:
    """The one id `--scene-id` names and its number in its run, or (None, 0)."""
    if args.scene_id is None:
        return None, 0
    text = str(args.scene_id)
    if args.task == "grasp" and args.category == "all":
        parser.error("--scene-id names one trial: give one --category, not all")
    if args.task == "grasp" and args.category == TEMPORAL:
        return _temporal_id(parser, args, text)
    try:
        if text.isdigit():
            index = int(text)
            if args.task == "grasp":
                return [scene_id(args.category, args.seed, index)], index
            return [round_id(args.scene, args.objects, args.seed, index)], index
        if args.task == "grasp":
            kind, _, index = parse_scene_id(text)
            if kind != args.category:
                parser.error(f"--scene-id {text}: its category is not --category "
                             f"{args.category}")
        else:
            _, _, _, index = parse_round_id(text)
        return [text], index
    except UnknownSceneError as e:
        parser.error(f"--scene-id {text}: {e}")


def _temporal_id(parser: OneLineParser, args, text: str) -> tuple[list[str], int]:
    try:
        index = int(text) if text.isdigit() else parse_temporal_id(text)
    except UnknownSceneError as e:
        parser.error(f"--scene-id {text}: {e}")
    count = len(single_expressions(args.episode))
    if index >= count:
        parser.error(f"--scene-id {text}: --episode has {count} single-answer expressions")
    return [temporal_scene_id(index)], index


def _options(parser: OneLineParser, args, out: Path) -> RunOptions:
    try:
        noise = SensorNoise(depth_sigma=args.depth_noise, edge_dropout=args.edge_dropout,
                            pose_jitter_m=args.pose_jitter, pose_jitter_deg=args.rot_jitter,
                            intrinsics_error=args.intrinsics_error, seed=args.noise_seed)
    except ValueError as e:
        parser.error(f"sensor noise: {e}")
    return RunOptions(noise=noise, out=out, trajectories=args.trajectories, video=args.video,
                      gui=args.gui, episode=args.episode, view=args.view,
                      wrist_height=args.wrist_height, place=args.place)


def _out(parser: OneLineParser, args, sids: list[str] | None) -> Path:
    if args.out is not None:
        out = args.out
    else:
        what = (args.category if args.task == "grasp" else f"{args.scene}{args.objects}")
        noisy = any((args.depth_noise, args.edge_dropout, args.pose_jitter, args.rot_jitter,
                     args.intrinsics_error))
        what += "_noisy" if noisy else ""
        what += "_wrist" if args.view == "wrist" else ""
        what += f"_place-{args.place}" if args.place else ""
        what += f"_id{sids[0].replace('/', '-')}" if sids else ""
        what += "_unchecked" if args.clearance == "off" else ""
        out = default_out(DEFAULT_OUT, args.planner, what, args.seed, args.ckpt)
    try:
        return check_out_dir(out)
    except ValueError as e:
        parser.error(str(e))


def _prepare(parser: OneLineParser, args, out: Path, origin: dict) -> bool:
    """`out` made ready for this run (`prepare_run_dir`): True when it resumes the last run
    with these arguments there; a folder of another run's results is refused by name."""
    sha = (origin["checkpoint"] or {}).get("sha256")
    try:
        return prepare_run_dir(out, run_identity(vars(args), sha), force=args.force)
    except RunDirError as e:
        parser.error(str(e))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    _check_numbers(parser, args)
    _check_planner(parser, args)
    sids, first = _scene_ids(parser, args)
    out = _out(parser, args, sids)
    options = _options(parser, args, out)
    origin = provenance(seed=args.seed, flags=vars(args), ckpt=args.ckpt)
    resume = _prepare(parser, args, out, origin)
    kwargs = {"ckpt": args.ckpt} if args.planner in CHECKPOINT_PLANNERS else {}
    if args.planner in CLEARANCE_PLANNERS:
        kwargs["clearance"] = args.clearance == "on"
    planner = make_planner(args.planner, **kwargs)
    if hasattr(planner, "load"):
        try:
            planner.load()  # a broken checkpoint fails here, once, not in every trial
        except Exception as e:
            parser.exit(1, f"{parser.prog}: error: cannot load --ckpt {args.ckpt}: "
                           f"{type(e).__name__}: {e}\n")
    common = dict(workers=args.workers, name=args.planner, progress=not args.no_progress,
                  options=options, provenance=origin, first_index=first, resume=resume)
    if args.task == "clutter-removal":
        summary = run_clutter_removal(planner, args.scene, args.objects, args.rounds,
                                      args.seed, out=out, budget=args.budget,
                                      prompt=args.prompt, round_ids=sids, **common)
        print(dumps_json(summary, indent=2), end="")
        return 0
    categories = list(CATEGORIES) if args.category == "all" else [args.category]  # no temporal
    summaries = {}
    for category in categories:
        where = out / category if len(categories) > 1 else out
        summaries[category] = run_trials(planner, category, args.trials, args.seed, out=where,
                                         scene_ids=sids, **common)
    if len(categories) == 1:
        print(dumps_json(summaries[categories[0]], indent=2), end="")
    else:
        print(dumps_json({**_overall(args.planner, summaries), "provenance": origin},
                         indent=2), end="")
    return 0


def _overall(planner: str, summaries: dict) -> dict:
    """The per-category summaries and their pooled success rate."""
    from sim_grasp.trials.report import wilson_interval
    from sim_grasp.trials.run import DECLINED

    n = sum(s["n"] for s in summaries.values())
    k = sum(s["successes"] for s in summaries.values())
    lo, hi = wilson_interval(k, n)
    failures: dict[str, int] = {}
    for s in summaries.values():
        for reason, count in s["failures"].items():
            failures[reason] = failures.get(reason, 0) + count
    seconds = sum(s["seconds_per_trial"] * s["n"] for s in summaries.values()) / max(n, 1)
    declined = {o: sum(s.get(o, 0) for s in summaries.values()) for o in DECLINED}
    return {"planner": planner, "n": n, "successes": k,
            "success_rate": round(k / n, 4) if n else 0.0, "ci95": [round(lo, 4), round(hi, 4)],
            **declined, "failures": dict(sorted(failures.items())),
            "seconds_per_trial": round(seconds, 3), "categories": summaries}


if __name__ == "__main__":
    sys.exit(main())
