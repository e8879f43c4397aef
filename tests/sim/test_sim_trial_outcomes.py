"""A planner that declines ends its trial with an outcome of its own, not a planner error: a
resolver's refusal is `refused` (its sentence in the record), every grasp colliding is
`no_clear_grasp`; the summary counts each."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

import sim_grasp.trials.run as trials_module
from sim_grasp.trials.planners import OraclePlanner, make_planner
from sim_grasp.trials.run import run_trials


def read_log(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.fixture
def dcg_cache(tmp_path_factory, monkeypatch):
    """The DCG grounders' model cache under this test run's folder (never the user's own),
    the folder `tests/grounding` trains into, so a run of both trains once."""
    monkeypatch.setenv("VLGRASP_CACHE", str(tmp_path_factory.getbasetemp() / "dcg-cache"))


def test_a_refusal_is_its_own_outcome_with_the_sentence(tmp_path, monkeypatch, dcg_cache):
    real_load = trials_module.load_scene

    def absent(table, sid):  # the same scene, commanded to fetch what is not on the table
        return replace(real_load(table, sid), text="pick up the giraffe")

    monkeypatch.setattr(trials_module, "load_scene", absent)
    summary = run_trials(make_planner("dcg"), "seen", trials=1, out=tmp_path, progress=False)
    (record,) = read_log(tmp_path / "trials.jsonl")
    assert record["text"] == "pick up the giraffe"
    assert record["outcome"] == "refused" and not record["success"]
    assert record["refusal"] == "I do not know 'giraffe'" == record["detail"]
    assert record["grasp"] is None and record["cause"] == "refused"
    assert summary["refused"] == 1 and summary["no_clear_grasp"] == 0
    assert summary["failures"] == {"refused": 1} and summary["causes"] == {"refused": 1}


def test_every_grasp_colliding_is_no_clear_grasp(tmp_path, monkeypatch):
    real_load = trials_module.load_scene

    def walled(table, sid):  # the whole view raised to the highest top: every finger lands on it
        scene = real_load(table, sid)
        return replace(scene, depth=np.full_like(scene.depth, np.nanmin(scene.depth)))

    monkeypatch.setattr(trials_module, "load_scene", walled)
    summary = run_trials(OraclePlanner(), "seen", trials=1, out=tmp_path, progress=False)
    (record,) = read_log(tmp_path / "trials.jsonl")
    assert record["outcome"] == "no_clear_grasp" and not record["success"]
    assert "collides" in record["detail"] and "refusal" not in record
    assert record["grasp"] is None and record["cause"] == "no_clear_grasp"
    assert summary["no_clear_grasp"] == 1 and summary["refused"] == 0
    assert "planner_error" not in summary["failures"]


def test_all_categories_pool_the_declines():
    """`--category all` adds each category's refusals and blocked grasps, as it adds failures."""
    from sim_grasp.trials.__main__ import _overall

    def summary(n, k, refused, blocked):
        return {"n": n, "successes": k, "refused": refused, "no_clear_grasp": blocked,
                "failures": {"refused": refused, "no_clear_grasp": blocked},
                "seconds_per_trial": 1.0}

    pooled = _overall("dcg", {"seen": summary(4, 2, 1, 1), "unseen": summary(4, 1, 2, 0)})
    assert (pooled["n"], pooled["successes"]) == (8, 3)
    assert (pooled["refused"], pooled["no_clear_grasp"]) == (3, 1)
    assert pooled["failures"] == {"no_clear_grasp": 1, "refused": 3}
