"""The demo's temporal trials: a small LG-TAP episode and the Panda grasping what LG-TAP grounds.

`temporal_trials(out, clock)` records one small dynamic episode (`EPISODE`: 10 objects, 60 s at
1 Hz, seed 0; kept and reused when `out/episode/episode.json` exists) and runs
`python -m sim_grasp.trials --planner lgtap --category temporal` on its single-answer
expressions.  It answers `trials.temporal` of the demo's summary: success rate, n, 95 %
interval, failures, the episode's settings and, when the budget cut the part, `budget_cut`
saying how.

Budget: with a budgeted `clock` the part runs as many trials as the time left allows at
`TRIAL_S` seconds a trial (LG-TAP's grounding included: the measured time, rounded up; see
docs/experiments.md) after the episode (`RECORD_S`), decided before it starts; with
no time for the episode and one trial it is skipped, and the summary says so.
"""

from __future__ import annotations

import time
from pathlib import Path

EPISODE = {"n_objects": 10, "duration": 60.0, "rate": 1.0, "seed": 0}
RECORD_S = 5.0  # s kept for recording `EPISODE`: its measured time, rounded up
TRIAL_S = 2.0  # s kept for a temporal trial: its measured time, rounded up
MAX_TRIALS = 12  # the episode's expressions at most


def planned_trials(available: int, left_s: float) -> int:
    """Trials that fit `left_s` seconds (inf: all `available`) after the episode's recording."""
    fit = int((left_s - RECORD_S) // TRIAL_S) if left_s != float("inf") else available
    return max(0, min(available, MAX_TRIALS, fit))


def temporal_trials(out: Path, clock=None) -> dict:
    """Record (or reuse) the demo's episode under `out/episode` and run the lgtap temporal
    trials under `out/trials`; the summary's `trials.temporal` part (see the module)."""
    from sim_grasp.trials.planners import make_planner
    from sim_grasp.trials.runner import RunOptions
    from sim_grasp.trials.temporal import TEMPORAL, single_expressions
    from vlgrasp.lgtap.episodes.recorder import record_episode

    left = float("inf") if clock is None or clock.budget_s is None else clock.left()
    settings = {**EPISODE, "dir": str(out / "episode")}
    planned = planned_trials(MAX_TRIALS, left)  # the recording's time reserved
    if planned < 1:
        return {"skipped": f"the budget was spent ({max(left, 0.0):.0f} s left, "
                f"{RECORD_S + TRIAL_S:.0f} s needed for the episode and one trial)",
                "episode": settings}
    episode = out / "episode"
    t = time.perf_counter()
    if not (episode / "episode.json").is_file():
        record_episode(episode, EPISODE["n_objects"], EPISODE["duration"], EPISODE["rate"],
                       EPISODE["seed"])
    record_s = time.perf_counter() - t
    available = len(single_expressions(episode))
    count = min(planned, available)
    part = {"episode": {**settings, "record_s": round(record_s, 1)}}
    if count < 1:
        return {**part, "skipped": "the episode has no single-answer expression"}
    from sim_grasp.trials.run import run_trials

    s = run_trials(make_planner("lgtap"), TEMPORAL, count, out=out / "trials", name="lgtap",
                   progress=False, options=RunOptions(episode=episode))
    part.update(success_rate=s["success_rate"], n=s["n"], ci95=s.get("ci95"),
                failures=s.get("failures"), trials_s=s["wall_s"])
    if count < min(available, MAX_TRIALS):
        part["budget_cut"] = (f"{count} of {min(available, MAX_TRIALS)} trials to stay in "
                              f"the budget ({TRIAL_S:g} s a trial)")
    return part
