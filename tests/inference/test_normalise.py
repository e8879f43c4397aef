"""Normalisation before the text branch: a person's words → the generator's words through the one
lexicon, the words nothing knows in the confidence and the refusal, and the query path that
every caller shares reading the rewritten sentence."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from helpers import save_bare_checkpoint, tiny_config

from vlgrasp.data.synthetic.template import COLORS_WORDS, NOUNS, command_text, realize
from vlgrasp.langgrasp.confidence import THRESHOLD, GroundingConfidence
from vlgrasp.langgrasp.normalise import build_normaliser, generator_words
from vlgrasp.langgrasp.predictor import answer, load_module, load_predictor
from vlgrasp.language.semantics import Ref


@pytest.fixture(scope="module")
def normaliser():
    return build_normaliser()


def test_the_generator_sentences_reach_the_model_unchanged(normaliser):
    rng = np.random.default_rng(0)
    for kind in NOUNS:
        for color in (None, *COLORS_WORDS[:3]):
            for ref in (Ref(type=kind, color=color), Ref(type=kind, size="large", place="left"),
                        Ref(type=kind, relation="left_of", landmarks=(Ref(type="mug"),))):
                sentence = command_text(realize(ref, rng), rng)
                read = normaliser(sentence)
                assert read.text == sentence and read.lexicon == {} and read.unknown == ()


@pytest.mark.parametrize("said, word, symbol", [
    ("Bring me the carton.", "carton", "type:box"),
    ("The giant mug", "giant", "size:large"),
    ("the closest mug", "closest", "superlative:near"),
    ("pick up the orb on the left", "orb", "type:sphere"),
    ("Take the cueb", "cueb", "type:cube"),
])
def test_a_word_the_lexicon_places_becomes_the_generator_word(normaliser, said, word, symbol):
    readings = normaliser.lexicon.readings(word)
    assert [r.symbol for r in readings] == [symbol] and readings[0].source != "lexicon"
    target = normaliser.targets[symbol]
    read = normaliser(said)
    start = said.lower().index(word)
    written = said[:start] + target + said[start + len(word):]
    assert read.text.lower() == written.lower()
    assert read.text[:1] == said[:1] or read.text[:1] == target[:1].upper()  # case kept
    assert set(read.lexicon) == {word} and symbol in read.lexicon[word]
    assert read.unknown == ()


def test_a_symbol_the_generator_says_is_written_in_its_words(normaliser):
    said = set(generator_words())
    for kind in NOUNS:
        if kind is not None:
            assert normaliser.targets[f"type:{kind}"] in said
    for color in COLORS_WORDS:
        assert normaliser.targets[f"color:{color}"] == color


def test_a_word_with_several_readings_is_left_as_written(normaliser):
    lex = normaliser.lexicon
    word = "blocks"  # "block" inflected: the cube and the jenga piece
    assert len({r.symbol for r in lex.readings(word)}) > 1
    read = normaliser(f"the {word} left of the mug")
    assert read.text == f"the {word} left of the mug" and read.lexicon == {}


def test_only_words_nothing_knows_are_unknown(normaliser):
    assert not normaliser.lexicon.wordnet.has("blicket")
    read = normaliser("the blicket left of the mug, thanks")
    assert read.unknown == ("blicket",)  # "thanks" is English WordNet has, not placed
    assert read.text == "the blicket left of the mug, thanks"


def test_a_word_nothing_knows_leaves_the_answer_unconfident():
    conf = GroundingConfidence(vocabulary=frozenset("the blicket left of mug".split()))
    sure = conf("the blicket left of the mug", 0.99, unplaced=())
    assert sure["confident"] and sure["unknown"] == []
    out = conf("the blicket left of the mug", 0.99, unplaced=("blicket",))
    assert not out["confident"] and out["confidence"] < THRESHOLD
    assert out["refusal"] == "I do not know 'blicket'" and out["unknown"] == ["blicket"]
    assert "blicket" in out["unknown_words"]
    before = conf("the blicket left of the mug", 0.99)  # no check made: as before
    assert "unknown" not in before and before["confidence"] == sure["confidence"]


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory):
    from vlgrasp.langgrasp.lit.module import LanguageGraspModule

    torch.manual_seed(0)
    path = tmp_path_factory.mktemp("normalise") / "tiny.ckpt"
    save_bare_checkpoint(LanguageGraspModule(model=tiny_config()), path)
    return path


def test_the_query_path_reads_the_normalised_sentence(tiny_checkpoint):
    """The model answers "the giant carton" exactly as it answers "the large box", and with
    normalisation off as it answers the words as typed."""
    on, off = load_module(tiny_checkpoint), load_module(tiny_checkpoint, normalise=False)
    assert off.normaliser is None and on.normaliser is not None
    g = torch.Generator().manual_seed(1)
    batch = {"images": torch.rand(1, 3, 96, 96, generator=g), "depth": None,
             "image_index": torch.tensor([0, 0])}
    said = answer(on, {**batch, "sentences": ["the giant carton", "the large box"]})
    assert [n.text for n in said["normalised"]] == ["the large box", "the large box"]
    # one sentence twice in a batch: the same box up to float summation order
    assert torch.allclose(said["box_xywh"][0], said["box_xywh"][1], atol=1e-3)
    typed = answer(off, {**batch, "sentences": ["the giant carton", "the large box"]})
    assert "normalised" not in typed
    assert torch.allclose(typed["box_xywh"][1], said["box_xywh"][1], atol=1e-3)
    assert not torch.allclose(typed["box_xywh"][0], said["box_xywh"][0], atol=1e-3)


def test_the_predictor_reports_rewrites_and_refuses_unknown_words(tiny_checkpoint):
    predictor = load_predictor(tiny_checkpoint)
    rgb = np.random.default_rng(0).integers(0, 255, (96, 96, 3), dtype=np.uint8)
    depth = np.full((96, 96), 0.6, dtype=np.float32)
    out = predictor.predict(rgb, depth, "Bring me the carton")
    assert out["model_sentence"] == "Bring me the box" and "carton" in out["lexicon"]
    assert out["unknown"] == []
    out = predictor.predict(rgb, depth, "the blicket left of the mug")
    assert not out["confident"] and out["unknown"] == ["blicket"]
    assert out["refusal"] == "I do not know 'blicket'"
    plain = load_predictor(tiny_checkpoint, normalise=False).predict(rgb, depth, "the carton")
    assert "lexicon" not in plain and "unknown" not in plain
