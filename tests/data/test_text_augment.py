"""Training-time text augmentation: synonym swaps inside the training grammar's own groups,
spatial words untouched, word dropout that never empties a sentence."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from vlgrasp.data.datamodules import QueryCollator
from vlgrasp.data.synthetic.phrasing import HELDOUT, construction_sets
from vlgrasp.data.text_augment import TextAugment, synonym_groups

SPATIAL = ("left", "right", "front", "back", "behind", "middle", "between", "next", "second")


def test_groups_hold_training_words_only_and_no_shared_noun():
    words = {w for g in synonym_groups() for w in g}
    assert {"mug", "cup", "small", "tiny", "big"} <= words
    assert "block" not in words  # a cube and a jenga block share it
    assert not words & construction_sets(HELDOUT)["nouns"]


def test_synonym_swaps_stay_in_their_group_and_keep_spatial_words():
    aug, rng = TextAugment(synonym_prob=0.9), np.random.default_rng(0)
    sentence = "pick up the small red mug to the left of the second cube"
    seen = set()
    for _ in range(50):
        out = aug(sentence, rng)
        seen.add(out)
        for w in SPATIAL:
            assert (w in out.split()) == (w in sentence.split())
        assert "red" in out.split()
        assert any(w in out for w in ("mug", "cup", "coffee cup"))
    assert len(seen) > 3


def test_word_dropout_never_empties_a_sentence():
    aug, rng = TextAugment(word_dropout=0.95), np.random.default_rng(1)
    for _ in range(30):
        out = aug("grasp the duck", rng).split()
        assert 1 <= len(out) <= 3 and set(out) <= {"grasp", "the", "duck"}


def test_off_is_the_identity_and_bad_rates_fail():
    assert not TextAugment().active
    assert TextAugment()("the red cube", np.random.default_rng(0)) == "the red cube"
    with pytest.raises(ValueError, match="word_dropout"):
        TextAugment(word_dropout=1.0)


def test_collator_augments_with_its_seed():
    item = {"image": torch.zeros(3, 8, 8), "depth": None, "image_id": 1,
            "image_path": "a.png", "depth_path": None,
            "queries": [{"sentence": "the small mug on the left", "box_xywh": np.ones(4),
                         "grasps": np.zeros((0, 5)), "ref_id": 0, "sent_id": i}
                        for i in range(6)]}

    def run(seed):
        return QueryCollator(None, seed, text_augment=TextAugment(0.2, 0.5))([item])["sentences"]

    assert run(3) == run(3) and run(3) != ["the small mug on the left"] * 6
