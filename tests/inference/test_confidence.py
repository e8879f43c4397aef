"""Grounding confidence: peak mass, Platt calibration, the known-word rule (in every script),
the type-presence factor and its refusals, and a trained checkpoint that trusts its own
vocabulary more than nonsense."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.langgrasp.confidence import (
    Calibrator,
    GroundingConfidence,
    fit_platt,
    named_type,
    peak_mass,
    type_probs_at,
    vocabulary_of,
    words_of,
)


def test_peak_mass_counts_the_weight_around_the_top_token():
    grid = (5, 6)
    one_hot = torch.zeros(1, 30)
    one_hot[0, 14] = 1.0
    uniform = torch.full((1, 30), 1 / 30)
    spread = torch.zeros(1, 30)
    spread[0, [0, 29]] = 0.5  # two far corners: only one is near the top
    mass = peak_mass(torch.cat([one_hot, uniform, spread]), grid)
    assert mass.tolist() == pytest.approx([1.0, 4 / 30, 0.5])  # token 0 is a corner: 2×2
    assert peak_mass(uniform, grid, radius=0).item() == pytest.approx(1 / 30)


def test_platt_recovers_the_law_it_was_sampled_from():
    rng = np.random.default_rng(0)
    mass = rng.uniform(0.02, 0.98, 20000)
    logit = np.log(mass / (1 - mass))
    correct = rng.random(20000) < 1 / (1 + np.exp(-(2.0 * logit - 1.0)))
    a, b = fit_platt(mass, correct)
    assert a == pytest.approx(2.0, abs=0.1) and b == pytest.approx(-1.0, abs=0.1)
    a, b = fit_platt([0.9, 0.8, 0.95], [True, True, True])  # one class only: still finite
    assert np.isfinite([a, b]).all()


def test_unknown_words_lower_the_confidence_and_are_named():
    conf = GroundingConfidence(vocabulary=frozenset(vocabulary_of(["pick up the red cube"])),
                               platt=(1.0, 0.0))
    known = conf("the red cube", 0.9)
    nonsense = conf("the blorfy zibble", 0.9)
    assert known["confident"] and known["known_words"] == 1.0 and known["calibrated"]
    assert nonsense["confidence"] < known["confidence"] and not nonsense["confident"]
    assert nonsense["unknown_words"] == ["blorfy", "zibble"]
    again = GroundingConfidence.from_dict(conf.to_dict())
    assert again == conf
    raw = GroundingConfidence()("anything at all", 0.3)
    assert raw["confidence"] == 0.3 and not raw["calibrated"]


def test_text_in_other_scripts_counts_as_unknown_words():
    """Chinese, emoji or accented words are words the model never read, not no words."""
    english = "pick up the red cup"
    conf = GroundingConfidence(vocabulary=frozenset(vocabulary_of([english])), platt=(1.0, 0.0))
    known = conf(english, 0.9)
    for sentence in ("拿起红色的杯子", "🥤🥤🥤", "pick up the red 🥤", "pick up the rouge café"):
        out = conf(sentence, 0.9)
        assert out["unknown_words"] and out["known_words"] < 1.0, sentence
        assert out["confidence"] < known["confidence"], sentence
    chinese = conf("拿起红色的杯子", 0.9)
    assert chinese["known_words"] == 0.0 and not chinese["confident"]
    assert "".join(chinese["unknown_words"]) == "拿起红色的杯子"  # one word per character
    assert conf("pick up the red 🥤", 0.9)["unknown_words"] == ["🥤"]
    # ASCII sentences split as the training sentences always did
    assert words_of("Pick up the red cube, please! (it's_here)") == \
        ["pick", "up", "the", "red", "cube", "please", "it", "s", "here"]


def test_the_named_type_is_the_first_noun():
    assert named_type("could you get the teddy bear left of the cube?") == ("teddy", "teddy bear")
    assert named_type("the second small cup from the left") == ("mug", "cup")
    assert named_type("the red thing next to the duck") is None  # generic: names no type
    assert named_type("pick it up") is None


def test_an_absent_type_is_refused_and_a_present_one_kept():
    conf = GroundingConfidence(vocabulary=frozenset(vocabulary_of(
        ["the red cube", "the duck", "the thing"])), platt=(1.0, 0.0))
    seen = {"cube": 0.97, "duck": 0.02}
    plain = conf("the red cube", 0.9)
    cube = conf("the red cube", 0.9, seen)
    duck = conf("the duck", 0.9, seen)
    assert cube["confident"] and "refusal" not in cube
    assert cube["named_type"] == "cube" and cube["type_presence"] == 0.97
    assert plain["confidence"] >= cube["confidence"] > duck["confidence"]
    assert not duck["confident"] and duck["confidence"] < conf.threshold
    assert duck["refusal"] == "I do not see a duck here"
    generic = conf("the thing", 0.9, seen)  # no type named: the factor does not apply
    assert generic["confidence"] == conf("the thing", 0.9)["confidence"]
    assert "named_type" not in generic and "refusal" not in generic
    assert conf("the zibble", 0.9)["refusal"] == "I do not know 'zibble'"
    assert GroundingConfidence.from_dict(conf.to_dict()) == conf


def test_type_probabilities_are_read_around_the_answered_box():
    grid, categories = (4, 4), ("cube", "duck")
    logits = torch.zeros(16, 3)  # (N, C): cube, duck, background
    logits[:, 2] = 10.0  # background everywhere ...
    logits[5, 0] = 20.0  # ... but a cube on the cell (row 1, col 1)
    near = type_probs_at(logits, grid, [40, 40, 8, 8], (64, 64), categories)  # centre (2, 2)
    far = type_probs_at(logits, grid, [56, 56, 8, 8], (64, 64), categories)  # centre (3, 3)
    assert near["cube"] > 0.99 and near["duck"] < 0.01
    assert far["cube"] < 0.01


def test_calibrator_labels_answers_by_iou():
    cal = Calibrator(min_answers=3)
    cal.update(torch.tensor([0.9, 0.2, 0.8]), [[0, 0, 10, 10], [0, 0, 10, 10], [5, 5, 10, 10]],
               [[0, 0, 10, 10], [50, 50, 10, 10], [0, 0, 10, 10]])
    assert cal.correct == [True, False, False]  # the third overlaps 25/175 < 0.5
    assert cal.fit() is not None and Calibrator(min_answers=4).fit() is None


@pytest.mark.slow
def test_a_trained_checkpoint_trusts_its_vocabulary_over_nonsense(trained, tiny_synthetic):
    from vlgrasp.data.datasets.image_io import read_depth, read_rgb
    from vlgrasp.data.datasets.refcoco import ReferDataset
    from vlgrasp.langgrasp.predictor import load_predictor

    # the vocabulary factor alone: the type-presence factor (tested on its own below) reads
    # this few-step model's untrained attribute head, which doubts every type it names
    predictor = load_predictor(trained, presence=False)
    assert "cube" in predictor.confidence.vocabulary  # the training sentences' words
    s = ReferDataset(tiny_synthetic / "refcoco", "synthetic", "unc", "train")[0]
    rgb, depth = read_rgb(s["image_path"]), read_depth(s["depth_path"])
    real = predictor.predict(rgb, depth, s["sentence"])
    nonsense = predictor.predict(rgb, depth, "florp the wibbly snorkelwhump")
    assert real["known_words"] == 1.0 and nonsense["known_words"] < 0.5
    assert nonsense["confidence"] < real["confidence"]
    assert set(nonsense["unknown_words"]) >= {"florp", "wibbly"}
