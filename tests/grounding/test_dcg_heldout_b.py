"""The second held-out split: deterministic, large enough, and no sentence of training."""

from __future__ import annotations

import json

import pytest

from vlgrasp.dcg.build import CORPORA, CORRECTIONS
from vlgrasp.dcg.core.corpus import load_corpus
from vlgrasp.dcg.corpora import __main__ as corpora_command
from vlgrasp.dcg.corpora import heldout_b


def _training_texts() -> set[str]:
    out = set()
    for name in ("referring", "corrections_dimensions", "corrections_people", "upup"):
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


@pytest.mark.parametrize(("split", "folder"), [("a", "heldout"), ("b", "heldout_b")])
def test_command_writes_the_committed_heldout_split(split, folder, tmp_path, capsys):
    assert corpora_command.main(["--heldout", split, "--out", str(tmp_path)]) == 0
    assert "'referring':" in capsys.readouterr().out
    for name in ("referring", "corrections", "upup"):
        assert (tmp_path / f"{name}.jsonl").read_bytes() == \
            (CORPORA / folder / f"{name}.jsonl").read_bytes()


def test_command_refuses_only_with_heldout(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        corpora_command.main(["--heldout", "a", "--only", "referring", "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and "--heldout" in capsys.readouterr().err
