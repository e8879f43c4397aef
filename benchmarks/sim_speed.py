"""Seconds per simulated grasp trial, per category, in one process and over two workers, and
seconds per clutter-removal round (pile and packed) beside them in the same run.

    python benchmarks/sim_speed.py [--trials 5] [--rounds 2] [--planner oracle] [--seed 0]

Beside the categories, `seen` trials are timed with the wrist camera's view (the arm moves to
its observation pose first) and with the put-down in the tray after the lift.
A trial is everything the runner does for one scene id: build and settle the scene, render it,
choose the referred object and its command, plan, convert, execute (pre-grasp, approach, close,
lift, hold 1 s) and render the after frame.  A round builds a pile or a packed scene of 5
objects and grasps until it is clear, two grasps fail in a row or the budget is spent
(`sim_grasp.trials.clutter`); its seconds are also given per grasp attempt, the unit
comparable with a trial.  The target is under 5 s of wall time per trial on this machine.  Writes
benchmarks/results/sim_speed.json.
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path

from machine import write_result

from sim_grasp.scenes.trial_scene import CATEGORIES
from sim_grasp.trials.planners import make_planner
from sim_grasp.trials.run import run_clutter_removal, run_trials
from sim_grasp.trials.runner import RunOptions

TARGET_S = 5.0
# the single-grasp trial with the wrist camera's view, and with the put-down after the lift
VARIANTS = {"wrist view": RunOptions(view="wrist"), "place in tray": RunOptions(place="tray")}


def timed(planner: str, category: str, trials: int, seed: int, workers: int,
          options: RunOptions | None = None) -> dict:
    """One run's throughput and the per-trial wall times of its log."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_trials(planner_of(planner), category, trials, seed, workers, tmp,
                             name=planner, progress=False, options=options)
        lines = (Path(tmp) / "trials.jsonl").read_text().splitlines()
        seconds = [json.loads(line)["seconds"] for line in lines]
    return {"category": category, "workers": workers, "trials": trials,
            "successes": summary["successes"], "wall_s": summary["wall_s"],
            "seconds_per_trial": summary["seconds_per_trial"], "max_trial_s": max(seconds),
            "trials_per_s": round(trials / summary["wall_s"], 3)}


def planner_of(spec: str):
    """A planner from `name` or `neural:<checkpoint>`."""
    name, _, ckpt = spec.partition(":")
    return make_planner(name, ckpt=ckpt) if ckpt else make_planner(name)


def timed_rounds(planner: str, scene: str, rounds: int, seed: int) -> dict:
    """One clutter-removal run's seconds per round and per grasp attempt."""
    with tempfile.TemporaryDirectory() as tmp:
        s = run_clutter_removal(planner_of(planner), scene, 5, rounds, seed, 1, tmp,
                                name=planner, progress=False)
    return {"scene": scene, "rounds": rounds, "attempts": s["attempts"],
            "percent_cleared": s["percent_cleared"], "wall_s": s["wall_s"],
            "seconds_per_round": s["seconds_per_round"],
            "seconds_per_attempt": round(s["wall_s"] / max(s["attempts"], 1), 3)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--trials", type=int, default=5, help="trials per category (default 5)")
    p.add_argument("--rounds", type=int, default=2,
                   help="clutter-removal rounds per scene (default 2)")
    p.add_argument("--planner", default="oracle",
                   help="oracle, random, or neural:<checkpoint> (default oracle)")
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    load_before = os.getloadavg()  # a shared machine's other work slows every figure alike
    runs = [timed(args.planner, c, args.trials, args.seed, 1) for c in CATEGORIES]
    for r in runs:
        print(f"{r['category']:12s} 1 worker : {r['seconds_per_trial']:.2f} s/trial "
              f"(max {r['max_trial_s']:.2f} s)")
    slowest = max(CATEGORIES, key=lambda c: next(r for r in runs if r["category"] == c)
                  ["seconds_per_trial"])
    parallel = timed(args.planner, slowest, 2 * args.trials, args.seed, 2)
    serial = next(r for r in runs if r["category"] == slowest)
    ratio = round(parallel["trials_per_s"] / serial["trials_per_s"], 2)
    print(f"{slowest:12s} 2 workers: {parallel['trials_per_s']:.2f} trials/s, "
          f"{ratio}x one worker (includes starting the workers)")
    variants = [{"variant": name, **timed(args.planner, "seen", args.trials, args.seed, 1,
                                          options)} for name, options in VARIANTS.items()]
    for r in variants:
        print(f"seen, {r['variant']:13s}: {r['seconds_per_trial']:.2f} s/trial "
              f"(max {r['max_trial_s']:.2f} s)")
    worst = max(r["max_trial_s"] for r in runs + variants)
    rounds = [timed_rounds(args.planner, scene, args.rounds, args.seed)
              for scene in ("pile", "packed")]
    mean_trial = sum(r["seconds_per_trial"] for r in runs) / len(runs)
    for r in rounds:
        r["round_over_trial"] = round(r["seconds_per_round"] / mean_trial, 2)
        print(f"{r['scene']:12s} round    : {r['seconds_per_round']:.2f} s/round, "
              f"{r['seconds_per_attempt']:.2f} s/attempt ({r['round_over_trial']}x a trial)")
    result = {"planner": args.planner, "runs": runs, "variants": variants,
              "two_workers": parallel,
              "throughput_2_over_1": ratio, "max_trial_s": worst,
              "clutter_removal": rounds, "mean_trial_s": round(mean_trial, 3),
              "load_average_1min": [round(load_before[0], 2), round(os.getloadavg()[0], 2)],
              "target_s": TARGET_S, "under_target": worst < TARGET_S}
    print(f"slowest trial {worst:.2f} s (target < {TARGET_S:g} s)")
    print(f"wrote {write_result('sim_speed', result)}")


if __name__ == "__main__":
    main()
