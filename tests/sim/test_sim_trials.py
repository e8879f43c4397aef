"""The trial runner: determinism, bad input recorded as failed trials, log, summary and CLI."""

from __future__ import annotations

import json
import pickle
import sys
import types

import numpy as np
import pytest

import sim_grasp.trials.run as trials_module
from sim_grasp.trials.__main__ import main
from sim_grasp.trials.planners import (
    PLANNERS,
    NeuralPlanner,
    OraclePlanner,
    RandomPlanner,
    make_planner,
    register,
)
from sim_grasp.trials.report import summarize, wilson_interval
from sim_grasp.trials.run import run_trials

OUTCOME_KEYS = ("trial", "scene_id", "text", "target", "grasp", "outcome", "success", "lift_m",
                "sim_s")


def read_log(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def outcomes(log: list[dict]) -> list[tuple]:
    return [tuple(json.dumps(r.get(k), sort_keys=True) for k in OUTCOME_KEYS) for r in log]


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(16, 20)
    assert lo == pytest.approx(0.5840, abs=1e-4) and hi == pytest.approx(0.9193, abs=1e-4)
    assert wilson_interval(20, 20)[1] == 1.0 and wilson_interval(0, 20)[0] == 0.0
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_summary_counts_failures_by_reason():
    records = [{"success": True, "outcome": "success", "seconds": 1.0},
               {"success": False, "outcome": "missed", "seconds": 2.0},
               {"success": False, "outcome": "missed", "seconds": 3.0}]
    s = summarize(records)
    assert (s["n"], s["successes"], s["failures"]) == (3, 1, {"missed": 2})
    assert s["seconds_per_trial"] == 2.0


def test_the_same_seed_gives_the_same_trials(tmp_path):
    a = run_trials(OraclePlanner(), "seen", trials=2, seed=5, out=tmp_path / "a",
                   progress=False)
    b = run_trials(RandomPlanner(seed=1), "seen", trials=2, seed=5, out=tmp_path / "b",
                   progress=False)
    run_trials(RandomPlanner(seed=1), "seen", trials=2, seed=5, out=tmp_path / "c",
               progress=False)
    assert a["n"] == b["n"] == 2
    log_b, log_c = read_log(tmp_path / "b" / "trials.jsonl"), read_log(tmp_path / "c" /
                                                                        "trials.jsonl")
    assert outcomes(log_b) == outcomes(log_c)
    # Every planner faces the same scenes and commands.
    log_a = read_log(tmp_path / "a" / "trials.jsonl")
    assert [r["text"] for r in log_a] == [r["text"] for r in log_b]


def test_worker_processes_give_the_same_outcomes(tmp_path):
    one = run_trials(OraclePlanner(), "unseen", trials=3, seed=2, workers=1,
                     out=tmp_path / "one", progress=False)
    two = run_trials(OraclePlanner(), "unseen", trials=3, seed=2, workers=2,
                     out=tmp_path / "two", progress=False)
    assert one["successes"] == two["successes"] and two["workers"] == 2
    assert outcomes(read_log(tmp_path / "one" / "trials.jsonl")) == outcomes(
        read_log(tmp_path / "two" / "trials.jsonl"))


class ScriptedPlanner:
    """Misbehaves differently per call: raises, answers off the image, answers garbage."""

    def __init__(self):
        self.calls = 0

    def __call__(self, rgb, depth, text, camera):
        self.calls += 1
        if self.calls == 1:
            raise RuntimeError("model exploded")
        if self.calls == 2:
            return {"x": 500.0, "y": 10.0, "theta": 0.0, "width": 20.0}
        if self.calls == 3:
            return {"x": float("nan"), "y": 10.0, "theta": 0.0, "width": 20.0}
        return {"x": 112.0, "y": 112.0, "theta": 0.0, "width": 20.0, "quality": np.float32(0.5),
                "logit": float("nan"), "box": np.zeros(4)}


def test_bad_input_fails_its_trial_and_the_run_goes_on(tmp_path):
    sids = ["seen/0/0", "nowhere/0/0", "seen/0/1", "seen/0/2", "seen/0/3"]
    summary = run_trials(ScriptedPlanner(), "seen", scene_ids=sids, out=tmp_path,
                         progress=False)
    log = read_log(tmp_path / "trials.jsonl")
    assert [r["trial"] for r in log] == [0, 1, 2, 3, 4]
    reasons = [r["outcome"] for r in log]
    assert reasons[:4] == ["planner_error", "unknown_scene", "invalid_grasp", "invalid_grasp"]
    assert "model exploded" in log[0]["detail"]
    assert reasons[4] != "error" and log[4]["grasp"]["quality"] == 0.5
    assert summary["n"] == 5 and summary["failures"]["invalid_grasp"] == 2
    assert (tmp_path / "contact_sheet.png").stat().st_size > 1000
    assert json.loads((tmp_path / "summary.json").read_text())["n"] == 5


def test_a_nan_depth_under_the_grasp_fails_the_trial(tmp_path, monkeypatch):
    real_load = trials_module.load_scene

    def holed(table, sid):  # a sensor hole exactly under the oracle's grasp centre
        scene = real_load(table, sid)
        x, y = (int(round(v)) for v in scene.grasps[0][:2])
        scene.depth[y, x] = np.nan
        return scene

    monkeypatch.setattr(trials_module, "load_scene", holed)
    # unchecked: the clearance check would pass over a grasp with no depth at its centre
    run_trials(OraclePlanner(clearance=False), "seen", trials=1, out=tmp_path, progress=False)
    (record,) = read_log(tmp_path / "trials.jsonl")
    assert record["outcome"] == "invalid_depth" and not record["success"]


def test_registry_and_planner_contracts(tmp_path):
    assert {"oracle", "random", "neural"} <= set(PLANNERS)
    with pytest.raises(KeyError, match="known"):
        make_planner("telepathy")
    with pytest.raises(ValueError):
        register("oracle")(OraclePlanner)
    neural = make_planner("neural", ckpt=str(tmp_path / "m.ckpt"))
    neural._predictor = object()  # a loaded model never travels to a worker
    copy = pickle.loads(pickle.dumps(neural))
    assert isinstance(copy, NeuralPlanner) and copy._predictor is None
    with pytest.raises(RuntimeError):
        OraclePlanner()(None, None, "", None)  # no ground truth, no answer


class FakePredictor:
    """Stands in for `vlgrasp.langgrasp.predictor`'s predictor: a fixed grasp at the image
    centre."""

    def predict(self, rgb, depth, text):
        assert rgb.shape == (224, 224, 3) and depth.shape == (224, 224) and text
        return {"box": [0, 0, 10, 10], "confidence": 0.9,
                "grasp": {"x": 111.5, "y": 111.5, "theta": 0.0, "width": 30.0, "quality": 0.7}}


def test_the_neural_planner_loads_its_predictor_lazily(tmp_path, monkeypatch):
    ckpt = tmp_path / "model.ckpt"
    ckpt.write_bytes(b"")
    loaded = []
    fake = types.ModuleType("vlgrasp.langgrasp.predictor")
    fake.load_predictor = lambda path: loaded.append(path) or FakePredictor()
    monkeypatch.setitem(sys.modules, "vlgrasp.langgrasp.predictor", fake)
    # unchecked: the stand-in's fixed grasp is executed whatever its clearance
    planner = make_planner("neural", ckpt=str(ckpt), clearance=False)
    assert loaded == []  # nothing is imported or loaded before the first trial
    run_trials(planner, "seen", trials=1, out=tmp_path / "run", progress=False)
    (record,) = read_log(tmp_path / "run" / "trials.jsonl")
    assert loaded == [str(ckpt)]
    assert record["grasp"]["quality"] == 0.7 and record["outcome"] != "planner_error"
    # the planner's box is scored against the referred object's: a corner box misses it
    assert record["box"] == [0, 0, 10, 10] and record["grounding_iou"] == 0.0
    assert record["grasp"]["confidence"] == 0.9
    assert record["cause"] == ("grounding" if not record["success"] else None)


def test_cli_reports_a_checkpoint_that_does_not_load(tmp_path, monkeypatch, capsys):
    ckpt = tmp_path / "broken.ckpt"
    ckpt.write_bytes(b"not a checkpoint")
    fake = types.ModuleType("vlgrasp.langgrasp.predictor")

    def load_predictor(path):
        raise ValueError("bad magic number")

    fake.load_predictor = load_predictor
    monkeypatch.setitem(sys.modules, "vlgrasp.langgrasp.predictor", fake)
    with pytest.raises(SystemExit) as e:
        main(["--planner", "neural", "--ckpt", str(ckpt), "--trials", "1"])
    assert e.value.code == 1
    assert "bad magic number" in capsys.readouterr().err


def test_cli_prints_the_summary_as_json(tmp_path, capsys):
    assert main(["--planner", "oracle", "--trials", "1", "--category", "clutter",
                 "--out", str(tmp_path), "--no-progress"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["category"] == "clutter" and summary["n"] == 1
    assert set(summary) >= {"success_rate", "ci95", "failures", "seconds_per_trial"}


def test_cli_refuses_bad_arguments_in_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        main(["--planner", "neural", "--trials", "1", "--ckpt", "no/such/last.ckpt"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert "--ckpt no/such/last.ckpt: no such file" in err and len(err.splitlines()) == 1
