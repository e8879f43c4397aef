"""Corrections as people say them, for *training* beside the corrections paper's corpus.

That corpus (`corrections.py`) keeps to a few verbs and adverbs ("go slower", "by the handle").
People name the speed as a thing ("drop the speed", "raise your speed"), say "head", "hold", "get"
for the motion and the grasp, and add "while moving", "for me".  The lists here share no template
with either held-out split (`paraphrase.py`, `heldout_b.py`); the worlds and prior commands are that
corpus's (`corrections.WORLDS`, `CONTEXTS`), and each phrase is annotated by the same `Annotator`
(with the stop and keep-away rules of `safety.SafetyAnnotator`) and checked against the symbols
written here; `SAFETY_SPECS` teach the STOP constraint and the keep-away costs.  The file is
`data/corpora/corrections_people.json`; the paper's leave-one-out protocol stays on its corpus.
"""

from __future__ import annotations

from vlgrasp.dcg.corpora.corrections import (
    _MIDDLE,
    CONTEXTS,
    WORLDS,
    _c,
    build_corpus,
)
from vlgrasp.dcg.corpora.corrections import _RIGHT as _START
from vlgrasp.dcg.corpora.safety import SafetyAnnotator

# The paper's grasp-point worlds hold the grasped object alone, so nothing teaches that "by the
# handle" acts on the prior command's object rather than on a neighbour: these put it among
# others (and not first, and not white as the paper's cup), each with its own prior command.
_LEFT, _RIGHT = (0.5, 0.16), (0.5, -0.16)
PEOPLE_WORLDS = {
    **WORLDS,
    "cup_among": [("obj0", "box", "brown", _RIGHT, (0.12, 0.12, 0.10)),
                  ("obj1", "cup", "red", _MIDDLE, (0.08, 0.11, 0.10)),
                  ("obj2", "apple", "red", _LEFT, (0.07, 0.07, 0.07))],
    "teabox_among": [("obj0", "cup", "blue", _LEFT, (0.08, 0.11, 0.10)),
                     ("obj1", "teabox", "green", _MIDDLE, (0.06, 0.12, 0.08)),
                     ("obj2", "baseball", "white", _RIGHT, (0.07, 0.07, 0.07))],
    # keep-away: the moved object first, the one to keep off beside its path
    "cup_box": [("obj0", "cup", "white", _START, (0.08, 0.11, 0.10)),
                ("obj1", "box", "brown", _MIDDLE, (0.12, 0.12, 0.10))],
    "apple_cup": [("obj0", "apple", "red", _START, (0.07, 0.07, 0.07)),
                  ("obj1", "cup", "blue", _MIDDLE, (0.08, 0.11, 0.10))],
    "cup_cube": [("obj0", "cup", "red", _START, (0.08, 0.11, 0.10)),
                 ("obj1", "cube", "green", _MIDDLE, (0.05, 0.05, 0.05))],
}
PEOPLE_CONTEXTS = {**CONTEXTS, "cup_among": "pick up the cup",
                   "teabox_among": "pick up the teabox", "cup_box": "move the cup to the left",
                   "apple_cup": "move the apple to the left",
                   "cup_cube": "move the cup to the left"}

# Safety (`safety.py`): a stop word in any running motion, and keep-away from a named object.
SAFETY_SPECS = (
    _c("banana", "stop", "stop:hold", "stop", "stop now", "please stop", "halt", "wait")
    + _c("baseball", "stop", "stop:hold", "hold on", "freeze", "stop moving", "pause",
         "wait a second")
    + _c("cup", "stop", "stop:hold", "stop", "halt right there", "wait a moment")
    + _c("apple_box", "stop", "stop:hold", "stop", "hold on please", "freeze", "halt",
         "hold on a second")
    + _c("cup_among", "stop", "stop:hold", "stop moving", "wait", "hold on",
         "wait a second")
    + _c("teabox", "stop", "stop:hold", "stop", "pause", "halt", "stop right there")
    + _c("cup_cube", "stop", "stop:hold", "halt now", "freeze right there")
    + _c("apple_box", "keep_away", "penalty:obj1:around", "avoid the box",
         "stay away from the box", "don't touch the box", "keep clear of the box")
    + _c("baseball_box", "keep_away", "penalty:obj1:around", "keep away from the box",
         "do not touch the box", "avoid the box")
    + _c("cup_box", "keep_away", "penalty:obj1:around", "stay away from the box",
         "avoid the box", "stay clear of the box")
    + _c("apple_cup", "keep_away", "penalty:obj1:around", "avoid the mug",
         "stay away from the cup", "don't touch the mug", "keep away from the mug")
    + _c("cup_cube", "keep_away", "penalty:obj1:around", "avoid the cube",
         "stay away from the cube", "don't touch the block", "keep clear of the cube")
    + _c("cup_among", "keep_away", "penalty:obj0:around", "avoid the box",
         "stay away from the box")
    + _c("cup_among", "keep_away", "penalty:obj2:around", "don't touch the apple")
)

SPECS = (
    _c("banana", "speed_up", "velocity:high", "raise the speed", "boost your speed",
       "speed it up", "move quicker for me")
    + _c("baseball", "speed_up", "velocity:high", "raise your speed",
         "go a lot faster")
    + _c("banana", "slow_down", "velocity:low", "drop the speed",
         "move slowly for me")
    + _c("baseball", "slow_down", "velocity:low", "drop your speed",
         "go much more slowly")
    + _c("cup", "orientation", "orientation:upright", "keep it steady",
         "hold the cup upright")
    + _c("glass", "orientation", "orientation:upright", "keep the glass steady",
         "hold it level")
    + _c("apple_box", "behind", "reward:obj1:back", "head behind the box")
    + _c("baseball_box", "above", "reward:obj1:above", "head over the box")
    # The paper's corpus has no "around": people steer round a landmark as often as over it
    + _c("apple_box", "around", "reward:obj1:around", "head around the box",
         "steer around the box")
    + _c("baseball_box", "around", "reward:obj1:around", "swing around the box")
    + _c("cup_grasp", "handle", "grasp:handle", "get it by the handle")
    + _c("teabox", "top", "grasp:top", "get it from the top")
    + _c("teabox", "side", "grasp:side", "get it from the side")
    + _c("cup_among", "handle", "grasp:handle", "get it by the handle", "by the handle")
    + _c("teabox_among", "side", "grasp:side", "get it from the side", "from the side")
    + _c("teabox_among", "top", "grasp:top", "get it from the top")
)


def generate_corrections_people():
    """The corpus; `ValueError` names a phrasing whose annotation disagrees with its spec."""
    return build_corpus(
        "corrections_people", SPECS + SAFETY_SPECS, "corp",
        "Corrections as people phrase them (speed as a noun, other verbs), in the corrections "
        "paper's worlds with its prior commands, and the safety corrections (stop words, keep away "
        "from an object); training only. Rebuild: "
        "python -m vlgrasp.dcg.corpora --out data/corpora",
        PEOPLE_WORLDS, PEOPLE_CONTEXTS, SafetyAnnotator)
