"""Scenes per second of the synthetic generator at 1 and 2 workers, side by side.

    python benchmarks/synthetic_generation.py [--scenes 200] [--full]

`--full` also times the full run: 1,000 scenes with 2 workers (target: under 3 minutes
on a 2-core machine).  Writes benchmarks/results/synthetic_generation.json.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from machine import write_result

from vlgrasp.data.synthetic.dataset import generate_dataset
from vlgrasp.data.synthetic.generate import GeneratorConfig


def timed_run(scenes: int, workers: int, seed: int) -> dict:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        summary = generate_dataset(GeneratorConfig(seed=seed, scenes=scenes), Path(tmp) / "ds",
                                   workers=workers, progress=False)
        seconds = time.perf_counter() - start
    return {"scenes": scenes, "workers": workers, "seconds": round(seconds, 2),
            "scenes_per_s": round(scenes / seconds, 2), "objects": summary["objects"],
            "expressions": summary["expressions"], "grasps": summary["grasps"]}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenes", type=int, default=200)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--full", action="store_true", help="also 1,000 scenes at 2 workers")
    args = p.parse_args()
    runs = [timed_run(args.scenes, w, args.seed) for w in (1, 2)]
    for r in runs:
        print(f"{r['workers']} worker(s): {r['scenes']} scenes in {r['seconds']} s "
              f"= {r['scenes_per_s']} scenes/s")
    result = {"runs": runs, "speedup_2_over_1": round(runs[1]["scenes_per_s"]
                                                      / runs[0]["scenes_per_s"], 2)}
    print(f"2 workers / 1 worker: {result['speedup_2_over_1']}×")
    if args.full:
        full = timed_run(1000, 2, args.seed)
        full["under_3_minutes"] = full["seconds"] < 180
        result["full_1000_scenes_2_workers"] = full
        print(f"1000 scenes, 2 workers: {full['seconds']} s")
    print(f"wrote {write_result('synthetic_generation', result)}")


if __name__ == "__main__":
    main()
