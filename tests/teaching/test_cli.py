"""`vlgrasp teach --batch`: line formats, the previous scene kept, bad lines, bad memory."""

from __future__ import annotations

import json

import pytest

from vlgrasp.cli.main import main
from vlgrasp.teaching.memory import SCHEMA

# the tiny appearance network is trained once for these (about 30 s)
pytestmark = pytest.mark.slow


def _run(tmp_path, lines, memory="memory.json"):
    (tmp_path / "in.jsonl").write_text("\n".join(
        x if isinstance(x, str) else json.dumps(x) for x in lines) + "\n")
    status = main(["teach", "--batch", str(tmp_path / "in.jsonl"), "--out",
                   str(tmp_path / "out.jsonl"), "--memory", str(tmp_path / memory),
                   "--appearance", str(tmp_path / "appearance.pt"),
                   "--resolver", "appearance"])
    out = [json.loads(x) for x in (tmp_path / "out.jsonl").read_text().splitlines()]
    return status, out


def test_batch_teach_and_ask(scene_files, tmp_path):
    (s0, ids0), (s1, ids1) = scene_files
    status, out = _run(tmp_path, [
        {"id": 1, "say": "this is a flurb", "point": ids0[0], "scene": s0},
        {"id": 2, "say": "what is this?", "point": ids0[0]},  # the previous scene stays
        {"id": 3, "say": "what is this?", "point": ids1[0], "scene": s1},
        {"id": 4, "say": "pick up the flurb", "point": None},
    ])
    assert status == 0
    assert [o["id"] for o in out] == [1, 2, 3, 4]
    assert set(out[0]) == {"id", "reply", "object_ids", "plan", "learned", "ms"}
    assert out[0]["learned"] == ["name:flurb"]
    assert out[2]["reply"].startswith("a flurb") and out[2]["object_ids"] == [ids1[0]]
    assert out[3]["plan"][0]["primitive"] == "pick_up"
    assert out[3]["plan"][0]["object_id"] == ids1[0]


def test_bad_lines_are_reported_and_the_batch_goes_on(scene_files, tmp_path):
    (s0, ids0), _ = scene_files
    status, out = _run(tmp_path, [
        {"id": "a", "say": "this is a flurb", "point": ids0[0], "scene": s0},
        "{not json",
        {"id": "c", "point": ids0[0]},
        {"id": "d", "say": "hello", "scene": {"rgb": "missing.png"}},
        {"id": "e", "say": "what is this?", "point": ids0[0]},
    ])
    assert status == 1
    assert "line 2: invalid JSON" in out[1]["error"]
    assert "'say'" in out[2]["error"] and "'scene'" in out[3]["error"]
    assert out[4]["reply"].startswith("a flurb")  # nothing was lost


def test_newer_memory_is_refused(scene_files, tmp_path, capsys):
    (tmp_path / "new.json").write_text(json.dumps({"schema": SCHEMA, "version": 7}))
    status, _ = (main(["teach", "--batch", "x", "--out", str(tmp_path / "o"), "--memory",
                       str(tmp_path / "new.json"), "--appearance",
                       str(tmp_path / "appearance.pt")]), None)
    assert status == 1
    assert "version 7 is newer" in capsys.readouterr().err
    assert json.loads((tmp_path / "new.json").read_text())["version"] == 7


def test_missing_appearance_network_says_how_to_train(tmp_path, capsys):
    status = main(["teach", "--batch", "x", "--out", str(tmp_path / "o"), "--memory",
                   str(tmp_path / "m.json"), "--appearance", str(tmp_path / "none.pt")])
    assert status == 1
    assert "vlgrasp.teaching.appearance" in capsys.readouterr().err


def test_a_checkpoint_goes_with_the_neural_resolver_only(tmp_path, capsys):
    # without --checkpoint the neural resolver takes the default weights
    # (tests/weights/test_resolve.py); a checkpoint for another resolver is refused
    base = ["teach", "--batch", "x", "--out", str(tmp_path / "o"), "--memory",
            str(tmp_path / "m.json")]
    assert main([*base, "--checkpoint", str(tmp_path / "c.ckpt")]) == 2
    assert "works with --resolver neural" in capsys.readouterr().err
    assert not (tmp_path / "m.json").exists()
