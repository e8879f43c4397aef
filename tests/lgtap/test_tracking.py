"""Tracking through crossings, missed detections and false positives, with ID switches counted
against the truth (`scoring.id_switches`)."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.lgtap.episodes.scoring import id_switches
from vlgrasp.lgtap.perception.lifting import Observation3D
from vlgrasp.lgtap.perception.tracking import Tracker, predict, update

RATE = 2.0


def obs(p, type_="cube", color="red"):
    return Observation3D(type_, color, np.asarray(p, float), np.full(3, 0.04), (0, 0, 1, 1), 0.9)


def crossing_truth(n=21):
    """Two red cubes (same class, same colour) carried past each other 3 cm apart at
    0.1 m/s — 5 cm a frame, so the nearest last position is the *other* cube's at the
    crossing and only the velocity keeps them apart — and a third resting; truth in the
    episode's `truth.json` layout."""
    t = np.arange(n) / RATE
    a = np.stack([0.0 + 0.1 * t, np.full(n, -0.015), np.full(n, 0.15)], 1)
    b = np.stack([1.0 - 0.1 * t, np.full(n, 0.015), np.full(n, 0.15)], 1)
    c = np.tile([0.8, 0.3, 0.02], (n, 1))
    objects = [{"id": f"o{i}", "type": "cube", "track": np.column_stack([t, p]).tolist()}
               for i, p in enumerate((a, b, c))]
    return t, (a, b, c), {"objects": objects}


def run(times, frames, reverse=False):
    tracker = Tracker()
    order = range(len(times) - 1, -1, -1) if reverse else range(len(times))
    for i in order:
        tracker.step(float(times[i]), frames[i])
    return tracker.world(float(times[-1]), None)


@pytest.mark.parametrize("reverse", [False, True])
def test_crossing_keeps_identities(reverse):
    t, paths, truth = crossing_truth()
    rng = np.random.default_rng(0)
    frames = [[obs(p[i] + rng.normal(0, 0.003, 3)) for p in paths] for i in range(len(t))]
    world = run(t, frames, reverse)
    score = id_switches(world.objects, truth)
    assert len(world.objects) == 3
    assert score["switches"] == 0 and score["coverage"] > 0.95


def test_missed_detections_and_false_positives():
    t, paths, truth = crossing_truth()
    rng = np.random.default_rng(1)
    frames = []
    for i in range(len(t)):
        frame = [obs(p[i]) for k, p in enumerate(paths) if not (k == 2 and 6 <= i < 10)]
        if i % 7 == 3:  # a one-frame false positive of another colour
            frame.append(obs(rng.uniform(0.2, 0.8, 3), color="blue"))
        frames.append(frame)
    world = run(t, frames)
    assert len(world.objects) == 3  # no track for the false positives, none lost
    assert id_switches(world.objects, truth)["switches"] == 0


def test_a_long_gap_closes_the_track_and_counts_a_switch():
    t, paths, truth = crossing_truth()
    frames = [[obs(p[i]) for k, p in enumerate(paths) if not (k == 2 and 3 <= i < 18)]
              for i in range(len(t))]
    world = run(t, frames)
    assert len(world.objects) == 4  # the resting cube came back as a new track
    assert id_switches(world.objects, truth)["switches"] == 1


def test_kalman_predict_update_round_trip():
    x, P = np.array([0.1, 0.2, 0.0, 1.0, 0.0, 0.0]), np.eye(6) * 1e-4
    xf, Pf = predict(x, P, 0.5)
    xb, _ = predict(xf, Pf, -0.5)
    assert np.allclose(xf[:3], [0.6, 0.2, 0.0]) and np.allclose(xb, x)
    xu, Pu = update(xf, Pf, np.array([0.6, 0.2, 0.0]))
    assert np.trace(Pu) < np.trace(Pf)


@pytest.mark.parametrize("reverse", [False, True])
def test_tracks_of_a_rendered_episode_against_its_truth(tiny_episode, reverse):
    """Perception on rendered depth + the simulated detector's errors, then tracking, in the
    direction the Exhaustive baseline (forward) and LG-TAP (backward) use."""
    import json

    from vlgrasp.lgtap.episodes.reader import load_episode
    from vlgrasp.lgtap.loop import Perceiver

    ep = load_episode(tiny_episode)
    truth = json.loads((tiny_episode / "truth.json").read_text())
    perceiver = Perceiver(ep, None)
    n = len(ep.times)
    perceiver.perceive(range(n - 1, -1, -1) if reverse else range(n))
    world = perceiver.world(ep.t_end)
    score = id_switches(world.objects, truth)
    assert len(world.objects) == len(truth["objects"])
    assert score["switches"] == 0 and score["coverage"] > 0.9
