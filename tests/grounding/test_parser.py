"""The PCFG / CKY parser: command structures, unknown words, punctuation, case, bad input."""

from __future__ import annotations

import pytest

from vlgrasp.language.parser import MAX_TOKENS, ParseError, parse, tag_scores, tokenize


def labels(tree) -> list[str]:
    return [n.label for n in tree.phrases()]


def phrase(tree, text: str):
    return next(n for n in tree.phrases() if n.text() == text)


def test_a_command_is_a_verb_phrase_over_its_noun_phrase():
    tree = parse("pick up the red cube")
    assert tree.label == "VP"
    assert [(w, t) for w, t in tree.own_words()] == [("pick", "VB"), ("up", "RP")]
    np_ = phrase(tree, "the red cube")
    assert np_.label == "NP" and np_.own_words() == [("the", "DT"), ("red", "JJ"),
                                                     ("cube", "NN")]


def test_spatial_pp_attaches_to_the_noun_phrase_for_grasp_verbs():
    tree = parse("grasp the cube behind the duck")
    outer = phrase(tree, "the cube behind the duck")
    assert [c.label for c in outer.child_phrases()] == ["NP", "PP"]


def test_placement_verbs_take_their_pp_as_in_003_fig_2():
    tree = parse("move the ball over the box")
    assert [c.label for c in tree.child_phrases()] == ["NP", "PP"]


def test_relational_nouns_keep_of_inside_their_own_np():
    tree = parse("pick up the mug to the right of the box")
    region = phrase(tree, "the right of the box")
    assert region.label == "NP" and region.own_words()[1] == ("right", "NR")
    assert phrase(tree, "the mug to the right of the box").label == "NP"


def test_between_takes_both_landmarks_and_ordinals_take_their_direction():
    tree = parse("grasp the box between the mug and the cylinder")
    pp = phrase(tree, "between the mug and the cylinder")
    assert [c.text() for c in pp.child_phrases()] == ["the mug", "the cylinder"]
    ordinal = phrase(parse("the second cube from the left"), "the second cube from the left")
    assert [c.label for c in ordinal.child_phrases()] == ["NP", "PP"]


@pytest.mark.parametrize("text,unknown", [
    ("pick up the green cordless drill", ["cordless", "drill"]),
    ("grab the traffic safety cone", ["traffic", "safety", "cone"]),
    ("navigate to the fire hydrant", ["fire", "hydrant"]),
    ("go to the zorblax", ["zorblax"]),
])
def test_unknown_words_become_nouns_of_a_noun_phrase(text, unknown):
    tree = parse(text)
    leaf_np = [n for n in tree.phrases() if n.label == "NP" and not n.child_phrases()][-1]
    tags = dict(leaf_np.own_words())
    assert all(tags[w] in ("NN", "NNS", "JJ") for w in unknown)
    assert tags[unknown[-1]] in ("NN", "NNS")


def test_punctuation_and_case_do_not_change_the_tree():
    assert str(parse("PICK UP the Red Cube!!!")) == str(parse("pick up the red cube"))
    assert str(parse("Could you get the ball?")) == str(parse("could you get the ball"))


def test_contractions_and_other_scripts_tokenize():
    assert tokenize("Don't spill it, OK?") == ["do", "not", "spill", "it", "ok"]
    assert tokenize("nimm den Würfel ☺ 日本") == ["nimm", "den", "würfel", "日本"]
    assert parse("nimm den Würfel").label in ("NP", "S", "VP")


def test_unknown_word_tags_follow_suffixes():
    assert max(tag_scores("quickishly"), key=tag_scores("quickishly").get) == "RB"
    assert "NN" in tag_scores("blorp")


def test_ungrammatical_input_still_gets_a_tree_covering_every_word():
    tree = parse("the the cube of and")
    assert tree.label == "S" and tree.start == 0 and tree.end == 5
    assert [leaf.word for leaf in tree.leaves()] == ["the", "the", "cube", "of", "and"]


def test_spans_index_the_tokens():
    tree = parse("Please grasp the cube on the left.")
    for node in tree.phrases():
        assert node.text() == " ".join(tokenize("please grasp the cube on the left")
                                       [node.start:node.end])


def test_bad_input_is_a_clear_parse_error():
    with pytest.raises(ParseError, match="no words"):
        parse("  ?!  ")
    with pytest.raises(ParseError, match="500 words"):
        parse("cube " * 500)
    with pytest.raises(ParseError, match="text"):
        parse(None)
    assert parse("cube " * MAX_TOKENS).end == MAX_TOKENS
