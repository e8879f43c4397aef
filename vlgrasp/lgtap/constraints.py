"""Grounding constraints (GCI's symbols) and their checker, GCC (LG-TAP §IV).

GCI infers, from the words alone, what a correct answer must look like; GCC checks NLU's
answer against it in the windowed world:

* ``con:type:T``   — every answer object is of type T (LG-TAP's ∃! γ_o | type(o) = T);
* ``con:count:k``  — |Γ| = k;
* ``con:action:moved`` — every answer object shows a move in the window's history;
* ``con:span:full``    — the window reaches the start of the history ("moved first" cannot be
  known from a part of it).

With no count constraint (a plural without a number) the answer must still be non-empty.
`check` returns a `Check`: whether all hold and a readable line per constraint.
"""

from __future__ import annotations

from dataclasses import dataclass

from vlgrasp.lgtap import relations as rel


@dataclass(frozen=True)
class Check:
    satisfied: bool
    failed: tuple[str, ...]


def readable(symbols) -> list[str]:
    """"con:count:2" → "|Γ| = 2", ... for the output's `constraints`."""
    out = []
    for s in sorted(symbols):
        _, kind, value = s.split(":", 2)
        out.append({"type": f"∃ γ_o ∈ Γ | type(o) = {value}", "count": f"|Γ| = {value}",
                    "action": f"∀ γ_o ∈ Γ: {value}(o)",
                    "span": "window reaches the history's start"}[kind])
    return out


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
    for s in constraints:
        _, kind, value = s.split(":", 2)
        if kind == "type" and any(o.type != value for o in objs):
            failed.append(f"an answer object is not a {value}")
        elif kind == "action" and value == "moved" and not all(rel.moved(o) for o in objs):
            failed.append("an answer object shows no move")
        elif kind == "span" and window[0] > history_start + 1e-6:
            failed.append("the window does not reach the history's start")
    return Check(not failed, tuple(failed))
