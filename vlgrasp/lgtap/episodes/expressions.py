"""Referring expressions of an episode, written from a grammar over its `truth.json`.

Each candidate *meaning* (`phrasings`) is answered by `evaluate` over the true histories with
the relations of `relations` — the same functions the NLU's features use — and kept only when
it picks out exactly the number of objects it says (one, or "the two mugs ..."), and does so
both at the relations' own borders and with a margin (`CLEAR_MARGIN`: "was on your left" only
for an object that was well inside the left half and is now well outside it), so that a few
millimetres of perception noise cannot change the answer.

Kinds: ``present`` ("the red cube on the plate"), ``past`` ("the cube that was on your left"),
``event`` ("the two mugs that were used"), ``count`` ("the box that has three cubes"), ``order``
("the mug that was moved last").  The event lag of an expression is the time from the event
that made it true (its last move, the put-down it describes) to the episode's end; its group is
that lag in whole minutes (0-3), as LG-TAP §V.D.  Twelve expressions are chosen, three per group
where the episode allows, varying the kinds.  Each carries a held-out phrasing (`HELDOUT`).
"""

from __future__ import annotations

import os

import numpy as np

from vlgrasp.core.io import atomic_write_json
from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.language.phrasings import HELDOUT, TRAIN, realise

EXPRESSIONS_SCHEMA = "vlgrasp.episode-expressions/1"
CLEAR_MARGIN = 0.05  # m beyond a half's border
LAG_GROUPS = (0, 1, 2, 3)


def histories_from_truth(truth: dict) -> list[rel.History]:
    return [rel.History.from_samples(o["id"], o["type"], o["color"], o["extent"], o["track"])
            for o in truth["objects"]]


def matches(h: rel.History, desc: dict) -> bool:
    return h.type == desc["type"] and (not desc.get("color") or h.color == desc["color"])


def evaluate(meaning: dict, histories, margin: float = 0.0) -> list[str]:
    """The ids of the objects `meaning` picks out in `histories` (in their order)."""
    head = [h for h in histories if matches(h, meaning["head"])]
    lm = meaning.get("landmark") or {}
    regions = [lm["region"]] if "region" in lm else []
    landmarks = [h for h in histories if "type" in lm and matches(h, lm)]
    count = lm.get("count") if meaning["relation"] == "has" else None
    return [h.id for h in head
            if rel.holds(meaning["relation"], h, landmarks, regions, head, count, margin)]


def unique(meaning: dict, histories) -> list[str] | None:
    """The answer when it is exactly `meaning`'s count of objects with and without margin."""
    a = evaluate(meaning, histories)
    b = evaluate(meaning, histories, CLEAR_MARGIN)
    return a if a == b and len(a) == meaning.get("count", 1) else None


def _desc(h: rel.History, with_color: bool) -> dict:
    return {"type": h.type, "color": h.color} if with_color else {"type": h.type}


def candidate_meanings(histories) -> list[tuple[dict, float]]:
    """(meaning, time of the event it refers to) for every phrasing the grammar can make."""
    out = []
    by_id = {h.id: h for h in histories}
    containers = [h for h in histories if h.type in rel.CONTAINERS]
    movables = [h for h in histories if h.type not in rel.CONTAINERS]
    for h in movables:
        m = rel.moves(h)
        if not m:
            continue
        t_last = m[-1][1]
        for col in (False, True):
            d = _desc(h, col)
            out.append(({"kind": "event", "head": d, "relation": "moved"}, t_last))
            out.append(({"kind": "order", "head": d, "relation": "moved_last"}, t_last))
            out.append(({"kind": "order", "head": d, "relation": "moved_first"}, m[0][0]))
            for c in containers:
                for lc in (False, True):
                    lm = _desc(c, lc)
                    if rel.on_at(h, c, float(h.times[-1])):
                        out.append(({"kind": "present", "head": d, "relation": "on",
                                     "landmark": lm}, t_last))
                    elif rel.was_on(h, c):
                        out.append(({"kind": "past", "head": d, "relation": "was_on",
                                     "landmark": lm}, t_last))
            for region in rel.REGIONS:
                if rel.was_in_region(h, region, CLEAR_MARGIN):
                    out.append(({"kind": "past", "head": d, "relation": "was_on",
                                 "landmark": {"region": region}}, t_last))
    moved_groups: dict = {}
    for h in movables:
        if rel.moved(h):
            for col in (False, True):
                key = (h.type, h.color if col else None)
                moved_groups.setdefault(key, []).append(h)
    for (type_, color), group in moved_groups.items():
        if 2 <= len(group) <= 3:
            d = {"type": type_, **({"color": color} if color else {})}
            lag_t = min(rel.last_move_end(g) for g in group)
            out.append(({"kind": "event", "head": d, "relation": "moved", "count": len(group)},
                        lag_t))
    for c in containers:
        inside = [by_id[i] for i in rel.contents(c, movables)]
        for type_ in sorted({o.type for o in inside}):  # sorted: str hashes vary by process
            k = sum(o.type == type_ for o in inside)
            t_last = max((rel.last_move_end(o) or 0.0) for o in inside if o.type == type_)
            for col in (False, True):
                out.append(({"kind": "count", "head": _desc(c, col), "relation": "has",
                             "landmark": {"type": type_, "count": k}}, t_last))
    return out


def lag_group(lag_s: float) -> int:
    return int(min(3, max(0, (lag_s + 30.0) // 60.0)))


def choose_expressions(truth: dict, t_end: float, rng: np.random.Generator,
                       n: int = 12) -> list[dict]:
    """`n` unique-answer expressions spread over the lag groups and kinds."""
    histories = histories_from_truth(truth)
    pool: dict[int, list] = {g: [] for g in LAG_GROUPS}
    seen = set()
    for meaning, t_event in candidate_meanings(histories):
        answer = unique(meaning, histories)
        key = repr(sorted(meaning.items()))
        if answer is None or key in seen:
            continue
        seen.add(key)
        pool[lag_group(t_end - t_event)].append((meaning, answer, t_end - t_event))
    chosen: list = []
    per_group = max(1, n // len(LAG_GROUPS))
    for g in LAG_GROUPS:
        chosen += _varied(pool[g], per_group, rng)
    rest = [c for g in LAG_GROUPS for c in pool[g] if not any(c is x for x in chosen)]
    chosen += _varied(rest, n - len(chosen), rng)
    out = []
    for i, (meaning, answer, lag) in enumerate(chosen[:n]):
        out.append({"id": f"e{i:02d}", "text": realise(meaning, TRAIN, rng),
                    "heldout_text": realise(meaning, HELDOUT, rng), "answer": answer,
                    "kind": meaning["kind"], "lag_s": round(lag, 2),
                    "lag_group": lag_group(lag), "meaning": meaning})
    return out


def _varied(items: list, k: int, rng: np.random.Generator) -> list:
    """Up to `k` of `items`, a different kind each while kinds last (random within a kind)."""
    order = [items[int(i)] for i in rng.permutation(len(items))]
    out, kinds = [], set()
    for item in order:
        if len(out) < k and item[0]["kind"] not in kinds:
            out.append(item)
            kinds.add(item[0]["kind"])
    for item in order:
        if len(out) < k and not any(item is x for x in out):
            out.append(item)
    return out


def write_expressions(path: str | os.PathLike, truth: dict, t_end: float,
                      rng: np.random.Generator, n: int = 12) -> None:
    exprs = choose_expressions(truth, t_end, rng, n)
    atomic_write_json(path, {"schema": EXPRESSIONS_SCHEMA, "time": t_end,
                             "expressions": exprs}, indent=1)
