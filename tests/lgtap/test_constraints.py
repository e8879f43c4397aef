"""GCC on hand cases: each constraint can fail on its own."""

from __future__ import annotations

from test_relations import CUBE, PLATE, STILL

from vlgrasp.lgtap.constraints import check, readable

WORLD = {h.id: h for h in (CUBE, PLATE, STILL)}
ONE_MOVED_CUBE = ["con:action:moved", "con:count:1", "con:type:cube"]


def test_all_constraints_hold():
    result = check(ONE_MOVED_CUBE, ["c"], WORLD, (0.0, 30.0), 0.0)
    assert result.satisfied and result.failed == ()


def test_each_constraint_fails_alone():
    assert not check(ONE_MOVED_CUBE, [], WORLD, (0.0, 30.0), 0.0).satisfied
    assert not check(ONE_MOVED_CUBE, ["c", "s"], WORLD, (0.0, 30.0), 0.0).satisfied
    assert not check(ONE_MOVED_CUBE, ["s"], WORLD, (0.0, 30.0), 0.0).satisfied  # not moved
    assert not check(ONE_MOVED_CUBE, ["p"], WORLD, (0.0, 30.0), 0.0).satisfied  # a plate
    span = ["con:span:full", "con:count:1"]
    assert check(span, ["c"], WORLD, (0.0, 30.0), 0.0).satisfied
    failed = check(span, ["c"], WORLD, (10.0, 30.0), 0.0)
    assert not failed.satisfied and "start" in failed.failed[0]


def test_two_objects_and_readable_forms():
    assert check(["con:count:2", "con:type:cube"], ["c", "s"], WORLD, (0, 30), 0).satisfied
    assert readable(["con:count:2"]) == ["|Γ| = 2"]


def test_not_moved_fails_on_a_moved_object():
    still = ["con:action:not_moved", "con:count:1"]
    assert check(still, ["s"], WORLD, (0.0, 30.0), 0.0).satisfied
    failed = check(still, ["c"], WORLD, (0.0, 30.0), 0.0)
    assert not failed.satisfied and "shows a move" in failed.failed[0]
    assert readable(["con:action:not_moved"]) == ["∀ γ_o ∈ Γ: ¬moved(o)"]
