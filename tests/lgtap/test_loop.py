"""The LG-TAP loop on a scripted short episode: it stops as soon as the constraints hold and
extends the window when they do not; answers repeat; baselines agree on an easy case."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vlgrasp.lgtap.episodes.expressions import histories_from_truth, unique
from vlgrasp.lgtap.episodes.reader import load_episode
from vlgrasp.lgtap.episodes.scoring import MATCH_M
from vlgrasp.lgtap.language.phrasings import noun_phrase
from vlgrasp.lgtap.loop import LGTAP, EpisodeObservation, Exhaustive, window_schedule


def moved_expressions(folder):
    """("the <colour> <type> that was moved", event) for each event whose object is unique."""
    truth = json.loads((folder / "truth.json").read_text())
    histories = histories_from_truth(truth)
    out = []
    for e in truth["events"]:
        o = next(x for x in truth["objects"] if x["id"] == e["object"])
        meaning = {"kind": "event", "head": {"type": o["type"], "color": o["color"]},
                   "relation": "moved"}
        if unique(meaning, histories) == [o["id"]]:
            out.append((f"the {noun_phrase(meaning['head'])} that was moved", e, o))
    return out


def test_the_window_extends_until_the_event_and_no_further(tiny_episode, models):
    ep = load_episode(tiny_episode)
    cases = moved_expressions(tiny_episode)
    assert len(cases) >= 2
    resolver = LGTAP(models)
    iterations = []
    for text, event, obj in cases:
        out = resolver(text, EpisodeObservation(ep))
        assert out["satisfied"], (text, out)
        assert len(out["object_ids"]) == 1
        (found,) = out["objects"]
        end = next(s for s in obj["track"] if s[0] == ep.t_end)
        assert abs(found["position"][0] - end[1]) < MATCH_M
        t0, t1 = out["window"]
        width = t1 - t0
        assert t0 <= event["t_start"] + 1.0  # the window holds the move ...
        schedule = window_schedule(t1 - ep.t0)
        assert width == pytest.approx(schedule[out["iterations"] - 1], abs=1.0)
        if out["iterations"] > 1:  # ... and the one before it did not
            assert t1 - schedule[out["iterations"] - 2] > event["t_start"] - 1.0
        assert out["frames_perceived"] == round(width * ep.meta["rate"]) + 1
        iterations.append((event["t_start"], out["iterations"]))
    iterations.sort()
    assert iterations[0][1] > iterations[-1][1]  # older events need more iterations


def test_the_schedule_doubles_then_steps_by_a_sixth_of_the_history():
    assert window_schedule(180.0, steps=None) == [10, 20, 40, 80, 160, 180]
    assert window_schedule(180.0) == [10, 20, 40, 70, 100, 130, 160, 180]
    assert window_schedule(40.0) == [10, 20, 30, 40]  # never a step below the first window
    assert window_schedule(6.0) == [6.0]
    # The window a lag needs, averaged over each lag group of a 3-minute history (LG-TAP's
    # whole minutes, rounded): doubling lumps groups 2 and 3 into its 160 s window.
    def group_means(steps):
        schedule = window_schedule(180.0, steps=steps)
        return np.diff([np.mean([next(w for w in schedule if w >= lag)
                                 for lag in np.linspace(lo, hi, 60, endpoint=hi == 180)])
                        for lo, hi in ((0, 30), (30, 90), (90, 150), (150, 180))])
    assert min(group_means(None)) < 15.0 and min(group_means(6)) > 35.0
    with pytest.raises(ValueError, match="history_s > 0"):
        window_schedule(0.0)


def test_unsatisfiable_search_exhausts_the_history(tiny_episode, models):
    ep = load_episode(tiny_episode)
    out = LGTAP(models)("the two purple teddies that were moved", EpisodeObservation(ep))
    assert not out["satisfied"] and out["window"][0] == ep.t0
    assert out["frames_perceived"] == ep.meta["n_frames"]


def test_same_answers_and_baselines(tiny_episode, models):
    ep = load_episode(tiny_episode)
    text = moved_expressions(tiny_episode)[-1][0]
    a = LGTAP(models)(text, EpisodeObservation(ep))
    b = LGTAP(models)(text, EpisodeObservation(ep))
    assert a["object_ids"] == b["object_ids"] and a["window"] == b["window"]
    no_lgp = LGTAP(models, use_lgp=False, use_egu=False)(text, EpisodeObservation(ep))
    exhaustive = Exhaustive(models)(text, EpisodeObservation(ep))
    ssp = Exhaustive(models, ssp=True)(text, EpisodeObservation(ep))
    positions = [o["objects"][0]["position"][:2] for o in (a, no_lgp, exhaustive, ssp)]
    assert all(p == pytest.approx(positions[0], abs=0.01) for p in positions)
    assert a["world_objects"] < exhaustive["world_objects"]
    assert ssp["world_objects"] <= a["world_objects"] + 1
    assert exhaustive["frames_perceived"] == ep.meta["n_frames"]
