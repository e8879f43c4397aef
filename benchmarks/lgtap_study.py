"""LG-TAP Fig. 5 on the recorded episodes: compactness, perception rate, response time (with the
LGP / EGU ablation and by event lag) and accuracy, LG-TAP against Exhaustive (+ SSP).

    python benchmarks/lgtap_study.py [--episodes DIR] [--out benchmarks/results]

DIR holds the episodes of `python -m vlgrasp.lgtap.episodes --out DIR --objects
10,20,...,80 --duration 180 --rate 2 --seed 0` (default `data/generated/lgtap`).  Every
expression of every episode is answered by each configuration in turn, in one run, so the
ratios compare like with like; answers are scored against `truth.json` (track → true object
by position at the utterance time).  Writes `lgtap_study.json` (means with 95 % intervals per
object count, with the machine's description) and `lgtap_study.png` (panels a-f).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np
from machine import RESULTS, describe, write_result
from tqdm import tqdm

from vlgrasp.core.io import atomic_write_json
from vlgrasp.lgtap.episodes.reader import load_episode
from vlgrasp.lgtap.episodes.scoring import answer_from_output
from vlgrasp.lgtap.language.models import build_models
from vlgrasp.lgtap.language.nouns import lexicon
from vlgrasp.lgtap.loop import EpisodeObservation
from vlgrasp.resolvers import build_resolver

CONFIGS = ("lgtap", "lgtap_doubling", "lgtap_no_egu", "lgtap_no_lgp", "lgtap_no_lgp_no_egu",
           "exhaustive", "exhaustive_ssp")


ABLATION = ("lgtap_no_egu", "lgtap_no_lgp", "lgtap_no_lgp_no_egu")
LAG_BOUND = ("event", "past")  # expression kinds whose needed window grows with the lag


def resolvers(models):
    def lgtap(**ablation):
        return build_resolver("lgtap", models=models, **ablation)

    exhaustive = build_resolver("exhaustive", models=models, reuse_perception=True)
    ssp = build_resolver("exhaustive-ssp", models=models, reuse_perception=True)
    ssp.share_perception(exhaustive)  # one exhaustive tracking run per episode for both
    # lgtap_doubling: the window doubling all the way (`loop.window_schedule(steps=None)`), the
    # schedule before steps of a sixth of the history: their lag panels side by side.
    return {"lgtap": lgtap(), "lgtap_doubling": lgtap(steps=None),
            "lgtap_no_egu": lgtap(use_egu=False),
            "lgtap_no_lgp": lgtap(use_lgp=False),
            "lgtap_no_lgp_no_egu": lgtap(use_lgp=False, use_egu=False),
            "exhaustive": exhaustive, "exhaustive_ssp": ssp}


def mean_ci(values) -> dict:
    """Mean and a normal-approximation 95 % interval (Wilson's for 0/1 values)."""
    v = np.asarray(values, dtype=float)
    n = len(v)
    if n == 0:
        return {"mean": None, "ci95": None, "n": 0}
    m = float(v.mean())
    if set(np.unique(v)) <= {0.0, 1.0}:
        z = 1.96
        centre = (m + z * z / (2 * n)) / (1 + z * z / n)
        half = z * math.sqrt(m * (1 - m) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        return {"mean": round(m, 4), "ci95": [round(centre - half, 4), round(centre + half, 4)],
                "n": n}
    half = 1.96 * float(v.std(ddof=1)) / math.sqrt(n) if n > 1 else 0.0
    return {"mean": round(m, 4), "ci95": [round(m - half, 4), round(m + half, 4)], "n": n}


def run(episode_dirs, models, ablation_every: int = 1) -> list[dict]:
    rows = []
    res = resolvers(models)
    jobs = []
    for folder in episode_dirs:
        exprs = json.loads((folder / "expressions.json").read_text())["expressions"]
        jobs += [(folder, e) for e in exprs]
    episodes = {}
    for folder, e in tqdm(jobs, desc="expressions", file=sys.stderr):
        if folder not in episodes:
            episodes.clear()
            episodes[folder] = (load_episode(folder),
                                json.loads((folder / "truth.json").read_text()))
        ep, truth = episodes[folder]
        n_objects = ep.meta["objects"]
        ablate = int(e["id"][1:]) % ablation_every == 0
        plan = [(c, "text") for c in CONFIGS if ablate or c not in ABLATION]
        plan += [("lgtap", "heldout_text"), ("exhaustive", "heldout_text")]
        for config, field in plan:
            out = res[config](e[field], EpisodeObservation(ep))
            got = answer_from_output(out, truth, ep.t_end)
            rows.append({"episode": folder.name, "objects": n_objects, "expression": e["id"],
                         "kind": e["kind"], "lag_group": e["lag_group"], "config": config,
                         "phrasing": "heldout" if field == "heldout_text" else "test",
                         "correct": sorted(map(str, got)) == sorted(e["answer"]),
                         "satisfied": out["satisfied"], "iterations": out["iterations"],
                         "world_objects": out["world_objects"],
                         "world_span_s": out["world_span_s"],
                         "frames": out["frames_perceived"], "ms": out["ms"]})
    return rows


def summarise(rows) -> dict:
    counts = sorted({r["objects"] for r in rows})
    test = [r for r in rows if r["phrasing"] == "test"]

    def sel(config, n=None, phrasing="test", lag=None):
        pool = rows if phrasing is None else [r for r in rows if r["phrasing"] == phrasing]
        return [r for r in pool if r["config"] == config and (n is None or r["objects"] == n)
                and (lag is None or r["lag_group"] == lag)]

    per_count = {}
    for n in counts:
        entry = {}
        for c in CONFIGS:
            rs = sel(c, n)
            fps = [r["frames"] / (r["ms"]["perception"] / 1000.0) for r in rs
                   if r["ms"]["perception"] > 0]
            entry[c] = {"accuracy": mean_ci([r["correct"] for r in rs]),
                        "response_ms": mean_ci([r["ms"]["total"] for r in rs]),
                        "perception_ms": mean_ci([r["ms"]["perception"] for r in rs]),
                        "grounding_ms": mean_ci([r["ms"]["grounding"] for r in rs]),
                        "world_objects": mean_ci([r["world_objects"] for r in rs]),
                        "world_span_s": mean_ci([r["world_span_s"] for r in rs]),
                        "perception_fps": mean_ci(fps)}
        entry["heldout_accuracy"] = {c: mean_ci([r["correct"] for r in sel(c, n, "heldout")])
                                     for c in ("lgtap", "exhaustive")}
        per_count[str(n)] = entry
    by_lag = {str(g): {c: mean_ci([r["ms"]["total"] for r in sel(c, lag=g)])
                       for c in ("lgtap", "lgtap_doubling", "exhaustive")}
              for g in (0, 1, 2, 3)}
    by_lag_frames = {str(g): mean_ci([r["frames"] for r in sel("lgtap", lag=g)])
                     for g in (0, 1, 2, 3)}
    by_lag_frames_doubling = {str(g): mean_ci([r["frames"] for r in sel("lgtap_doubling",
                                                                       lag=g)])
                              for g in (0, 1, 2, 3)}
    # The kinds whose window the lag sets: an event or a past state must be seen; present and
    # count hold in the current state, order spans the history, whatever their lag.
    by_lag_bound = {str(g): {c: {k: mean_ci([r[k] if k == "frames" else r["ms"]["total"]
                                             for r in sel(c, lag=g) if r["kind"] in LAG_BOUND])
                                 for k in ("ms", "frames")}
                             for c in ("lgtap", "lgtap_doubling")} for g in (0, 1, 2, 3)}

    def slope(config):
        x = np.asarray(counts, float)
        y = np.asarray([per_count[str(n)][config]["response_ms"]["mean"] for n in counts])
        return float(np.polyfit(x, y, 1)[0]) if len(x) > 1 else None

    slopes = {c: slope(c) for c in CONFIGS}
    big = [n for n in counts if n >= 60]
    acc = {c: mean_ci([r["correct"] for r in test if r["config"] == c]) for c in CONFIGS}
    acc_big = {c: mean_ci([r["correct"] for r in test if r["config"] == c and r["objects"] in big])
               for c in ("lgtap", "exhaustive", "exhaustive_ssp")}
    held = {c: mean_ci([r["correct"] for r in sel(c, phrasing="heldout")])
            for c in ("lgtap", "exhaustive")}
    last = str(counts[-1])
    fps_ratio = (per_count[last]["lgtap"]["perception_fps"]["mean"]
                 / per_count[last]["exhaustive"]["perception_fps"]["mean"])
    acceptance = {
        "accuracy_lgtap": acc["lgtap"]["mean"], "accuracy_exhaustive": acc["exhaustive"]["mean"],
        "accuracy_60_80": {c: v["mean"] for c, v in acc_big.items()},
        "heldout_accuracy_lgtap": held["lgtap"]["mean"],
        "slope_ms_per_object": slopes,
        "slope_ratio_lgtap_over_exhaustive": (slopes["lgtap"] / slopes["exhaustive"]
                                              if slopes["exhaustive"] else None),
        "lgtap_ms_by_lag_group": {g: v["lgtap"]["mean"] for g, v in by_lag.items()},
        "lgtap_doubling_ms_by_lag_group": {g: v["lgtap_doubling"]["mean"]
                                           for g, v in by_lag.items()},
        "world_objects_at_max": {"lgtap": per_count[last]["lgtap"]["world_objects"]["mean"],
                                 "exhaustive": per_count[last]["exhaustive"]["world_objects"][
                                     "mean"], "world": counts[-1]},
        "perception_fps_ratio_at_max": round(fps_ratio, 3)}
    return {"object_counts": counts, "per_count": per_count, "by_lag_ms": by_lag,
            "by_lag_frames_lgtap": by_lag_frames,
            "by_lag_frames_lgtap_doubling": by_lag_frames_doubling,
            "by_lag_event_past": by_lag_bound, "accuracy": acc,
            "heldout_accuracy": held,
            "acceptance": acceptance}


def plot(summary: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    counts = summary["object_counts"]
    pc = summary["per_count"]
    colors = {"lgtap": "green", "lgtap_doubling": "olive", "lgtap_no_egu": "red",
              "lgtap_no_lgp": "blue", "lgtap_no_lgp_no_egu": "gray", "exhaustive": "black",
              "exhaustive_ssp": "orange"}
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    panels = [("(a) world-model objects", "world_objects", ("lgtap", "exhaustive")),
              ("(b) world-model time span (s)", "world_span_s", ("lgtap", "exhaustive")),
              ("(c) perception frequency (frames/s)", "perception_fps",
               ("lgtap", "exhaustive")),
              ("(d) response time (ms)", "response_ms", tuple(colors)),
              (None, None, None),
              ("(f) accuracy", "accuracy", ("lgtap", "exhaustive", "exhaustive_ssp"))]
    for ax, (title, key, configs) in zip(axes.ravel(), panels, strict=True):
        if title is None:
            lags = [0, 1, 2, 3]
            for c in ("lgtap", "lgtap_doubling", "exhaustive"):
                m = [summary["by_lag_ms"][str(g)][c] for g in lags]
                _errorbar(ax, lags, m, colors[c], c)
            ax.set_title("(e) response time by event lag (ms)")
            ax.set_xlabel("event lag (min)")
            ax.legend(fontsize=7)
            continue
        for c in configs:
            _errorbar(ax, counts, [pc[str(n)][c][key] for n in counts], colors[c], c)
        if key == "world_objects":
            ax.plot(counts, counts, ":", color="k", lw=0.8, label="world")
        ax.set_title(title)
        ax.set_xlabel("objects in the world")
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _errorbar(ax, x, stats, color, label):
    m = np.asarray([s["mean"] for s in stats], float)
    lo = np.asarray([s["ci95"][0] for s in stats], float)
    hi = np.asarray([s["ci95"][1] for s in stats], float)
    ax.errorbar(x, m, yerr=[m - lo, hi - m], color=color, label=label, marker="o", ms=3,
                capsize=2)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=Path, default=Path("data/generated/lgtap"))
    p.add_argument("--out", type=Path, default=RESULTS)
    p.add_argument("--ablation-every", type=int, default=1,
                   help="run the LGP / EGU ablation on every K-th expression of an episode "
                        "(their no-LGP runs track every object of the window; default 1)")
    args = p.parse_args(argv)
    dirs = sorted(d for d in args.episodes.glob("objects_*") if (d / "episode.json").exists())
    if not dirs:
        p.error(f"--episodes {args.episodes}: no complete episode (objects_*/episode.json)")
    args.out.mkdir(parents=True, exist_ok=True)
    models = build_models()
    # The lexicon (with WordNet) loads once per process: before the clock of any answer runs,
    # as the DCGs are trained or loaded before it.
    lexicon_load_s = sum(lexicon().load_seconds.values())
    rows = run(dirs, models, args.ablation_every)
    summary = summarise(rows)
    summary["ablation_every"] = args.ablation_every
    summary["dcg_training"] = models.reports
    summary["lexicon_load_s"] = round(lexicon_load_s, 3)
    summary["episodes"] = [d.name for d in dirs]
    summary["command"] = ("python -m vlgrasp.lgtap.episodes --out DIR --objects "
                          "10,20,30,40,50,60,70,80 --duration 180 --rate 2 --seed 0; "
                          "python benchmarks/lgtap_study.py --episodes DIR")
    path = write_result("lgtap_study", {**summary, "rows": rows}) if args.out == RESULTS \
        else _write(args.out / "lgtap_study.json", summary, rows)
    plot(summary, path.with_suffix(".png"))
    print(json.dumps(summary["acceptance"], indent=1))
    print(path)
    return 0


def _write(path: Path, summary, rows) -> Path:
    return atomic_write_json(path, {"benchmark": "lgtap_study", "machine": describe(),
                                    **summary, "rows": rows}, indent=1)


if __name__ == "__main__":
    sys.exit(main())
