"""The DCG-UPUP-Away memory file: concurrent learners, read-only files, bad entries."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest

from vlgrasp.dcg.build import build_upup_grounder
from vlgrasp.dcg.upup import LearnedSymbol, Memory, load_memory, save_memory

pytestmark = pytest.mark.usefixtures("dcg_cache")

_LEARNER = textwrap.dedent("""
    import sys, time
    from vlgrasp.dcg.upup import LearnedSymbol, Memory, save_memory
    path, name, start = sys.argv[1], sys.argv[2], float(sys.argv[3])
    while time.time() < start:
        time.sleep(0.001)
    for n in range(20):
        save_memory(path, Memory([LearnedSymbol(f"{name}{n}", [f"{name}{n}"], [])]))
""")


def test_two_concurrent_learners_keep_every_symbol(tmp_path):
    import time
    path = tmp_path / "memory.json"
    start = str(time.time() + 1.5)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    procs = [subprocess.Popen([sys.executable, "-c", _LEARNER, str(path), name, start],
                              env=env) for name in ("alpha", "beta")]
    assert [p.wait(timeout=120) for p in procs] == [0, 0]
    types = {s.type for s in load_memory(path).symbols}
    assert types == {f"{n}{i}" for n in ("alpha", "beta") for i in range(20)}


def test_save_merges_what_another_process_wrote(tmp_path):
    path = tmp_path / "memory.json"
    save_memory(path, Memory([LearnedSymbol("cone", ["cone"], [])]))
    merged, added = save_memory(path, Memory([LearnedSymbol("drill", ["drill"], [])]))
    assert added and [s.type for s in merged.symbols] == ["drill", "cone"]
    assert {s.type for s in load_memory(path).symbols} == {"cone", "drill"}


def test_a_read_only_memory_file_is_refused(tmp_path):
    path = tmp_path / "memory.json"
    save_memory(path, Memory([LearnedSymbol("cone", ["cone"], [])]))
    path.chmod(0o444)
    try:
        with pytest.raises(ValueError, match="read-only"):
            build_upup_grounder(memory_path=path)
    finally:
        path.chmod(0o644)


def test_a_folder_as_memory_path_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="is a folder"):
        load_memory(tmp_path)


@pytest.mark.parametrize("doc, where", [
    ({"symbols": {"a": 1}}, "'symbols' must be a list"),
    ({"symbols": [{"type": 3, "words": ["w"]}]}, "symbols[0].type"),
    ({"symbols": [{"type": "cone", "words": "cone"}]}, "symbols[0].words"),
    ({"symbols": [{"type": "cone", "words": ["cone"], "signatures": [["x", 1]]}]},
     "symbols[0].signatures"),
    ({"examples": [{"id": "e", "utterance": "the cone", "phrases": []}]},
     "examples[0]: missing or bad 'world_model'"),
    ({"model": [1, 2]}, "'model' must be an object"),
])
def test_bad_memory_entries_are_clear_errors(tmp_path, doc, where):
    path = tmp_path / "memory.json"
    path.write_text(json.dumps({"schema": "vlgrasp.dcg_memory/1", **doc}))
    with pytest.raises(ValueError) as e:
        load_memory(path)
    assert where in str(e.value) and str(path) in str(e.value)


def test_cli_reports_a_bad_memory_without_a_traceback(tmp_path, capsys):
    from vlgrasp.cli.main import main
    path = tmp_path / "memory.json"
    path.write_text(json.dumps({"schema": "vlgrasp.dcg_memory/1",
                                "examples": [{"id": "e"}]}))
    world = tmp_path / "w.json"
    world.write_text(json.dumps({"schema": "vlgrasp.world/1", "time": 0, "objects": []}))
    rc = main(["ground", "--resolver", "dcg-upup", "--memory", str(path), "--world",
               str(world), "--text", "the cone"])
    assert rc == 1 and "examples[0]" in capsys.readouterr().err
