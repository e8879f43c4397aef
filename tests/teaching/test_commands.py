"""Composite actions: definitions, nesting, argument substitution, bad definitions."""

from __future__ import annotations

import pytest

from vlgrasp.teaching.commands import (
    DefinitionError,
    UnknownVerb,
    expand,
    parse_command,
    parse_definition,
)


def _teach(taught: dict, text: str) -> None:
    verb, action = parse_definition(text, taught)
    taught[verb] = action


def _flat(cmd_text: str, taught: dict) -> list[tuple]:
    return [(c.verb, *c.args) for c in expand(parse_command(cmd_text, taught), taught)]


def test_definition_with_pronoun_and_parameter():
    taught = {}
    _teach(taught, "to clear the cube: step 1 pick up the cube, step 2 put it in the box")
    assert taught["clear"]["params"] == ["the cube"]
    assert _flat("clear the sphere", taught) == [("pick_up", "the sphere"),
                                                 ("put_in", "the sphere", "the box")]


def test_nested_composites_substitute_at_every_level():
    taught = {}
    _teach(taught, "to clear the cube: step 1 pick up the cube, step 2 put it in the box")
    _teach(taught, "to tidy up: step 1 clear the cube, step 2 clear the mug")
    _teach(taught, "to clean the table: first tidy up, then push the flurb to the left")
    assert _flat("clean the table", taught) == [
        ("pick_up", "the cube"), ("put_in", "the cube", "the box"),
        ("pick_up", "the mug"), ("put_in", "the mug", "the box"), ("push", "the flurb")]
    assert expand(parse_command("clean the table", taught), taught)[-1].place == "left"


def test_primitive_commands():
    assert parse_command("put the cube on the zorp", {}).to_dict() == {
        "verb": "put_on", "args": ["the cube", "the zorp"]}
    assert parse_command("place the toma on the right", {}).to_dict() == {
        "verb": "place", "args": ["the toma"], "place": "right"}
    assert parse_command("pick the glim up", {}).args == ["the glim"]


def test_taught_verb_overrides_primitive():
    taught = {}
    _teach(taught, "to take the mug: step 1 grasp the mug, step 2 lift it")
    assert parse_command("take the cube", taught).verb == "take"


@pytest.mark.parametrize("text, message", [
    ("to stash the cube: step 1 pick up the cube, step 3 put it in the box", "step 2 is missing"),
    ("to stash the cube: step 1 pick up the cube, step 2 frobnicate it", "step 2: I do not know"),
    ("to stash the cube", "needs its steps"),
    ("to stash the cube: step 1 stash the cube", "itself"),
])
def test_bad_definitions(text, message):
    with pytest.raises(DefinitionError, match=message):
        parse_definition(text, {})


def test_unknown_verb():
    with pytest.raises(UnknownVerb, match="I do not know how to make tea"):
        parse_command("make tea", {})


def test_compound_command_and_pronoun_in_first_step():
    from vlgrasp.teaching.commands import split_commands
    assert split_commands("grab the blick and put it on the left", {}) == [
        "grab the blick", "put it on the left"]
    assert split_commands("put the cube and the mug in the box", {}) == [
        "put the cube and the mug in the box"]
    taught = {}
    _teach(taught, "to pack the blick, first pick it up and then put it in the box")
    assert _flat("pack the wug", taught) == [("pick_up", "the wug"),
                                             ("put_in", "the wug", "the box")]


def test_put_it_down_is_a_place_below_the_hand_and_keeps_the_definition():
    from vlgrasp.teaching.commands import HERE
    assert parse_command("put it down", {}).to_dict() == {"verb": "place", "args": ["it"],
                                                          "place": HERE}
    assert parse_command("set the mug down on the left", {}).place == "left"
    assert parse_command("put the cube down in the box", {}).verb == "put_in"
    taught = {}
    _teach(taught, "to stash the X: step 1 pick up the X, step 2 lift it, step 3 put it down")
    assert [(c.verb, *c.args, c.place) for c in expand(parse_command("stash the cube", taught),
                                                       taught)] == [
        ("pick_up", "the cube", None), ("lift", "the cube", None), ("place", "the cube", HERE)]
    with pytest.raises(ValueError, match="where should I put it"):
        parse_command("put the cube", {})
