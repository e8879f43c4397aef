"""The one lexicon: the five word lists it replaces, WordNet's open vocabulary, misspellings,
unknown words, and the file's own checks."""

from __future__ import annotations

import statistics
import time

import pytest

from sim_grasp.corrections.task_terms import TYPE_WORDS as TASK_TYPE_WORDS
from vlgrasp.data.synthetic import template
from vlgrasp.data.synthetic.phrasing import HELDOUT, RICH
from vlgrasp.dcg.corpora import referring, upup
from vlgrasp.dcg.words.wordmatch import BASE_FORMS
from vlgrasp.language.lexicon import EDGE_DECAY, build_lexicon
from vlgrasp.lgtap.language import nouns as lgtap_nouns


def symbols(lexicon, word):
    return {r.symbol for r in lexicon.readings(word)}


# -- the five sources ------------------------------------------------------------------------------
@pytest.mark.parametrize("source, mapping", [
    ("sim_grasp task_terms", TASK_TYPE_WORDS),
    ("dcg referring corpus", referring.LEXICON.nouns),
    ("dcg upup corpus", upup.LEXICON.nouns),
    ("synthetic template", {w: t for t, ws in template.NOUNS.items() if t for w in ws}),
    ("synthetic rich grammar", {w: t for t, ws in RICH.nouns.items() if t for w in ws}),
])
def test_every_source_reading_of_a_type_word_is_a_reading_of_the_lexicon(lexicon, source,
                                                                        mapping):
    missing = {w: t for w, t in mapping.items() if f"type:{t}" not in symbols(lexicon, w)}
    assert not missing, f"{source}: the lexicon lacks these readings: {missing}"


def test_block_names_the_cube_and_the_jenga_piece(lexicon):
    readings = lexicon.readings("block")
    assert {r.symbol for r in readings} == {"type:cube", "type:jenga"}
    assert all(r.source == "lexicon" and r.confidence == 1.0 for r in readings)
    # the two sources that disagree are both kept
    assert f"type:{BASE_FORMS['block']}" in symbols(lexicon, "block")
    assert f"type:{referring.LEXICON.nouns['block']}" in symbols(lexicon, "block")
    # a phrase decides: "jenga block" is one token with one reading
    tokens, _, _ = lexicon.normalise("the jenga block")
    assert [(t.text, [r.symbol for r in t.readings]) for t in tokens][-1] == \
        ("jenga block", ["type:jenga"])


def test_lgtap_nouns_plural_and_multi_word_read_as_their_type(lexicon):
    for words, (type_, _) in lgtap_nouns.ENTRIES.items():
        tokens, unknown, _ = lexicon.normalise(" ".join(words))
        want = "generic:object" if type_ == lgtap_nouns.GENERIC else f"type:{type_}"
        assert len(tokens) == 1 and not unknown, (words, tokens)
        assert want in {r.symbol for r in tokens[0].readings}, (words, tokens[0].readings)


def test_rich_grammar_sizes_and_colours(lexicon):
    for size, ws in RICH.sizes.items():
        for w in ws:
            assert symbols(lexicon, w) == {f"size:{size}"}, w
    for color, ws in RICH.colors.items():
        for w in ws:
            assert symbols(lexicon, w) == {f"color:{color}"}, w


def test_verbs_that_sources_read_differently_keep_every_reading(lexicon):
    assert symbols(lexicon, "move") == {"action:place", "action:reach"}
    assert symbols(lexicon, "take") == {"action:grasp", "action:place"}
    assert symbols(lexicon, "pick up") == {"action:grasp"}


# -- WordNet -----------------------------------------------------------------------------------
@pytest.mark.parametrize("word, symbol, relation", [
    ("carton", "type:box", "hypernym"),
    ("orb", "type:sphere", "synonym"),
    ("canister", "type:cylinder", "sister"),
    ("giant", "size:large", "similar"),
    ("closest", "superlative:near", "superlative"),
])
def test_wordnet_places_a_word_outside_the_lexicon(lexicon, word, symbol, relation):
    assert word not in lexicon.words
    readings = lexicon.readings(word)
    best = readings[0]
    assert best.symbol == symbol, readings
    assert best.source in ("wordnet", "inflection")
    assert 0.0 < best.confidence < 1.0
    assert best.path.startswith(f"{symbol} (") and relation in best.path
    assert word in best.path


def test_carton_path_is_reported_as_people_read_it(lexicon):
    _, unknown, report = lexicon.normalise("grab the carton")
    assert not unknown
    assert report == {"carton": "type:box (hypernym: carton → box)"}


def test_heldout_nouns_are_placed_on_their_own_type(lexicon):
    """The generator's held-out grammar names types with words no source lists: every one
    WordNet places lands on the type the grammar means, and most are placed."""
    placed, wrong = 0, {}
    for type_, ws in HELDOUT.nouns.items():
        if type_ is None:
            continue
        for w in ws:
            if " " in w:
                continue
            got = symbols(lexicon, w)
            placed += bool(got)
            if got and f"type:{type_}" not in got:
                wrong[w] = got
    assert not wrong
    assert placed >= 6


def test_confidence_falls_with_the_path_length(lexicon):
    near, far = lexicon.readings("pipe")[0], lexicon.readings("hydrant")[0]
    assert near.symbol == far.symbol == "type:cylinder"
    assert near.path.count("→") < far.path.count("→")
    assert far.confidence < near.confidence
    sister = lexicon.readings("canister")[0]  # two edges, below a one-edge path
    assert sister.confidence < near.confidence == pytest.approx(EDGE_DECAY)


def test_inflections_read_as_the_lexicon_word(lexicon):
    for word, symbol in (("cubes", "type:cube"), ("grabbing", "action:grasp"),
                         ("dominoes", "type:domino")):
        r = lexicon.readings(word)
        assert [x.symbol for x in r] == [symbol] and r[0].confidence == 1.0, (word, r)


# -- misspellings and unknown words ------------------------------------------------------------
@pytest.mark.parametrize("typo, meant, symbol", [
    ("crtae", "crate", "type:box"), ("craet", "crate", "type:box"),
    ("cratte", "crate", "type:box"), ("crat", None, None),
    ("cueb", "cube", "type:cube"), ("rde", "red", "color:red"),
    ("canistr", "canister", "type:cylinder"),
])
def test_misspellings_read_as_the_word_a_few_edits_away(lexicon, typo, meant, symbol):
    readings = lexicon.readings(typo)
    if meant is None:  # 4 letters: only a swap of neighbours is a typo ("crat" is one deletion)
        assert all(r.source != "spelling" or "crate" not in r.path for r in readings)
        return
    assert readings and readings[0].symbol == symbol
    assert readings[0].source == "spelling" and f"{typo} → {meant}" in readings[0].path
    assert readings[0].confidence < (lexicon.readings(meant)[0].confidence)


def test_nonsense_stays_unknown(lexicon):
    assert lexicon.readings("zorble") == []
    tokens, unknown, report = lexicon.normalise("put the zorble on the plate")
    assert unknown == ["zorble"] and report == {"zorble": "unknown"}
    assert [t.known for t in tokens] == [True, True, False, True, True, True]


def test_function_words_are_known_and_name_nothing(lexicon):
    tokens, unknown, report = lexicon.normalise("pick up the cube that is to the left of it")
    assert not unknown and not report
    assert {t.text: bool(t.readings) for t in tokens}["the"] is False


# -- speed ----------------------------------------------------------------------------------------
def test_a_sentence_takes_well_under_a_millisecond_once_loaded(lexicon):
    sentence = "Grab the small red cueb next to the carton, closest to the orb"
    lexicon.normalise(sentence)  # first time: WordNet and spelling searches, then cached
    times = []
    for _ in range(50):
        t0 = time.perf_counter()
        lexicon.normalise(sentence)
        times.append(time.perf_counter() - t0)
    assert statistics.median(times) < 1e-3
    assert set(lexicon.load_seconds) == {"entries", "wordnet", "anchors"}


# -- the file's own checks ------------------------------------------------------------------------
def test_without_a_database_only_the_lexicon_and_its_spellings(lexicon):
    bare = build_lexicon(database=None)
    assert symbols(bare, "block") == {"type:cube", "type:jenga"}
    assert symbols(bare, "cueb") == {"type:cube"}
    assert bare.readings("carton") == []


def test_a_bad_symbol_names_the_file_and_line(tmp_path):
    path = tmp_path / "lex.yaml"
    path.write_text("symbols:\n  type:cube: {}\n  colour:red: {}\nwords:\n  cube: [type:cube]\n")
    with pytest.raises(ValueError, match=r"lex\.yaml:3: symbol 'colour:red'"):
        build_lexicon(path, database=None)


def test_an_anchor_must_be_a_sense_of_the_symbols_own_words(tmp_path, lexicon):
    """Anchors choose senses of the catalogue's words: one that would add a synonym fails."""
    path = tmp_path / "lex.yaml"
    path.write_text("symbols:\n  type:box: {wordnet: [carton.n.02]}\nwords:\n  box: [type:box]\n")
    with pytest.raises(ValueError, match=r"lex\.yaml:2: anchor carton\.n\.02 of type:box"):
        build_lexicon(path, database=lexicon.wordnet)
