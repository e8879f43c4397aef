"""Primitives of taught actions on the Panda: a friction grasp carried to the tray and let go
by opening the fingers (no constraint ever holds the object)."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import primitive_spec


def _constraints_on(client: int, body: int) -> int:
    n = pb.getNumConstraints(physicsClientId=client)
    ids = [pb.getConstraintUniqueId(i, physicsClientId=client) for i in range(n)]
    infos = [pb.getConstraintInfo(c, physicsClientId=client) for c in ids]
    return sum(body in (info[0], info[2]) for info in infos)


@pytest.mark.slow
def test_pick_up_and_put_in_tray_really_releases():
    from sim_grasp.teaching.execute import TRAY_ID, TeachingSimulation
    sim = TeachingSimulation()
    rgb, depth, world = sim.build([primitive_spec("cube", "red", "large")],
                                  np.random.default_rng(1))
    run = sim.executor(0)
    plan = [{"primitive": "pick_up", "object_id": "obj0"},
            {"primitive": "put_in", "object_id": "obj0", "target_id": TRAY_ID}]
    out = run(plan, None)
    assert [o["outcome"] for o in out] == ["success", "success"], out
    body, tray = sim.bodies["obj0"], sim.bodies[TRAY_ID]
    assert _constraints_on(sim.engine.client, body) == 0
    lo, hi = sim.engine.aabb(tray)
    c = np.mean(sim.engine.aabb(body), axis=0)
    assert lo[0] < c[0] < hi[0] and lo[1] < c[1] < hi[1] and c[2] < hi[2]
    # the fingers are open and the object rests: it is not in the hand
    assert sim.robot.opening() > 0.06
    assert not pb.getContactPoints(sim.robot.body, body, physicsClientId=sim.engine.client)
