"""Constructions people use, rewritten into the grammar's word order (no model involved)."""

from __future__ import annotations

import pytest

from vlgrasp.language.constructions import rephrase
from vlgrasp.language.utterance import normalise


@pytest.mark.parametrize("text, want", [
    ("there is the red cube", "the red cube"),
    ("go ahead and take the black duck", "take the black duck"),
    ("go and get the red cone", "get the red cone"),
    ("the next one is the green mug", "the green mug"),
    ("and the cone this time", "the cone"),
    ("grabbing the cup", "grab the cup"),
    ("the cube that is largest", "the largest cube"),
    ("the duck that is red", "the red duck"),
    ("the cube that is second from the left", "the second cube from the left"),
    ("the cube third from the right", "the third cube from the right"),
    ("the mug sitting just left of the box", "the mug to the left of the box"),
    ("the duck placed to the right of the cube", "the duck to the right of the cube"),
    ("the cube furthest to the left", "the cube on the left"),
    ("the cube on the far right", "the cube on the right"),
    ("the mug furthest back", "the mug at the back"),
    ("the mug nearest the front", "the mug at the front"),
    ("grab the pair of mugs", "grab the two mugs"),
    ("all three cubes", "the three cubes"),
])
def test_rephrase(text, want):
    assert rephrase(text) == want


@pytest.mark.parametrize("text", [
    "the cube that is not red",  # negation is the operators' business
    "the mug nearest the duck",  # a relation, not a place
    "the duck between the cube and the mug",
    "pick up the red cube",
])
def test_rephrase_keeps_what_the_grammar_reads(text):
    assert rephrase(text) == text


def test_normalise_applies_the_rewrites_after_politeness():
    assert normalise("Would you mind grabbing the cup that is smallest?") == \
        "grab the smallest cup?"
