"""The temporal trial category: an LG-TAP episode's final scene, the lgtap planner, bad input."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from sim_grasp.robot.grasp_executor import REACH_XY
from sim_grasp.trials.__main__ import main
from sim_grasp.trials.planners import make_planner
from sim_grasp.trials.run import run_trials
from sim_grasp.trials.runner import RunOptions
from sim_grasp.trials.temporal import TEMPORAL, single_expressions


@pytest.fixture(scope="module")
def episode(tmp_path_factory):
    """A 10-object, 60 s, 1 Hz episode (five scripted events), recorded once."""
    from vlgrasp.lgtap.episodes.recorder import record_episode

    return record_episode(tmp_path_factory.mktemp("temporal") / "ep", 10, 60.0, 1.0, seed=0)


def test_final_scene_matches_the_recording_and_lgtap_grasps_the_answer(episode, tmp_path):
    expressions = single_expressions(episode)
    options = RunOptions(episode=episode)
    summary = run_trials(make_planner("lgtap"), TEMPORAL, 2, out=tmp_path / "a",
                         progress=False, options=options)
    records = [json.loads(line) for line in open(summary["log"], encoding="utf-8")]
    assert summary["n"] == 2 and summary["episode"] == str(episode)
    ends = {o["id"]: o["track"][-1][1:] for o in json.loads(
        (episode / "truth.json").read_text())["objects"]}
    for r, e in zip(records, expressions, strict=False):
        assert r["text"] == e["text"] and r["target"]["id"] == e["answer"][0]
        end = ends[e["answer"][0]]  # where the episode left the expression's answer
        if r["outcome"] == "unreachable":  # the grid reaches past the arm: only out there
            assert np.hypot(*end[:2]) > REACH_XY[1], r["detail"]
            continue
        # the grasp lies on the answer, which was lifted by friction
        assert np.linalg.norm(np.subtract(r["grasp_world"]["position"][:2], end[:2])) < 0.04
        assert r["success"], r["detail"]
    assert sum(r["success"] for r in records) >= 1


def test_a_scene_unlike_the_recording_fails_its_trial_by_name(episode, tmp_path):
    copy = tmp_path / "ep"
    shutil.copytree(episode, copy)
    truth = json.loads((copy / "truth.json").read_text())
    moved = truth["objects"][0]
    moved["track"][-1][1] += 0.05
    (copy / "truth.json").write_text(json.dumps(truth))
    summary = run_trials(make_planner("oracle"), TEMPORAL, 1, out=tmp_path / "b",
                         progress=False, options=RunOptions(episode=copy))
    assert summary["failures"] == {"unknown_scene": 1}
    record = json.loads(open(summary["log"], encoding="utf-8").readline())
    assert moved["id"] in record["detail"] and "5.0 cm" in record["detail"]


def test_the_lgtap_planner_needs_an_episode_scene():
    planner = make_planner("lgtap")
    with pytest.raises(RuntimeError, match="--category temporal"):
        planner(np.zeros((4, 4, 3), np.uint8), np.ones((4, 4), np.float32), "the cube", None)


@pytest.mark.parametrize("extra, says", [
    (["--planner", "lgtap"], "give --category temporal"),
    (["--planner", "oracle", "--category", TEMPORAL], "needs one"),
    (["--planner", "oracle", "--episode", "."], "--episode goes with"),
    (["--planner", "neural", "--ckpt", __file__, "--category", TEMPORAL, "--episode", "."],
     "takes --planner lgtap, oracle or random"),
    (["--planner", "lgtap", "--category", TEMPORAL, "--episode", "/nonexistent"],
     "missing"),
])
def test_bad_temporal_arguments_are_refused(extra, says, capsys):
    with pytest.raises(SystemExit) as e:
        main([*extra, "--no-progress"])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and says in err, err


def test_a_scene_id_beyond_the_episode_is_refused(episode, capsys):
    with pytest.raises(SystemExit) as e:
        main(["--planner", "lgtap", "--category", TEMPORAL, "--episode", str(episode),
              "--scene-id", "99", "--no-progress"])
    assert e.value.code == 2
    assert "single-answer expressions" in capsys.readouterr().err
