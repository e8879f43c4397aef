"""The trial command line: bad input refused before any trial, provenance, replay, video."""

from __future__ import annotations

import hashlib
import json
import sys
import types
from pathlib import Path

import numpy as np
import pytest

from sim_grasp.media.recording import write_video
from sim_grasp.trials import report
from sim_grasp.trials.__main__ import main
from sim_grasp.trials.provenance import check_out_dir, checkpoint_name, default_out

ORACLE = ["--planner", "oracle", "--trials", "1", "--no-progress"]


def refused(argv, capsys) -> str:
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    return err


def test_an_unusable_out_is_refused_before_any_trial(tmp_path, capsys):
    a_file = tmp_path / "file.txt"
    a_file.write_text("x")
    assert "not a folder" in refused([*ORACLE, "--out", str(a_file)], capsys)
    assert "is a file" in refused([*ORACLE, "--out", str(a_file / "under")], capsys)
    assert "not writable" in refused([*ORACLE, "--out", "/proc/vlgrasp-trials"], capsys)
    assert list(tmp_path.iterdir()) == [a_file]  # nothing ran, nothing was written


@pytest.mark.parametrize("argv, says", [
    (["--seed", "-1"], "--seed"),
    (["--workers", "-2"], "--workers"),
    (["--trials", "0"], "--trials"),
    (["--edge-dropout", "2"], "edge_dropout"),
    (["--depth-noise", "-0.01"], "depth_sigma"),
    (["--scene-id", "seen/x/1"], "--scene-id"),
    (["--scene-id", "unseen/0/1"], "--category"),
    (["--scene-id", "1", "--category", "all"], "--scene-id"),
    (["--task", "clutter-removal", "--rounds", "0"], "--rounds"),
    (["--task", "clutter-removal", "--budget", "0"], "--budget"),
    (["--task", "clutter-removal", "--scene-id", "heap/5/0/0"], "--scene-id"),
    (["--view", "wrist", "--wrist-height", "1.2"], "--wrist-height"),
    (["--task", "clutter-removal", "--place", "tray"], "--place"),
    (["--task", "clutter-removal", "--view", "wrist"], "--view wrist"),
])
def test_bad_arguments_are_refused_by_name(tmp_path, capsys, argv, says):
    assert says in refused([*ORACLE, "--out", str(tmp_path / "o"), *argv], capsys)
    assert not (tmp_path / "o").exists()


def test_a_checkpoint_is_never_silently_dropped(tmp_path, capsys):
    err = refused(["--planner", "dcg", "--ckpt", "/nonexistent", "--trials", "1"], capsys)
    assert "--ckpt /nonexistent" in err and "no such file" in err
    ckpt = tmp_path / "model.ckpt"
    ckpt.write_bytes(b"weights")
    assert "not by --planner oracle" in refused([*ORACLE, "--ckpt", str(ckpt)], capsys)
    err = refused(["--task", "clutter-removal", "--planner", "dcg"], capsys)
    assert "oracle, random, neural" in err


def test_clearance_switch_reaches_the_planner_and_only_those_that_have_one(tmp_path, capsys):
    said = refused(["--planner", "random", "--trials", "1", "--clearance", "off",
                    "--out", str(tmp_path / "r")], capsys)
    assert "--clearance" in said and "random" in said
    for switch in ("on", "off"):
        out = tmp_path / switch
        assert main([*ORACLE, "--clearance", switch, "--out", str(out)]) == 0
        line = json.loads((out / "trials.jsonl").read_text().splitlines()[0])
        # the checked choice weighs its candidates and records the clearance; unchecked, not
        assert ("clearance_mm" in json.dumps(line)) == (switch == "on")


def test_out_checks_and_default_names():
    assert checkpoint_name("runs/demo/ckpt/last.ckpt") == "ckpt-last"
    base = default_out(Path("runs/trials"), "neural", "seen", 3, "a/b/last.ckpt")
    assert base.name == "neural_b-last_seen_s3"
    assert default_out(Path("r"), "oracle", "pile5", 0).name == "oracle_pile5_s0"
    with pytest.raises(ValueError, match="--out"):
        check_out_dir("/proc/version")


class BoxPredictor:
    """A grasp decoder that answers the box's centre (the DCG planner's `grasps_in_box`)."""

    def grasps_in_box(self, rgb, depth, box):
        x, y, w, h = box
        return [{"x": x + w / 2, "y": y + h / 2, "theta": 0.0, "width": 30.0, "quality": 0.9}]


def test_summary_names_checkpoint_version_commit_seed_and_flags(tmp_path, monkeypatch,
                                                                capsys):
    ckpt = tmp_path / "models" / "best.ckpt"
    ckpt.parent.mkdir()
    ckpt.write_bytes(b"not really weights")
    fake = types.ModuleType("vlgrasp.langgrasp.predictor")
    fake.load_predictor = lambda path: BoxPredictor()
    monkeypatch.setitem(sys.modules, "vlgrasp.langgrasp.predictor", fake)
    monkeypatch.chdir(tmp_path)
    assert main(["--planner", "dcg", "--ckpt", str(ckpt), "--trials", "1", "--seed", "4",
                 "--no-progress"]) == 0
    printed = json.loads(capsys.readouterr().out)
    folder = tmp_path / "runs" / "trials" / "dcg_models-best_seen_s4"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary == printed
    origin = summary["provenance"]
    assert origin["checkpoint"]["sha256"] == hashlib.sha256(ckpt.read_bytes()).hexdigest()
    assert origin["checkpoint"]["path"] == str(ckpt.resolve())
    assert origin["seed"] == 4 and origin["flags"]["planner"] == "dcg"
    assert origin["version"] and len(origin["git"]["commit"]) == 40


def read_log(path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.mark.slow
def test_scene_id_re_runs_one_trial_exactly_with_its_trajectory(tmp_path, capsys):
    main([*ORACLE, "--trials", "2", "--out", str(tmp_path / "run"), "--trajectories"])
    main([*ORACLE, "--scene-id", "1", "--out", str(tmp_path / "again"), "--trajectories",
          "--video", "gif"])
    capsys.readouterr()
    full = read_log(tmp_path / "run" / "trials.jsonl")[1]
    (one,) = read_log(tmp_path / "again" / "trials.jsonl")
    for key in ("trial", "scene_id", "text", "grasp", "grasp_world", "outcome", "lift_m",
                "sim_s"):
        assert one[key] == full[key], key
    a, b = np.load(full["trajectory"]), np.load(one["trajectory"])
    assert a["q"].shape[1] == 7 and len(a["t"]) > 100
    for key in ("t", "q", "gripper", "p_world_ee", "quat_world_ee"):
        np.testing.assert_array_equal(a[key], b[key])
    # The tool went down to the grasp and back up: its lowest point is far below the start.
    z = a["p_world_ee"][:, 2]
    assert z.min() < z[0] - 0.2
    import imageio.v3 as iio

    frames = iio.imread(one["video"], index=None)
    assert frames.shape[0] > 10 and frames.shape[-1] in (3, 4)


def test_mp4_video_and_contact_sheet_pages(tmp_path):
    import imageio.v3 as iio

    frames = [np.full((64, 64, 3), 10 * k, np.uint8) for k in range(12)]
    path = write_video(tmp_path / "v.mp4", frames, 15)
    assert iio.imread(path, index=None, plugin="FFMPEG").shape[0] == 12
    with pytest.raises(ValueError, match="suffix"):
        write_video(tmp_path / "v.avi", frames, 15)
    tile = np.zeros((20, 30, 3), np.uint8)
    pages = report.write_sheets(tmp_path / "sheet.png", [tile] * (report.MAX_SHEET_TRIALS + 3))
    assert [p.name for p in pages] == ["sheet.png", "sheet_2.png"]
