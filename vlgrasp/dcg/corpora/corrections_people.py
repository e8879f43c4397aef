"""Corrections as people say them, for *training* beside the corrections paper's corpus.

That corpus (`corrections.py`) keeps to a few verbs and adverbs ("go slower", "by the handle").
People name the speed as a thing ("drop the speed", "raise your speed"), say "head", "hold", "get"
for the motion and the grasp, and add "while moving", "for me".  The lists here share no template
with either held-out split (`paraphrase.py`, `heldout_b.py`); the worlds and prior commands are that
corpus's (`corrections.WORLDS`, `CONTEXTS`), and each phrase is annotated by the same `Annotator`
and checked against the symbols written here.  The file is `data/corpora/corrections_people.json`;
the paper's leave-one-out protocol stays on its corpus.
"""

from __future__ import annotations

from vlgrasp.dcg.corpora.corrections import _MIDDLE, CONTEXTS, WORLDS, _c, build_corpus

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
}
PEOPLE_CONTEXTS = {**CONTEXTS, "cup_among": "pick up the cup",
                   "teabox_among": "pick up the teabox"}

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
        "corrections_people", SPECS, "corp",
        "Corrections as people phrase them (speed as a noun, other verbs), in the corrections "
        "paper's worlds with its prior commands; training only. Rebuild: "
        "python -m vlgrasp.dcg.corpora --out data/corpora",
        PEOPLE_WORLDS, PEOPLE_CONTEXTS)
