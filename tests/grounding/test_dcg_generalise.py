"""Words outside the training vocabulary: inflections, misspellings, MiniLM near-synonyms."""

from __future__ import annotations

import pytest

from vlgrasp.core.world import WorldObject
from vlgrasp.dcg.build import build_dcg_grounder
from vlgrasp.dcg.corpora.worlds import default_camera, table_world
from vlgrasp.dcg.words.wordmatch import lemma_candidates, spelling_match, squeezed

pytestmark = pytest.mark.usefixtures("dcg_cache")


def obj(i, t, c, x, y, size="small"):
    return WorldObject(i, t, c, size, [x, y, 0.02], None, [0.04] * 3, None)


TABLE = table_world([obj("obj0", "cube", "red", 0.5, 0.12),
                     obj("obj1", "cube", "green", 0.5, -0.12),
                     obj("obj2", "mug", "blue", 0.62, 0.0, "large"),
                     obj("obj3", "sphere", "yellow", 0.4, 0.0)], default_camera())


@pytest.fixture(scope="module")
def dcg():
    return build_dcg_grounder()


def test_word_forms():
    assert "cube" in lemma_candidates("cubes") and "grab" in lemma_candidates("grabbing")
    assert "slower" in squeezed("slooower")
    words = ["cube", "green", "one", "left", "leftmost", "slower"]
    assert spelling_match("cbue", words) == "cube"
    assert spelling_match("grean", words) == "green"
    assert spelling_match("cone", words) is None  # short unknown nouns stay unknown (UPUP)


@pytest.mark.parametrize("text, want", [
    ("pick up the grean cube", ["obj1"]),       # misspelt colour
    ("grab the cbue on the left", ["obj0"]),    # transposed letters
    ("the huge mug", ["obj2"]),                 # MiniLM: huge ~ large
    ("pick up the tiny ball", ["obj3"]),        # tiny ~ small (every object is small)
])
def test_unseen_words_ground_through_a_known_one(dcg, text, want):
    g = dcg.ground(text, TABLE)
    assert g.confident and g.object_ids == want, g.to_dict()


def test_resolution_says_how(dcg):
    v = dcg.vocab
    assert v.resolve("cubes") == ("cube", "lemma")
    assert v.resolve("grean") == ("green", "spelling")
    assert v.resolve("huge") == ("large", "lexicon")  # the package lexicon before MiniLM
    assert v.resolve("cubelet") == ("cube", "similar")  # a word WordNet does not place
    assert v.resolve("xqzzy") is None


@pytest.mark.parametrize("word", ["and", "at", "could", "you", "please"])
def test_function_words_name_no_symbol(dcg, word):
    assert word not in dcg.vocab.lexicon  # "and" is no between, "could" no grasp


def test_relations_keep_their_words(dcg):
    assert dcg.vocab.lexicon["behind"] and dcg.vocab.lexicon["between"]
