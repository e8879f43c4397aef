"""The LG-TAP training corpora: one set of utterances, annotated three ways (LG-TAP §V.A).

    python -m vlgrasp.lgtap.language --out data/corpora [--worlds 64] [--seed 0]

writes `lgtap_nlu.json` (with the synthetic history worlds), `lgtap_lgp.json`, `lgtap_gci.json`
— the same utterances, each phrase annotated with its true NLU groundings (objects, regions,
relations), its detectors, or its grounding constraints — and `heldout/lgtap_heldout.json`:
the same meanings said with the held-out phrasings (`phrasings.HELDOUT`), for evaluation only.

The worlds are table-tops simulated at the level of object histories (no rendering: LG-TAP's
corpora were likewise generated in simulation): objects on a grid, containers, and a person
moving objects, with carried samples in between.  Utterances are the expression grammar's
(`expressions.candidate_meanings`, unique-answer checked) with the training phrasings, so the
annotation is the grammar's own meaning, never a lookup by the trained models.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from vlgrasp.core.io import atomic_write_json
from vlgrasp.lgtap import relations as rel
from vlgrasp.lgtap.episodes.expressions import candidate_meanings, evaluate, matches, unique
from vlgrasp.lgtap.episodes.table import CONTAINER_TYPES, MOVABLE_TYPES, SUB_SLOTS
from vlgrasp.lgtap.language.graph import HEAD, LM, REL, phrases
from vlgrasp.lgtap.language.phrasings import HELDOUT, TRAIN, realise
from vlgrasp.tabletop.catalog import COLORS

CORPUS_SCHEMA = "vlgrasp.lgtap-corpus/1"
ANNOTATIONS = ("nlu", "lgp", "gci")
PER_WORLD = 16
TEST_SHARE = 0.2
_MOVE_FAMILY = ("moved", "moved_last", "moved_first")


def synthetic_world(rng: np.random.Generator, wid: str) -> list[rel.History]:
    """A random table-top history: 6-16 objects, 1-3 containers, 3-7 events over 60 s."""
    n_cont = int(rng.integers(1, 4))
    n_obj = int(rng.integers(5, 14))
    cells = [(x, y) for x in np.arange(0.2, 0.81, 0.08) for y in np.arange(-0.32, 0.33, 0.08)]
    order = rng.permutation(len(cells))
    free = [np.array(cells[int(i)]) for i in order]
    objs = []
    for _ in range(n_cont):
        xy = free.pop()
        objs.append({"type": str(rng.choice(CONTAINER_TYPES)), "xy": xy, "ext": 0.14})
    for _ in range(n_obj):
        objs.append({"type": str(rng.choice(MOVABLE_TYPES)), "xy": free.pop(), "ext": 0.04})
    for k, o in enumerate(objs):
        o.update(id=f"{wid}o{k}", color=str(rng.choice(list(COLORS))),
                 samples=[[0.0, *o["xy"], 0.02]], inside=None)
    t = 2.0
    for _ in range(int(rng.integers(3, 8))):
        o = objs[n_cont + int(rng.integers(n_obj))]
        rooms = [c for c in objs[:n_cont]
                 if sum(m["inside"] == c["id"] for m in objs) < len(SUB_SLOTS)]
        if o["inside"] is None and rooms and rng.random() < 0.5:
            c = rooms[int(rng.integers(len(rooms)))]
            used = {m.get("sub") for m in objs if m["inside"] == c["id"]}
            sub = min(set(range(len(SUB_SLOTS))) - used)
            to = c["xy"] + np.asarray(SUB_SLOTS[sub])
            o["inside"], o["sub"] = c["id"], sub
        else:
            to = free.pop(int(rng.integers(len(free))))
            o["inside"], o["sub"] = None, None
        start = np.array(o["samples"][-1][1:3])
        o["samples"].append([round(t, 2), *start, 0.02])
        for s in (0.33, 0.66):
            p = start + s * (to - start)
            o["samples"].append([round(t + 1 + 2 * s, 2), *p, 0.15])
        o["samples"].append([round(t + 4, 2), *to, 0.02])
        t += float(rng.uniform(5.0, 10.0))
    end = max(t, 60.0)
    out = []
    for o in objs:
        o["samples"].append([end, *o["samples"][-1][1:]])
        s = np.asarray(o["samples"], dtype=float)
        out.append(rel.History(o["id"], o["type"], o["color"], np.array([o["ext"]] * 2 + [0.03]),
                               s[:, 0], s[:, 1:4]))
    return out


def world_to_dict(wid: str, histories) -> dict:
    return {"id": wid, "objects": [
        {"id": h.id, "type": h.type, "color": h.color,
         "extent": [round(float(v), 4) for v in h.extent],
         "history": [[round(float(t), 3), *(round(float(v), 4) for v in p)]
                     for t, p in zip(h.times, h.p_world, strict=True)]} for h in histories]}


def world_from_dict(d: dict) -> list[rel.History]:
    return [rel.History.from_samples(o["id"], o["type"], o["color"], o["extent"], o["history"])
            for o in d["objects"]]


def annotate(meaning: dict, answer: list[str], histories) -> dict[str, dict]:
    """The three annotations of one meaning's phrases (role → symbols)."""
    lm = meaning.get("landmark") or {}
    r = meaning["relation"]
    lm_ids = [h.id for h in histories if "type" in lm and matches(h, lm)]
    nlu = {HEAD: [f"obj:{i}" for i in answer], REL: [f"rel:{r}"],
           LM: ([f"region:{lm['region']}"] if "region" in lm else [f"obj:{i}" for i in lm_ids])}
    lgp = {HEAD: [f"det:{meaning['head']['type']}"], REL: [],
           LM: [f"det:{lm['type']}"] if "type" in lm else []}
    gci_rel = (["con:action:moved"] if r in _MOVE_FAMILY else []) + (
        ["con:span:full"] if r == "moved_first" else [])
    gci = {HEAD: [f"con:type:{meaning['head']['type']}",
                  f"con:count:{meaning.get('count', 1)}"], REL: gci_rel, LM: []}
    return {"nlu": nlu, "lgp": lgp, "gci": gci}


def _balanced(found: list, k: int, rng: np.random.Generator) -> list:
    """Up to `k` of `found`, taking the kinds in turn (order meanings are the most common)."""
    by_kind: dict = {}
    for i in rng.permutation(len(found)):
        by_kind.setdefault(found[int(i)][0]["kind"], []).append(found[int(i)])
    out = []
    while len(out) < k and any(by_kind.values()):
        for kind in sorted(by_kind):
            if by_kind[kind] and len(out) < k:
                out.append(by_kind[kind].pop())
    return out


def build_corpora(n_worlds: int, seed: int) -> tuple[dict, dict]:
    """({annotation: corpus dict}, held-out corpus dict)."""
    rng = np.random.default_rng(seed)
    worlds, examples, heldout = [], [], []
    for w in range(n_worlds):
        wid = f"w{w:03d}"
        histories = synthetic_world(rng, wid)
        worlds.append(world_to_dict(wid, histories))
        found = []
        for meaning, _ in candidate_meanings(histories):
            answer = unique(meaning, histories)
            if answer is not None and answer == evaluate(meaning, histories):
                found.append((meaning, answer))
        for meaning, answer in _balanced(found, PER_WORLD, rng):
            ann = annotate(meaning, answer, histories)
            for texts, templates in ((examples, TRAIN), (heldout, HELDOUT)):
                text = realise(meaning, templates, rng)
                phs = phrases(text)
                if ("landmark" in meaning) != (LM in phs):
                    continue  # the phrase graph does not have the meaning's shape
                split = "test" if rng.random() < TEST_SHARE else "train"
                texts.append({"id": f"{wid}u{len(texts)}", "utterance": text, "world": wid,
                              "split": split if templates is TRAIN else "heldout",
                              "kind": meaning["kind"], "annotations": ann})
    corpora = {}
    for a in ANNOTATIONS:
        corpora[a] = {"schema": CORPUS_SCHEMA, "annotation": a,
                      "examples": [{**{k: v for k, v in e.items() if k != "annotations"},
                                    "phrases": e["annotations"][a]} for e in examples]}
    corpora["nlu"]["worlds"] = worlds
    held = {"schema": CORPUS_SCHEMA, "annotation": "all", "examples": heldout}
    return corpora, held


def write_corpora(out: Path, n_worlds: int, seed: int) -> list[Path]:
    corpora, held = build_corpora(n_worlds, seed)
    paths = [atomic_write_json(out / f"lgtap_{a}.json", corpora[a]) for a in ANNOTATIONS]
    paths.append(atomic_write_json(out / "heldout" / "lgtap_heldout.json", held))
    return paths
