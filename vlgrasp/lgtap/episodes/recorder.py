"""Record one dynamic episode: build the table, run the person's script, render every frame.

`record_episode(folder, n_objects, duration, rate, seed)` writes the `vlgrasp.episode/1`
folder (docs/design.md): `frames/` (depth and RGB chunks), `detections.jsonl`, `truth.json`,
`expressions.json` and, last, `episode.json` — so a folder with `episode.json` is complete and
`--resume` skips it.  Everything is a function of (`n_objects`, `duration`, `rate`, `seed`):
the same arguments give the same bytes.

Physics runs only where something happens: the scene settles after it is built and after
every put-down (`TableScene` steps); a carried object is held by the hand, and resting
objects do not move between events, so the frames between need no simulation steps.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_json, atomic_write_text, dumps_json
from vlgrasp.lgtap.episodes import framestore
from vlgrasp.lgtap.episodes.expressions import write_expressions
from vlgrasp.lgtap.episodes.person import carry_point, plan_events
from vlgrasp.lgtap.episodes.table import (
    CONTAINER_HALF,
    CONTAINER_TYPES,
    EPISODE_CAMERA,
    FITS_CONTAINER,
    MOVABLE_TYPES,
    EpisodeTable,
    Item,
    block_xy,
    build_table,
)
from vlgrasp.lgtap.perception.detector import DetectorModel, detect
from vlgrasp.tabletop import catalog
from vlgrasp.tabletop.bullet import pb

EPISODE_SCHEMA = "vlgrasp.episode/1"
TRUTH_SCHEMA = "vlgrasp.episode-truth/1"
CLASSES = MOVABLE_TYPES + CONTAINER_TYPES  # the detector's classes
_FLOOR = {"box": 0.005, "bowl": 0.005, "plate": 0.008}


def episode_name(n_objects: int) -> str:
    return f"objects_{n_objects:03d}"


def record_episode(folder: str | os.PathLike, n_objects: int, duration: float, rate: float,
                   seed: int, n_expressions: int = 12) -> Path:
    """Write one episode into `folder` (see the module docstring); returns the folder."""
    folder = Path(folder)
    (folder / "frames").mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng([seed, n_objects])
    client = pb.connect(pb.DIRECT)
    try:
        table = EpisodeTable(client)
        items = build_table(table, n_objects, rng)
        by_id = {it.id: it for it in items}
        footprints = {it.id: table.footprint(it.placed) for it in items}
        events = plan_events(items, duration, rng, footprints, FITS_CONTAINER)
        camera = EPISODE_CAMERA.camera()
        times = np.arange(int(round(duration * rate)) + 1) / rate
        words = [(it.type, it.color) for it in items]
        colors = tuple(catalog.COLORS)
        tracks = {it.id: [] for it in items}
        holders = {it.id: [[0.0, None]] for it in items if not it.is_container}
        truth_events, pending = [], list(events)
        active = None
        penetration = max(table.penetration(it.placed) for it in items)  # the built table
        depth_buf, rgb_buf, det_lines = [], [], []
        for k, t in enumerate(times):
            while pending and pending[0].t_start <= t:
                e = pending.pop(0)
                if active is not None:
                    penetration = max(penetration, _finish(table, by_id, active, truth_events,
                                                           holders))
                active = _start(table, by_id, e, holders)
            if active is not None and active[0].t_end <= t:
                penetration = max(penetration, _finish(table, by_id, active, truth_events,
                                                       holders))
                active = None
            if active is not None:
                e, z_to = active
                table.carry(by_id[e.object].placed, carry_point(e, float(t), z_to))
            rgb, depth, labels = table.render(camera)
            for it in items:
                p, _ = it.placed.pose(client)
                tracks[it.id].append([round(float(t), 3), *(round(float(v), 4) for v in p)])
            dets = detect(labels, words, CLASSES, colors, rng)
            det_lines.append(dumps_json({"t": round(float(t), 3), "detections": dets}))
            depth_buf.append(depth)
            rgb_buf.append(rgb)
            if len(depth_buf) == framestore.CHUNK or k == len(times) - 1:
                index = k // framestore.CHUNK
                framestore.write_chunk(folder / "frames" / framestore.chunk_name("depth", index),
                                       {"depth": np.stack(depth_buf)})
                framestore.write_chunk(folder / "frames" / framestore.chunk_name("rgb", index),
                                       {"rgb": np.stack(rgb_buf)})
                depth_buf, rgb_buf = [], []
    finally:
        pb.disconnect(client)
    atomic_write_text(folder / "detections.jsonl", "".join(det_lines))
    truth = {"schema": TRUTH_SCHEMA,
             "objects": [{"id": it.id, "type": it.type, "color": it.color, "size": it.size,
                          "container_type": it.is_container,
                          "extent": [round(float(v), 4) for v in _extent(it)],
                          "track": tracks[it.id],
                          "container": holders.get(it.id, [[0.0, None]])} for it in items],
             "events": truth_events}
    atomic_write_json(folder / "truth.json", truth)
    write_expressions(folder / "expressions.json", truth, float(times[-1]), rng, n_expressions)
    meta = {"schema": EPISODE_SCHEMA, "camera": camera.to_dict(), "rate": rate,
            "duration": duration, "n_frames": int(len(times)), "objects": n_objects,
            "seed": seed, "classes": list(CLASSES), "detector": DetectorModel().to_dict(),
            "frames": {"chunk": framestore.CHUNK, "depth": "frames/depth_NNN.npz",
                       "rgb": "frames/rgb_NNN.npz", "depth_units": "m (camera z), float32"},
            "max_penetration_m": round(penetration, 4)}
    atomic_write_json(folder / "episode.json", meta, indent=1)
    return folder


def final_scene(table: EpisodeTable, n_objects: int, duration: float, rate: float,
                seed: int) -> list[Item]:
    """Rebuild on `table` the scene as `record_episode` with these arguments left it at its
    last frame, without rendering: the same table, then the script's events (put-downs
    settled by physics as in the recording; an event still under way at the last frame leaves
    its object in the hand).  Returns the items (`items[i]` is `table.objects[i]`)."""
    rng = np.random.default_rng([seed, n_objects])
    items = build_table(table, n_objects, rng)
    by_id = {it.id: it for it in items}
    footprints = {it.id: table.footprint(it.placed) for it in items}
    events = plan_events(items, duration, rng, footprints, FITS_CONTAINER)
    t_last = float(int(round(duration * rate)) / rate)
    holders = {it.id: [[0.0, None]] for it in items if not it.is_container}
    logged: list = []
    for e in events:
        if e.t_start > t_last + 1e-9:
            break
        active = _start(table, by_id, e, holders)
        if e.t_end <= t_last + 1e-9:
            _finish(table, by_id, active, logged, holders)
        else:
            table.carry(by_id[e.object].placed, carry_point(e, t_last, active[1]))
    return items


def _extent(it) -> np.ndarray:
    return np.asarray(it.placed.local_extent, dtype=float)


def _height(table: EpisodeTable, body: int) -> float:
    lo, hi = pb.getAABB(body, physicsClientId=table.client)
    return float(hi[2] - lo[2])


def _start(table, by_id, e, holders):
    """Lift the event's object: (event, z of its centre when put down)."""
    item = by_id[e.object]
    target = by_id[e.container] if e.kind in ("put_in", "put_on") else None
    floor = _FLOOR[target.type] if target is not None else 0.0
    centre, _ = item.placed.pose(table.client)
    e.p_from = centre
    holders[e.object].append([round(e.t_start, 3), None])
    return e, floor + 0.002 + _height(table, item.placed.body) / 2.0


def _finish(table, by_id, active, truth_events, holders) -> float:
    """Put the carried object down, let physics settle it, log the event; its penetration."""
    e, _ = active
    item = by_id[e.object]
    target = by_id[e.container] if e.kind in ("put_in", "put_on") else None
    floor = _FLOOR[target.type] if target is not None else 0.0
    yaw = 0.0 if target is not None else float(np.pi / 2 * (len(truth_events) % 2))
    within = (block_xy(target.slot), CONTAINER_HALF) if target is not None else None
    table.put_clear(item.placed, e.xy_to, (yaw, yaw + np.pi / 2), floor, within)
    table.settle()
    to, _ = item.placed.pose(table.client)
    if target is not None:
        holders[e.object].append([round(e.t_end, 3), target.id])
    truth_events.append({"t_start": round(e.t_start, 3), "t_end": round(e.t_end, 3),
                         "object": e.object, "kind": e.kind,
                         "from": [round(float(v), 4) for v in e.p_from],
                         "to": [round(float(v), 4) for v in to], "container": e.container})
    return table.penetration(item.placed)
