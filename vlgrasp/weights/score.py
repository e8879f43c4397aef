"""Scores of a model on the re-score split, and the intervals a re-score must fall in.

`score_module(module, data_root)` runs the package's evaluation (`evaluate_refer`) on each
test split and keeps, as counts, what the demo reports: grounding accuracy per split,
the decoder's J@1 in the true box over testA + testB, and referring-grasp accuracy per split.
`intervals(scores)` gives each score's Wilson 95 % interval (its own count and size);
`outside(scores, intervals)` lists the scores that left theirs.
"""

from __future__ import annotations

import math
from pathlib import Path

from vlgrasp.langgrasp.evaluate.metrics import wilson_interval
from vlgrasp.weights.score_split import TEST_SPLITS

GRASP_SPLITS = ("testA", "testB")  # J@1 pools these, as the demo's summary does


def _count(metrics: dict) -> dict:
    """{k, n, rate} of one `evaluate_refer` meter summary (`acc` or `j1` with `n`)."""
    n = int(metrics["n"])
    rate = float(metrics["acc"] if "acc" in metrics else metrics["j1"])
    return {"k": int(round(rate * n)), "n": n, "rate": rate}


def score_module(module, data_root: Path) -> dict[str, dict]:
    """{name: {k, n, rate}} of `module` on the split at `data_root`: ``grounding/<split>``,
    ``refgrasp/<split>`` for each test split and ``j1`` (testA + testB pooled)."""
    from vlgrasp.langgrasp.evaluate.refer import evaluate_refer

    scores, grasp_k, grasp_n = {}, 0, 0
    for split in TEST_SPLITS:
        metrics, _ = evaluate_refer(module, data_root, "synthetic", "unc", split)
        scores[f"grounding/{split}"] = _count(metrics["grounding"])
        scores[f"refgrasp/{split}"] = _count(metrics["refgrasp"])
        if split in GRASP_SPLITS:
            g = _count(metrics["grasp"])
            grasp_k, grasp_n = grasp_k + g["k"], grasp_n + g["n"]
    scores["j1"] = {"k": grasp_k, "n": grasp_n, "rate": grasp_k / max(grasp_n, 1)}
    return scores


def intervals(scores: dict[str, dict]) -> dict[str, list[float]]:
    """{name: [low, high]}: each score's Wilson 95 % interval, rounded outwards to 1e-4."""
    out = {}
    for name, s in scores.items():
        lo, hi = wilson_interval(s["k"], s["n"])
        out[name] = [math.floor(lo * 1e4) / 1e4, math.ceil(hi * 1e4) / 1e4]
    return out


def outside(scores: dict[str, dict], bounds: dict[str, list[float]]) -> dict[str, str]:
    """{name: why} for each bounded score that is missing or lies outside its interval."""
    bad = {}
    for name, (lo, hi) in bounds.items():
        if name not in scores:
            bad[name] = "not scored"
        elif not lo <= scores[name]["rate"] <= hi:
            bad[name] = f"{scores[name]['rate']:.4f} outside [{lo:.4f}, {hi:.4f}]"
    return bad
