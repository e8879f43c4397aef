"""The LG-TAP loop on a scripted short episode: it stops as soon as the constraints hold and
extends the window when they do not; answers repeat; baselines agree on an easy case."""

from __future__ import annotations

import json

import pytest

from vlgrasp.lgtap.episode import load_episode
from vlgrasp.lgtap.expressions import histories_from_truth, unique
from vlgrasp.lgtap.loop import GROWTH, LGTAP, EpisodeObservation, Exhaustive
from vlgrasp.lgtap.phrasings import noun_phrase
from vlgrasp.lgtap.scoring import MATCH_M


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
        if out["iterations"] > 1:  # ... and the one before it did not
            assert t1 - width / GROWTH > event["t_start"] - 1.0
        assert out["frames_perceived"] == round(width * ep.meta["rate"]) + 1
        iterations.append((event["t_start"], out["iterations"]))
    iterations.sort()
    assert iterations[0][1] > iterations[-1][1]  # older events need more iterations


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
