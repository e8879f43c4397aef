"""LG-TAP reads the package's one lexicon: its nouns and word tables come from it, a word
outside it is placed by WordNet or spelling (and reported, with a lower confidence), a word of
several readings keeps them all, a past tense the corpora never used reads as the past, and
ordinals and superlatives are computed from the tracks — each scored against the episode's
truth."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import numpy as np
import pytest

from vlgrasp.core.io import read_json
from vlgrasp.lgtap.constraints import check
from vlgrasp.lgtap.episodes.reader import load_episode
from vlgrasp.lgtap.episodes.scoring import answer_from_output
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.graph import HEAD, LM, REL, is_past, phrases
from vlgrasp.lgtap.language.models import CORPORA, accuracy, contexts_of, load_corpus
from vlgrasp.lgtap.loop import LGTAP, EpisodeObservation, Exhaustive
from vlgrasp.lgtap.refusal import THRESHOLD
from vlgrasp.lgtap.relations import History
from vlgrasp.lgtap.selection import parse

PACKAGE = Path(__file__).resolve().parents[2] / "vlgrasp" / "lgtap"


def resolvers(models):
    return (LGTAP(models), Exhaustive(models, reuse_perception=True))


def truth_of(episode) -> dict:
    return json.loads((episode / "truth.json").read_text())


def answer(resolver, episode, text: str) -> tuple[dict, list]:
    out = resolver(text, EpisodeObservation(load_episode(episode)))
    return out, answer_from_output(out, truth_of(episode), load_episode(episode).t_end)


def final_xy(truth: dict, id_: str) -> np.ndarray:
    o = next(o for o in truth["objects"] if o["id"] == id_)
    return np.asarray(o["track"][-1][1:3], dtype=float)


# -- the tables come from the lexicon --------------------------------------------------------
def _string_constants(path: Path) -> set[str]:
    """Every string literal of a module that is not a docstring."""
    tree = ast.parse(path.read_text())
    docs = {id(n.body[0].value) for n in ast.walk(tree)
            if isinstance(n, ast.Module | ast.FunctionDef | ast.ClassDef) and n.body
            and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
    return {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant)
            and isinstance(n.value, str) and id(n) not in docs}


def test_no_type_word_table_of_its_own():
    """No module of vlgrasp/lgtap spells a word the lexicon has for a type other than the
    type's own name ("cup", "teddy bear", "block", "crate"): those are the lexicon's."""
    synonyms = {w for t in nouns.TYPES for w in nouns.words_for(t) if w != t}
    assert {"cup", "teddy bear", "block", "crate", "ball"} <= synonyms
    found = {str(p.relative_to(PACKAGE)): _string_constants(p) & synonyms
             for p in PACKAGE.rglob("*.py")}
    assert not {k: v for k, v in found.items() if v}


def test_every_lexicon_noun_of_a_type_reads_as_it():
    for type_ in nouns.TYPES:
        for word in nouns.words_for(type_):
            got = nouns.read(word.split())
            assert len(got) == 1 and type_ in got[0].types, (type_, word, got)


@pytest.mark.parametrize("word, type_", [("canister", "cylinder"), ("crate", "box"),
                                          ("carton", "box"), ("cylnder", "cylinder")])
def test_a_word_the_lexicon_places_reads_as_its_type(word, type_):
    phs = phrases(f"the {word} that was moved")
    assert phs[HEAD].types() == {type_}
    assert phs[REL].words == ("that", "was", "moved")


def test_a_word_of_several_readings_keeps_them_all():
    phs = phrases("the block that was moved")
    assert phs[HEAD].types() == {"cube", "jenga"}
    cube = History("c", "cube", "red", np.full(3, 0.04), np.array([0.0]), np.zeros((1, 3)))
    both = ["con:type:cube", "con:type:jenga"]
    assert check(both, ["c"], {"c": cube}, (0.0, 1.0), 0.0).satisfied
    assert not check(["con:type:jenga"], ["c"], {"c": cube}, (0.0, 1.0), 0.0).satisfied


# -- tense ---------------------------------------------------------------------------------------
def test_past_forms_by_wordnet_morphology():
    assert [w for w in ("was", "were", "been", "had", "moved", "is", "are", "has", "left",
                        "holding", "contains", "cubes") if is_past(w)] == [
        "was", "were", "been", "had", "moved"]


def test_a_past_perfect_reads_as_was_on(models):
    """No training utterance says "had been on": the held-out corpus's do, and each grounds
    exactly as annotated (the relation: was_on), in its own world."""
    held = read_json(CORPORA / "heldout" / "lgtap_heldout.json")["examples"]
    perfect = [e for e in held if "had been" in e["utterance"]]
    assert len(perfect) >= 10
    assert all(e["annotations"]["nlu"][REL] == ["rel:was_on"] for e in perfect)
    contexts = contexts_of(load_corpus(CORPORA / "lgtap_nlu.json"))
    assert accuracy(models.nlu, perfect, contexts, "nlu") == 1.0


# -- in an episode -------------------------------------------------------------------------------
def test_a_wordnet_word_is_reported_and_lowers_the_confidence(cylinder_episode, models):
    reading = nouns.lexicon().readings("canister")[0]
    assert reading.source == "wordnet" and reading.confidence < 1.0
    for resolver in resolvers(models):
        base, want = answer(resolver, cylinder_episode, "the cylinder that was not moved")
        out, got = answer(resolver, cylinder_episode, "the canister that was not moved")
        assert got == want and len(got) == 1
        assert base["lexicon"] == {} and out["lexicon"] == {"canister": reading.path}
        assert out["confidence"] == pytest.approx(base["confidence"] * reading.confidence,
                                                  abs=1e-3)
        assert out["confident"] is (out["confidence"] >= THRESHOLD)


def test_an_ambiguous_noun_is_decided_by_the_scene(cylinder_episode, models):
    truth = truth_of(cylinder_episode)
    cubes = sorted(o["id"] for o in truth["objects"] if o["type"] == "cube")
    assert len(cubes) == 2 and not any(o["type"] == "jenga" for o in truth["objects"])
    for resolver in resolvers(models):
        out, got = answer(resolver, cylinder_episode, "the blocks")
        assert sorted(got) == cubes and out["satisfied"]


@pytest.mark.parametrize("text, sentence", [
    ("the blicket that was moved", "I do not know 'blicket'"),
    ("the first blicket you moved", "I do not know 'blicket'"),
    ("the bannana that was moved", "I do not see a banana here"),
])
def test_invented_and_absent_nouns_are_still_refused(cylinder_episode, models, text,
                                                     sentence):
    for resolver in resolvers(models):
        out, _ = answer(resolver, cylinder_episode, text)
        assert out["object_ids"] == [] and not out["confident"]
        assert out["refusal"] == sentence


# -- ordinals and superlatives -------------------------------------------------------------------
def test_selections_parse_into_the_rest_of_the_sentence():
    assert parse("the cube that was moved first") is None  # the corpora's relation
    s = parse("the second cup from the left")
    assert (s.kind, s.k, s.direction, s.text) == ("rank", 2, "left", "the cup")
    s = parse("the first banana you moved")
    assert (s.kind, s.k, s.text) == ("order", 1, "the banana you moved")
    s = parse("the last one you moved")
    assert (s.kind, s.k, s.text) == ("order", -1, "the object you moved")
    s = parse("the closest to the bowl")
    assert (s.kind, s.landmark, s.text) == ("distance", ("bowl",), "the object")
    assert s.confidence < 1.0 and "closest" in s.path  # WordNet: the superlative of close


def test_ordinals_over_moves_come_from_the_event_order(cylinder_episode, models):
    truth = truth_of(cylinder_episode)
    cylinders = {o["id"] for o in truth["objects"] if o["type"] == "cylinder"}
    events = [e for e in truth["events"] if e["object"] in cylinders]
    order = list(dict.fromkeys(e["object"] for e in sorted(events, key=lambda e: e["t_start"])))
    last = max(events, key=lambda e: e["t_end"])["object"]
    assert len(order) == 2
    for resolver in resolvers(models):
        for text, want in (("the first cylinder that was moved", order[0]),
                           ("the first cylinder you moved", order[0]),
                           ("the second cylinder that was moved", order[1]),
                           ("the last cylinder that was moved", last)):
            out, got = answer(resolver, cylinder_episode, text)
            assert got == [want] and out["satisfied"], (resolver.name, text, out)


def test_ordinals_and_superlatives_over_places_come_from_the_scene(cylinder_episode, models):
    truth = truth_of(cylinder_episode)
    of = {t: [o["id"] for o in truth["objects"] if o["type"] == t] for t in
          ("cylinder", "mug", "bowl")}
    by_left = sorted(of["cylinder"], key=lambda i: -final_xy(truth, i)[1])  # left = +y
    bowl = final_xy(truth, of["bowl"][0])
    nearest = min(of["mug"], key=lambda i: np.linalg.norm(final_xy(truth, i) - bowl))
    leftmost_mug = max(of["mug"], key=lambda i: final_xy(truth, i)[1])
    for resolver in resolvers(models):
        for text, want in (("the second cylinder from the left", by_left[1]),
                           ("the third cylinder from the right", by_left[0]),
                           ("the mug closest to the bowl", nearest),
                           ("the leftmost mug", leftmost_mug)):
            out, got = answer(resolver, cylinder_episode, text)
            assert got == [want] and out["satisfied"], (resolver.name, text, out)
    phs = phrases("the cylinder on your left")
    assert phs[LM].regions() == {"left"}
