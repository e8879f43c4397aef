"""The DCG-UPUP-Away memory file under two and four learners at once: every symbol is kept
and the file's ``revision`` counts every write."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time

import pytest

from vlgrasp.dcg.upup import LearnedSymbol, Memory, load_memory, save_memory

_LEARNER = textwrap.dedent("""
    import sys, time
    from vlgrasp.dcg.upup import LearnedSymbol, Memory, save_memory
    path, name, start = sys.argv[1], sys.argv[2], float(sys.argv[3])
    while time.time() < start:
        time.sleep(0.001)
    for n in range(10):
        save_memory(path, Memory([LearnedSymbol(f"{name}{n}", [f"{name}{n}"], [])]))
""")


@pytest.mark.parametrize("learners", [2, 4])
def test_learners_at_once_keep_every_symbol_and_count_writes(tmp_path, learners):
    path = tmp_path / "memory.json"
    start = str(time.time() + 3.0)  # all start together, after their imports
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    names = [f"l{k}x" for k in range(learners)]
    procs = [subprocess.Popen([sys.executable, "-c", _LEARNER, str(path), name, start],
                              env=env) for name in names]
    assert [p.wait(timeout=180) for p in procs] == [0] * learners
    types = {s.type for s in load_memory(path).symbols}
    assert types == {f"{n}{i}" for n in names for i in range(10)}
    assert json.loads(path.read_text())["revision"] == 10 * learners


def test_revision_of_an_older_file_starts_at_zero_and_a_bad_one_is_refused(tmp_path):
    path = tmp_path / "memory.json"
    save_memory(path, Memory([LearnedSymbol("cone", ["cone"], [])]))
    d = json.loads(path.read_text())
    assert d["revision"] == 1
    del d["revision"]  # as written before revisions were counted
    path.write_text(json.dumps(d))
    save_memory(path, Memory([LearnedSymbol("drill", ["drill"], [])]))
    assert json.loads(path.read_text())["revision"] == 1
    assert {s.type for s in load_memory(path).symbols} == {"cone", "drill"}
    path.write_text(json.dumps({**d, "revision": "many"}))
    with pytest.raises(ValueError, match="'revision' must be a non-negative integer"):
        save_memory(path, Memory([LearnedSymbol("cup", ["cup"], [])]))
