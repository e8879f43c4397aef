"""benchmarks/heldout_words.py: the per-word tally and the pairing are right on hand-made
queries, bad arguments are named, and a run on a trained checkpoint pairs every test query."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import import_benchmark

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "benchmarks" / "heldout_words.py"


@pytest.fixture(scope="module")
def hw():
    return import_benchmark("heldout_words")


PAIRS = [("bring me the giant orb", True, False),
         ("bring me the mini orb", True, True),
         ("take that giant cuboid", False, False),
         ("take the giant cuboid", True, False)]


def test_by_word_counts_the_queries_each_word_loses(hw):
    rows = {r["word"]: r for r in hw.by_word(PAIRS, min_count=1)}
    assert rows["giant"] == {"word": "giant", "n": 3, "template_acc": 0.667,
                             "heldout_acc": 0.0, "gap": 0.667, "lost": 2}
    assert rows["mini"]["lost"] == 0 and rows["mini"]["heldout_acc"] == 1.0
    assert rows["the"]["n"] == 3  # counted once per query, not per occurrence
    order = [r["word"] for r in hw.by_word(PAIRS, min_count=1)]
    assert order[:2] == ["giant", "the"] and rows["mini"]["gap"] == 0  # largest gap first
    assert order.index("bring") < order.index("mini")
    assert "that" not in {r["word"] for r in hw.by_word(PAIRS, min_count=2)}


def test_by_unknown_groups_by_words_outside_the_vocabulary(hw):
    vocab = frozenset({"bring", "me", "the", "take", "that"})
    groups = hw.by_unknown(PAIRS, vocab)
    assert groups == {"2": {"n": 4, "template_acc": 0.75, "heldout_acc": 0.25}}
    groups = hw.by_unknown(PAIRS, vocab | {"giant", "mini", "orb"})
    assert groups["0"]["n"] == 2 and groups["1"]["n"] == 2
    assert hw.by_unknown(PAIRS, None) == {}


def test_pairing_refuses_queries_out_of_order(hw):
    t = [("a.png", "the cube", True), ("b.png", "the ball", False)]
    h = [("a.png", "that cuboid", False), ("b.png", "that orb", True)]
    assert hw.paired(t, h, "testA") == [("that cuboid", True, False), ("that orb", False, True)]
    with pytest.raises(RuntimeError, match="testB: the held-out queries"):
        hw.paired(t, h[::-1], "testB")
    with pytest.raises(RuntimeError):
        hw.paired(t, h[:1], "testB")


def test_bad_arguments_are_named(hw, tmp_path, capsys):
    with pytest.raises(SystemExit):
        hw.parse_args(["--ckpt", str(tmp_path / "none.ckpt")])
    assert "no such file" in capsys.readouterr().err
    ckpt = tmp_path / "m.ckpt"
    ckpt.write_bytes(b"")
    with pytest.raises(SystemExit):
        hw.parse_args(["--ckpt", str(ckpt), "--data", str(tmp_path)])
    assert "no refcoco/ folder" in capsys.readouterr().err
    rich = tmp_path / "rich"
    (rich / "refcoco").mkdir(parents=True)
    (rich / "manifest.json").write_text(json.dumps({"phrasing": "rich"}))
    with pytest.raises(SystemExit):
        hw.parse_args(["--ckpt", str(ckpt), "--data", str(rich)])
    assert re.search("'rich' grammar", capsys.readouterr().err)


@pytest.mark.slow
def test_run_pairs_every_test_query(trained, eval_synthetic, tmp_path):
    out = tmp_path / "heldout_words.json"
    r = subprocess.run([sys.executable, str(SCRIPT), "--ckpt", str(trained),
                        "--data", str(eval_synthetic), "--min-count", "1",
                        "--run", str(tmp_path / "run"), "--out", str(out)],
                       capture_output=True, text=True, timeout=900, cwd=ROOT)
    assert r.returncode == 0, r.stderr[-2000:]
    res = json.loads(out.read_text())
    assert set(res["splits"]) == {"testA", "testB", "novel"}
    n = sum(s["n"] for s in res["splits"].values())
    assert n > 0
    assert sum(g["n"] for g in res["by_unknown_words"].values()) == n
    assert max(w["n"] for w in res["by_word"]) <= n
    assert all(0 <= w["lost"] <= w["n"] for w in res["by_word"])
