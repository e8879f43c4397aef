"""Fixtures of the teaching tests: a tiny appearance network trained here (no checkpoint file
is needed), and scenes of distinct novel-split objects rendered twice (two layouts)."""

from __future__ import annotations

import numpy as np
import pytest
from teaching_helpers import fixture_specs


@pytest.fixture(scope="session")
def tiny_embedder():
    """An `AppearanceEmbedder` (width 8) trained in seconds on rendered views of the test
    objects and a few training-pool ones; the layouts below are new views of them."""
    from vlgrasp.data.synthetic.generate import _client
    from vlgrasp.tabletop.scene import TableScene
    from vlgrasp.teaching.appearance.network import AppearanceEmbedder
    from vlgrasp.teaching.appearance.train import known_threshold, train_net
    from vlgrasp.teaching.appearance.views import render_views, seen_specs

    rng = np.random.default_rng(0)
    specs = fixture_specs() + seen_specs(rng, 8)
    views = render_views(TableScene(_client()), specs, 4, rng)
    net = train_net(views.crops, views.identity, steps=80, seed=0, width=8)
    emb = AppearanceEmbedder(net, known_threshold(net, views.crops, views.identity),
                             {"id": "tiny-test"})
    return emb


@pytest.fixture(scope="session")
def two_layouts():
    """(specs, [(rgb, depth, world, {spec index: object id}) × 2]): 3 novel objects of
    distinct colours and a red cube, laid out twice at different poses."""
    from vlgrasp.data.synthetic.generate import _client
    from vlgrasp.tabletop.scene import TableScene
    from vlgrasp.teaching.appearance.views import render_group

    specs = fixture_specs()
    table = TableScene(_client())
    rng = np.random.default_rng(3)
    layouts = []
    for _ in range(2):
        rgb, depth, world, pairs = render_group(table, specs, rng, jitter=False)
        assert len(pairs) == len(specs)
        layouts.append((rgb, depth, world, {k: o.id for o, k in pairs}))
    return specs, layouts


@pytest.fixture
def session_factory(tiny_embedder, tmp_path):
    """`make(memory_path=None) -> TeachingSession` with the tiny embedder."""
    from vlgrasp.teaching.build import build_teaching_session

    def make(memory_path=tmp_path / "memory.json", executor=None):
        return build_teaching_session(memory_path, None, executor=executor,
                                      embedder=tiny_embedder)
    return make



@pytest.fixture
def scene_files(two_layouts, tiny_embedder, tmp_path):
    """[(batch line's scene dict, {spec index: object id})] of the two layouts written into
    `tmp_path` (s0.*, s1.*; paths relative to it), and the tiny network as appearance.pt."""
    from vlgrasp.core.world import save_world
    from vlgrasp.data.datasets.image_io import write_depth, write_rgb

    _, layouts = two_layouts
    out = []
    for k, (rgb, depth, world, ids) in enumerate(layouts):
        write_rgb(tmp_path / f"s{k}.png", rgb)
        write_depth(tmp_path / f"s{k}.tiff", depth)
        save_world(tmp_path / f"s{k}.json", world)
        out.append(({"rgb": f"s{k}.png", "depth": f"s{k}.tiff", "world": f"s{k}.json"}, ids))
    tiny_embedder.save(tmp_path / "appearance.pt")
    return out
