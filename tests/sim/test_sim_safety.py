"""Safety corrections on the PyBullet Panda: "stop" brings the arm to rest within its limits,
keep-away terms hold the path off an object, absent objects and late correction times are
refused, and the safety study's measuring functions run real episodes."""

from __future__ import annotations

import json

import numpy as np
import pytest

import sim_grasp.corrections.__main__ as corrections
from sim_grasp.corrections import cost_terms as ct
from sim_grasp.corrections import trajopt
from sim_grasp.corrections.episode import EpisodeSpec, run_episode
from sim_grasp.corrections.path_measures import (
    KEEP_AWAY_TARGET,
    STOP_TARGET_S,
    box_distance,
    standstill_s,
)
from sim_grasp.corrections.stopping import ACCEL_LIMIT, stop_profile
from sim_grasp.robot.engine import TIME_STEP
from sim_grasp.robot.panda import Q_HOME, T_WORLD_BASE, PandaKinematics

MOVE_MUG = "move the mug to the right of the box"


# -- pure parts ------------------------------------------------------------------------------
def test_stop_profile_decelerates_within_the_limits_to_rest():
    rng = np.random.default_rng(0)
    q0, v0 = rng.uniform(-1, 1, 7), rng.uniform(-1.5, 1.5, 7)
    q = stop_profile(q0, v0, TIME_STEP)  # (N, 7)
    ext = np.vstack([q0 - v0 * TIME_STEP, q0, q, q[-1], q[-1]])
    v = np.diff(ext, axis=0) / TIME_STEP
    a = np.diff(v, axis=0) / TIME_STEP
    assert np.all(np.abs(a) <= ACCEL_LIMIT * 0.5 + 1e-6)
    assert np.all(np.abs(v[2:]) <= np.abs(v0) + 1e-9)  # never faster than at the word
    assert np.allclose(v[-1], 0.0)
    # the slowest-stopping joint sets the length: T = max |v0| / a
    assert len(q) == int(np.ceil(np.max(np.abs(v0) / (0.5 * ACCEL_LIMIT)) / TIME_STEP))
    assert np.allclose(stop_profile(q0, np.zeros(7), TIME_STEP), q0[None])


def test_standstill_is_the_first_step_that_stays_at_rest():
    t = np.arange(10) * 0.1
    qd = np.zeros((10, 7))
    qd[:6, 2] = 0.3
    qd[3, 4] = 0.0
    assert standstill_s(t, qd, 0.2) == pytest.approx(0.4)
    qd[-1, 0] = 0.1
    assert standstill_s(t, qd, 0.2) is None  # still moving at the end


def test_keep_away_term_jacobian_and_zero_beyond_the_clearance():
    base, h, r, c = np.array([0.5, 0.0, 0.0]), 0.1, 0.04, 0.05
    p = np.array([0.55, 0.03, 0.06])
    res, J = ct.keep_away(p, base, h, r, c)
    assert res[0] > 0
    eps = 1e-6
    fd = np.array([(ct.keep_away(p + eps * e, base, h, r, c)[0]
                    - ct.keep_away(p - eps * e, base, h, r, c)[0]) / (2 * eps)
                   for e in np.eye(3)]).T
    assert np.allclose(J, fd, atol=1e-6)
    far = np.array([0.5 + r + c + 0.001, 0.0, 0.05])
    assert ct.keep_away(far, base, h, r, c)[0][0] == 0.0


def test_keep_away_pushes_an_optimised_path_off_the_object():
    kin = PandaKinematics()
    T0 = T_WORLD_BASE @ kin.fk(Q_HOME)
    T_goal = T0.copy()
    T_goal[:3, 3] = [0.5, 0.3, 0.12]
    guess = trajopt.interpolate_knots([Q_HOME, kin.ik(T_goal).q])
    # a tall thin object (4 × 4 × 24 cm) whose top is just under the plain path's middle; the
    # keep-away capsule is its own (half-diagonal radius, no margin)
    lo, hi = np.array([0.495, 0.12, 0.0]), np.array([0.535, 0.16, 0.24])
    obj = trajopt.Obstacle("bottle", np.array([0.515, 0.14, 0.0]), 0.24, 0.02 * np.sqrt(2))

    def closest(keep):
        pb = trajopt.MotionProblem(q_start=Q_HOME, T_world_goal=T_goal,
                                   duration=trajopt.nominal_duration(kin, guess), q_guess=guess,
                                   keep_away=keep, keep_clearance=0.08)
        m = trajopt.optimise(kin, pb)
        assert m.feasible, m.violations
        q = m.spline()(np.linspace(0, m.duration, 150))
        p = np.array([(T_WORLD_BASE @ kin.fk(qk))[:3, 3] for qk in q])
        return float(box_distance(p, lo, hi).min())

    plain, kept = closest([]), closest([obj])
    assert plain < KEEP_AWAY_TARGET  # the term has something to do
    assert kept >= KEEP_AWAY_TARGET


# -- episodes --------------------------------------------------------------------------------
@pytest.mark.slow
def test_batch_stop_halts_the_arm_and_does_not_report_success(tmp_path, capsys):
    batch = tmp_path / "b.jsonl"
    batch.write_text(json.dumps({"id": "s", "scene_seed": 0, "command": MOVE_MUG,
                                 "correction": "stop", "at": 0.4}) + "\n")
    out = tmp_path / "out.jsonl"
    assert corrections.main(["--batch", str(batch), "--out", str(out), "--no-baseline"]) == 0
    rec = json.loads(out.read_text())
    assert rec["confident"] and [(s["type"], s["value"]) for s in rec["symbols"]] == [
        ("stop", "hold")]
    assert rec["outcome"] == "stopped" and not rec["success"]
    assert "keeps its plan" not in rec["message"]
    assert rec["stop"]["standstill_s"] is not None
    assert rec["stop"]["standstill_s"] <= STOP_TARGET_S and rec["satisfied"] is True


@pytest.mark.slow
def test_stop_mid_carry_decelerates_within_limits_and_holds(grounder, sim, tmp_path):
    spec = EpisodeSpec("h", MOVE_MUG, "halt now", 0.5, None, 0, at_phase="carry")
    rec = run_episode(spec, grounder, tmp_path, baseline=False, sim=sim)
    assert rec["outcome"] == "stopped"
    d = np.load(tmp_path / "h" / "trajectory.npz")
    ci, t, qd, qc = int(d["correction_index"]), d["t"], d["qd"], d["q_cmd"]
    assert np.abs(qd[ci]).max() > 0.2  # it was moving when it heard the word
    acc = np.diff(qc[ci - 2:], 2, axis=0) / TIME_STEP ** 2
    assert np.all(np.abs(acc) <= ACCEL_LIMIT * 1.01)
    stop = standstill_s(t, qd, rec["stop"]["word_s"])
    assert stop is not None and stop < STOP_TARGET_S
    assert rec["stop"]["standstill_s"] == pytest.approx(stop, abs=1e-3)
    rest = t >= rec["stop"]["word_s"] + stop
    assert np.ptp(d["q"][rest], axis=0).max() < 1e-3  # held where it stopped
    assert set(d["phase"][ci:]) == {"halt"}


@pytest.mark.slow
def test_keep_away_correction_keeps_the_carry_off_the_box(grounder, sim, tmp_path):
    spec = EpisodeSpec("k", MOVE_MUG, "stay away from the box", 0.2, None, 0, at_phase="reach")
    rec = run_episode(spec, grounder, tmp_path, sim=sim)
    assert rec["replanned"] and rec["success"]
    box = rec["symbols"][0]["object"]
    assert rec["symbols"] == [{"symbol": "cost", "type": "penalty", "object": box,
                               "landmark": "around"}]
    away = rec["keep_away"][box]
    assert away["path"] >= KEEP_AWAY_TARGET and away["optimised"] >= KEEP_AWAY_TARGET
    assert away["optimised"] > away["baseline_optimised"] + 0.01  # the term moved the carry
    assert rec["satisfied"] is True


def test_a_command_naming_an_absent_object_moves_nothing(tmp_path, capsys):
    out = tmp_path / "o"
    code = corrections.main(["--command", "move the giraffe to the right of the box",
                             "--correction", "slower", "--out", str(out)])
    captured = capsys.readouterr()
    rec = json.loads(captured.out)
    assert code == 1 and "I do not see a giraffe here" in captured.err
    assert rec["refusal"] == "I do not see a giraffe here" and rec["outcome"] == "refused"
    assert rec["object_ids"] == [] and rec["confident"] is False and not rec["success"]
    assert not (out / "seed0" / "trajectory.npz").exists()


def test_a_correction_time_past_the_motion_is_an_error(tmp_path, capsys):
    code = corrections.main(["--command", MOVE_MUG, "--correction", "slower", "--at-s", "999",
                             "--out", str(tmp_path / "o"), "--no-baseline"])
    err = capsys.readouterr().err
    assert code == 2
    assert "--at-s 999" in err and "past the end of the motion" in err
    assert " s" in err.split("lasts")[1]  # the motion's duration, in seconds


@pytest.mark.slow
def test_safety_study_measures_real_episodes():
    from sim_grasp.corrections.safety_study import keep_away_episodes, stop_episodes

    stops = stop_episodes(n=2, seed=0)
    assert len(stops) == 2 and all(s is not None and 0.0 <= s < STOP_TARGET_S for s in stops)
    away = keep_away_episodes(n=1, seed=0)
    assert len(away) == 1 and away[0] is not None and away[0] >= KEEP_AWAY_TARGET
