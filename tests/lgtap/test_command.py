"""`vlgrasp ground --resolver lgtap|exhaustive|exhaustive-ssp`: output keys, batches, and each
kind of bad input (a clear error, or a documented, counted repair)."""

from __future__ import annotations

import json
import shutil

import pytest

from vlgrasp.cli.main import main

KEYS = {"object_ids", "confidence", "constraints", "satisfied", "window", "iterations",
        "world_objects", "frames_perceived", "ms"}


@pytest.fixture
def episode_copy(tiny_episode, tmp_path):
    folder = tmp_path / "ep"
    shutil.copytree(tiny_episode, folder)
    return folder


def ground(*args):
    return main(["ground", *args])


def test_single_query_prints_the_documented_keys(tiny_episode, models, capsys):
    assert ground("--resolver", "lgtap", "--episode", str(tiny_episode), "--text",
                  "the cube that was moved", "--time", "40") == 0
    out = json.loads(capsys.readouterr().out)
    assert KEYS <= set(out) and set(out["ms"]) == {"perception", "grounding", "total"}
    assert out["window"][1] == 40.0


def test_batch_answers_good_lines_and_names_bad_ones(tiny_episode, models, tmp_path, capsys):
    lines = [{"id": "a", "episode": str(tiny_episode), "text": "the cube that was moved"},
             {"id": "b", "episode": str(tiny_episode), "text": "  "},
             {"id": "c", "episode": str(tiny_episode), "text": "the cube", "time": 999},
             {"id": "d", "episode": "ep", "text": "the box that has one cube", "time": 20}]
    src = tmp_path / "in.jsonl"
    src.write_text("\n".join(json.dumps(x) for x in lines) + "\n{oops\n")
    (tmp_path / "ep").symlink_to(tiny_episode)  # relative to the input file's folder
    out = tmp_path / "out.jsonl"
    assert ground("--resolver", "exhaustive", "--batch", str(src), "--out", str(out)) == 1
    got = [json.loads(x) for x in out.read_text().splitlines()]
    assert [g.get("id") for g in got] == ["a", "b", "c", "d", None]
    assert KEYS <= set(got[0]) and KEYS <= set(got[3])
    assert "empty" in got[1]["error"] and "outside the episode's history" in got[2]["error"]
    assert got[4]["line"] == 5


def test_bad_episodes_are_named(episode_copy, tmp_path, models, capsys):
    meta = json.loads((episode_copy / "episode.json").read_text())
    (episode_copy / "episode.json").write_text(json.dumps({**meta, "schema": "vlgrasp.episode/0"}))
    assert ground("--resolver", "lgtap", "--episode", str(episode_copy), "--text", "the cube") == 1
    err = capsys.readouterr().err
    assert "episode.json" in err and "vlgrasp.episode/0" in err
    empty = tmp_path / "empty"
    empty.mkdir()
    (empty / "episode.json").write_text(json.dumps(meta))
    assert ground("--resolver", "lgtap", "--episode", str(empty), "--text", "the cube") == 1
    assert "no frames" in capsys.readouterr().err
    assert ground("--resolver", "lgtap", "--world", "w.json", "--text", "x") == 2
    assert ground("--resolver", "dcg", "--episode", str(empty), "--text", "x") == 2


def test_truncated_detection_line_and_missing_chunk_are_skipped_and_counted(
        episode_copy, models, capsys):
    det = episode_copy / "detections.jsonl"
    lines = det.read_text().splitlines()
    lines[-3] = lines[-3][: len(lines[-3]) // 2]  # a truncated line
    det.write_text("\n".join(lines) + "\n")
    (episode_copy / "frames" / "depth_000.npz").unlink()  # frames 0-39 lost
    assert ground("--resolver", "exhaustive", "--episode", str(episode_copy), "--text",
                  "the cube that was moved") == 0
    out = json.loads(capsys.readouterr().out)
    assert out["skipped_detection_lines"] == 1
    assert out["frames_skipped"] == 40 and out["frames_perceived"] == 1
