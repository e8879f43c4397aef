"""Corrections during execution on the PyBullet Panda: re-planning mid-path without a jump,
the measured effect against the uncorrected run, determinism, and bad input."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import sim_grasp.corrections.__main__ as corrections
from sim_grasp.corrections.episode import (
    EpisodeSpec,
    SpecError,
    read_batch,
    run_episode,
)
from sim_grasp.robot.engine import TIME_STEP
from sim_grasp.robot.panda import PandaKinematics


def spec(correction, command="move the cube to the left", **kw):
    return EpisodeSpec(kw.pop("id", "e"), command, correction, kw.pop("at", 0.3), None,
                       kw.pop("scene_seed", 0), None, at_phase=kw.pop("at_phase", "carry"),
                       **kw)


@pytest.mark.slow
def test_slower_mid_carry_replans_from_the_current_state(grounder, sim, tmp_path):
    # early in the carry, before it has gathered speed (re-planning continues the current
    # velocity, so a late "slowly" cannot lower a peak already reached)
    rec = run_episode(spec("slowly", at=0.15), grounder, tmp_path, sim=sim)
    assert rec["replanned"] and rec["success"] and rec["baseline"]["success"]
    # on the command's object: the seed scene lays out the mug, the box, then the cube
    assert rec["symbols"] == [{"symbol": "constraint", "type": "velocity", "value": "low",
                               "object": "obj2"}]
    data = np.load(tmp_path / "e" / "trajectory.npz")
    T = len(data["t"])
    assert data["q"].shape == (T, 7) and data["ee_pose"].shape == (T, 7)
    assert data["object_pose"].shape == (T, 7)
    ci = int(data["correction_index"])
    assert ci == rec["correction_index"] and 0 < ci < T
    assert data["phase"][ci] == "carry"
    # no jump: the commanded joints move no faster across the switch than the URDF allows
    limit = PandaKinematics().velocity_limit * TIME_STEP
    step = np.abs(np.diff(data["q_cmd"][ci - 3:ci + 3], axis=0))
    assert np.all(step <= limit * 1.05)
    assert np.abs(np.diff(data["q"][ci - 3:ci + 3], axis=0)).max() < 0.01
    # the measured effect: the carry's peak tool speed after the correction drops ≥ 30 %
    assert rec["after"]["peak_speed"] <= 0.7 * rec["baseline"]["after"]["peak_speed"]
    assert rec["satisfied"] is True
    assert (tmp_path / "e" / "path.png").stat().st_size > 0


@pytest.mark.slow
def test_go_over_the_box_passes_above_it(grounder, sim, tmp_path):
    rec = run_episode(spec("go over the box"), grounder, tmp_path, sim=sim)
    assert rec["replanned"] and rec["success"]
    box = rec["symbols"][0]["object"]
    assert rec["after"]["sides"][box] == "above"
    assert rec["baseline"]["after"]["sides"][box] != "above"


@pytest.mark.slow
def test_episode_is_deterministic(grounder, sim, tmp_path):
    a = run_episode(spec("go faster", id="a"), grounder, tmp_path, baseline=False, sim=sim)
    b = run_episode(spec("go faster", id="b"), grounder, tmp_path, baseline=False, sim=sim)
    qa, qb = (np.load(tmp_path / x / "trajectory.npz")["q"] for x in "ab")
    np.testing.assert_array_equal(qa, qb)
    assert a["after"] == b["after"]


@pytest.mark.slow
def test_unconfident_correction_keeps_the_plan(grounder, sim, tmp_path):
    rec = run_episode(spec("banana flurb wibble"), grounder, tmp_path, baseline=False, sim=sim)
    assert not rec["replanned"] and rec["correction_index"] == -1
    assert "keeps its plan" in rec["message"]
    assert rec["success"]


def test_infeasible_goal_stops_the_arm(grounder, sim, tmp_path):
    # the box's place "to the left" is where the mug stands: no collision-free plan
    rec = run_episode(spec("slowly", command="move the box to the left", at_phase=None),
                      grounder, tmp_path, baseline=False, sim=sim)
    assert rec["outcome"] == "infeasible" and not rec["success"]
    q = np.load(tmp_path / "e" / "trajectory.npz")["q"]
    assert np.abs(q - q[0]).max() < 0.01  # it never moved


def test_cli_help_and_bad_arguments(capsys, tmp_path):
    with pytest.raises(SystemExit) as e:
        corrections.main(["--help"])
    assert e.value.code == 0
    assert "--correction" in capsys.readouterr().out
    assert corrections.main(["--correction", "slower", "--out", str(tmp_path / "o")]) == 2
    assert "running command" in capsys.readouterr().err


def test_nan_world_is_named(tmp_path, capsys):
    world = tmp_path / "w.json"
    world.write_text('{"schema": "vlgrasp.world/1", "time": 0, "objects": [{"id": "obj0", '
                     '"type": "cube", "position": [NaN, 0, 0]}]}')
    code = corrections.main(["--command", "pick up the cube", "--correction", "slower",
                             "--world", str(world), "--out", str(tmp_path / "o")])
    assert code == 2  # bad input, refused before the simulator starts
    assert not (tmp_path / "o").exists()
    err = capsys.readouterr().err
    assert str(world) in err and "non-finite" in err


def test_batch_lines_are_checked_with_file_and_line(tmp_path):
    batch = tmp_path / "in.jsonl"
    good = {"id": "a", "scene_seed": 0, "command": "pick up the mug", "correction": "slower",
            "at": 0.3}
    batch.write_text(json.dumps(good) + "\n" + json.dumps({**good, "id": "b", "at": 2}) + "\n")
    with pytest.raises(SpecError, match=r"in.jsonl:2: `at` must be a fraction"):
        read_batch(batch)
    batch.write_text(json.dumps(good) + "\n")
    (only,) = read_batch(batch)
    assert only.scene_seed == 0 and math.isclose(only.at, 0.3)


def test_batch_output_is_one_json_object_a_line(tmp_path):
    batch = tmp_path / "in.jsonl"
    lines = [{"id": i, "scene_seed": 0, "command": "pick up the mug", "correction": "from the top",
              "at": 0.3} for i in ("a", "b")]
    batch.write_text("".join(json.dumps(x) + "\n" for x in lines))
    out = tmp_path / "out.jsonl"
    assert corrections.main(["--batch", str(batch), "--out", str(out), "--no-baseline"]) == 0
    rows = out.read_text().splitlines()
    assert [json.loads(r)["id"] for r in rows] == ["a", "b"]  # no blank line between them
    assert (tmp_path / "out" / "a" / "trajectory.npz").is_file()


def test_a_world_file_rebuilds_its_objects_with_their_ids(sim, tmp_path):
    from sim_grasp.scenes.task_scene import build_seed_scene, build_world_scene
    from vlgrasp.core.world import World, save_world

    seeded = build_seed_scene(sim.table, 3).world
    renamed = World(seeded.time, seeded.camera, seeded.robot_base,
                    [type(o)(**{**o.__dict__, "id": f"thing{i}"})
                     for i, o in enumerate(seeded.objects)])
    path = save_world(tmp_path / "w.json", renamed)
    rebuilt = build_world_scene(sim.table, World.from_dict(json.loads(path.read_text())),
                                str(path)).world
    assert [o.id for o in rebuilt.objects] == [f"thing{i}" for i in range(len(seeded.objects))]
    for a, b in zip(seeded.objects, rebuilt.objects, strict=True):
        assert a.type == b.type
        assert np.linalg.norm(np.subtract(a.position, b.position)) < 0.005
