"""benchmarks/model_speed.py runs end to end at a tiny size and writes a complete result (its
timings mean nothing here; the benchmark itself is run by hand, see its --help)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "model_speed.py"
TINY = ["--quick", "--demo-image", "64", "--paper-image", "64", "--paper-text", "minilm",
        "--depths", "1", "2", "--warmup", "0", "--repeats", "1", "--batch", "2",
        "--batch-repeats", "1", "--train-repeats", "1", "--demo-train", "1", "2",
        "--paper-train", "1", "2", "--threads", "1"]


def test_help_names_the_quick_mode():
    r = subprocess.run([sys.executable, str(SCRIPT), "--help"], capture_output=True, text=True,
                       timeout=300)
    assert r.returncode == 0 and "--quick" in r.stdout and "50 ms" in r.stdout


@pytest.mark.slow
def test_tiny_run_writes_every_measurement(tmp_path):
    out = tmp_path / "model_speed.json"
    r = subprocess.run([sys.executable, str(SCRIPT), *TINY, "--out", str(out)],
                       capture_output=True, text=True, timeout=1200, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "demo_query_ms_batch1" in r.stdout
    res = json.loads(out.read_text())
    assert res["benchmark"] == "model_speed" and res["settings"]["threads"] == 1
    assert res["demo_query_ms_batch1"] > 0
    assert res["target"]["meets_target"] == (res["demo_query_ms_batch1"] < 50.0)
    for name in ("demo", "paper_r50"):
        c = res["configs"][name]
        parts = ("text", "visual_backbone", "visual_encoder", "fusion", "box_head", "decoder",
                 "box_refiner", "verifier")
        assert abs(sum(c["params_m"][p] for p in parts) - c["params_m"]["total"]) < 0.01
        assert c["gflops_per_query"]["total"] >= sum(c["gflops_per_query"][p] for p in parts)
        for prec in ("fp32", "bf16"):
            assert c[prec]["inference"]["queries_per_s"] > 0
            assert c[prec]["training"]["samples_per_s"] > 0
            assert c[prec]["training"]["queries"] == 2
    path = res["query_path"]
    assert path["path"] == "vlgrasp.langgrasp.predictor.answer"
    assert path["batch1_ms"] == res["demo_query_ms_batch1"] and path["gflops_bound_ms"] > 0
    spent = path["parts_ms"]
    assert {"visual_encoder", "fusion", "box_head", "grasp_verifier", "other"} <= set(spent)
    assert spent["text_encoder.bert"] > 0  # each query brings a new sentence
    assert sum(v for k, v in spent.items() if k != "total") == pytest.approx(spent["total"],
                                                                              abs=0.01)
    for table in ("encoder", "decoder"):
        one, two = res["depth_sweep"][table]
        assert (one["layers"], two["layers"]) == (1, 2)
        assert two["layers_gflops"] == pytest.approx(2 * one["layers_gflops"], rel=0.02, abs=0.002)
        assert two["part_params_m"] > one["part_params_m"]
    assert set(res["ratios"]) >= {"demo_bf16_speedup", "paper_bf16_speedup",
                                  "paper_slowdown_fp32", "paper_slowdown_bf16"}
