"""Grounding constraints (GCI's symbols) and their checker, GCC (LG-TAP §IV).

GCI infers, from the words alone, what a correct answer must look like; GCC checks NLU's
answer against it in the windowed world:

* ``con:type:T``   — every answer object is of type T (LG-TAP's ∃! γ_o | type(o) = T); with
  several (a noun of several readings, "block": cube or jenga) of one of them — the scene
  decides which;
* ``con:count:k``  — |Γ| = k;
* ``con:action:moved`` — every answer object shows a move in the window's history;
* ``con:action:not_moved`` — no answer object shows a move ("the cube that was not moved");
* ``con:span:full``    — the window reaches the start of the history ("moved first" cannot be
  known from a part of it, nor that something never moved).

With no count constraint (a plural without a number) the answer must still be non-empty.
`grammatical` adds what the sentence's grammar says beside GCI's trained symbols: a negated
relation, a plural without a number ("objects that were moved": all of them), a generic head
("the object": any type).  `check` returns a `Check`: whether all hold and a readable line per
constraint.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.language.graph import HEAD, REL


@dataclass(frozen=True)
class Check:
    satisfied: bool
    failed: tuple[str, ...]


def readable(symbols) -> list[str]:
    """"con:count:2" → "|Γ| = 2", ... for the output's `constraints`."""
    out = []
    for s in sorted(symbols):
        _, kind, value = s.split(":", 2)
        action = "¬moved" if value == "not_moved" else value
        out.append({"type": f"∃ γ_o ∈ Γ | type(o) = {value}", "count": f"|Γ| = {value}",
                    "action": f"∀ γ_o ∈ Γ: {action}(o)",
                    "span": "window reaches the history's start"}[kind])
    return out


def grammatical(symbols, phrases: dict) -> list[str]:
    """GCI's `symbols` with the sentence's grammar applied (`phrases`: role → `graph.Phrase`):

    * a negated relation phrase turns ``con:action:moved`` into ``con:action:not_moved`` and
      needs ``con:span:full`` (that a relation never held is known only from the whole history);
    * a plural head without a number word asks for every object that fits: no count, and
      with a relation the whole history (a part of it may hold only some of them);
    * a generic head ("the object", "things") asks for no type."""
    out = set(symbols)
    head, relation = phrases.get(HEAD), phrases.get(REL)
    if relation is not None and relation.negated:
        if "con:action:moved" in out:
            out = (out - {"con:action:moved"}) | {"con:action:not_moved"}
        out.add("con:span:full")
    if head is not None and head.plural() and head.number() is None:
        out = {s for s in out if not s.startswith("con:count:")}
        if relation is not None:  # "all that were moved" is known from the whole history
            out.add("con:span:full")
    if head is not None and head.generic():
        out = {s for s in out if not s.startswith("con:type:")}
    return sorted(out)


def check(constraints, answer_ids, histories_by_id: dict, window: tuple[float, float],
          history_start: float) -> Check:
    """GCC: do the NLU's answer objects satisfy `constraints` in the windowed world?"""
    failed = []
    objs = [histories_by_id[i] for i in answer_ids if i in histories_by_id]
    counts = [int(s.split(":")[2]) for s in constraints if s.startswith("con:count:")]
    if not objs:
        failed.append("Γ is empty")
    for k in counts:
        if len(objs) != k:
            failed.append(f"|Γ| = {len(objs)}, expected {k}")
    types = sorted(s.split(":", 2)[2] for s in constraints if s.startswith("con:type:"))
    if types and any(o.type not in types for o in objs):
        failed.append(f"an answer object is not a {' or a '.join(types)}")
    for s in constraints:
        _, kind, value = s.split(":", 2)
        if kind == "action" and value == "moved" and not all(rel.moved(o) for o in objs):
            failed.append("an answer object shows no move")
        elif kind == "action" and value == "not_moved" and any(rel.moved(o) for o in objs):
            failed.append("an answer object shows a move")
        elif kind == "span" and window[0] > history_start + 1e-6:
            failed.append("the window does not reach the history's start")
    return Check(not failed, tuple(failed))
