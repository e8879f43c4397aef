"""The phrase grammar of table-top commands and corrections: PCFG rules and a POS lexicon.

`RULES` is written as relative weights per left-hand side (the parser normalises them into
probabilities).  Nonterminals: S, VP, NP, PP, SBAR, ADVP, ADJP, and NOM — the nominal core of a
noun phrase ("small red cube"), which the parser splices into its NP so that the adjectives and
nouns become the NP's own words.  Everything else on a right-hand side is a POS tag.

A few tags are finer than the Penn Treebank's because the attachment they decide matters to the
grounder and a context-free grammar cannot see words:

* `NR`  relational nouns (left, front, top, handle, ...): "the left of the box" is one NP with
  its own PP, so "to the left of the box" does not attach "of the box" to the outer NP;
* `INB` "between", whose PP takes both coordinated landmarks ("between the duck and the cube");
* `VBM` verbs of placement and motion (move, put, place, ...), whose PP attaches to the VP ("move
  the ball over the box", Broad et al. Fig. 2), where plain `VB` verbs (pick, grasp, ...) leave the
  PP inside the NP ("grasp the cube behind the duck");
* `OD`  ordinals, whose NP carries the direction PP ("the second cube from the left").
"""

from __future__ import annotations

PHRASE_LABELS = ("S", "VP", "NP", "PP", "SBAR", "ADVP", "ADJP")
TRANSPARENT = ("NOM",)  # spliced into the parent: its words become the parent's own
START = "S"

# (lhs, rhs, relative weight)
RULES: tuple[tuple[str, tuple[str, ...], float], ...] = (
    ("S", ("VP",), 40), ("S", ("NP",), 20), ("S", ("PP",), 8), ("S", ("ADVP",), 5),
    ("S", ("ADJP",), 2), ("S", ("MD", "PRP", "VP"), 6), ("S", ("PRP", "VP"), 3),
    ("S", ("VP", "CC", "VP"), 2), ("S", ("S", "S"), 0.5), ("S", ("RB", "S"), 2),
    ("VP", ("VB", "NP"), 22), ("VP", ("VB", "RP", "NP"), 10), ("VP", ("VB", "NP", "RP"), 5),
    ("VP", ("VB", "PRP", "NP"), 4), ("VP", ("VB", "PP"), 8), ("VP", ("VB", "ADVP"), 5),
    ("VP", ("VB", "RP"), 4), ("VP", ("VB",), 3), ("VP", ("VB", "NP", "ADVP"), 3),
    ("VP", ("VB", "NP", "ADJP"), 3), ("VP", ("VB", "ADJP"), 2), ("VP", ("RB", "VP"), 5),
    ("VP", ("VP", "RB"), 3), ("VP", ("VP", "ADVP"), 3), ("VP", ("VB", "RB", "VP"), 3),
    ("VP", ("VB", "TO", "VP"), 1), ("VP", ("VB", "RP", "PP"), 1), ("VP", ("VP", "PP"), 0.5),
    ("VP", ("VB", "PRP", "PP"), 3), ("VP", ("VB", "PRP", "RP", "PP"), 2),
    ("VP", ("VB", "PRP", "RP"), 3), ("VP", ("VBM", "PRP", "PP"), 3),
    ("VP", ("VBM", "NP", "PP"), 10), ("VP", ("VBM", "NP"), 8), ("VP", ("VBM", "PP"), 8),
    ("VP", ("VBM", "NP", "RP", "PP"), 1), ("VP", ("VBM", "RP", "NP", "PP"), 1),
    ("VP", ("VBM", "ADVP"), 4), ("VP", ("VBM", "RP"), 2), ("VP", ("VBM",), 2),
    ("VP", ("VBM", "NP", "ADVP"), 2), ("VP", ("VBM", "ADVP", "PP"), 1),
    ("NP", ("DT", "NOM"), 40), ("NP", ("NOM",), 10), ("NP", ("PRP",), 5),
    ("NP", ("NP", "PP"), 15), ("NP", ("NP", "CC", "NP"), 5), ("NP", ("NP", "SBAR"), 3),
    ("NP", ("DT", "OD", "NP", "PP"), 6), ("NP", ("DT", "OD", "NOM"), 2),
    ("NP", ("DT", "NR", "PP"), 5), ("NP", ("DT", "NR"), 5), ("NP", ("NR", "PP"), 3),
    ("NP", ("NR",), 2), ("NP", ("DT", "JJ", "NR"), 1), ("NP", ("DT", "JJS"), 1),
    ("NOM", ("NN",), 45), ("NOM", ("NNS",), 10), ("NOM", ("JJ", "NOM"), 20),
    ("NOM", ("JJS", "NOM"), 3), ("NOM", ("NN", "NOM"), 12), ("NOM", ("CD", "NOM"), 1),
    ("NOM", ("VBG", "NOM"), 1), ("NOM", ("JJ",), 1),
    ("NOM", ("NN", "NR"), 2),
    ("PP", ("IN", "NP"), 60), ("PP", ("TO", "NP"), 12), ("PP", ("JJ", "TO", "NP"), 4),
    ("PP", ("RB", "TO", "NP"), 2), ("PP", ("JJ", "IN", "NP"), 10), ("PP", ("NR", "IN", "NP"), 6),
    ("PP", ("JJS", "TO", "NP"), 2), ("PP", ("IN", "IN", "NP"), 2), ("PP", ("RB", "PP"), 2),
    ("PP", ("INB", "NP", "CC", "NP"), 8), ("PP", ("INB", "NP"), 2), ("PP", ("IN", "PP"), 1),
    ("PP", ("RP", "NP"), 1), ("PP", ("IN",), 0.5),
    ("SBAR", ("WDT", "VBZ", "PP"), 50), ("SBAR", ("WDT", "PP"), 15),
    ("SBAR", ("WDT", "VBZ", "ADJP"), 10), ("SBAR", ("WDT", "VBZ", "NP"), 5),
    ("ADVP", ("RB",), 45), ("ADVP", ("RBR",), 20), ("ADVP", ("RB", "RB"), 5),
    ("ADVP", ("RB", "RBR"), 5), ("ADVP", ("RB", "ADVP"), 3), ("ADVP", ("NP", "RBR"), 3),
    ("ADVP", ("ADVP", "PP"), 3), ("ADVP", ("RBR", "PP"), 2),
    ("ADJP", ("JJ",), 60), ("ADJP", ("RB", "JJ"), 15), ("ADJP", ("JJ", "PP"), 3),
    ("ADJP", ("JJS", "PP"), 5),
)


def _tags(tag_weights: str) -> dict[str, float]:
    """"NN:3 JJ" → {"NN": 3.0, "JJ": 1.0}."""
    out = {}
    for item in tag_weights.split():
        tag, _, weight = item.partition(":")
        out[tag] = float(weight) if weight else 1.0
    return out


def _words(spec: str) -> dict[str, dict[str, float]]:
    """Lexicon lines "tags | word word ..." → {word: {tag: weight}} (later lines merge)."""
    out: dict[str, dict[str, float]] = {}
    for line in spec.strip().splitlines():
        tags, _, words = line.partition("|")
        for word in words.split():
            out.setdefault(word, {}).update(_tags(tags))
    return out


# Nouns of the scene itself and of motion, not of objects on the table: always "there", so a
# sentence that names them ("left of the table", "nearest the robot") is never refused for them.
SCENE_NOUN_SPEC = """
NN | table robot arm gripper hand way path trajectory speed rate motion
NN | contents water liquid spilling spill bit
"""
SCENE_NOUNS = frozenset(_words(SCENE_NOUN_SPEC))

# POS lexicon: a word's tags with relative weights (the parser normalises per word).
LEXICON = _words("""
DT | the a an this these those any some each every your my our
DT:3 WDT | that
WDT | which
PRP | it me you them him her us i
MD | could would can will should might must may
VB | pick grasp grab take get hand give bring fetch lift hold keep avoid find try use
VB | reach raise select choose show touch stop do grip seize collect pass stay approach help
VB | want need slow speed turn rotate tilt spill tip watch be
VB:4 VBM | go
VBM | move put place set carry drop lower navigate drive travel head come transport
VBM | shift slide push pull deliver
VB:3 NN | hand
RP:3 IN:2 | up down
RP:2 RB | away off out
RP IN:4 | over around
IN | of on in at from by with beside behind above under below into onto
IN | without opposite across through toward towards along past like underneath beneath for
IN:4 JJ | near
INB | between among
TO | to
CC | and or but then
RB | please slowly quickly carefully gently not never again very more less too just now
RB | also instead so really kindly fast slow rather quite little
RBR | faster slower quicker closer further farther higher lower
JJ | red green blue yellow orange purple white black grey gray pink brown
JJ | small large big little tiny huge mini
JJ | slow fast quick upright level straight other same close far full empty careful steady
JJ | flat vertical horizontal tall short wooden plastic rubber
JJ:2 NR:3 RB | left right
NR:3 JJ RB:2 | back front
NR:3 JJ | middle center centre top bottom side rear edge corner
NR | handle
JJS | leftmost rightmost frontmost backmost nearest closest farthest furthest
JJS | biggest smallest largest highest lowest
OD | first second third fourth fifth last
JJ:3 RB | next
NN | cube box cylinder sphere ball mug cup duck teddy bear lego brick jenga block domino
NN | object thing one item piece toy can bottle glass banana apple baseball teabox tea
NN | wine container
NNS | cubes boxes cylinders spheres balls mugs cups ducks bears blocks bricks dominoes
NNS | objects things items ones pieces toys
VBZ | is are was be
CD | two three four five
""")
for _word, _tags_of in _words(SCENE_NOUN_SPEC).items():  # after the lines they followed
    LEXICON.setdefault(_word, {}).update(_tags_of)

