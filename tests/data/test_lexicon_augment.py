"""The lexicon swap of training sentences: off by default, deterministic per (seed, epoch,
index), WordNet words that the lexicon places back on the same symbol, never a held-out word,
and every sentence it writes among the variants the text cache is filled with."""

from __future__ import annotations

import numpy as np
import pytest

from vlgrasp.data.datamodules import ReferDataModule
from vlgrasp.data.lexicon_augment import build_lexicon_augment, heldout_words
from vlgrasp.data.synthetic.template import command_text, realize
from vlgrasp.language.semantics import Ref
from vlgrasp.tabletop.catalog import TYPES


@pytest.fixture(scope="module")
def augment():
    return build_lexicon_augment(0.5, seed=3)


def sentences(n: int = 60) -> list[str]:
    rng = np.random.default_rng(0)
    colors = ("red", "green", "blue", "yellow", None)
    out = []
    for i in range(n):
        ref = Ref(type=TYPES[i % len(TYPES)], color=colors[i % len(colors)],
                  relation="left_of", landmarks=(Ref(type="mug"),))
        out.append(command_text(realize(ref, rng), rng))
    return out


def test_off_by_default_and_nothing_loaded():
    assert build_lexicon_augment(0.0) is None
    dm = ReferDataModule()
    assert dm.lexicon_augment is None and dm.sentence_variants(["the red cube"]) == []
    batch = {"sentences": ["the red cube"], "sent_ids": [7]}
    assert dm.on_before_batch_transfer(dict(batch), 0) == batch


def test_bad_probability_names_the_argument():
    with pytest.raises(ValueError, match="lexicon_augment"):
        ReferDataModule(lexicon_augment=1.5)


def test_the_draw_is_a_function_of_seed_epoch_and_index(augment):
    said = sentences()
    first = [augment(s, 0, i) for i, s in enumerate(said)]
    assert first == [augment(s, 0, i) for i, s in enumerate(said)]
    assert first != [augment(s, 1, i) for i, s in enumerate(said)]
    other = build_lexicon_augment(0.5, seed=4)
    assert first != [other(s, 0, i) for i, s in enumerate(said)]
    changed = sum(a != s for a, s in zip(first, said, strict=True))
    assert 0.25 * len(said) < changed < 0.75 * len(said)  # about p of them


def test_a_swap_is_a_wordnet_word_on_the_same_symbol(augment):
    lex, banned = augment.lexicon, heldout_words()
    assert {"carton", "orb", "giant", "beaker"} <= banned
    swapped = 0
    for i, s in enumerate(sentences()):
        out = augment(s, 2, i)
        if out == s:
            continue
        swapped += 1
        found = [(s[b:e], w) for b, e, subs in augment.spans(s) for w in subs
                 if out == s[:b] + (w.capitalize() if s[b].isupper() else w) + s[e:]]
        assert len(found) >= 1, (s, out)
        said, word = found[0]
        assert word not in lex.words and word not in banned and lex.wordnet.has(word)
        (symbol,) = {r.symbol for r in lex.readings(said)}  # a catalogue word of one symbol
        assert said.lower() in lex.words
        assert {r.symbol for r in lex.readings(word)} == {symbol}
    assert swapped


def test_every_written_sentence_is_among_the_variants(augment):
    said = sentences(30)
    variants = set(augment.variants(said))
    written = {augment(s, epoch, i) for epoch in range(6) for i, s in enumerate(said)}
    assert written - set(said) and written - set(said) <= variants


def test_the_datamodule_swaps_training_batches_only(augment):
    dm = ReferDataModule(lexicon_augment=1.0, seed=3)

    class Trainer:
        training, current_epoch = True, 2

    said = sentences(12)
    dm.trainer = Trainer()
    out = dm.on_before_batch_transfer({"sentences": list(said),
                                       "sent_ids": list(range(12))}, 0)
    full = build_lexicon_augment(1.0, seed=3)
    assert out["sentences"] == [full(s, 2, i) for i, s in enumerate(said)]
    assert sum(a != s for a, s in zip(out["sentences"], said, strict=True)) >= 6
    Trainer.training = False
    kept = dm.on_before_batch_transfer({"sentences": list(said),
                                        "sent_ids": list(range(12))}, 0)
    assert kept["sentences"] == said
