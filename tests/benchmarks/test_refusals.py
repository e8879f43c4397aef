"""benchmarks/refusals.py: absent sentences name only types the scene lacks, rates carry their
interval, the floor sweep re-scores the same answers, a refusal is counted only by the
convention, the table-top measures refuse on real worlds, the options are checked, and a run
keeps the sections and resolvers it does not measure."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from helpers import import_benchmark

from vlgrasp.core.world import World
from vlgrasp.langgrasp.confidence import named_type
from vlgrasp.tabletop.catalog import TYPES

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def refusals():
    return import_benchmark("refusals")


def _world(types) -> World:
    return World.from_dict({"schema": "vlgrasp.world/1", "time": 0.0, "objects": [
        {"id": f"obj{i}", "type": t, "color": "red", "position": [0.4, 0.1 * i, 0.02]}
        for i, t in enumerate(types)]})


def test_absent_sentences_name_a_type_the_scene_lacks(refusals):
    world = _world(["cube", "mug", "unknown"])
    pairs = refusals.absent_sentences(world, 60, np.random.default_rng(0))
    assert len(pairs) == 60
    for sentence, kind in pairs:
        assert kind in TYPES and kind not in {"cube", "mug"}
        assert named_type(sentence)[0] == kind, sentence  # the referred object's noun
    assert refusals.absent_sentences(_world(TYPES), 5, np.random.default_rng(0)) == []


def test_rates_carry_counts_and_a_wilson_interval(refusals):
    r = refusals.rate(19, 20)
    assert (r["count"], r["n"], r["rate"]) == (19, 20, 0.95)
    assert r["ci95"][0] < 0.95 < r["ci95"][1] <= 1.0
    assert refusals.rate(0, 0)["rate"] is None


def test_the_floor_sweep_rescores_the_answers_without_the_factor(refusals):
    before = [{"absent": True, "confidence": 0.9, "correct": False},
              {"absent": False, "confidence": 0.9, "correct": True}]
    after = [{"type_presence": 0.3}, {"type_presence": 0.9}]
    sweep = {s["floor"]: s for s in refusals.floor_sweep(before, after)}
    assert sweep[1.0]["absent_below_threshold"]["rate"] == 1.0  # 0.9 · 0.3 < 0.5
    assert sweep[0.5]["absent_below_threshold"]["rate"] == 0.0  # 0.9 · 0.6 ≥ 0.5
    assert sweep[1.0]["present_confident_and_correct"]["rate"] == 1.0  # 0.9 · 0.9


def test_a_run_keeps_what_it_does_not_measure(refusals, tmp_path):
    path = tmp_path / "refusals.json"
    path.write_text(json.dumps({"sections": {
        "stop_episodes": {"n": 3},
        "absent_objects": {"images": 5, "resolvers": {"dcg": {"x": 1}, "neural": {"x": 0}}}}}))
    out = refusals.merged(path, {"absent_objects": {"images": 9,
                                                    "resolvers": {"neural": {"x": 2}}}})
    assert out["sections"]["stop_episodes"] == {"n": 3}
    assert out["sections"]["absent_objects"]["images"] == 9
    assert out["sections"]["absent_objects"]["resolvers"] == {"dcg": {"x": 1}, "neural": {"x": 2}}
    path.write_text("{not json")
    with pytest.raises(SystemExit, match="not a JSON result file"):
        refusals.merged(path, {})


def test_a_refusal_counts_only_by_the_convention(refusals):
    said = {"object_ids": [], "confident": False, "confidence": 0.0,
            "refusal": "I do not see a duck here"}
    silent = {"object_ids": [], "confident": False, "confidence": 0.1}
    picked = {"object_ids": ["obj0"], "confident": True, "confidence": 0.9}
    confident = {**said, "confident": True}
    out = refusals.refusal_score([{"text": t, "answer": a} for t, a in
                                  (("a", said), ("b", silent), ("c", picked), ("d", confident))])
    assert (out["refused"]["count"], out["refused"]["n"]) == (1, 4)
    assert out["selected"]["count"] == 1
    assert [m["text"] for m in out["missed"]] == ["b", "c", "d"]
    assert refusals.refused({"refusal": "I do not see a duck here"})  # a correction's dict


def test_the_table_top_measures_refuse_absent_objects_of_real_worlds(refusals, tmp_path):
    args = refusals.parse_args(["--worlds", "3", "--per-world", "1", "--out",
                                str(tmp_path / "r.json")])
    dcg = refusals.ABSENT_MEASURES["dcg"](args)
    assert dcg["sentences"] == dcg["refused"]["n"] > 0
    unrefused = dcg["refused"]["n"] - dcg["refused"]["count"]
    assert len(dcg["missed"]) == min(unrefused, refusals.MISSED_KEPT)
    corrections = refusals.ABSENT_MEASURES["corrections"](args)
    assert corrections["absent_in_correction"]["n"] > 0
    assert corrections["refused"]["n"] == (corrections["absent_in_command"]["n"]
                                           + corrections["absent_in_correction"]["n"])


def test_options_are_checked(refusals, tmp_path):
    args = refusals.parse_args([])
    assert "neural" not in args.resolvers and "dcg" in args.resolvers  # no checkpoint
    assert set(args.sections) == {"absent_objects", "stop", "keep_away", "teach_writers"}
    with pytest.raises(SystemExit):
        refusals.parse_args(["--resolvers", "neural"])
    with pytest.raises(SystemExit):
        refusals.parse_args(["--stop", "0"])
    with pytest.raises(SystemExit):
        refusals.parse_args(["--episodes", str(tmp_path / "none")])
    args.resolvers = ["zorble"]
    with pytest.raises(SystemExit, match="no absent_objects measure"):
        refusals.absent_objects(args)
