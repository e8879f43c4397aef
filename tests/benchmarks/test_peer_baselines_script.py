"""benchmarks/peer_baselines.py: its variants' configs, the demo's ratios to each baseline and
the table (the run itself trains five models: it is run by hand, see its --help)."""

from __future__ import annotations

import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "peer_baselines.py"


@pytest.fixture(scope="module")
def peers():
    sys.path.insert(0, str(SCRIPT.parent))  # its `machine` and `model_speed` imports
    try:
        spec = importlib.util.spec_from_file_location("peer_baselines_script", SCRIPT)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        yield module
    finally:
        sys.path.remove(str(SCRIPT.parent))


@pytest.mark.slow  # a fresh interpreter importing torch and Lightning: ~80 s on a loaded CPU
def test_help_names_the_budget_and_the_quick_mode():
    r = subprocess.run([sys.executable, str(SCRIPT), "--help"], capture_output=True, text=True,
                       timeout=300, cwd=ROOT)
    assert r.returncode == 0 and "--budget-min" in r.stdout and "--quick" in r.stdout


def test_variant_configs_train_into_the_run_with_their_part(peers, tmp_path):
    for name in peers.VARIANTS:
        conf = yaml.safe_load(peers.variant_config(name, tmp_path).read_text())
        train = (tmp_path / name / "train").as_posix()
        assert conf["trainer"]["default_root_dir"] == train
        dirs = {c["init_args"]["dirpath"] for c in conf["trainer"]["callbacks"]
                if "dirpath" in c.get("init_args", {})}
        assert dirs == {f"{train}/checkpoints"}
        model = conf["model"]["model"]
        plain = name == "grconvnet_plain"
        assert (model["grasp_window"] is None) == plain and (model["verifier"] is None) == plain
        assert model["decoder"].get("kind", "language_grasp") == {
            "grconvnet": "grconvnet", "grconvnet_plain": "grconvnet", "ggcnn": "ggcnn"
        }.get(name, "language_grasp")
        assert model["fusion"].get("kind", "dual") == ("transvg" if name == "transvg" else "dual")


def _result(ground: float, j1: float, ms: float) -> dict:
    split = {"grounding": {"acc": ground}, "grasp": {"j1": j1, "j5": j1},
             "refgrasp": {"acc": ground * j1}}
    return {"splits": {s: split for s in ("testA", "testB", "novel")},
            "grasp_benchmarks": {"jacquard_image": {"j1": j1}, "cornell_object": {"skipped": "x"}},
            "speed": {"params_m": {"total": 2.0}, "gflops_per_query": {"total": 1.0},
                      "batch1_ms": ms}}


def test_ratios_are_the_demo_over_each_baseline(peers):
    results = {"demo": _result(0.8, 0.9, 40.0), "ggcnn": _result(0.8, 0.45, 20.0),
               "transvg": _result(0.0, 0.9, 40.0)}
    r = peers.ratios(results)
    assert set(r) == {"ggcnn", "transvg"}
    assert r["ggcnn"]["grasp_j1_testA"] == 2.0 and r["ggcnn"]["batch1_ms"] == 2.0
    assert r["ggcnn"]["grounding_testA"] == 1.0 and r["ggcnn"]["jacquard_image_j1"] == 2.0
    assert r["transvg"]["grounding_testA"] is None  # the baseline's 0: no ratio
    assert "cornell_object_j1" not in r["ggcnn"]  # a skipped split has none
    table = peers.markdown({"variants": results, "costs": {
        n: {"train_samples_per_s": {"grasp": 3.5}} for n in results}})
    assert "| ggcnn | GG-CNN as the grasp network | 80.0 | 80.0 | 80.0 | 45.0 |" in table
    assert "| TransVG R-101 (Language-Grasp Table II) | RefCOCO testA / testB |" in table
