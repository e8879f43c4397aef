"""The teaching memory file: versioned, atomic, locked against two writers, forget."""

from __future__ import annotations

import json
import multiprocessing as mp
from pathlib import Path

import pytest

from vlgrasp.teaching import memory as memory_mod
from vlgrasp.teaching.memory import SCHEMA, Memory, MemoryError_, MemoryFile


def _add_name(m: Memory, name: str) -> None:
    m.names[name] = {"views": [[1.0, 0.0]]}


def test_update_persists_and_reloads(tmp_path):
    path = tmp_path / "m.json"
    MemoryFile(path).update(lambda m: _add_name(m, "flurb"))
    again = MemoryFile(path)
    assert list(again.memory.names) == ["flurb"]
    assert json.loads(path.read_text())["version"] == 1


def test_interrupted_write_keeps_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "m.json"
    mf = MemoryFile(path)
    mf.update(lambda m: _add_name(m, "flurb"))
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(memory_mod, "atomic_write_json", boom)
    with pytest.raises(OSError):
        mf.update(lambda m: _add_name(m, "dax"))
    assert path.read_bytes() == before
    assert list(mf.memory.names) == ["flurb"]  # the failed change is not kept in memory either


def test_failing_change_writes_nothing(tmp_path):
    path = tmp_path / "m.json"
    mf = MemoryFile(path)
    mf.update(lambda m: _add_name(m, "flurb"))
    before = path.read_bytes()

    def half_then_fail(m):
        _add_name(m, "dax")
        raise ValueError("bad step")
    with pytest.raises(ValueError):
        mf.update(half_then_fail)
    assert path.read_bytes() == before


def _writer(path: str, names: list[str]) -> None:
    mf = MemoryFile(path)
    for n in names:
        mf.update(lambda m, n=n: _add_name(m, n))


@pytest.mark.parametrize("writers", [2, 4])
def test_writers_at_once_lose_nothing_and_count_every_write(tmp_path, writers):
    path = str(tmp_path / "m.json")
    ctx = mp.get_context("fork")
    procs = [ctx.Process(target=_writer, args=(path, [f"w{k}n{i}" for i in range(15)]))
             for k in range(writers)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(60)
    assert [p.exitcode for p in procs] == [0] * writers
    names = set(MemoryFile(path).memory.names)
    assert names == {f"w{k}n{i}" for k in range(writers) for i in range(15)}
    d = json.loads(Path(path).read_text())
    assert (d["version"], d["revision"]) == (1, 15 * writers)  # version: the format


def test_revision_counts_writes_and_a_bad_one_is_refused(tmp_path):
    path = tmp_path / "m.json"
    mf = MemoryFile(path)
    for n in ("flurb", "dax", "wug"):
        mf.update(lambda m, n=n: _add_name(m, n))
    assert mf.memory.revision == 3 == MemoryFile(path).memory.revision
    old = {"schema": SCHEMA, "version": 1, "names": {}}  # a file from before revisions
    path.write_text(json.dumps(old))
    MemoryFile(path).update(lambda m: _add_name(m, "flurb"))
    assert json.loads(path.read_text())["revision"] == 1
    path.write_text(json.dumps({**old, "revision": -2}))
    with pytest.raises(MemoryError_, match="'revision' must be a non-negative integer"):
        MemoryFile(path)


def test_newer_version_refused_and_untouched(tmp_path):
    path = tmp_path / "m.json"
    path.write_text(json.dumps({"schema": SCHEMA, "version": 99, "names": {}}))
    before = path.read_bytes()
    with pytest.raises(MemoryError_, match="version 99 is newer"):
        MemoryFile(path)
    assert path.read_bytes() == before


@pytest.mark.parametrize("text, message", [
    ("{not json", "line 1"),
    (json.dumps({"schema": "other"}), "not a teaching memory"),
    (json.dumps({"schema": SCHEMA, "version": 1, "names": {"x": {"views": "no"}}}),
     r"names\['x'\]"),
])
def test_corrupt_file_refused_with_location(tmp_path, text, message):
    path = tmp_path / "m.json"
    path.write_text(text)
    with pytest.raises(MemoryError_, match=message):
        MemoryFile(path)
    assert path.read_text() == text


def test_forget_removes_name_category_and_action():
    m = Memory(names={"flurb": {"views": [[1.0]]}}, categories={"flurb": ["tool"],
                                                                "dax": ["flurb"]},
               actions={"clear": {"params": [], "steps": []}})
    removed = m.forget("flurb")
    assert "name:flurb" in removed and "flurb" not in m.categories and "dax" not in m.categories
    assert m.forget("clear") == ["action:clear"] and m.actions == {}
    assert m.forget("nothing") == []
