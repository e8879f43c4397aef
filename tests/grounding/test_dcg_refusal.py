"""The table-top DCGs refuse what the world does not hold, and misread words lower confidence."""

from __future__ import annotations

import json

import numpy as np
import pytest

from vlgrasp.cli.main import main
from vlgrasp.core.world import save_world
from vlgrasp.dcg.build import REFERRING, build_dcg_grounder, build_upup_grounder
from vlgrasp.dcg.core.corpus import load_corpus
from vlgrasp.dcg.corpora.absent import absent_object_sentences, absent_types, plural
from vlgrasp.dcg.corpora.worlds import default_camera, place_object, table_world
from vlgrasp.dcg.grounder import CONFIDENCE_THRESHOLD
from vlgrasp.dcg.words.wordmatch import reading_probability

pytestmark = pytest.mark.usefixtures("dcg_cache")
CAM = default_camera()
# a yellow box, a red cube and a blue mug: no banana, no duck
TABLE = table_world([
    place_object("obj0", "box", "yellow", "large", (0.45, 0.05), (0.04, 0.075, 0.045), CAM),
    place_object("obj1", "cube", "red", "small", (0.55, -0.08), (0.035,) * 3, CAM),
    place_object("obj2", "mug", "blue", "small", (0.5, 0.12), (0.06, 0.06, 0.08), CAM)], CAM)
THREE_CUBES = table_world([
    place_object(f"obj{i}", "cube", c, "small", (0.4 + 0.08 * i, 0.02 * i), (0.035,) * 3, CAM)
    for i, c in enumerate(("red", "green", "blue"))], CAM)


@pytest.fixture(scope="module")
def grounders(dcg_cache):
    return {"dcg": build_dcg_grounder(), "dcg-upup": build_upup_grounder()}


def assert_refused(answer: dict, sentence: str) -> None:
    assert answer["object_ids"] == [] and answer["confident"] is False, answer
    assert answer["confidence"] < CONFIDENCE_THRESHOLD
    assert answer["refusal"] == sentence


@pytest.mark.parametrize("resolver", ["dcg", "dcg-upup"])
@pytest.mark.parametrize("text", ["the banana", "the red banana", "pick up the bananas"])
def test_ground_refuses_an_object_the_world_does_not_hold(resolver, text, tmp_path, capsys):
    save_world(tmp_path / "w.json", TABLE)
    rc = main(["ground", "--resolver", resolver, "--world", str(tmp_path / "w.json"),
               "--text", text])
    answer = json.loads(capsys.readouterr().out)
    assert rc == 0
    assert_refused(answer, "I do not see a banana here")
    assert answer.get("kind") != "known_perceived"


@pytest.mark.parametrize("resolver", ["dcg", "dcg-upup"])
def test_every_absent_catalogue_type_is_refused(grounders, resolver):
    corpus = load_corpus(REFERRING)
    worlds = [TABLE] + [corpus.worlds[w] for w in sorted(corpus.worlds)[:12]]
    cases = absent_object_sentences(worlds, np.random.default_rng(7), per_world=3)
    assert len(cases) >= 30
    for world, text in cases:
        answer = grounders[resolver].ground(text, world).to_dict()
        assert answer["object_ids"] == [] and not answer["confident"], (text, answer)
        assert answer["refusal"].startswith("I do not see a"), (text, answer)
        assert answer["confidence"] < CONFIDENCE_THRESHOLD


def test_a_type_the_world_holds_is_not_refused(grounders):
    g = grounders["dcg"].ground("the yellow box", TABLE)
    assert g.confident and g.object_ids == ["obj0"] and not g.refusal
    # the presence check reads the scene's own types: this world has a banana
    banana_world = table_world([*TABLE.objects, place_object(
        "obj3", "banana", "yellow", None, (0.6, 0.1), (0.05, 0.18, 0.04), CAM)], CAM)
    assert "see a banana" not in grounders["dcg"].ground("the banana", banana_world).refusal


@pytest.mark.parametrize("resolver", ["dcg", "dcg-upup"])
def test_misread_words_lower_the_confidence_and_never_widen(grounders, resolver):
    g = grounders[resolver]
    clean = g.ground("the red cube", THREE_CUBES)
    assert clean.confident and clean.object_ids == ["obj0"]
    typo = g.ground("teh rde cueb", THREE_CUBES).to_dict()
    assert typo["object_ids"] in ([], ["obj0"]), typo
    assert set(typo.get("best_guess", [])) != {"obj0", "obj1", "obj2"}
    assert typo["confidence"] < clean.confidence
    assert {r["word"] for r in typo["readings"]} >= {"rde", "cueb"}
    one = g.ground("the red cueb", THREE_CUBES).to_dict()
    assert one["confidence"] < clean.confidence
    assert {"word": "cueb", "read_as": "cube", "how": "spelling"}.items() <= \
        one["readings"][0].items()


@pytest.mark.parametrize("text", ["the xqz cube", "teh xqz cueb"])
def test_an_unreadable_modifier_is_named_and_not_confident(grounders, text):
    g = grounders["dcg"].ground(text, THREE_CUBES)
    assert not g.confident and g.object_ids == []
    assert "'xqz'" in g.message and g.extras["readings"][-1]["read_as"] is None


@pytest.mark.parametrize("text, word", [("the zorble", "zorble"), ("the blue flurb", "flurb"),
                                        ("pick up the zorble", "zorble")])
def test_an_invented_noun_never_selects_an_object(grounders, text, word):
    g = grounders["dcg"].ground(text, TABLE)
    assert (g.object_ids, g.confident, g.refusal) == ([], False, f"I do not know {word!r}")
    u = grounders["dcg-upup"].ground(text, TABLE)
    assert u.object_ids == [] and not u.confident and f"{word!r}" in u.refusal
    assert (u.kind, u.action, u.best_guess) == ("unknown_hypothetical", "explore",
                                                ["hyp:unknown"])


def test_absent_object_sentences_name_a_type_the_world_lacks():
    corpus = load_corpus(REFERRING)
    worlds = [corpus.worlds[w] for w in sorted(corpus.worlds)[:20]]
    a = absent_object_sentences(worlds, np.random.default_rng(3))
    b = absent_object_sentences(worlds, np.random.default_rng(3))
    assert a == b and len(a) == 2 * len(worlds)
    from vlgrasp.data.synthetic.expressions import NOUNS
    for world, text in a:
        named = [t for t in absent_types(world)
                 if any(n in text or plural(n) in text for n in NOUNS[t])]
        present = [o.type for o in world.objects if any(n in text for n in NOUNS.get(o.type, ()))]
        assert named and not present, (text, [o.type for o in world.objects])


def test_reading_probability_falls_with_the_edits():
    assert reading_probability("cube", "cube") == 1.0
    assert reading_probability("bule", "blue") == pytest.approx(0.8)
    assert reading_probability("cylnder", "cylinder") > reading_probability("cyldr",
                                                                             "cylinder")
