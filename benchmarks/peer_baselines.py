"""Peer baselines side by side in one run: the demo model against GR-ConvNet and GG-CNN as its
grasp network and a TransVG-style grounding as its fusion, on the demo dataset, trained with
one schedule fitted to one time budget.

    python benchmarks/peer_baselines.py                        # data/generated/demo, 60 min
    python benchmarks/peer_baselines.py --budget-min 3 --quick --data /tmp/small --run /tmp/r

Variants (configs/*.yaml, each the demo config with one part swapped): `demo`, `grconvnet`,
`ggcnn`, `transvg`, and `grconvnet_plain` — GR-ConvNet without the grasp window and the
verifier, so that what those two add is measured against GR-ConvNet on the same true boxes.

The budget: a few real training steps of every stage of every variant are timed (as `make demo`
does, `demo.__main__.measure_epochs`), and `demo.budget.plan_schedule` cuts ONE schedule
(epochs where they cost least accuracy, `demo.budget.STAGE_CUTS`, then the share of train scenes
per epoch, then the share of test images scored)
so that all variants' training and evaluation fit the budget less a quarter kept aside; the
result says what was cut.  Every variant then trains with that schedule from scratch.

Reported per variant: grounding accuracy on testA / testB / novel; the grasp network's J@1 / J@5 in
the true boxes and referring-grasp accuracy (grasps in the predicted box) on the same splits
(`vlgrasp.langgrasp.evaluate.refer.evaluate_refer`, the one query path); whole-image J@1 / J@5 on
the synthetic Jacquard and Cornell exports, image-wise and object-wise
(`vlgrasp.langgrasp.evaluate.grasp_benchmark`, label-free 224² input, test fold 0); parameters,
GFLOPs and ms per query at batch 1 through `answer` (`benchmarks/model_speed.py`'s counters), and
training samples/s per stage.  The demo's lead or deficit against each baseline is the ratio demo /
baseline of each metric.  JSON: benchmarks/results/<name>.json with the machine description (`--out`
elsewhere; `--quick`: peer_baselines_quick.json, never the full run's file); a markdown table beside
it.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path for `demo`)
import torch
import yaml
from machine import RESULTS, write_result
from model_speed import Queries, gflops, param_counts, timed

from demo.__main__ import (
    DEMO_DATA,
    EVAL_SPLITS,
    _first_images,
    config_epochs,
    measure_epochs,
    train,
)
from demo.budget import MARGIN, DemoClock, eval_seconds, minutes, plan_schedule
from vlgrasp.core.io import atomic_write_text
from vlgrasp.data.grasp.splits import fold_keys, make_split, sample_key
from vlgrasp.langgrasp.evaluate.grasp_benchmark import evaluate_grasp_benchmark
from vlgrasp.langgrasp.evaluate.grasp_cli import _dataset
from vlgrasp.langgrasp.evaluate.refer import evaluate_refer
from vlgrasp.langgrasp.evaluate.tables import (
    CORNELL_002,
    GRCONVNET_PAPER,
    JACQUARD_002,
    TABLE_II_PUBLISHED,
)
from vlgrasp.langgrasp.postprocess import VerifierPostProcessor
from vlgrasp.langgrasp.predictor import load_module

ROOT = Path(__file__).resolve().parents[1]
NO_WINDOW = ["--model.model.grasp_window", "null", "--model.model.verifier", "null"]
VARIANTS = {  # name: (config, overrides, what it swaps)
    "demo": ("configs/demo.yaml", [], "Language-Grasp decoder, dual cross-attention"),
    "grconvnet": ("configs/baseline_grconvnet.yaml", [], "GR-ConvNet as the grasp network"),
    "ggcnn": ("configs/baseline_ggcnn.yaml", [], "GG-CNN as the grasp network"),
    "transvg": ("configs/baseline_transvg.yaml", [], "TransVG-style joint-encoder grounding"),
    "grconvnet_plain": ("configs/baseline_grconvnet.yaml", NO_WINDOW,
                        "GR-ConvNet on the whole image, no grasp window, no verifier"),
}
GRASP_SETS = ("jacquard", "cornell")
SPLIT_MODES = ("image", "object")
SIDE = 224
# Published numbers beside ours (%, each from its own paper's data: not this dataset).
TRANSVG_R101 = next(r for r in TABLE_II_PUBLISHED if r[0].startswith("TransVG"))[3]
LG_R101 = [r for r in TABLE_II_PUBLISHED if r[0] == "Language-Grasp"][-1][3]
PUBLISHED = [
    {"method": "Language-Grasp (Table VI)", "data": "Cornell (split not stated)",
     "metric": "grasp accuracy",
     "value": next(r[2] for r in CORNELL_002 if r[1] == "GraspDecoder")},
    {"method": "GR-ConvNet RGB-D (Kumra 2020)", "data": "Cornell image-wise",
     "metric": "grasp accuracy", "value": GRCONVNET_PAPER["cornell_image"]},
    {"method": "GR-ConvNet RGB-D (Kumra 2020)", "data": "Cornell object-wise",
     "metric": "grasp accuracy", "value": GRCONVNET_PAPER["cornell_object"]},
    {"method": "GG-CNN (Morrison 2018, Language-Grasp Table VI)", "data": "Cornell",
     "metric": "grasp accuracy", "value": next(r[2] for r in CORNELL_002 if r[1] == "GG-CNN")},
    {"method": "Language-Grasp (Table VII)", "data": "Jacquard", "metric": "grasp accuracy",
     "value": next(r[3] for r in JACQUARD_002 if r[1] == "GraspDecoder")},
    {"method": "GR-ConvNet RGB-D (Kumra 2020)", "data": "Jacquard", "metric": "grasp accuracy",
     "value": GRCONVNET_PAPER["jacquard"]},
    {"method": "GG-CNN2 D (Language-Grasp Table VII)", "data": "Jacquard",
     "metric": "grasp accuracy", "value": next(r[3] for r in JACQUARD_002 if r[1] == "GG-CNN2")},
    {"method": "Language-Grasp R-101 (Table II)", "data": "RefCOCO testA / testB",
     "metric": "grounding accuracy", "value": f"{LG_R101[1]} / {LG_R101[2]}"},
    {"method": "TransVG R-101 (Language-Grasp Table II)", "data": "RefCOCO testA / testB",
     "metric": "grounding accuracy", "value": f"{TRANSVG_R101[1]} / {TRANSVG_R101[2]}"},
]


def variant_config(name: str, run: Path) -> Path:
    """A copy of the variant's config with its overrides applied and its run paths (root dir,
    logs, checkpoints) pointing into `run/<name>/train`."""
    config = ROOT / VARIANTS[name][0]
    text = config.read_text(encoding="utf-8").replace(f"runs/{config.stem}/train",
                                                       (run / name / "train").as_posix())
    extra = VARIANTS[name][1]
    if extra:
        conf = yaml.safe_load(text)
        for flag, value in zip(extra[::2], extra[1::2], strict=True):
            *path, key = flag.removeprefix("--").split(".")
            node = conf
            for part in path:
                node = node.setdefault(part, {})
            node[key] = yaml.safe_load(value)
        text = yaml.safe_dump(conf, sort_keys=False)
    out = run / name / f"{name}.yaml"
    atomic_write_text(out, text)
    return out


def measure(configs: dict[str, Path], data: Path, full: dict[str, int], steps: int = 3) -> dict:
    """Per variant: seconds of one epoch of each stage, training samples/s per stage, and the
    evaluation's seconds, from `steps` real steps a stage and one evaluation batch."""
    costs = {}
    stages = [s for s, n in full.items() if n > 0]
    for name, config in configs.items():
        m = measure_epochs(config, data, stages, steps)
        ev, per_query = eval_seconds(m.pop("module"), data, EVAL_SPLITS)
        costs[name] = {"epoch_s": m["epoch_s"], "evaluate_s": ev, "query_s": per_query,
                       "train_samples_per_s": {s: round(m["queries_per_step"] / m["step_s"][s],
                                                        2) for s in stages},
                       "precision": m["precision"].precision}
        epochs = ", ".join(f"{s} {v:.0f} s" for s, v in m["epoch_s"].items())
        print(f"[peers] {name}: epochs {epochs}; evaluation {ev:.0f} s", flush=True)
    return costs


def grasp_benchmarks(module, data: Path) -> dict:
    """Whole-image J@1 / J@5 on the synthetic Jacquard and Cornell exports' test fold 0,
    image-wise and object-wise (label-free 224² input); a split the export cannot make
    (object-wise Cornell needs the real dataset's z.txt object ids) says why it was skipped."""
    out = {}
    for name in GRASP_SETS:
        root = data / name
        if not root.is_dir():
            continue
        ds = _dataset(name, root)
        where = {sample_key(name, s): i for i, s in enumerate(ds.samples)}
        for mode in SPLIT_MODES:
            try:
                split = make_split(name, root, mode)
            except FileNotFoundError as exc:  # no object ids: the synthetic Cornell export
                out[f"{name}_{mode}"] = {"skipped": str(exc).split(";")[0]}
                continue
            test = [where[k] for k in fold_keys(split, 0)[1]]
            r = evaluate_grasp_benchmark(module, ds, test, mode="label-free", size=SIDE)
            out[f"{name}_{mode}"] = {k: r[k] for k in ("j1", "j5", "n", "ms_per_image")}
    return out


def evaluate(module, data: Path, fraction: float) -> dict:
    """Grounding, true-box grasp and referring-grasp metrics on each test split."""
    per_split = {}
    for split in EVAL_SPLITS:
        images = _first_images(data, split, fraction)
        m, _ = evaluate_refer(module, data, "synthetic", "unc", split, max_images=images)
        per_split[split] = {k: m[k] for k in ("grounding", "grasp", "refgrasp") if k in m}
    return per_split


def verifier_off(module, data: Path, fraction: float) -> dict | None:
    """testA's true-box grasp metrics with the verifier's re-angling off (None without one)."""
    if module.net.grasp_verifier is None:
        return None
    kept, module.verify_post = module.verify_post, VerifierPostProcessor(None)
    try:
        m, _ = evaluate_refer(module, data, "synthetic", "unc", "testA",
                              max_images=_first_images(data, "testA", fraction))
    finally:
        module.verify_post = kept
    return m.get("grasp")


def speed(module, quick: bool) -> dict:
    """Parameters (M), GFLOPs of one query, ms per query at batch 1 through `answer`."""
    repeats, warmup = (5, 1) if quick else (20, 3)
    queries = Queries(module, 1, SIDE, cached=False)

    def call():
        with torch.no_grad():
            queries()

    t = timed(call, warmup, repeats, budget_s=5.0 if quick else 30.0)
    return {"params_m": param_counts(module.net), "gflops_per_query": gflops(module, SIDE),
            "batch1_ms": t["median_ms"], "batch1_repeats": t["repeats"]}


def headline(r: dict) -> dict:
    """The numbers the ratios compare (higher is better but for cost)."""
    out = {}
    for split, m in r["splits"].items():
        out[f"grounding_{split}"] = m["grounding"]["acc"]
        if "grasp" in m:
            out[f"grasp_j1_{split}"] = m["grasp"]["j1"]
            out[f"refgrasp_{split}"] = m["refgrasp"]["acc"]
    for k, v in r["grasp_benchmarks"].items():
        if "j1" in v:
            out[f"{k}_j1"] = v["j1"]
    out["params_m"] = r["speed"]["params_m"]["total"]
    out["gflops"] = r["speed"]["gflops_per_query"]["total"]
    out["batch1_ms"] = r["speed"]["batch1_ms"]
    return out


def ratios(results: dict) -> dict:
    """demo / baseline for each headline number both have (> 1: the demo is ahead, except for
    params, GFLOPs and ms, where > 1 means it costs more)."""
    ours = headline(results["demo"])
    out = {}
    for name, r in results.items():
        if name == "demo":
            continue
        theirs = headline(r)
        out[name] = {k: (round(ours[k] / theirs[k], 3) if theirs.get(k) else None)
                     for k in ours if k in theirs}
    return out


def markdown(result: dict) -> str:
    """The results table, a row per variant, and the published numbers beside it."""
    splits = list(EVAL_SPLITS)
    head = (["variant", "what it swaps"] + [f"ground {s}" for s in splits]
            + [f"J@1 true box {s}" for s in splits[:2]] + [f"refgrasp {s}" for s in splits[:2]]
            + [f"{g} {m}-wise J@1" for g in GRASP_SETS for m in SPLIT_MODES]
            + ["params M", "GFLOPs", "ms/query", "train samples/s (grasp stage)"])
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

    def pct(v):
        return "-" if v is None else f"{100 * v:.1f}"

    for name, r in result["variants"].items():
        s = r["splits"]
        row = [name, VARIANTS[name][2]]
        row += [pct(s[x]["grounding"]["acc"]) for x in splits]
        row += [pct(s[x].get("grasp", {}).get("j1")) for x in splits[:2]]
        row += [pct(s[x].get("refgrasp", {}).get("acc")) for x in splits[:2]]
        row += [pct(r["grasp_benchmarks"].get(f"{g}_{m}", {}).get("j1"))
                for g in GRASP_SETS for m in SPLIT_MODES]
        sp = r["speed"]
        row += [f"{sp['params_m']['total']:.2f}", f"{sp['gflops_per_query']['total']:.2f}",
                f"{sp['batch1_ms']:.0f}",
                str(result["costs"][name]["train_samples_per_s"].get("grasp", "-"))]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", "Published (each on its own paper's data, not this dataset):", "",
              "| method | data | metric | % |", "|---|---|---|---|"]
    lines += [f"| {p['method']} | {p['data']} | {p['metric']} | {p['value']} |"
              for p in PUBLISHED]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--data", type=Path, default=DEMO_DATA,
                   help="a generated synthetic root (refcoco/, jacquard/, cornell/; default "
                        f"{DEMO_DATA})")
    p.add_argument("--run", type=Path, default=Path("runs/peer_baselines"),
                   help="where the variants train (replaced)")
    p.add_argument("--budget-min", type=float, default=60.0,
                   help="minutes for the whole run (default 60)")
    p.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    p.add_argument("--quick", action="store_true",
                   help="one probe step a stage, fewer timing repeats (a proof that the run "
                        "works, not a measurement); results named peer_baselines_quick")
    p.add_argument("--out", type=Path, default=None,
                   help="result file (default benchmarks/results/peer_baselines.json, or "
                        "peer_baselines_quick.json with --quick); the table beside it (.md)")
    args = p.parse_args(argv)
    if "demo" not in args.variants:
        p.error("the variants must include demo (the ratios are against it)")
    clock = DemoClock(args.budget_min * 60.0)
    refcoco = args.data / "refcoco"
    if not refcoco.is_dir():
        print(f"{refcoco}: no synthetic RefCOCO layout (make demo, or python -m "
              "vlgrasp.data.synthetic --out DIR)", file=sys.stderr)
        return 2
    shutil.rmtree(args.run, ignore_errors=True)
    configs = {n: variant_config(n, args.run) for n in args.variants}
    full = config_epochs(ROOT / VARIANTS["demo"][0])
    print(f"[peers] measuring {len(configs)} variants for the {minutes(clock.budget_s)} "
          "budget ...", flush=True)
    costs = measure(configs, refcoco, full, steps=1 if args.quick else 3)
    stages = [s for s, n in full.items() if n > 0]
    epoch_s = {s: sum(c["epoch_s"][s] for c in costs.values()) for s in stages}
    eval_s = sum(c["evaluate_s"] for c in costs.values())
    available = clock.left() * (1.0 - MARGIN)
    measured_over = available <= 0  # measuring alone spent the budget: the smallest schedule
    schedule = plan_schedule(full, epoch_s, eval_s, 0.0, 0, max(available, 1.0),
                             trial_categories=0)
    if measured_over:
        schedule.cuts.insert(0, f"measuring the variants took {minutes(clock.elapsed())} of "
                                f"the {minutes(clock.budget_s)} budget")
    print(f"[peers] one schedule for all: {schedule.describe()}; cuts: "
          f"{'; '.join(schedule.cuts) or 'none'}", flush=True)
    results = {}
    for name, config in configs.items():
        t = time.perf_counter()
        ckpt, _ = train(config, args.run / name / "train", refcoco, schedule)
        train_s = time.perf_counter() - t
        module = load_module(ckpt)
        t = time.perf_counter()
        r = {"config": VARIANTS[name][0], "overrides": VARIANTS[name][1],
             "swaps": VARIANTS[name][2], "train_s": round(train_s, 1),
             "splits": evaluate(module, refcoco, schedule.eval_fraction),
             "grasp_benchmarks": grasp_benchmarks(module, args.data),
             "grasp_testA_verifier_off": verifier_off(module, refcoco, schedule.eval_fraction),
             "speed": speed(module, args.quick)}
        r["evaluate_s"] = round(time.perf_counter() - t, 1)
        results[name] = r
        print(f"[peers] {name}: trained {train_s:.0f} s, evaluated {r['evaluate_s']:.0f} s; "
              f"{minutes(clock.left())} left", flush=True)
    result = {"budget_min": args.budget_min, "elapsed_min": round(clock.elapsed() / 60, 2),
              "within_budget": clock.elapsed() <= clock.budget_s,
              "data": str(args.data), "schedule": schedule.to_dict(),
              "cut": schedule.cuts, "costs": costs, "variants": results,
              "demo_over_baseline": ratios(results), "published": PUBLISHED,
              "notes": NOTES}
    name = "peer_baselines_quick" if args.quick else "peer_baselines"
    path = write_result("peer_baselines", result, args.out or RESULTS / f"{name}.json")
    table = atomic_write_text(path.with_suffix(".md"), markdown(result))
    print(f"[peers] wrote {path} and {table} in {minutes(clock.elapsed())} of the "
          f"{minutes(clock.budget_s)} budget", flush=True)
    return 0


NOTES = [
    "every variant trains from scratch with the same schedule on the RefCOCO-layout train "
    "split of --data; the Jacquard / Cornell exports are scored zero-shot (whole image, "
    "label-free, test fold 0 of image-wise and object-wise splits), not trained on",
    "GR-ConvNet and GG-CNN read depth + the referred box's region mask, not the papers' "
    "RGB-D / depth alone (see vlgrasp/langgrasp/baselines/grconvnet.py)",
    "grasp_testA_verifier_off: testA's true-box grasps of the same checkpoint with the "
    "verifier's re-angling off; grconvnet_plain: GR-ConvNet trained without the grasp "
    "window and the verifier — together, what the window and the verifier add",
    "published rows are each paper's own data (Cornell, Jacquard, RefCOCO), not this dataset",
]


if __name__ == "__main__":
    sys.exit(main())
