"""vgn's clutter removal with the oracle, the neural model and random grasps, side by side in
one run: grasp success rate and percent cleared per planner and scene (pile, packed), each
planner with and without its clearance check (`--clearance on,off`; `least` also checks, but
when no object has a clear grasp it tries the least blocked one instead of refusing).

    python benchmarks/clutter_removal.py [--ckpt C] [--rounds 100] [--objects 5]
        [--scenes pile,packed] [--planners oracle,neural,random] [--clearance on,off]
        [--workers 2] [--seed 0] [--run runs/clutter_removal] [--out FILE]

With the check (`sim_grasp.trials.planners`, `vlgrasp.data.grasp.clearance`) the oracle and the
neural planner weigh their candidates by quality × clearance, move on to another object when
every grasp on theirs collides, and end a round by refusing (`refusals`, not attempts) when no
object has a clear grasp; without it they execute their best candidate unchecked (the
earlier planners).  The random planner has no check: it runs once, as `off`.

Every planner sees the same rounds (`<scene>/<objects>/<seed>/<i>`, a pure function of the
id).  The neural planner is asked `sim_grasp.trials.clutter.DEFAULT_PROMPT` ("Pick up the object.",
the training grammar's generic noun) for every grasp: its grounding picks one object of the
table and its grasp decoder grasps inside that box.  Without `--ckpt` the neural planner runs
the demo's checkpoint when `make demo` has run, else the shipped weights
(`vlgrasp.weights.resolve`; which ones is printed).  Each planner's run folder (rounds log,
contact sheets, summary with provenance) is `<run>/<planner>_<scene>_<on|least|off>`; it resumes
where an interrupted run with the same arguments stopped.  Writes
benchmarks/results/clutter_removal.json and a Markdown table beside it.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sim_options import (
    add_run_arguments,
    check_outputs,
    neural_weights,
    pick,
    write_with_table,
)

from sim_grasp.trials.clutter import DEFAULT_PROMPT, SCENES
from sim_grasp.trials.planners import make_planner
from sim_grasp.trials.provenance import provenance
from sim_grasp.trials.run import run_clutter_removal
from sim_grasp.trials.run_dir import RunDirError, prepare_run_dir, run_identity

PLANNERS = ("oracle", "neural", "random")
CHECKED = ("oracle", "neural")  # the planners with a clearance switch
SWITCH = ("on", "least", "off")
DEFAULT_SWITCHES = "on,off"
KEYS = ("rounds", "attempts", "successes", "success_rate", "ci95", "objects", "removed",
        "percent_cleared", "refusals", "ends", "failures", "seconds_per_round", "wall_s")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ckpt", type=Path, help="the neural planner's checkpoint (default: "
                   "runs/demo/train/checkpoints/last.ckpt when present, else the shipped "
                   "weights)")
    p.add_argument("--rounds", type=int, default=100, help="rounds per planner and scene")
    p.add_argument("--objects", type=int, default=5, help="objects a round")
    p.add_argument("--scenes", default=",".join(SCENES), help="comma-separated: pile, packed")
    p.add_argument("--planners", default=",".join(PLANNERS),
                   help=f"comma-separated, of {', '.join(PLANNERS)}")
    p.add_argument("--clearance", default=DEFAULT_SWITCHES,
                   help="comma-separated: on (the clearance check; refuse when no object has "
                        "a clear grasp), least (the check; then the least blocked grasp), off "
                        "(unchecked)")
    add_run_arguments(p, "clutter_removal", "round", "planner")
    args = p.parse_args(argv)
    args.scenes = pick(p, "--scenes", args.scenes, SCENES)
    args.planners = pick(p, "--planners", args.planners, PLANNERS)
    args.clearance = pick(p, "--clearance", args.clearance, SWITCH)
    if args.rounds < 1 or args.objects < 1 or args.workers < 1 or args.seed < 0:
        p.error("--rounds, --objects and --workers must be at least 1, --seed at least 0")
    if "neural" in args.planners or args.ckpt is not None:
        args.ckpt = neural_weights(p, args.ckpt, "clutter_removal")
    check_outputs(p, args.run, args.out, "clutter_removal")
    return args


def table(rows: list[dict]) -> str:
    """The side-by-side Markdown table of `rows` (one per planner and scene)."""
    lines = ["| scene | planner | clearance | rounds | grasp success rate [95 % CI] | "
             "percent cleared | refusals | failures |",
             "| --- | --- | --- | ---: | --- | ---: | ---: | --- |"]
    for r in sorted(rows, key=lambda r: (r["scene"], PLANNERS.index(r["planner"]),
                                         SWITCH.index(r["clearance"]))):
        lo, hi = r["ci95"]
        fails = ", ".join(f"{k} {v}" for k, v in sorted(r["failures"].items(),
                                                         key=lambda kv: -kv[1])) or "—"
        lines.append(f"| {r['scene']} | {r['planner']} | {r['clearance']} | {r['rounds']} | "
                     f"{r['successes']} / {r['attempts']} = {r['success_rate']:.3f} "
                     f"[{lo:.3f}, {hi:.3f}] | {r['removed']} / {r['objects']} = "
                     f"{r['percent_cleared']:.1f} % | {r.get('refusals', 0)} | {fails} |")
    return "\n".join(lines) + "\n"


def _runs(planners: list[str], switches: list[str]) -> list[tuple[str, str]]:
    """(planner, switch) pairs in table order; planners without the check run once, off."""
    runs = [(n, s) for n in planners for s in switches if n in CHECKED]
    return runs + [(n, "off") for n in planners if n not in CHECKED]


def _run_one(args, scene: str, name: str, switch: str) -> dict:
    kwargs = {"ckpt": str(args.ckpt)} if name == "neural" else {}
    if name in CHECKED:
        kwargs["clearance"] = switch != "off"
        kwargs["when_blocked"] = "least" if switch == "least" else "refuse"
    planner = make_planner(name, **kwargs)
    if hasattr(planner, "load"):
        planner.load()  # a broken checkpoint fails once, before any round
    ckpt = args.ckpt if name == "neural" else None
    flags = {"planner": name, "scene": scene, "clearance": switch, "rounds": args.rounds,
             "objects": args.objects, "seed": args.seed,
             "ckpt": None if ckpt is None else str(ckpt)}
    origin = provenance(seed=args.seed, flags=flags, ckpt=ckpt)
    out = args.run / f"{name}_{scene}_{switch}"
    sha = origin["checkpoint"]["sha256"] if ckpt is not None else None
    try:
        resume = prepare_run_dir(out, run_identity(flags, sha))
    except RunDirError as e:
        raise SystemExit(f"clutter_removal: {e}") from None
    return run_clutter_removal(planner, scene, args.objects, args.rounds, args.seed,
                               args.workers, out, name=f"{name}_{switch}", provenance=origin,
                               resume=resume)


def main(argv=None) -> int:
    args = parse_args(argv)
    rows = []
    for scene in args.scenes:
        for name, switch in _runs(args.planners, args.clearance):
            summary = _run_one(args, scene, name, switch)
            rows.append({"planner": name, "scene": scene, "clearance": switch,
                         **{k: summary[k] for k in KEYS}})
            print(f"{scene:7s} {name:7s} clearance {switch:3s} success "
                  f"{summary['success_rate']:.3f} cleared {summary['percent_cleared']:.1f} % "
                  f"refusals {summary['refusals']} ({summary['wall_s']:.0f} s)", flush=True)
    result = {"protocol": {"objects_per_round": args.objects, "budget": 2 * args.objects,
                           "clearance": "on: quality × clearance choice, move on, refuse; "
                                        "least: the same, then the least blocked grasp "
                                        "instead of refusing; off: the best candidate "
                                        "unchecked",
                           "end": "table clear, two failed grasps in a row, or the budget",
                           "prompt": DEFAULT_PROMPT, "seed": args.seed,
                           "workers": args.workers},
              "checkpoint": provenance(seed=args.seed, flags={},
                                       ckpt=args.ckpt)["checkpoint"],
              "git": provenance(seed=args.seed, flags={})["git"],
              "rows": rows, "table": table(rows)}
    write_with_table("clutter_removal", result, args.out, table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
