"""The demo's temporal trials: the budget's cut, the skip, and a short run's summary part."""

from __future__ import annotations

import json

from helpers import FixedClock

from demo.temporal import MAX_TRIALS, RECORD_S, TRIAL_S, planned_trials, temporal_trials


def test_planned_trials_fit_the_time_left():
    assert planned_trials(9, float("inf")) == 9
    assert planned_trials(40, float("inf")) == MAX_TRIALS
    assert planned_trials(9, RECORD_S + 3 * TRIAL_S + 0.1) == 3
    assert planned_trials(9, RECORD_S) == 0


def test_a_spent_budget_skips_the_part_and_says_so(tmp_path):
    part = temporal_trials(tmp_path, FixedClock(RECORD_S))
    assert "budget was spent" in part["skipped"] and "success_rate" not in part
    assert not (tmp_path / "episode").exists()  # nothing was recorded


def test_a_short_budget_runs_fewer_trials_and_reports_them(tmp_path):
    part = temporal_trials(tmp_path, FixedClock(RECORD_S + 2 * TRIAL_S))
    assert part["n"] == 2 and "2 of" in part["budget_cut"]
    assert 0.0 <= part["success_rate"] <= 1.0 and part["episode"]["n_objects"] == 10
    log = [json.loads(line) for line in open(tmp_path / "trials" / "trials.jsonl")]
    assert [r["category"] for r in log] == ["temporal", "temporal"]
