"""Clutter removal: piles touch and stack, packed scenes stand apart, vgn's round rules."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.scenes.trial_scene import UnknownSceneError
from sim_grasp.trials.clutter import (
    NO_CLEAR_GRASP,
    PACKED_HALF,
    ROUND_CAMERA,
    build_round,
    observe,
    parse_round_id,
    round_id,
    summarize_rounds,
)
from sim_grasp.trials.planners import NeuralPlanner, OraclePlanner, RandomPlanner
from sim_grasp.trials.run import run_clutter_removal
from sim_grasp.trials.runner import RunOptions
from vlgrasp.core.geometry import quat_to_matrix
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import TABLE_TOP_Z, WORKSPACE_CENTER


def touching_pairs(table) -> int:
    bodies = [o.body for o in table.objects]
    return sum(bool(pb.getClosestPoints(a, b, 0.001, physicsClientId=table.client))
               for i, a in enumerate(bodies) for b in bodies[i + 1:])


def positions(table) -> list:
    return [pb.getBasePositionAndOrientation(o.body, physicsClientId=table.client)
            for o in table.objects]


def test_round_ids_round_trip_and_refuse_nonsense():
    assert parse_round_id(round_id("pile", 5, 2, 7)) == ("pile", 5, 2, 7)
    for bad in ("heap/5/0/0", "pile/5/0", "pile/x/0/0", "pile/0/0/0", "pile/5/-1/0"):
        with pytest.raises(UnknownSceneError):
            parse_round_id(bad)


def test_piles_touch_and_stack(table):
    stacked = 0
    for index in range(3):
        build_round(table, round_id("pile", 5, 0, index))
        assert len(table.objects) == 5
        assert touching_pairs(table) >= 1
        lows = [pb.getAABB(o.body, physicsClientId=table.client)[0][2] for o in table.objects]
        stacked += sum(z > TABLE_TOP_Z + 0.01 for z in lows)  # resting on another object
    assert stacked >= 1


def test_packed_scenes_stand_upright_apart_and_close(table):
    for index in range(3):
        build_round(table, round_id("packed", 5, 0, index))
        assert len(table.objects) == 5 and touching_pairs(table) == 0
        for obj, (pos, quat) in zip(table.objects, positions(table), strict=True):
            assert np.abs(np.subtract(pos[:2], WORKSPACE_CENTER)).max() < PACKED_HALF + 0.05
            R_rest = quat_to_matrix(pb.getQuaternionFromEuler(obj.spec.rpy))
            # Standing as the catalogue rests it: only turned about the world z axis.
            assert abs(quat_to_matrix(quat)[:, 2][2] - R_rest[:, 2][2]) < 0.2


def test_a_round_is_a_pure_function_of_its_id(table):
    build_round(table, "pile/4/3/1")
    first = positions(table)
    build_round(table, "packed/4/3/1")
    build_round(table, "pile/4/3/1")
    np.testing.assert_allclose([p for p, _ in positions(table)], [p for p, _ in first])


@pytest.mark.slow
def test_the_oracle_clears_a_packed_round_and_removes_what_it_lifts(tmp_path):
    s = run_clutter_removal(OraclePlanner(), "packed", objects=3, rounds=1, seed=1,
                            out=tmp_path, progress=False)
    (r,) = s["per_round"]
    assert s["removed"] == s["successes"] and s["objects"] == 3
    assert s["percent_cleared"] == pytest.approx(100 * s["removed"] / 3, abs=0.01)
    assert s["success_rate"] == pytest.approx(s["successes"] / s["attempts"], abs=1e-4)
    assert r["end"] in ("cleared", "two_failures", "budget", NO_CLEAR_GRASP)
    assert s["attempts"] <= 6
    assert s["removed"] >= 2  # an oracle that cannot grasp packed objects is an executor bug
    assert (tmp_path / "rounds.jsonl").exists() and (tmp_path / "contact_sheet.png").exists()


class TableCorner:
    """Always the image corner: the table beyond the arm's reach."""

    def __call__(self, rgb, depth, text, camera):
        return {"x": 1.0, "y": 1.0, "theta": 0.0, "width": 20.0}


def test_two_failures_in_a_row_and_the_budget_end_a_round(tmp_path):
    s = run_clutter_removal(TableCorner(), "pile", objects=3, rounds=1, out=tmp_path / "a",
                            progress=False)
    assert (s["attempts"], s["successes"], s["ends"]) == (2, 0, {"two_failures": 1})
    assert s["failures"] == {"unreachable": 2} and s["percent_cleared"] == 0.0
    s = run_clutter_removal(RandomPlanner(seed=2), "pile", objects=3, rounds=1, budget=1,
                            out=tmp_path / "b", progress=False)
    assert s["attempts"] == 1 and s["ends"] == {"budget": 1}


def test_pooled_metrics_are_vgns():
    rounds = [{"attempts": 4, "successes": 3, "objects": 5, "removed": 3, "fell_off": 1,
               "end": "two_failures", "seconds": 2.0,
               "grasps": [{"outcome": "success"}] * 3 + [{"outcome": "slipped"}]},
              {"attempts": 5, "successes": 5, "objects": 5, "removed": 5, "fell_off": 0,
               "end": "cleared", "seconds": 4.0, "grasps": [{"outcome": "success"}] * 5}]
    s = summarize_rounds(rounds)
    assert s["success_rate"] == pytest.approx(8 / 9, abs=1e-4)
    assert s["percent_cleared"] == 80.0 and s["fell_off"] == 1
    assert s["failures"] == {"slipped": 1} and s["seconds_per_round"] == 3.0


@pytest.mark.slow
def test_the_neural_planner_grasps_in_a_pile(trained, tmp_path):
    s = run_clutter_removal(NeuralPlanner(str(trained)), "pile", objects=3, rounds=1,
                            budget=2, out=tmp_path, progress=False)
    assert 1 <= s["attempts"] <= 2
    assert "planner_error" not in s["failures"] and "error" not in s["ends"]


def test_the_oracle_takes_the_highest_object_then_the_next_after_a_failure(table):
    build_round(table, round_id("pile", 5, 0, 1))
    camera = ROUND_CAMERA.camera()
    first = observe(table, camera, "pile/5/0/1/0", "p", RunOptions())
    second = observe(table, camera, "pile/5/0/1/0", "p", RunOptions(), skip=1)
    assert first.target != second.target and len(second.grasps) > 0
    top = [pb.getAABB(o.body, physicsClientId=table.client)[1][2] for o in table.objects]
    assert top[first.target] >= top[second.target] - 0.005
