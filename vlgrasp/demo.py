"""`make demo`: the package's main job on a fresh machine, end to end.

Today: generate the default synthetic dataset into `data/generated/demo/` (resumed when it is
already there), print its summary, draw a preview, and write `runs/demo/summary.json` in
DESIGN.md's layout.  A part not yet built is absent from the summary, never zero.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import yaml

from vlgrasp.data.synthetic.dataset import generate_dataset
from vlgrasp.data.synthetic.export import format_summary
from vlgrasp.data.synthetic.generate import GeneratorConfig
from vlgrasp.data.synthetic.preview import write_preview
from vlgrasp.io import atomic_write_json, read_json

DEMO_DATA = Path("data/generated/demo")
DEMO_RUN = Path("runs/demo")
DEMO_DATASET_CONFIG = Path("configs/dataset_demo.yaml")


def load_generator_config(path: Path, scenes: int | None = None) -> GeneratorConfig:
    """The generator settings of a YAML file (safe loading); unknown keys name the file."""
    with open(path, encoding="utf-8") as f:
        values = yaml.safe_load(f) or {}
    if not isinstance(values, dict):
        raise ValueError(f"{path}: expected a mapping of generator settings")
    known = set(GeneratorConfig().to_dict())
    unknown = sorted(set(values) - known)
    if unknown:
        raise ValueError(f"{path}: unknown generator keys {unknown}; known: {sorted(known)}")
    if scenes is not None:
        values["scenes"] = scenes
    return GeneratorConfig(**values)


def dataset_part(summary: dict) -> dict:
    """The `dataset` part of the demo summary (DESIGN.md keys)."""
    keys = ("dir", "scenes", "objects", "expressions", "grasps", "splits")
    return {k: summary[k] for k in keys}


def update_summary(path: Path, part: str, value: dict, timing: dict) -> dict:
    """Merge one part and its timings into the demo summary file (atomic)."""
    summary = read_json(path) if path.exists() else {}
    summary[part] = value
    summary.setdefault("timing", {}).update(timing)
    atomic_write_json(path, summary, indent=2)
    return summary


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vlgrasp.demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset-config", type=Path, default=DEMO_DATASET_CONFIG,
                   help=f"generator settings (default {DEMO_DATASET_CONFIG})")
    p.add_argument("--scenes", type=int, default=None, help="override the dataset size")
    p.add_argument("--workers", type=int, default=2, help="generator processes")
    p.add_argument("--data", type=Path, default=DEMO_DATA, help="dataset folder")
    p.add_argument("--run", type=Path, default=DEMO_RUN, help="run folder (summary.json)")
    args = p.parse_args(argv)

    start = time.perf_counter()
    cfg = load_generator_config(args.dataset_config, args.scenes)
    print(f"[demo] synthetic dataset: {cfg.scenes} scenes into {args.data}", flush=True)
    data = generate_dataset(cfg, args.data, workers=args.workers, resume=True)
    generate_s = time.perf_counter() - start
    print(format_summary(data))
    args.run.mkdir(parents=True, exist_ok=True)
    preview = write_preview(args.data, args.run / "dataset_preview.png")
    if preview:
        print(f"[demo] preview: {preview}")
    summary = update_summary(args.run / "summary.json", "dataset", dataset_part(data),
                             {"generate_s": round(generate_s, 1),
                              "wall_s": round(time.perf_counter() - start, 1)})
    print(f"[demo] summary: {args.run / 'summary.json'}  (wall {summary['timing']['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
