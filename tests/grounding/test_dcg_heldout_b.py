"""The second held-out split: deterministic, large enough, and no sentence of training."""

from __future__ import annotations

import json

from vlgrasp.grounding.corpora import heldout_b
from vlgrasp.grounding.dcg.build import CORPORA, CORRECTIONS
from vlgrasp.grounding.dcg.corpus import load_corpus


def _training_texts() -> set[str]:
    out = set()
    for name in ("referring", "corrections_003", "corrections_people", "upup_001"):
        out |= {e.utterance.lower() for e in load_corpus(CORPORA / f"{name}.json").examples}
    return out


def test_split_b_is_the_committed_one_and_shares_no_sentence_with_training(tmp_path):
    sizes = heldout_b.write_heldout_b(tmp_path, CORRECTIONS)
    assert sizes["referring"] >= 150 and sizes["corrections"] >= 60 and sizes["upup"] >= 20
    for name in ("referring", "corrections", "upup"):
        assert (tmp_path / f"{name}.jsonl").read_bytes() == \
            (CORPORA / "heldout_b" / f"{name}.jsonl").read_bytes()
    train = _training_texts()
    rows = [json.loads(x) for x in (tmp_path / "referring.jsonl").read_text().splitlines()]
    rows += [json.loads(x) for x in (tmp_path / "corrections.jsonl").read_text().splitlines()]
    assert not {r["text"].lower() for r in rows} & train


def test_misspell_changes_long_words_only():
    import numpy as np
    rng = np.random.default_rng(0)
    assert heldout_b.misspell("cube", rng) == "cube"
    word = heldout_b.misspell("cylinder", rng)
    assert word != "cylinder" and abs(len(word) - len("cylinder")) == 1
