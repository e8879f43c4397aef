"""A taught composite over a taught name, executed on the simulated Panda, each step's
outcome in the reply."""

from __future__ import annotations

import numpy as np
import pytest
from teaching_helpers import fixture_specs


@pytest.mark.slow
def test_taught_composite_runs_with_step_outcomes(tiny_embedder):
    from sim_grasp.teaching.execute import TeachingSimulation
    from vlgrasp.teaching.appearance.recognition import Scene
    from vlgrasp.teaching.build import build_teaching_session
    green_shape, _, _, red_cube = fixture_specs()
    sim = TeachingSimulation()
    rgb, depth, world = sim.build([green_shape, red_cube], np.random.default_rng(2))
    s = build_teaching_session(None, None, embedder=tiny_embedder, executor=sim.executor(0),
                               resolver="dcg")
    s.set_scene(Scene(rgb, depth, world))
    assert s.say("this is a flurb", "obj1")["learned"] == ["name:flurb"]
    s.say("to stow the sphere: step 1 pick up the sphere, step 2 put it in the box")
    r = s.say("stow the flurb")
    assert [(p["primitive"], p["object_id"]) for p in r["plan"]] == [
        ("pick_up", "obj1"), ("put_in", "obj1")]
    assert r["plan"][1]["target_id"] == "tray"
    assert [p["outcome"] for p in r["plan"]] == ["success", "success"], r
    assert r["reply"].startswith("done")
    assert s.say("make tea")["reply"] == "I do not know how to make tea"


@pytest.mark.slow
def test_put_it_down_runs_on_the_panda(tiny_embedder):
    """"put it down" in a taught composite: the held object goes back on the table below
    the hand (the step succeeds only with the object resting on the table)."""
    from sim_grasp.teaching.execute import TeachingSimulation
    from vlgrasp.teaching.appearance.recognition import Scene
    from vlgrasp.teaching.build import build_teaching_session
    _, _, _, red_cube = fixture_specs()
    sim = TeachingSimulation()
    rgb, depth, world = sim.build([red_cube], np.random.default_rng(2))
    s = build_teaching_session(None, None, embedder=tiny_embedder, executor=sim.executor(0),
                               resolver="dcg")
    s.set_scene(Scene(rgb, depth, world))
    r = s.say("to stash the X: step 1 pick up the X, step 2 lift it, step 3 put it down")
    assert r["learned"] == ["action:stash"], r
    r = s.say("stash the cube")
    assert [p["primitive"] for p in r["plan"]] == ["pick_up", "lift", "place"], r
    assert [p["outcome"] for p in r["plan"]] == ["success"] * 3, r
    assert r["reply"].startswith("done")
