"""What the temporal resolvers read in a sentence beyond its type and relation: negation ("not
moved"), order over all objects ("the object moved first / last", from the event times), sets
("objects that were moved": all of them) and the catalogue's synonyms ("cup" for the mug) —
each answer scored against the episode's truth."""

from __future__ import annotations

import json

import pytest

from vlgrasp.cli.main import main
from vlgrasp.lgtap.constraints import grammatical
from vlgrasp.lgtap.episodes.expressions import histories_from_truth
from vlgrasp.lgtap.episodes.reader import load_episode
from vlgrasp.lgtap.episodes.scoring import answer_from_output
from vlgrasp.lgtap.language import nouns
from vlgrasp.lgtap.language.graph import HEAD, REL, phrases
from vlgrasp.lgtap.relations import moved

RESOLVERS = ("lgtap", "exhaustive")


def answer(episode, text: str, resolver: str, capsys) -> tuple[dict, list]:
    """The resolver's output and the true ids of its answer."""
    assert main(["ground", "--resolver", resolver, "--episode", str(episode), "--text",
                 text]) == 0
    out = json.loads(capsys.readouterr().out)
    truth = json.loads((episode / "truth.json").read_text())
    return out, answer_from_output(out, truth, load_episode(episode).t_end)


def truth_of(episode) -> dict:
    return json.loads((episode / "truth.json").read_text())


@pytest.mark.parametrize("resolver", RESOLVERS)
@pytest.mark.parametrize("text", ["the cylinder that was not moved",
                                  "the cylinder that wasn't moved"])
def test_negation_answers_the_object_that_was_not_moved(cylinder_episode, models, capsys,
                                                        resolver, text):
    histories = histories_from_truth(truth_of(cylinder_episode))
    still = [h.id for h in histories if h.type == "cylinder" and not moved(h)]
    assert len(still) == 1 and sum(h.type == "cylinder" for h in histories) == 3
    out, got = answer(cylinder_episode, text, resolver, capsys)
    assert got == still and out["satisfied"] and out["confident"]
    assert "∀ γ_o ∈ Γ: ¬moved(o)" in out["constraints"]
    assert out["window"][0] == 0.0  # that it never moved needs the whole history


@pytest.mark.parametrize("resolver", RESOLVERS)
def test_the_object_moved_first_and_last_from_the_event_times(cylinder_episode, models, capsys,
                                                              resolver):
    events = truth_of(cylinder_episode)["events"]
    first = min(events, key=lambda e: e["t_start"])["object"]
    last = max(events, key=lambda e: e["t_end"])["object"]
    assert first != last
    for text, want in (("the object moved first", first), ("the object moved last", last),
                       ("the thing that was moved first", first)):
        out, got = answer(cylinder_episode, text, resolver, capsys)
        assert got == [want] and out["confident"], (text, out)


@pytest.mark.parametrize("resolver", RESOLVERS)
def test_a_plural_without_a_number_answers_every_object_that_fits(cylinder_episode, models,
                                                                  capsys, resolver):
    truth = truth_of(cylinder_episode)
    moved_ids = sorted({e["object"] for e in truth["events"]})
    assert len(moved_ids) >= 3
    out, got = answer(cylinder_episode, "objects that were moved", resolver, capsys)
    assert sorted(got) == moved_ids and out["confident"]
    assert not any(c.startswith("|Γ|") for c in out["constraints"])
    mugs = sorted(o["id"] for o in truth["objects"] if o["type"] == "mug")
    out, got = answer(cylinder_episode, "the cups", resolver, capsys)
    assert sorted(got) == mugs and len(mugs) == 2


@pytest.mark.parametrize("resolver", RESOLVERS)
def test_the_catalogue_words_name_their_type(cylinder_episode, models, capsys, resolver):
    truth = truth_of(cylinder_episode)
    red = [o["id"] for o in truth["objects"] if o["type"] == "mug" and o["color"] == "red"]
    assert len(red) == 1
    out, got = answer(cylinder_episode, "the red cup", resolver, capsys)
    assert got == red and out["confident"]


def test_the_catalogue_nouns_become_their_type_words():
    words = "the teddy bears and a cup on the lego brick next to the thing".split()
    assert nouns.canonical(words) == "the teddies and a mug on the lego next to the object".split()
    assert nouns.said(words)["teddies"] == "teddy bears"
    assert nouns.canonical(["cups", "ball"]) == ["mugs", "sphere"]


def test_negation_and_number_change_the_constraints():
    phs = phrases("the cube that was not moved")
    assert phs[REL].negated and "not" not in phs[REL].words
    assert grammatical({"con:action:moved", "con:count:1"}, phs) == [
        "con:action:not_moved", "con:count:1", "con:span:full"]
    phs = phrases("objects that were moved")
    assert phs[HEAD].generic() and phs[HEAD].plural()
    assert grammatical({"con:action:moved", "con:count:1", "con:type:cube"}, phs) == [
        "con:action:moved", "con:span:full"]
