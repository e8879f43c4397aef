"""The catalogue's words as generators and annotators ask the lexicon for them: the file's order,
words naming several types, type names that are words, the generators' words all in the lexicon,
and no WordNet needed."""

from __future__ import annotations

import subprocess
import sys

import pytest

from vlgrasp.data.synthetic import phrasing, template
from vlgrasp.dcg.corpora import corrections, referring, upup
from vlgrasp.language import catalogue_words as cw
from vlgrasp.language.lexicon import DEFAULT_PATH, load_entries
from vlgrasp.tabletop.catalog import COLORS, TYPES


def test_words_of_a_symbol_follow_the_lexicon_file():
    _, words = load_entries(DEFAULT_PATH)
    for symbol in ("type:mug", "type:jenga", "color:purple", "generic:object"):
        got = cw.words_of(symbol)
        assert got and set(got) == {w for w, names in words.items() if symbol in names}
        order = [w for w in words if w in got]
        assert list(got) == order, symbol


def test_an_unknown_symbol_names_the_lexicon_file():
    with pytest.raises(ValueError, match=r"lexicon\.yaml.*'type:zorble'"):
        cw.words_of("type:zorble")


def test_a_word_naming_two_types_takes_the_callers_first():
    assert cw.types_of("block", TYPES) == ("cube", "jenga")
    assert cw.type_of("block", TYPES) == "cube"
    assert cw.type_of("block", ("jenga", *TYPES)) == "jenga"
    assert cw.type_of("ball", TYPES) == "sphere"  # the baseball is no catalogue type
    assert cw.type_of("ball", ("banana", "baseball")) == "baseball"
    assert cw.type_of("zorble", TYPES) is None


def test_a_type_name_that_is_a_word_stands_for_its_symbol():
    assert cw.type_symbol("mug") == "type:mug"
    assert cw.type_symbol("cup") == "type:mug"  # the corrections worlds' name of the mug
    assert cw.type_symbol(None) == cw.GENERIC
    with pytest.raises(ValueError, match="'zorble'"):
        cw.type_symbol("zorble")
    assert {w for w, t in cw.type_words(("cup",)).items()} == set(cw.words_of("type:mug"))


def test_nouns_by_type_keeps_the_grammars_order_and_every_reading():
    got = cw.nouns_by_type(("teddy bear", "block", "cube", "teddy", "jenga block", "thing"),
                           TYPES)
    assert got == {"cube": ("block", "cube"), "teddy": ("teddy bear", "teddy"),
                   "jenga": ("block", "jenga block"), None: ("thing",)}
    assert list(got) == ["cube", "teddy", "jenga", None]


def test_a_word_the_lexicon_lacks_is_named(tmp_path):
    path = tmp_path / "lexicon.yaml"
    path.write_text("symbols:\n  type:cube: {}\n  generic:object: {}\n"
                    "words:\n  cube: [type:cube]\n")
    with pytest.raises(ValueError, match=r"'block'.*add the word"):
        cw.nouns_by_type(("cube", "block"), ("cube",), path=path)
    assert cw.words_of("type:cube", path=path) == ("cube",)


@pytest.mark.parametrize("source, words, types", [
    ("template grammar", template.NOUN_WORDS, TYPES),
    ("rich grammar", template.NOUN_WORDS + phrasing.RICH_NOUN_WORDS, TYPES),
    ("upup corpus", upup.KNOWN_NOUN_WORDS, upup.KNOWN),
])
def test_every_generator_noun_is_a_lexicon_word_of_its_types(source, words, types):
    missing = [w for w in words if not cw.types_of(w, (*types, None))]
    assert not missing, f"{source}: lexicon.yaml lacks these words: {missing}"


def test_generators_and_annotators_read_their_words_from_the_lexicon():
    for t, nouns in template.NOUNS.items():
        assert all(t in cw.types_of(w, (*TYPES, None)) for w in nouns), t
    assert template.COLORS_WORDS == tuple(cw.words_of(f"color:{c}")[0] for c in COLORS)
    assert phrasing.RICH.colors["purple"] == cw.words_of("color:purple")
    assert referring.LEXICON.nouns["block"] == "jenga"  # "jenga block", read word by word
    assert corrections.LEXICON.nouns["block"] == "cube"
    assert corrections.LEXICON.nouns["ball"] == "baseball"
    assert corrections.LEXICON.nouns["mug"] == "cup"
    assert set(upup.LEXICON.nouns.values()) == set(upup.KNOWN)


def test_the_words_need_no_wordnet():
    # NLTK made unimportable: the YAML alone answers
    code = ("import sys; sys.modules['nltk'] = None\n"
            "from vlgrasp.language.catalogue_words import words_of, type_words\n"
            "from vlgrasp.tabletop.catalog import TYPES\n"
            "assert words_of('type:mug')[:2] == ('mug', 'cup')\n"
            "assert type_words(TYPES)['cup'] == 'mug'\n")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0, run.stderr
