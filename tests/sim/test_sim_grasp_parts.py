"""Grasp poses on a mug's parts: the side grasp closes across the body on the face opposite
the handle, never with the handle on its closing axis; the handle grasp lands on the handle."""

from __future__ import annotations

import numpy as np
import pytest

from sim_grasp.scenes.grasp_parts import grasp_part, handle_of, part_grasp
from sim_grasp.scenes.task_scene import build_seed_scene
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import TableScene


@pytest.fixture(scope="module")
def client():
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


def mug_of(client, seed):
    scene = build_seed_scene(TableScene(client), seed)
    mug = next(o.id for o in scene.world.objects if o.type == "mug")
    g = scene.geometry(mug)
    centre, _, _ = handle_of(g.body, client)
    d = g.T_world_obj[:3, :3] @ np.array([centre[0], centre[1], 0.0])
    return g, d[:2] / np.linalg.norm(d[:2])


@pytest.mark.parametrize("seed", [1, 11, 17, 25])  # the seeds whose side grasps hit the handle
def test_a_mugs_side_grasp_closes_across_its_body_away_from_the_handle(client, seed):
    g, handle_dir = mug_of(client, seed)
    candidates = part_grasp("side", g, client)
    assert candidates
    for T, opening in candidates:
        closing = T[:3, 1][:2] / np.linalg.norm(T[:3, 1][:2])
        assert abs(closing @ handle_dir) <= np.cos(np.deg2rad(45.0)) + 1e-9
        assert (T[:3, 3] - g.T_world_obj[:3, 3])[:2] @ handle_dir < 0  # the face opposite
        assert 0 < opening <= 0.08
        # the tool point is not on the handle, and the approach is tilted: a side grasp
        assert grasp_part(T, np.zeros((0, 3)), g, client)[0] == "side"


def test_the_handle_grasp_is_on_the_handle(client):
    g, handle_dir = mug_of(client, 1)
    (T, _), = part_grasp("handle", g, client)
    assert (T[:3, 3] - g.T_world_obj[:3, 3])[:2] @ handle_dir > 0.03  # from the body axis
    assert grasp_part(T, T[:3, 3][None], g, client)[0] == "handle"
