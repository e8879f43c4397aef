"""Recorded episodes: same seed → same bytes; physics settles without interpenetration; the
detections carry no identity; expressions pick out exactly their answers."""

from __future__ import annotations

import hashlib
import json
import os
import subprocess
import sys

import pytest

from vlgrasp.lgtap.episodes import __main__ as episodes
from vlgrasp.lgtap.episodes.expressions import histories_from_truth, unique
from vlgrasp.lgtap.episodes.recorder import record_episode


def digest(folder) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_same_seed_same_bytes(tmp_path):
    a = record_episode(tmp_path / "a", 5, 6.0, 1.0, seed=5, n_expressions=4)
    b = record_episode(tmp_path / "b", 5, 6.0, 1.0, seed=5, n_expressions=4)
    c = record_episode(tmp_path / "c", 5, 6.0, 1.0, seed=6, n_expressions=4)
    assert digest(a) == digest(b)
    assert digest(a)["detections.jsonl"] != digest(c)["detections.jsonl"]


def test_same_seed_same_bytes_in_processes_with_other_string_hashes(tmp_path):
    """Each process salts str hashes differently: nothing may iterate a set of words."""
    script = ("import sys; from vlgrasp.lgtap.episodes.recorder import record_episode; "
              "record_episode(sys.argv[1], 12, 60.0, 1.0, seed=0, n_expressions=12)")
    folders = []
    for hash_seed in ("1", "2"):
        folder = tmp_path / f"h{hash_seed}"
        env = {**os.environ, "PYTHONHASHSEED": hash_seed}
        subprocess.run([sys.executable, "-c", script, str(folder)], check=True, env=env,
                       capture_output=True)
        folders.append(folder)
    assert digest(folders[0]) == digest(folders[1])


def test_episode_contents(tiny_episode):
    meta = json.loads((tiny_episode / "episode.json").read_text())
    truth = json.loads((tiny_episode / "truth.json").read_text())
    assert meta["schema"] == "vlgrasp.episode/1" and meta["n_frames"] == 41
    assert meta["max_penetration_m"] < 0.003
    lines = (tiny_episode / "detections.jsonl").read_text().splitlines()
    assert len(lines) == 41
    det = json.loads(lines[0])["detections"][0]
    assert set(det) == {"type", "color", "bbox", "score"}  # no identity, no 3-D position
    assert len(truth["events"]) == 4
    kinds = {e["kind"] for e in truth["events"]}
    assert kinds <= {"move", "put_in", "put_on", "take_out"}
    for e in truth["events"]:  # the object rests where the event put it
        track = next(o["track"] for o in truth["objects"] if o["id"] == e["object"])
        after = [s for s in track if s[0] >= e["t_end"]]
        assert after and abs(after[0][1] - e["to"][0]) < 0.02


def test_expressions_pick_out_exactly_their_answers(tiny_episode):
    truth = json.loads((tiny_episode / "truth.json").read_text())
    exprs = json.loads((tiny_episode / "expressions.json").read_text())["expressions"]
    histories = histories_from_truth(truth)
    assert len(exprs) >= 6
    for e in exprs:
        assert unique(e["meaning"], histories) == e["answer"]
        assert e["lag_group"] in (0, 1, 2, 3) and e["heldout_text"] != e["text"]


def test_cli_refuses_bad_arguments_and_resumes(tmp_path, capsys):
    with pytest.raises(SystemExit):
        episodes.main(["--out", str(tmp_path), "--objects", "5,x"])
    assert "--objects" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        episodes.main(["--out", str(tmp_path), "--objects", "90"])
    args = ["--out", str(tmp_path), "--objects", "4", "--duration", "2", "--rate", "1",
            "--expressions", "2"]
    assert episodes.main(args) == 0
    with pytest.raises(SystemExit):  # complete already: not overwritten without --resume
        episodes.main(args)
    assert episodes.main(args + ["--resume"]) == 0
    assert "0 episode(s) written, 1 kept" in capsys.readouterr().err
