"""Colour names people use → the world model's colour words, from matplotlib's tables."""

from __future__ import annotations

import pytest

from vlgrasp.dcg.words.vocabulary import Vocabulary
from vlgrasp.language.colornames import basic_color

BASIC = ("red", "green", "blue", "yellow", "orange", "purple", "white", "black")


@pytest.mark.parametrize("word, want", [
    ("scarlet", "red"), ("crimson", "red"), ("navy", "blue"), ("ivory", "white"),
    ("violet", "purple"), ("lemon", "yellow"), ("charcoal", "black"), ("emerald", "green"),
])
def test_colour_names(word, want):
    assert basic_color(word, BASIC) == want


@pytest.mark.parametrize("word", ["cube", "mug", "teacup", "grey", "gold"])
def test_not_a_colour_or_ambiguous(word):
    assert basic_color(word, BASIC) is None  # gold lies on the orange / yellow edge


def test_meaning_outside_the_allowed_words():
    assert basic_color("navy", ("red", "green")) is None


def test_vocabulary_reads_a_colour_name_as_the_known_colour_word():
    vocab = Vocabulary(frozenset({"red", "cube"}), {"red": {"color": "red"},
                                                    "cube": {"type": "cube"}}, "forms")
    assert vocab.resolve("scarlet") == ("red", "color")
    assert vocab.resolve("navy") is None  # blue is no colour this vocabulary knows
    assert Vocabulary(vocab.known, vocab.lexicon, "off").resolve("scarlet") is None
