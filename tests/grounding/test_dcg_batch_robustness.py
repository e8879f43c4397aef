"""`--batch` and `--text` on input a new user gives: bad bytes, lone surrogates, exit codes."""

from __future__ import annotations

import json

import pytest

from vlgrasp.cli.batch import error_text, run_batch, writable
from vlgrasp.cli.main import main
from vlgrasp.core.world import WorldObject, save_world
from vlgrasp.dcg.corpora.worlds import default_camera, table_world

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture
def table(tmp_path):
    cam = default_camera()
    objs = [WorldObject("obj0", "cube", "red", None, [0.45, 0.05, 0.02], None, None, None)]
    path = tmp_path / "table.json"
    save_world(path, table_world(objs, cam))
    return path


def echo(text, world, context):
    return {"text": text, "n": len(world.objects)}


def test_a_non_utf8_line_is_one_bad_line_and_the_batch_goes_on(tmp_path, table):
    src, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    good = json.dumps({"id": "a", "text": "the cube", "world_path": table.name}).encode()
    src.write_bytes(good + b"\n" + b'{"id": "b", "text": "the \xff cube"}\n' + good + b"\n")
    lines, errors = run_batch(src, out, echo)
    got = [json.loads(line) for line in out.read_text(encoding="utf-8").splitlines()]
    assert (lines, errors) == (3, 1)
    assert "not UTF-8" in got[1]["error"] and got[2]["text"] == "the cube"


def test_a_lone_surrogate_id_is_written_escaped(tmp_path, table):
    src, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    src.write_text('{"id": "x\\ud800", "text": "the cube", "world_path": "table.json"}\n')
    assert run_batch(src, out, echo) == (1, 0)
    got = json.loads(out.read_text(encoding="utf-8"))
    assert got["id"] == "x\ud800" and got["text"] == "the cube"  # a JSON \u escape
    assert writable("a\udc80") == "a\\udc80"


def test_error_messages_keep_their_quotes():
    assert error_text(ValueError("'context' must be text")) == "'context' must be text"
    assert error_text(KeyError("world_model")) == "missing key 'world_model'"


def test_batch_exits_non_zero_when_a_line_failed_and_help_says_so(tmp_path, table, capsys):
    src, out = tmp_path / "in.jsonl", tmp_path / "out.jsonl"
    src.write_text(json.dumps({"id": 1, "text": "the red cube", "world_path": "table.json"})
                   + "\n")
    assert main(["ground", "--batch", str(src), "--out", str(out)]) == 0
    src.write_text(src.read_text() + "not json\n")
    assert main(["ground", "--batch", str(src), "--out", str(out)]) == 1
    with pytest.raises(SystemExit):
        main(["ground", "--help"])
    assert "at least one line failed" in " ".join(capsys.readouterr().out.split())


def test_invalid_utf8_text_is_refused(table, capsys):
    bad = b"the red \xff cube".decode("utf-8", "surrogateescape")
    assert main(["ground", "--world", str(table), "--text", bad]) == 1
    assert "not valid UTF-8" in capsys.readouterr().err
    assert main(["correct", "--world", str(table), "--text", bad, "--context", "x"]) == 1
