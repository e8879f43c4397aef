"""The demo's held-out-phrasing evaluation: the template run's test images, the same referents
in the held-out grammar, grounding only."""

from __future__ import annotations

import torch
from helpers import tiny_config

from demo.__main__ import EVAL_SPLITS, evaluate_heldout
from vlgrasp.data.datasets.refcoco import load_refer
from vlgrasp.langgrasp.lit.module import LanguageGraspModule


def test_heldout_phrasing_scores_the_same_images_in_other_words(eval_synthetic, tmp_path):
    torch.manual_seed(0)
    module = LanguageGraspModule(model=tiny_config()).eval()
    out = tmp_path / "heldout"
    results = evaluate_heldout(module, eval_synthetic / "refcoco", out, {"testA": None,
                                                                          "novel": 1})
    refer = load_refer(out / "refcoco", "synthetic", "unc")
    assert set(results) == set(EVAL_SPLITS)
    assert not (out / "refcoco" / "depth").exists()  # grounding only: no grasps decoded
    for split in EVAL_SPLITS:
        refs = [r for r in refer.refs if r["split"] == split]
        if split == "novel":  # only the first image, as the template run scored
            first = min(r["image_id"] for r in refs)
            refs = [r for r in refs if r["image_id"] == first]
        assert results[split]["n"] == sum(len(r["sentences"]) for r in refs) > 0
        assert 0.0 <= results[split]["acc"] <= 1.0
        assert (out / split / "metrics.json").is_file()
