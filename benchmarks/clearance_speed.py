"""Time of the gripper clearance check per candidate, and of preparing one view.

    python benchmarks/clearance_speed.py [--candidates 100 300 1000] [--repeats 50] [--out FILE]

The view is a clutter-removal pile (`pile/5/0/1`, the trials' 224² top-down camera, rendered by
the simulator); candidates are random image grasps (x, y, θ, w) on its raised pixels.  For each
count the check (`vlgrasp.data.grasp.clearance.clearance`: placement, the hand's volumes swept
against the height map) is timed `repeats` times and the fastest and median runs are reported as
µs per candidate; `prepare_view` (back-projection, height map, its pooled layers) is the
once-per-image part.  numpy on one process.  Writes benchmarks/results/clearance_speed.json with
the machine and the 1-minute load average at the start and the end (timings on a busy machine
are not the check's).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from pathlib import Path

import numpy as np
from machine import write_result

from sim_grasp.robot.engine import Engine
from sim_grasp.trials.clutter import ROUND_CAMERA, build_round, round_id
from vlgrasp.data.grasp.clearance import PANDA_HAND, _samples, clearance, prepare_view
from vlgrasp.tabletop.scene import TableScene

ROUND = round_id("pile", 5, 0, 1)


def pile_view():
    """(depth (H, W), labels (H, W), camera) of the pile, rendered once."""
    engine = Engine()
    try:
        table = TableScene(engine.client)
        build_round(table, ROUND)
        camera = ROUND_CAMERA.camera()
        _, depth, labels = table.render(camera)
    finally:
        engine.close()
    return depth, labels, camera


def candidates(labels: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 4) random image grasps on object pixels."""
    rows, cols = np.nonzero(labels >= 0)
    k = rng.integers(len(rows), size=n)
    return np.column_stack([cols[k], rows[k], rng.uniform(-np.pi / 2, np.pi / 2, n),
                            rng.uniform(15.0, 70.0, n)]).astype(np.float64)


def timed(fn, repeats: int) -> list[float]:
    out = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        out.append(time.perf_counter() - start)
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--candidates", type=int, nargs="+", default=[100, 300, 1000])
    p.add_argument("--repeats", type=int, default=50)
    p.add_argument("--out", type=Path)
    args = p.parse_args(argv)
    if args.repeats < 1 or min(args.candidates) < 1:
        p.error("--repeats and every --candidates count must be at least 1")
    load_start = os.getloadavg()[0]
    depth, labels, camera = pile_view()
    K, T = camera.K_array(), camera.T_array()
    prep = timed(lambda: prepare_view(depth, K, T), max(args.repeats // 5, 3))
    view = prepare_view(depth, K, T)
    rng = np.random.default_rng(0)
    rows = []
    for n in args.candidates:
        grasps = candidates(labels, n, rng)
        clearance(view, grasps)  # warm
        t = timed(lambda g=grasps: clearance(view, g), args.repeats)
        collide = float(np.mean(clearance(view, grasps).collides))
        rows.append({"candidates": n, "ms_min": round(min(t) * 1e3, 3),
                     "ms_median": round(statistics.median(t) * 1e3, 3),
                     "us_per_candidate_min": round(min(t) / n * 1e6, 3),
                     "us_per_candidate_median": round(statistics.median(t) / n * 1e6, 3),
                     "colliding_fraction": round(collide, 3)})
        print(f"{n:5d} candidates: {min(t) * 1e3:7.3f} ms fastest, "
              f"{statistics.median(t) / n * 1e6:6.2f} µs per candidate (median)", flush=True)
    result = {"view": {"round": ROUND, "image": list(depth.shape),
                       "height_map_cells": list(view.heights.z.shape),
                       "hand_samples": len(_samples(PANDA_HAND, view.heights.cell).along)},
              "prepare_view_ms": {"min": round(min(prep) * 1e3, 3),
                                  "median": round(statistics.median(prep) * 1e3, 3)},
              "rows": rows, "repeats": args.repeats,
              "load_average_1min": {"start": round(load_start, 2),
                                    "end": round(os.getloadavg()[0], 2)}}
    path = write_result("clearance_speed", result, args.out)
    print(f"prepare_view {min(prep) * 1e3:.2f} ms; wrote {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
