"""Refusals of the temporal resolvers: a noun that is no catalogue type, an unknown word, a type
the detectors do not know, a type the table lacks, and an empty answer — each with
`object_ids` empty, `confident` false, a confidence below the threshold and one sentence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vlgrasp.cli.main import main
from vlgrasp.lgtap.episodes.absent import absent_type_sentences, absent_types
from vlgrasp.lgtap.episodes.reader import load_episode
from vlgrasp.lgtap.loop import LGTAP, EpisodeObservation, Exhaustive
from vlgrasp.lgtap.refusal import THRESHOLD

RESOLVERS = ("lgtap", "exhaustive")


def ground(episode, text: str, resolver: str, capsys) -> dict:
    assert main(["ground", "--resolver", resolver, "--episode", str(episode), "--text",
                 text]) == 0
    return json.loads(capsys.readouterr().out)


def assert_refused(out: dict, sentence: str | None = None) -> None:
    assert out["object_ids"] == [] and out["objects"] == []
    assert out["confident"] is False and out["confidence"] < THRESHOLD
    assert out["satisfied"] is False
    assert isinstance(out["refusal"], str) and out["refusal"]
    if sentence is not None:
        assert out["refusal"] == sentence


@pytest.mark.parametrize("resolver", RESOLVERS)
@pytest.mark.parametrize("text, sentence", [
    ("the banana that was moved", "I do not see a banana here"),
    ("the zorble that was moved", "I do not know 'zorble'"),
    ("the ball that was moved", "I do not see a ball here"),  # no sphere detector
    ("the duck that was moved", "I do not see a duck here"),  # a class this table lacks
    ("the red teddy bear on the plate", "I do not see a red teddy bear here"),
])
def test_what_is_not_here_is_refused(cylinder_episode, models, capsys, resolver, text,
                                     sentence):
    assert_refused(ground(cylinder_episode, text, resolver, capsys), sentence)


def test_the_words_alone_refuse_before_any_perception(cylinder_episode, models):
    ep = load_episode(cylinder_episode)
    for resolver in (LGTAP(models), Exhaustive(models)):
        out = resolver("the banana that was moved", EpisodeObservation(ep))
        assert out["frames_perceived"] == 0 and out["iterations"] == 0


@pytest.mark.parametrize("resolver", RESOLVERS)
def test_an_empty_answer_is_never_confident(cylinder_episode, models, capsys, resolver):
    truth = json.loads((cylinder_episode / "truth.json").read_text())
    moved = {e["object"] for e in truth["events"]}
    mugs = [o["id"] for o in truth["objects"] if o["type"] == "mug"]
    assert mugs and not moved & set(mugs)  # mugs stand here, none of them moved
    out = ground(cylinder_episode, "the mug that was moved", resolver, capsys)
    assert_refused(out)
    assert "the mug that was moved" in out["refusal"]


def test_absent_type_sentences_name_only_absent_types(cylinder_episode):
    truth = json.loads((cylinder_episode / "truth.json").read_text())
    present = {o["type"] for o in truth["objects"]}
    absent = absent_types(truth)
    assert absent and not present & set(absent) and "sphere" in absent
    sentences = absent_type_sentences(truth, np.random.default_rng(0), 30)
    assert len(sentences) == 30
    assert {s["type"] for s in sentences} <= set(absent)
    assert all(s["noun"] in s["text"] for s in sentences)
    assert len({s["type"] for s in sentences}) > 2 and len({s["text"] for s in sentences}) > 20


def test_absent_type_sentences_are_refused(cylinder_episode, models):
    truth = json.loads((cylinder_episode / "truth.json").read_text())
    ep = load_episode(cylinder_episode)
    sentences = absent_type_sentences(truth, np.random.default_rng(1), 24)
    for resolver in (LGTAP(models), Exhaustive(models, reuse_perception=True)):
        refused = 0
        for s in sentences:
            out = resolver(s["text"], EpisodeObservation(ep))
            refused += out["object_ids"] == [] and not out["confident"] and "refusal" in out
        assert refused / len(sentences) >= 0.95, resolver.name
