"""Put-downs on the episode table touch nothing: `put_clear` turns or shifts an object out of a
too-tight spot, containers hold only what fits them, and a crowded table's whole script
settles without interpenetration."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.lgtap.episodes import recorder
from vlgrasp.lgtap.episodes.person import plan_events
from vlgrasp.lgtap.episodes.table import (
    CLEAR_TOL,
    FITS_CONTAINER,
    PITCH,
    EpisodeTable,
    _nudges,
    build_table,
    slot_xy,
    sub_slots,
)
from vlgrasp.tabletop import catalog
from vlgrasp.tabletop.bullet import pb


@pytest.fixture()
def table():
    client = pb.connect(pb.DIRECT)
    t = EpisodeTable(client)
    t.reset()
    yield t
    pb.disconnect(client)


def test_nudges_start_at_the_spot_and_grow():
    d = np.hypot(*_nudges().T)
    assert d[0] == 0.0 and np.all(np.diff(d) >= 0) and len(d) == len(np.unique(_nudges(), axis=0))


def test_a_domino_end_to_end_with_another_is_turned_or_shifted_clear(table):
    spec = catalog.mesh_spec("domino", "red", "small")
    a = table.add_movable(spec, slot_xy((5, 5)), 0.0)
    lo, hi = pb.getAABB(a.body, physicsClientId=table.client)
    along_x = hi[0] - lo[0] > hi[1] - lo[1]  # rows run along x, columns along y
    spot = slot_xy((6, 5) if along_x else (5, 6))  # the next slot along the long side
    b = table._load(spec)
    table.put(b, spot, 0.0, 0.0)
    assert table.footprint(b) > PITCH and table.penetration(b) > CLEAR_TOL
    pen = table.put_clear(b, spot, (0.0, np.pi / 2), 0.0)
    table.objects.append(b)
    assert pen <= CLEAR_TOL and table.penetration(b) <= CLEAR_TOL
    assert table.penetration(a) <= CLEAR_TOL


def test_put_clear_keeps_an_object_inside_its_container(table):
    bowl = table.add_container("bowl", "blue", (0.5, 0.0))
    cube = table._load(catalog.primitive_spec("cube", "red", "large"))
    centre = np.array([0.5, 0.0])
    spot = centre + (0.0, 0.046)  # 5 cm: its side would be in the bowl's wall
    table.put(cube, spot, 0.0, 0.005)
    assert table.penetration(cube) > CLEAR_TOL
    pen = table.put_clear(cube, spot, (0.0,), 0.005, (centre, 0.068))
    lo, hi = pb.getAABB(cube.body, physicsClientId=table.client)
    assert pen <= CLEAR_TOL and bowl.body != cube.body
    assert np.all(np.asarray(lo[:2]) >= centre - 0.068)
    assert np.all(np.asarray(hi[:2]) <= centre + 0.068)


def test_the_script_fills_containers_only_with_what_fits_them(table):
    rng = np.random.default_rng([0, 80])
    items = build_table(table, 80, rng)
    footprints = {it.id: table.footprint(it.placed) for it in items}
    events = plan_events(items, 180.0, rng, footprints, FITS_CONTAINER)
    by_id = {it.id: it for it in items}
    filled = [e for e in events if e.kind in ("put_in", "put_on")]
    assert filled
    for e in filled:
        kind = by_id[e.container].type
        assert footprints[e.object] < FITS_CONTAINER[kind] and e.sub_slot < len(sub_slots(kind))
    assert len(sub_slots("bowl")) == 2 and len(sub_slots("box")) == 4


@pytest.mark.slow
def test_a_crowded_table_settles_every_put_down_without_interpenetration(table):
    """80 objects, seed 0: before the bowls held two, a 5 cm cube went 7.5 mm into a duck."""
    rng = np.random.default_rng([0, 80])
    items = build_table(table, 80, rng)
    assert max(table.penetration(it.placed) for it in items) <= 0.001
    by_id = {it.id: it for it in items}
    footprints = {it.id: table.footprint(it.placed) for it in items}
    holders = {it.id: [[0.0, None]] for it in items if not it.is_container}
    logged: list = []
    for e in plan_events(items, 180.0, rng, footprints, FITS_CONTAINER):
        active = recorder._start(table, by_id, e, holders)
        assert recorder._finish(table, by_id, active, logged, holders) <= 0.001
    assert max(table.penetration(it.placed) for it in items) <= 0.001
