"""The corrections DCG: each dimension of the corrections Table 1 grounds to its planner symbol."""

from __future__ import annotations

import pytest

from vlgrasp.dcg.build import build_corrections_grounder
from vlgrasp.dcg.core import symbols as sym
from vlgrasp.dcg.corpora.corrections import CONTEXTS, build_worlds
from vlgrasp.dcg.corrections import merge

WORLDS = build_worlds()


pytestmark = pytest.mark.usefixtures("dcg_cache")


@pytest.fixture(scope="module")
def grounder(dcg_cache):
    return build_corrections_grounder()


# (world, correction, expected symbol) — one per Table 1 dimension and direction
TABLE_1 = [
    ("banana", "go faster", sym.constraint("velocity", "high", "obj0")),
    ("baseball", "slow down", sym.constraint("velocity", "low", "obj0")),
    ("cup", "do not spill it", sym.constraint("orientation", "upright", "obj0")),
    ("apple_box", "go behind the box", sym.cost("reward", "obj1", "back")),
    ("baseball_box", "go over the box", sym.cost("reward", "obj1", "above")),
    ("cup_grasp", "by the handle", sym.goal("grasp", "obj0", "handle")),
    ("cup_grasp", "grab it from the side opposite the handle",
     sym.goal("grasp", "obj0", "opposite_handle")),
    ("teabox", "from the top", sym.goal("grasp", "obj0", "top")),
    ("teabox", "grab it from the side", sym.goal("grasp", "obj0", "side")),
]


@pytest.mark.parametrize("world,text,expected", TABLE_1, ids=[t for _, t, _ in TABLE_1])
def test_each_table_1_dimension_grounds_to_its_symbol(grounder, world, text, expected):
    out = grounder.correct(CONTEXTS[world], text, WORLDS[world])
    assert out.confident, out.to_dict()
    assert out.symbols == [expected]


def test_the_context_command_grounds_to_its_goal(grounder):
    assert grounder.context_symbols("pick up the cup", WORLDS["cup_grasp"]) == (
        sym.goal("grasp", "obj0"),)
    assert grounder.context_symbols("move the banana to the left", WORLDS["banana"]) == (
        sym.goal("place", "obj0", "left"),)


def test_negation_turns_the_reward_into_a_penalty(grounder):
    out = grounder.correct(CONTEXTS["apple_box"], "do not go over the box", WORLDS["apple_box"])
    assert out.symbols == [sym.cost("penalty", "obj1", "above")]


def test_merge_replaces_goals_and_constraints_and_keeps_costs():
    ctx = [sym.goal("grasp", "cup"), sym.constraint("velocity", "low", "cup")]
    merged = merge(ctx, [sym.goal("grasp", "cup", "handle"),
                         sym.constraint("velocity", "high", "cup"),
                         sym.cost("reward", "box", "above")])
    assert merged == [sym.goal("grasp", "cup", "handle"), sym.constraint("velocity", "high", "cup"),
                      sym.cost("reward", "box", "above")]


def test_an_unrelated_utterance_changes_nothing_and_says_so(grounder):
    out = grounder.correct("pick up the cup", "zorp blick frumious", WORLDS["cup_grasp"])
    assert out.symbols == [] and out.merged == [sym.goal("grasp", "obj0")]
    assert out.message
