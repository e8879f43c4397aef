"""The held-out phrasing grammar shares nothing with the training grammar and keeps the Ref."""

from __future__ import annotations

import itertools
import re

import numpy as np
import pytest

from vlgrasp.data.synthetic import expressions as training
from vlgrasp.data.synthetic import heldout_phrasing as heldout
from vlgrasp.data.synthetic.catalog import TYPES
from vlgrasp.grounding.semantics import DIRECTIONS, PLACES, Ref


def all_refs() -> list[Ref]:
    """Every kind of description the trials can ask for, over the whole vocabulary."""
    lm_a, lm_b = Ref(type="duck"), Ref(type="mug", color="blue")
    refs = []
    for i, noun in enumerate([*TYPES, None]):
        color = training.COLORS_WORDS[i % len(training.COLORS_WORDS)]
        size = ("small", "large", None)[i % 3]
        refs += [Ref(type=noun), Ref(type=noun, color=color),
                 Ref(type=noun, size=size, color=color)]
        refs += [Ref(type=noun, color=color, place=p) for p in PLACES]
        refs += [Ref(type=noun, size=size, ordinal=(k, d))
                 for k, d in itertools.product((1, 2, 3), DIRECTIONS)]
        refs += [Ref(type=noun, color=color, relation=r, landmarks=(lm_a,))
                 for r in training.RELATION_WORDS]
        refs.append(Ref(type=noun, relation="between", landmarks=(lm_a, lm_b)))
    return refs


def sentences(n_each: int = 6):
    rng = np.random.default_rng(0)
    for ref in all_refs():
        for _ in range(n_each):
            yield ref, heldout.heldout_command(ref, rng)


def words(texts) -> set[str]:
    return {w for t in texts for w in re.findall(r"[a-z]+", t.replace("{np}", " "))}


def test_no_template_verb_place_or_relation_phrase_is_shared():
    assert not set(heldout.COMMAND_TEMPLATES) & set(training.COMMANDS)
    training_verbs = words(training.COMMANDS) - {"me", "you", "up", "could"}
    assert not set(heldout.VERBS) & training_verbs
    assert not words(heldout.COMMAND_TEMPLATES) & training_verbs
    training_places = {p for ps in training.PLACE_WORDS.values() for p in ps}
    heldout_places = {p for ps in heldout.PLACE_PHRASES.values() for p in ps}
    assert not training_places & heldout_places
    training_relations = {p for ps in training.RELATION_WORDS.values() for p in ps}
    heldout_relations = {p for ps in heldout.RELATION_PHRASES.values() for p in ps}
    assert not training_relations & heldout_relations


def test_the_training_grammar_cannot_read_any_held_out_sentence():
    count = 0
    for _, text in sentences():
        with pytest.raises(ValueError):
            training.parse(training.normalize(text))
        count += 1
    assert count > 500


def test_every_word_of_the_ref_is_said():
    for ref, text in sentences():
        low = text.lower()
        assert any(verb in low for verb in heldout.VERBS), text
        if ref.color:
            assert ref.color in low, text
        if ref.size:
            assert any(w in low.split() for w in heldout.SIZE_WORDS[ref.size]), text
        nouns = (*heldout.NOUN_SYNONYMS[ref.type], heldout.CATALOGUE_NOUNS[ref.type])
        assert any(n in low for n in nouns), text
        if ref.place:
            assert any(p in low for p in heldout.PLACE_PHRASES[ref.place]), text
        if ref.ordinal:
            k, direction = ref.ordinal
            assert heldout.ORDINAL_WORDS[k - 1] in low and f"from the {direction}" in low
        if ref.relation and ref.relation != "between":
            assert any(p in low for p in heldout.RELATION_PHRASES[ref.relation]), text
        assert text[0].isupper()


def test_the_same_stream_gives_the_same_sentence():
    ref = Ref(type="cube", color="red", place="left")
    a = heldout.heldout_command(ref, np.random.default_rng(3))
    b = heldout.heldout_command(ref, np.random.default_rng(3))
    assert a == b
