"""benchmarks/text_branch.py: its arguments refuse bad input, and a tiny run scores every
variant on both phrasings (the numbers mean nothing at this size)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import import_benchmark

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "text_branch.py"


@pytest.fixture(scope="module")
def text_branch():
    return import_benchmark("text_branch")


@pytest.mark.parametrize("args, message", [
    (["--variants", "frozen,bert"], "unknown \\['bert'\\]"),
    (["--epochs", "3"], "attributes,grounding"),
    (["--train-fraction", "0"], "must lie in"),
])
def test_bad_arguments_are_named(text_branch, eval_synthetic, args, message, capsys):
    with pytest.raises(SystemExit) as exc:
        text_branch.parse_args(["--data", str(eval_synthetic), *args])
    assert exc.value.code == 2 and re.search(message, capsys.readouterr().err)


def test_missing_dataset_is_named(text_branch, tmp_path, capsys):
    with pytest.raises(SystemExit):
        text_branch.parse_args(["--data", str(tmp_path)])
    assert "no refcoco/ folder" in capsys.readouterr().err


def test_a_rich_phrased_eval_dataset_is_refused(text_branch, eval_synthetic, tmp_path,
                                                capsys):
    rich = tmp_path / "rich"
    (rich / "refcoco").mkdir(parents=True)
    (rich / "manifest.json").write_text(json.dumps({"phrasing": "rich"}))
    args = text_branch.parse_args(["--data", str(rich), "--eval-data", str(eval_synthetic)])
    assert args.eval_data == eval_synthetic  # trained on rich, scored on template splits
    with pytest.raises(SystemExit):
        text_branch.parse_args(["--data", str(rich)])
    assert "'rich' grammar" in capsys.readouterr().err


@pytest.mark.slow
def test_tiny_run_scores_each_variant_on_both_phrasings(eval_synthetic, tmp_path):
    out = tmp_path / "text_branch.json"
    r = subprocess.run([sys.executable, str(SCRIPT), "--data", str(eval_synthetic),
                        "--epochs", "0,1", "--variants", "frozen,augment",
                        "--run", str(tmp_path / "run"), "--out", str(out)],
                       capture_output=True, text=True, timeout=1200, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())["variants"]
    assert set(res) == {"frozen", "augment"}
    for v in res.values():
        assert v["steps"] > 0
        for phrasing in ("template", "heldout"):
            assert set(v[phrasing]) == {"testA", "testB", "novel"}
            assert all(v[phrasing][s]["n"] > 0 for s in v[phrasing])
    assert res["frozen"]["heldout_gain_over_frozen"] == {"testA": 0, "testB": 0, "novel": 0}
