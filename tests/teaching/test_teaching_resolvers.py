"""A taught word in the DCG and appearance resolvers, in the same session and after a
restart (a new resolver reading the memory file)."""

from __future__ import annotations

import pytest
from teaching_helpers import scene_of

from vlgrasp.resolvers import Observation
from vlgrasp.teaching.taught import build_taught_resolver

# the tiny appearance network is trained once for these (about 30 s)
pytestmark = pytest.mark.slow


@pytest.mark.parametrize("kind", ["dcg", "appearance"])
def test_taught_word_grounds_now_and_after_restart(kind, session_factory, two_layouts,
                                                   tiny_embedder, tmp_path):
    _, (first, second) = two_layouts
    memory = tmp_path / "memory.json"
    s = session_factory(memory)
    s.set_scene(scene_of(first))
    resolver = build_taught_resolver(kind, memory, tiny_embedder)
    rgb, depth, world, ids = second
    obs = Observation(world, rgb, depth)
    assert resolver("pick up the flurb", obs)["object_ids"] == []  # not taught yet
    s.say("this is a flurb", first[3][0])
    assert resolver("pick up the flurb", obs)["object_ids"] == [ids[0]]  # same session
    restarted = build_taught_resolver(kind, memory, tiny_embedder)
    assert restarted("pick up the flurb", obs)["object_ids"] == [ids[0]]
    # the cube is a catalogue word: still grounded from the perceived type
    assert restarted("pick up the red cube", obs)["object_ids"] == [ids[3]]
