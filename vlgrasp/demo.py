"""`make demo`: the package's main job on a fresh machine, end to end.

1. generate the default synthetic dataset into `data/generated/demo/` (resumed when present);
2. train `configs/demo.yaml` (Lightning; resumed from `last.ckpt` when present);
3. evaluate on testA, testB and the novel-objects split (grounding, the decoder on true boxes,
   referring grasp) with pictures;
4. run 20 simulated Panda trials per category of 002 Table I with the trained model.

Every part fills its key of `runs/demo/summary.json` (the layout of docs/design.md) as soon as
it is done; a part not reached is absent, never zero.
"""

from __future__ import annotations

import argparse
import os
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
DEMO_TRAIN_CONFIG = Path("configs/demo.yaml")
EVAL_SPLITS = ("testA", "testB", "novel")
TRIAL_CATEGORIES = ("seen", "unseen", "clutter", "unseen_pose")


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
    """The `dataset` part of the demo summary (docs/design.md keys)."""
    keys = ("dir", "scenes", "objects", "expressions", "grasps", "splits")
    return {k: summary[k] for k in keys}


class Summary:
    """`runs/demo/summary.json`, rewritten atomically after every part."""

    def __init__(self, path: Path):
        self.path = path
        self.data = read_json(path) if path.exists() else {}
        self.data.setdefault("timing", {})

    def put(self, part: str, value, seconds_key: str | None = None,
            seconds: float | None = None) -> None:
        self.data[part] = value
        if seconds_key is not None:
            self.data["timing"][seconds_key] = round(seconds, 1)
        atomic_write_json(self.path, self.data, indent=2)


def _checkpoint(train_dir: Path) -> Path | None:
    last = train_dir / "checkpoints" / "last.ckpt"
    return last if last.is_file() else None


def train(config: Path, train_dir: Path, data_root: Path) -> Path:
    """Fit the demo config (resuming an interrupted fit); return the last checkpoint."""
    from vlgrasp.lit.cli import main as cli_main

    args = ["fit", "--config", str(config), "--data.data_root", str(data_root)]
    if _checkpoint(train_dir) is not None:
        args += ["--ckpt_path", str(_checkpoint(train_dir))]
    cli_main(args)
    ckpt = _checkpoint(train_dir)
    if ckpt is None:
        raise RuntimeError(f"training wrote no checkpoint under {train_dir}")
    return ckpt


def _group_lines(groups: dict, kind: str) -> list[str]:
    """One line per group of `evaluate_refer`'s `by_category` or `by_expression` (`kind`
    names which): queries, grounding accuracy, decoder J@1 in the true box, referring-grasp
    accuracy."""
    def fmt(v: dict, key: str, stat: str) -> str:
        return f"{v[key][stat]:.3f}" if key in v else "-"

    return [f"{kind:10s} {c:10s} n {v['grounding']['n']:4d}  "
            f"grounding {fmt(v, 'grounding', 'acc')}  grasp {fmt(v, 'grasp', 'j1')}  "
            f"refgrasp {fmt(v, 'refgrasp', 'acc')}"
            for c, v in groups.items()]


def evaluate(ckpt: Path, data_root: Path, out: Path) -> dict:
    """Grounding / grasp / refgrasp metrics per split, pictures under `out/<split>/`."""
    from vlgrasp.evaluation.metrics import GraspMeter
    from vlgrasp.evaluation.pictures import draw_queries
    from vlgrasp.evaluation.refer import evaluate_refer
    from vlgrasp.inference.predictor import load_module

    module = load_module(ckpt)
    results, grasp_state = {}, None
    for split in EVAL_SPLITS:
        metrics, samples = evaluate_refer(module, data_root, "synthetic", "unc", split,
                                          pictures=6)
        if samples:
            metrics["pictures"] = str(draw_queries(module, samples, out / split / "queries.png"))
        atomic_write_json(out / split / "metrics.json", metrics, indent=2)
        results[split] = metrics
        print(f"[demo] {split}: {metrics['grounding']}  refgrasp {metrics.get('refgrasp')}",
              flush=True)
        for kind in ("category", "expression"):
            for line in _group_lines(metrics.get(f"by_{kind}", {}), kind):
                print(f"[demo]   {line}", flush=True)
        if split != "novel" and "grasp" in metrics:
            m = GraspMeter.from_state(_grasp_state(metrics["grasp"]))
            grasp_state = m if grasp_state is None else grasp_state.merge(m)
    return {"per_split": results, "grasp": grasp_state.compute() if grasp_state else None}


def _grasp_state(g: dict) -> dict:
    n = g["n"]
    return {"n": n, "j1": round(g["j1"] * n), "j5": round(g["j5"] * n)}


def trials(ckpt: Path, out: Path, workers: int, n: int) -> dict:
    from sim_grasp.planners import make_planner
    from sim_grasp.trials import run_trials

    planner = make_planner("neural", ckpt=str(ckpt))
    results = {}
    for category in TRIAL_CATEGORIES:
        s = run_trials(planner, category, n, 0, workers, out / category, name="neural")
        results[category] = {"success_rate": s["success_rate"], "n": s["n"],
                             "ci95": s.get("ci95"), "failures": s.get("failures")}
        print(f"[demo] trials {category}: {s['successes']}/{s['n']}", flush=True)
    return results


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m vlgrasp.demo", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--dataset-config", type=Path, default=DEMO_DATASET_CONFIG)
    p.add_argument("--train-config", type=Path, default=DEMO_TRAIN_CONFIG)
    p.add_argument("--scenes", type=int, default=None, help="override the dataset size")
    p.add_argument("--workers", type=int, default=2, help="generator / trial processes")
    p.add_argument("--trials", type=int, default=20, help="simulated trials per category")
    p.add_argument("--data", type=Path, default=DEMO_DATA, help="dataset folder")
    p.add_argument("--run", type=Path, default=DEMO_RUN, help="run folder (summary.json)")
    p.add_argument("--skip", nargs="*", default=[], choices=("train", "evaluate", "trials"),
                   help="parts to leave out")
    args = p.parse_args(argv)
    os.environ.setdefault("HF_HUB_OFFLINE", "1")
    start = time.perf_counter()
    args.run.mkdir(parents=True, exist_ok=True)
    summary = Summary(args.run / "summary.json")

    cfg = load_generator_config(args.dataset_config, args.scenes)
    print(f"[demo] synthetic dataset: {cfg.scenes} scenes into {args.data}", flush=True)
    t = time.perf_counter()
    data = generate_dataset(cfg, args.data, workers=args.workers, resume=True)
    print(format_summary(data))
    write_preview(args.data, args.run / "dataset_preview.png")
    summary.put("dataset", dataset_part(data), "generate_s", time.perf_counter() - t)
    data_root = args.data / "refcoco"

    if "train" not in args.skip:
        t = time.perf_counter()
        ckpt = train(args.train_config, args.run / "train", data_root)
        summary.put("checkpoint", str(ckpt), "train_s", time.perf_counter() - t)
    ckpt = _checkpoint(args.run / "train")
    if ckpt is not None and "evaluate" not in args.skip:
        t = time.perf_counter()
        ev = evaluate(ckpt, data_root, args.run / "eval")
        per = ev["per_split"]
        summary.put("grounding", {s: {k: per[s]["grounding"][k] for k in ("acc", "miou")}
                                  for s in per})
        if ev["grasp"] is not None:
            summary.put("grasp", {"j1": ev["grasp"]["j1"], "j5": ev["grasp"]["j5"]})
            summary.put("refgrasp", {s: {"acc": per[s]["refgrasp"]["acc"]} for s in per
                                     if "refgrasp" in per[s]})
        summary.data["timing"]["evaluate_s"] = round(time.perf_counter() - t, 1)
    if ckpt is not None and "trials" not in args.skip:
        t = time.perf_counter()
        summary.put("trials", trials(ckpt, args.run / "trials", args.workers, args.trials),
                    "trials_s", time.perf_counter() - t)
    summary.put("timing", {**summary.data["timing"],
                           "wall_s": round(time.perf_counter() - start, 1)})
    print(f"[demo] summary: {summary.path}  (wall {summary.data['timing']['wall_s']} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
