"""A line of the dialogue → a teaching act with its words (`read_line`).

Which act a line is comes from the learnt `acts.ActClassifier`.  The act's words are read by
the rules below, written by hand and independent of any test phrasing:

* *content words* are the line's words minus `FUNCTION` words (determiners, pronouns,
  copulas, question words, the vocabulary of naming and classing: "called", "kind", "type");
* naming: the name is the last content word ("that one is called a flurb" → flurb);
* a category statement or yes/no question: the first content word is the thing, the last its
  category ("the flurb is a kind of tool", "is the swan a bird?");
* "what kind of thing is X": the last content word;
* "which is a C, the A or the B": the first content word is what is looked for, the others the
  candidates;
* missing object: the clause that lists what there is, minus the clause that says what is
  seen (or, when there is none, minus what is recognised in the scene);
* forget: the last content word, or the verb after "how to";
* definitions and commands: `commands.parse_definition` / `commands.parse_command`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from vlgrasp.teaching.acts import ActClassifier

FUNCTION = frozenset("""
a an the this that these those it its it's one ones thing things object objects item items piece
stuff i me my we us our you your he she they them their his her here there now just also
is are was were be been being am 's do does did can could would will should may might must
called named call name names calls naming known know knows remember learn teach tell say show
see seen sees look looking looks visible only find finds found point pointing points locate
kind kinds sort sorts type types class classes category categories group groups family member
members part counts count counted classed belong belongs belonging consider considered
what which who whom whose where how why whether if or and nor but not no yes true false
of to in on at by for with from as into onto about over under than then so all every each
any some other another table missing absent gone lacking not here's there's what's that's
should have has had put down up cannot can't don't forget unlearn erase delete word
idea please kindly hey okay ok well right am showing shown show showed pointed holding hold
holds giving present presenting placed
""".split())
_CLAUSE = re.compile(r"[;:.?!]+|\s+-\s+")
_WORD = re.compile(r"[a-z][a-z0-9'-]*")
_SEEING = frozenset({"see", "seen", "sees", "visible", "only", "notice", "spot"})


def words_of(text: str) -> list[str]:
    text = text.lower().replace("’", "'")
    return [w.removesuffix("'s") for w in _WORD.findall(text)]


def content_words(text: str) -> list[str]:
    """The line's words that are not `FUNCTION` words, in order."""
    return [w for w in words_of(text) if w not in FUNCTION]


def lemma(word: str) -> str:
    """A crude singular: what a plural of a taught word is compared as (rules)."""
    if len(word) > 4 and word.endswith("ies"):
        return word[:-3] + "y"
    if len(word) > 4 and word.endswith(("ches", "shes", "xes", "sses")):
        return word[:-2]
    if len(word) > 3 and word.endswith("s") and not word.endswith("ss"):
        return word[:-1]
    return word


@dataclass
class Act:
    """A read line: its act, the learnt classifier's probability, and the act's words."""

    kind: str
    text: str
    confidence: float
    words: list[str] = field(default_factory=list)
    expected: list[str] = field(default_factory=list)  # missing task: what there is
    seen: list[str] | None = None  # missing task: what is said to be seen (None: perceive)


def read_line(text: str, classifier: ActClassifier, pointed: bool = False) -> Act:
    """The act of `text` (said with a point when `pointed`); `ValueError` for an empty
    line."""
    if not isinstance(text, str) or not text.strip():
        raise ValueError("empty line: say something (\"this is a flurb\", \"what is this?\")")
    kind, p = classifier.classify(text.strip(), pointed)
    act = Act(kind, text.strip(), p, content_words(text))
    if kind == "missing":
        _read_missing(act)
    return act


_LISTED = re.compile(r"\b(?:a|an|the|one)\s+(.+?)(?=\s*(?:,|;|\band\b|\bor\b|$))")


def listed(clause: str) -> list[str]:
    """The things a clause lists ("a swan, a cube and a mug" → swan, cube, mug): the last
    content word after each determiner; the clause's content words when it has none."""
    out = []
    for m in _LISTED.finditer(clause.lower()):
        words = content_words(m.group(1))
        if words and words[-1] not in out:
            out.append(words[-1])
    return out or content_words(clause)


def _read_missing(act: Act) -> None:
    clauses = [c for c in _CLAUSE.split(act.text.lower()) if content_words(c)]
    if not clauses:
        return
    seen_clauses = [c for c in clauses[1:] if _SEEING & set(words_of(c))]
    act.expected = listed(clauses[0]) if (seen_clauses or len(clauses) > 1) else \
        listed(act.text)
    if seen_clauses:
        act.seen = listed(seen_clauses[0])
