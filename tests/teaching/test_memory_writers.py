"""Several `vlgrasp teach --batch` processes on one memory file at once, each naming the
same objects: every lesson of every writer is kept, and the file counts the writes."""

from __future__ import annotations

import json

import pytest

from vlgrasp.teaching.concurrency import concurrent_writers

# the tiny appearance network is trained once, and each writer loads the models (minutes)
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("writers", [2, 4])
def test_teach_batches_at_once_keep_every_lesson(scene_files, tmp_path, writers):
    (s0, ids), _ = scene_files
    objects = [ids[k] for k in sorted(ids)]
    r = concurrent_writers(writers, 6, tmp_path, s0, tmp_path / "appearance.pt", objects)
    assert r["exit_status"] == [0] * writers, r
    assert r["ok_replies"] == 6 * writers, r  # every line was answered "OK, ..."
    assert r["lessons_kept"] == r["lessons_written"] == 6 * writers, r
    assert (r["version"], r["revision"]) == (1, 6 * writers), r
    names = json.loads((tmp_path / "memory.json").read_text())["names"]
    for k in range(writers):  # each writer's names of the same four objects are all there
        assert {f"w{k}n{i}" for i in range(4)} <= set(names)
