"""The demo's teaching session: the budget's skip and the scripted dialogue's summary part."""

from __future__ import annotations

import json

import pytest
from helpers import FixedClock

from demo.teaching import ESTIMATE_S, SCRIPT, teaching_session


def test_a_spent_budget_skips_the_part_and_says_so(tmp_path):
    part = teaching_session(tmp_path / "teaching", FixedClock(ESTIMATE_S - 1))
    assert "budget was spent" in part["skipped"] and "lines" not in part
    assert not (tmp_path / "teaching").exists()  # nothing was trained or written


@pytest.mark.slow
def test_the_script_teaches_asks_and_executes(tmp_path, tiny_embedder):
    part = teaching_session(tmp_path, embedder=tiny_embedder)
    replies = [line["reply"] for line in part["lines"]]
    assert len(replies) == len(SCRIPT)
    assert replies[0] == "I do not know this"  # asked before anything was taught
    assert replies[1] == "OK, this is a glorp" and part["lines"][1]["learned"] == ["name:glorp"]
    assert replies[4].startswith("yes")  # the taught category
    assert replies[-1].startswith("I do not know how to polish")
    executed = next(line["steps"] for line in part["lines"] if line["say"] == "tidy up")
    assert [s["primitive"] for s in executed][:2] == ["pick_up", "put_in"]
    assert part["steps"] == len(executed) and part["task_success"] == (
        part["steps_succeeded"] == 4 == len(executed))
    memory = json.loads((tmp_path / "memory.json").read_text())
    assert set(memory["names"]) == {"glorp", "vint"}
    assert {"stow", "tidy up"} <= set(memory["actions"])
