"""Time to accuracy: validation grounding and grasp scores against training wall-clock seconds,
for the demo's earlier recipe and later ones, trained one after the other in one run on this
machine.

    python benchmarks/time_to_accuracy.py [--data-root DIR] [--recipes before 12+8+2 8+6+2]
                                          [--val-batches 6] [--out-dir benchmarks/results]

Each recipe trains `configs/demo.yaml`'s model and data (with the recipe's overrides) from
scratch with Lightning, validating after every epoch on the same `--val-batches` batches of
the val split.  Its clock runs from the fit's start (the text-feature cache filled, the data
loaded) to each validation, less the validations themselves: what the curve shows is training
time.  For each score (grounding `val/acc`; referring grasp `val/refgrasp`, the grasp in the
predicted box) the target is the earlier recipe's last validation less one standard error of
it (over the validation's queries), and `time_to_target_s` is when each recipe first reaches
it; `ratio` is each recipe's time over the earlier one's.
A GEMM probe before and after each recipe records how fast the machine was (it drifts on
shared machines: read the ratio with it).  A finished recipe is kept in the JSON and skipped
when the run is started again (`--fresh` trains every recipe anew).  Writes
`time_to_accuracy.json` and `time_to_accuracy.png` under `--out-dir`.
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path)
import lightning as L
import torch
from machine import describe
from model_speed import gemm_gflop_per_s

from vlgrasp.cli.train import build_cli
from vlgrasp.core.io import atomic_write_json, read_json
from vlgrasp.langgrasp.lit.trainer import Trainer
from vlgrasp.langgrasp.model import attention

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "demo.yaml"
# The recipes, as overrides of configs/demo.yaml.  "before" is the recipe of commit 8ee6de4:
# four grasp epochs, the text features cached as the steps met the sentences, the fused CPU
# attention kernel everywhere.  (BERT's run on the sentences' real width, a later change that
# gives the same features, is in both: the earlier recipe's steps are, if anything, faster
# here than they were.)
RECIPES = {
    "before": {"overrides": ["--model.attribute_epochs", "12", "--model.grounding_epochs", "8",
                             "--model.grasp_epochs", "4", "--model.prefill_text", "false"],
               "attention": "never",
               "about": "configs/demo.yaml of 8ee6de4: 12+8+4 epochs, text features cached "
                        "as met, fused attention kernel"},
    "12+8+2": {"overrides": ["--model.attribute_epochs", "12", "--model.grounding_epochs", "8",
                             "--model.grasp_epochs", "2"], "attention": "auto",
               "about": "the step speed-ups (text features cached up front, explicit short "
                        "attention) at 12+8+2 epochs"},
    "8+6+2": {"overrides": ["--model.attribute_epochs", "8", "--model.grounding_epochs", "6",
                            "--model.grasp_epochs", "2"], "attention": "auto",
              "about": "the step speed-ups at 8+6+2 epochs (each stage's cosine shorter)"},
}
SCORES = {"grounding": "val/acc", "refgrasp": "val/refgrasp"}
METRICS = ("val/acc", "val/miou", "val/j1", "val/refgrasp", "val/category_acc")


class TrainingClock(L.Callback):
    """Training seconds (the fit's wall clock less its validations) and the validation
    metrics at every validation."""

    def __init__(self):
        self.points: list[dict] = []
        self._start = self._val_start = 0.0
        self._val_s = 0.0

    def on_fit_start(self, trainer, pl_module) -> None:  # before the module's own (the cache)
        self._start, self._val_s = time.perf_counter(), 0.0

    def on_validation_start(self, trainer, pl_module) -> None:
        self._val_start, self._queries = time.perf_counter(), 0

    def on_validation_batch_end(self, trainer, pl_module, outputs, batch, batch_idx,
                                dataloader_idx=0) -> None:
        self._queries += len(batch["sentences"])

    def on_validation_end(self, trainer, pl_module) -> None:
        now = time.perf_counter()
        self._val_s += now - self._val_start
        metrics = {k: round(float(v), 4) for k, v in trainer.callback_metrics.items()
                   if k in METRICS}
        self.points.append({"epoch": trainer.current_epoch + 1,
                            "stage": pl_module.stage_of(trainer.current_epoch),
                            "train_s": round(now - self._start - self._val_s, 1),
                            "val_s": round(now - self._val_start, 1),
                            "val_queries": self._queries, **metrics})
        print(f"[time-to-accuracy] epoch {trainer.current_epoch + 1} "
              f"({self.points[-1]['stage']}): {self.points[-1]['train_s']} s {metrics}",
              flush=True)


def train_recipe(name: str, recipe: dict, data_root: Path, val_batches: int, work: Path) -> dict:
    """Train one recipe from scratch; its curve, schedule and the machine's GEMM rate
    before and after."""
    cli = build_cli(["--config", str(CONFIG), "--data.data_root", str(data_root),
                     *recipe["overrides"]], run=False)
    config = cli.config
    clock = TrainingClock()
    trainer = Trainer(accelerator="cpu", devices=1, precision=config.trainer.precision,
                      gradient_clip_val=config.trainer.gradient_clip_val,
                      max_epochs=cli.model.schedule.total_epochs, check_val_every_n_epoch=1,
                      limit_val_batches=val_batches, num_sanity_val_steps=0, logger=False,
                      enable_checkpointing=False, enable_model_summary=False,
                      default_root_dir=str(work / name), callbacks=[clock])
    gemm_before = gemm_gflop_per_s()
    previous = attention.EXPLICIT["mode"]
    attention.EXPLICIT["mode"] = recipe["attention"]
    try:
        trainer.fit(cli.model, datamodule=cli.datamodule)
    finally:
        attention.EXPLICIT["mode"] = previous
    schedule = cli.model.schedule
    return {"about": recipe["about"], "overrides": recipe["overrides"],
            "attention": recipe["attention"], "precision": trainer.precision_choice.to_dict(),
            "epochs": {s.epochs_arg: int(b - a) for s, a, b in
                       zip(_stages(), schedule.edges[:-1], schedule.edges[1:], strict=True)},
            "curve": clock.points, "train_s": clock.points[-1]["train_s"] if clock.points else None,
            "gemm_gflop_per_s": {"before": round(gemm_before, 1),
                                 "after": round(gemm_gflop_per_s(), 1)}}


def _stages():
    from vlgrasp.langgrasp.lit.stages import STAGES

    return STAGES


def first_reach(curve: list[dict], key: str, target: float) -> float | None:
    """Training seconds of the first validation with `key` ≥ `target` (None: never)."""
    for point in curve:
        if point.get(key) is not None and point[key] >= target:
            return point["train_s"]
    return None


def compare(recipes: dict, base: str = "before") -> dict:
    """Per score: the target (the `base` recipe's last value less one standard error of it,
    sqrt(p (1 - p) / n) over the n val queries: a smaller gap is within the validation's
    own noise), each recipe's first time at it, and each recipe's time over the base's."""
    out = {}
    if base not in recipes:
        return out
    for score, key in SCORES.items():
        points = [p for p in recipes[base]["curve"] if p.get(key) is not None]
        if not points:
            continue
        last, n = points[-1][key], points[-1].get("val_queries") or 0
        tolerance = math.sqrt(last * (1 - last) / n) if n else 0.0
        target = round(last - tolerance, 4)
        times = {n: first_reach(r["curve"], key, target) for n, r in recipes.items()}
        out[score] = {"metric": key, "base_last": last, "standard_error": round(tolerance, 4),
                      "target": target, "time_to_target_s": times,
                      "ratio": {n: (None if t is None or not times[base] else
                                    round(t / times[base], 3)) for n, t in times.items()},
                      "final": {n: next((p[key] for p in reversed(r["curve"])
                                         if p.get(key) is not None), None)
                                for n, r in recipes.items()}}
    return out


def plot(recipes: dict, comparison: dict, path: Path) -> None:
    """Grounding and referring-grasp validation scores against training minutes, one line
    per recipe, the targets dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (score, key) in zip(axes, SCORES.items(), strict=True):
        for name, r in recipes.items():
            pts = [(p["train_s"] / 60, p[key]) for p in r["curve"] if p.get(key) is not None]
            if pts:
                ax.plot(*zip(*pts, strict=True), marker="o", ms=3, label=name)
        if score in comparison:
            ax.axhline(comparison[score]["target"], ls="--", c="grey", lw=0.8,
                       label="target (before's last less one s.e.)")
        ax.set_xlabel("training minutes (validations excluded)")
        ax.set_ylabel(key)
        ax.set_title({"grounding": "grounding (IoU ≥ 0.5)",
                      "refgrasp": "referring grasp (predicted box)"}[score])
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.png")
    fig.savefig(tmp, dpi=110)
    tmp.replace(path)
    plt.close(fig)


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--data-root", type=Path, default=ROOT / "data/generated/demo/refcoco",
                   help="the demo dataset (default: the one make demo builds)")
    p.add_argument("--recipes", nargs="+", default=list(RECIPES), choices=list(RECIPES),
                   help="recipes to train, in order (default: all)")
    p.add_argument("--val-batches", type=int, default=6,
                   help="val batches of 8 scenes scored after every epoch (default 6)")
    p.add_argument("--out-dir", type=Path, default=ROOT / "benchmarks" / "results",
                   help="where time_to_accuracy.json / .png go")
    p.add_argument("--fresh", action="store_true", help="train recipes already in the JSON again")
    args = p.parse_args(argv)
    if not (args.data_root / "synthetic").is_dir():
        p.error(f"--data-root {args.data_root}: no synthetic dataset there (make demo builds it)")
    if not args.out_dir.is_dir():
        p.error(f"--out-dir {args.out_dir}: no such folder")
    return args


def main(argv=None) -> int:
    args = parse_args(argv)
    import transformers

    transformers.logging.set_verbosity_error()
    out = args.out_dir / "time_to_accuracy.json"
    stored = read_json(out) if out.is_file() and not args.fresh else {}
    recipes = dict(stored.get("recipes", {}))
    with tempfile.TemporaryDirectory() as work:
        for name in args.recipes:
            if name in recipes:
                print(f"[time-to-accuracy] {name}: kept from {out}", flush=True)
                continue
            print(f"[time-to-accuracy] training {name}: {RECIPES[name]['about']}", flush=True)
            recipes[name] = train_recipe(name, RECIPES[name], args.data_root, args.val_batches,
                                         Path(work))
            _write(out, recipes, args)  # each finished recipe survives an interrupted run
    comparison = compare(recipes)
    _write(out, recipes, args, comparison)
    plot(recipes, comparison, args.out_dir / "time_to_accuracy.png")
    for score, c in comparison.items():
        print(f"[time-to-accuracy] {score}: target {c['target']}, time to it "
              f"{c['time_to_target_s']}, ratio {c['ratio']}", flush=True)
    print(f"wrote {out}")
    return 0


def _write(out: Path, recipes: dict, args, comparison: dict | None = None) -> None:
    atomic_write_json(out, {"benchmark": "time_to_accuracy",
                            "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "machine": describe(), "threads": torch.get_num_threads(),
                            "val_batches": args.val_batches, "recipes": recipes,
                            "comparison": comparison or compare(recipes)}, indent=2)


if __name__ == "__main__":
    sys.exit(main())
