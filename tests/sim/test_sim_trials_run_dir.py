"""The trials' output folder: another run's results are never silently replaced, and a rerun
with the same arguments resumes where a killed run stopped."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from helpers import ROOT

from sim_grasp.trials.__main__ import main
from sim_grasp.trials.run_dir import FINISHED, RUN_FILE, prepare_run_dir, run_identity

ORACLE = ["--planner", "oracle", "--no-progress"]


def read_log(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


def test_another_seed_into_the_same_out_is_refused_unless_forced(tmp_path, capsys):
    out = tmp_path / "run"
    assert main([*ORACLE, "--trials", "1", "--out", str(out)]) == 0
    before = (out / "trials.jsonl").read_text()
    capsys.readouterr()
    with pytest.raises(SystemExit) as e:
        main([*ORACLE, "--trials", "1", "--seed", "1", "--out", str(out)])
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert f"--out {out}" in err and "trials.jsonl" in err and "summary.json" in err
    assert "--seed 0 → 1" in err and "--force" in err
    assert (out / "trials.jsonl").read_text() == before  # nothing ran, nothing was replaced
    assert main([*ORACLE, "--trials", "1", "--seed", "1", "--out", str(out), "--force"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["seed"] == 1 and summary["resumed"] == 0
    (record,) = read_log(out / "trials.jsonl")
    assert record["scene_id"] == "seen/1/0"


def test_a_folder_of_unrecorded_results_is_refused_and_foreign_files_survive_force(tmp_path):
    out = tmp_path / "old"
    out.mkdir()
    (out / "summary.json").write_text("{}")
    (out / "notes.txt").write_text("mine")
    identity = run_identity({"seed": 0, "workers": 1}, None)
    with pytest.raises(ValueError, match=r"holds summary.json.*not recorded.*--force"):
        prepare_run_dir(out, identity)
    assert prepare_run_dir(out, identity, force=True) is False
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", RUN_FILE]
    # Workers do not change results: the same run with more of them resumes.
    assert prepare_run_dir(out, run_identity({"seed": 0, "workers": 4}, None)) is True


def test_a_killed_run_resumes_where_it_stopped(tmp_path, capsys):
    out = tmp_path / "run"
    argv = [*ORACLE, "--trials", "6", "--out", str(out)]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    proc = subprocess.Popen([sys.executable, "-m", "sim_grasp.trials", *argv], cwd=ROOT,
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    log = out / "trials.jsonl"
    deadline = time.monotonic() + 300
    try:
        while time.monotonic() < deadline and proc.poll() is None:
            if log.is_file() and len(log.read_text().splitlines()) >= 5:
                break
            time.sleep(0.02)
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    killed = read_log(log)
    assert len(killed) >= 5, "the run ended before it finished 5 trials"
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["n"] == 6 and summary["resumed"] == len(killed)
    final = read_log(log)
    assert [r["trial"] for r in final] == list(range(6))
    assert final[:len(killed)] == killed  # kept, not run again (their timings too)
    assert len(list((out / FINISHED).glob("*.json"))) == 6
