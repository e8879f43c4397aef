"""`vlgrasp ground` / `vlgrasp correct`: single answers, batch mode, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vlgrasp.cli.main import main
from vlgrasp.core.world import save_world
from vlgrasp.dcg.build import REFERRING
from vlgrasp.dcg.core.corpus import load_corpus
from vlgrasp.dcg.corpora.corrections import build_worlds
from vlgrasp.dcg.corpora.upup import appearance_prototypes, perceive
from vlgrasp.dcg.corpora.worlds import default_camera, table_world

pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def files(tmp_path_factory, dcg_cache):
    root = tmp_path_factory.mktemp("cli")
    corpus = load_corpus(REFERRING)
    example = next(e for e in corpus.examples if e.extras["split"] == "test")
    save_world(root / "table.json", corpus.world(example))
    save_world(root / "cup.json", build_worlds()["cup_grasp"])
    cam, rng = default_camera(), np.random.default_rng(0)
    save_world(root / "cone.json", table_world(
        [perceive("obj0", "cube", "red", (0.45, 0.06), cam, rng, appearance_prototypes()),
         perceive("obj1", "cone", "green", (0.55, -0.08), cam, rng, appearance_prototypes())],
        cam))
    (root / "bad.json").write_text(json.dumps(
        {"schema": "vlgrasp.world/1", "time": 0, "objects": [{"id": "a", "type": "cube",
                                                              "position": [0, 0]}]}))
    return root, example


def run(capsys, *argv):
    rc = main(list(argv))
    out, err = capsys.readouterr()
    return rc, out, err


def test_ground_prints_one_json_answer(files, capsys):
    root, example = files
    rc, out, _ = run(capsys, "ground", "--world", str(root / "table.json"), "--text",
                     example.utterance)
    assert rc == 0
    answer = json.loads(out)
    assert answer["object_ids"] == example.answer["object_ids"]
    assert {"kind", "confidence", "action", "phrases", "ms"} <= set(answer)
    assert answer["action"] == "none" and answer["confidence"] >= 0.75


def test_bad_input_is_a_clear_error_or_a_low_confidence_answer(files, capsys):
    root, _ = files
    rc, _, err = run(capsys, "ground", "--world", str(root / "bad.json"), "--text", "the cube")
    assert rc == 1 and "objects[0].position" in err and "wrong length" in err
    rc, _, err = run(capsys, "ground", "--world", str(root / "table.json"), "--text", "")
    assert rc == 1 and "no words" in err
    rc, _, err = run(capsys, "ground", "--world", str(root / "table.json"), "--text",
                     "cube " * 500)
    assert rc == 1 and "500 words" in err
    rc, out, _ = run(capsys, "ground", "--world", str(root / "table.json"), "--text",
                     "nimm den grünen Würfel ☺")
    answer = json.loads(out)
    assert rc == 0 and not answer["confident"] and answer["object_ids"] == []
    rc, _, err = run(capsys, "ground", "--text", "the cube")
    assert rc == 2 and "--world" in err
    rc, _, err = run(capsys, "ground", "--world", "nowhere.json", "--text", "the cube")
    assert rc == 1 and "nowhere.json" in err


def test_batch_reports_a_bad_line_and_goes_on_with_memory(files, capsys, tmp_path):
    root, _ = files
    lines = [{"id": "a", "text": "pick up the cone", "world_path": str(root / "cone.json")},
             "this is not json",
             {"id": "c", "text": "pick up the cone", "world_path": "cone.json"},
             {"id": "d", "text": "", "world_path": "cone.json"},
             {"id": "e", "text": "pick up the red cube", "world_path": "bad.json"}]
    src = root / "in.jsonl"
    src.write_text("\n".join(x if isinstance(x, str) else json.dumps(x) for x in lines) + "\n")
    out = tmp_path / "out.jsonl"
    memory = tmp_path / "memory.json"
    rc, _, err = run(capsys, "ground", "--resolver", "dcg-upup", "--memory", str(memory),
                     "--batch", str(src), "--out", str(out))
    assert rc == 1 and "5 line(s), 3 error(s)" in err
    got = [json.loads(line) for line in out.read_text().splitlines()]
    assert [g["id"] for g in got] == ["a", None, "c", "d", "e"]
    assert (got[0]["kind"], got[0]["action"]) == ("unknown_perceived", "learn")
    assert (got[2]["kind"], got[2]["object_ids"]) == ("known_perceived", ["obj1"])
    assert "line 2" in got[1]["error"] and "no words" in got[3]["error"]
    assert "objects[0].position" in got[4]["error"]
    assert memory.exists()


def test_correct_prints_the_correction_symbols(files, capsys):
    root, _ = files
    rc, out, _ = run(capsys, "correct", "--context", "pick up the cup", "--text",
                     "by the handle", "--world", str(root / "cup.json"))
    assert rc == 0
    answer = json.loads(out)
    assert answer["symbols"] == [{"symbol": "goal", "type": "grasp", "object": "obj0",
                                  "landmark": "handle"}]
    assert answer["merged"] == answer["symbols"]


def test_correct_batch(files, capsys, tmp_path):
    root, _ = files
    src = tmp_path / "in.jsonl"
    src.write_text(json.dumps({"id": 1, "text": "from the top", "context": "pick up the cup",
                               "world_path": str(root / "cup.json")}) + "\n" +
                   json.dumps({"id": 2, "context": "pick up the cup"}) + "\n")
    out = tmp_path / "out.jsonl"
    rc, _, _ = run(capsys, "correct", "--batch", str(src), "--out", str(out))
    got = [json.loads(line) for line in out.read_text().splitlines()]
    assert rc == 1 and got[0]["symbols"][0]["landmark"] == "top"
    assert got[1]["id"] == 2 and "text" in got[1]["error"]
