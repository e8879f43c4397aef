"""Language-Grasp's Table I categories with the neural planner, with and without its clearance
check, side by side in one run: successes of N per category and switch, the collisions on
approach of each, and whether the check ever lost trials.

    python benchmarks/table1_clearance.py [--ckpt C] [--trials 100] [--categories all]
        [--clearance on,off] [--workers 2] [--seed 0] [--run runs/table1_clearance] [--out FILE]

Both switches see the same scenes (`<category>/<seed>/<i>`, a pure function of the id).  With
the check (`sim_grasp.trials.planners`, `vlgrasp.data.grasp.clearance`) the planner weighs the
decoder's candidates inside the referred box by quality × clearance and refuses when none is
clear (`no_clear_grasp`, a failed trial); without it, it executes its best candidate unchecked.
Without `--ckpt` the planner runs the demo's checkpoint when `make demo` has run, else the
shipped weights (`vlgrasp.weights.resolve`; which ones is printed).  Each run folder
(`<run>/<on|off>/<category>`: trial log, contact sheets, summary with provenance) resumes where
an interrupted run with the same arguments stopped.  Writes
benchmarks/results/table1_clearance.json and a Markdown table beside it.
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

from sim_grasp.scenes.trial_scene import CATEGORIES
from sim_grasp.trials.planners import make_planner
from sim_grasp.trials.provenance import provenance
from sim_grasp.trials.run import run_trials
from sim_grasp.trials.run_dir import RunDirError, prepare_run_dir, run_identity

SWITCH = ("on", "off")
COLLISION = "collision_on_approach"  # the failure the check exists to prevent
KEYS = ("n", "successes", "success_rate", "ci95", "failures", "refused", "no_clear_grasp",
        "seconds_per_trial", "wall_s")


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--ckpt", type=Path, help="the planner's checkpoint (default: "
                   "runs/demo/train/checkpoints/last.ckpt when present, else the shipped "
                   "weights)")
    p.add_argument("--trials", type=int, default=100, help="trials per category and switch")
    p.add_argument("--categories", default="all",
                   help=f"comma-separated, of {', '.join(CATEGORIES)} (all: every one)")
    p.add_argument("--clearance", default=",".join(SWITCH),
                   help="comma-separated: on (the clearance check), off (unchecked)")
    add_run_arguments(p, "table1_clearance", "trial", "switch")
    args = p.parse_args(argv)
    args.categories = (list(CATEGORIES) if args.categories == "all" else
                       pick(p, "--categories", args.categories, tuple(CATEGORIES)))
    args.clearance = pick(p, "--clearance", args.clearance, SWITCH)
    if args.trials < 1 or args.workers < 1 or args.seed < 0:
        p.error("--trials and --workers must be at least 1, --seed at least 0")
    args.ckpt = neural_weights(p, args.ckpt, "table1_clearance")
    check_outputs(p, args.run, args.out, "table1_clearance")
    return args


def collisions(row: dict) -> int:
    """Trials of `row` that failed by a collision on the approach."""
    return int(row["failures"].get(COLLISION, 0))


def compare(rows: list[dict]) -> list[dict]:
    """Per category with both switches: on and off successes, their difference, collisions."""
    by = {(r["category"], r["clearance"]): r for r in rows}
    out = []
    for category in dict.fromkeys(r["category"] for r in rows):
        on, off = by.get((category, "on")), by.get((category, "off"))
        if on and off:
            out.append({"category": category, "on": on["successes"], "off": off["successes"],
                        "n": on["n"], "on_minus_off": on["successes"] - off["successes"],
                        "collisions_on": collisions(on), "collisions_off": collisions(off)})
    return out


def table(rows: list[dict]) -> str:
    """The side-by-side Markdown table of `rows` (one per category and switch)."""
    lines = ["| category | clearance | successes [95 % CI] | collisions on approach | "
             "no clear grasp | other failures |",
             "| --- | --- | --- | ---: | ---: | --- |"]
    for r in rows:
        lo, hi = r["ci95"]
        other = {k: v for k, v in r["failures"].items() if k not in (COLLISION, "no_clear_grasp")}
        fails = ", ".join(f"{k} {v}" for k, v in sorted(other.items(), key=lambda kv: -kv[1]))
        lines.append(f"| {r['category']} | {r['clearance']} | {r['successes']} / {r['n']} = "
                     f"{r['success_rate']:.2f} [{lo:.2f}, {hi:.2f}] | {collisions(r)} | "
                     f"{r.get('no_clear_grasp', 0)} | {fails or '—'} |")
    return "\n".join(lines) + "\n"


def _run_one(args, category: str, switch: str) -> dict:
    planner = make_planner("neural", ckpt=str(args.ckpt), clearance=switch == "on")
    planner.load()  # a broken checkpoint fails once, before any trial
    flags = {"ckpt": str(args.ckpt), "trials": args.trials, "seed": args.seed,
             "category": category, "clearance": switch, "planner": "neural"}
    origin = provenance(seed=args.seed, flags=flags, ckpt=args.ckpt)
    out = args.run / switch / category
    try:
        resume = prepare_run_dir(out, run_identity(flags, origin["checkpoint"]["sha256"]))
    except RunDirError as e:
        raise SystemExit(f"table1_clearance: {e}") from None
    return run_trials(planner, category, args.trials, args.seed, args.workers, out,
                      name=f"neural_{switch}", provenance=origin, resume=resume)


def main(argv=None) -> int:
    args = parse_args(argv)
    rows = []
    for category in args.categories:
        for switch in args.clearance:
            summary = _run_one(args, category, switch)
            rows.append({"category": category, "clearance": switch,
                         **{k: summary.get(k, 0) for k in KEYS}})
            print(f"{category:12s} clearance {switch:3s} {summary['successes']} / "
                  f"{summary['n']} collisions {collisions(rows[-1])} "
                  f"({summary['wall_s']:.0f} s)", flush=True)
    result = {"protocol": {"trials": args.trials, "seed": args.seed, "workers": args.workers,
                           "planner": "neural",
                           "clearance": "on: quality × clearance choice inside the referred "
                                        "box, refuse when none is clear; off: the best "
                                        "candidate unchecked",
                           "paper_table_i": {c: CATEGORIES[c].paper for c in args.categories}},
              "checkpoint": provenance(seed=args.seed, flags={}, ckpt=args.ckpt)["checkpoint"],
              "git": provenance(seed=args.seed, flags={})["git"],
              "rows": rows, "compare": compare(rows), "table": table(rows)}
    write_with_table("table1_clearance", result, args.out, table(rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
