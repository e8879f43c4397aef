"""The teaching paper's Table 1 at run time: teach novel objects, then ask ~750 held-out
phrases of tasks 1–3; recognition against the number of taught views; taught composites
executed on the Panda.

    python benchmarks/teaching_study.py [--appearance runs/appearance/appearance.pt]
                                        [--sets 2] [--scenes 20] [--quick]

Perception (per set, `--sets` sets of 10 objects of the novel split's shapes the appearance
network never saw): each object gets a made-up name and a category; half are taught directly
("this is a …", pointed, in 3 layouts), half are first asked about ("what is this?" →
expected "I do not know this"), then taught the same way, then asked again in a new layout
(the self-correction count).  Then the phrases: task 1 (what is this, pointed, in new layouts
with new viewpoints; untaught novel distractors must get "I do not know this"), task 2
(yes/no category questions, what kind of thing, which is a C among two), task 3 (missing
object, said or perceived).  The phrasings below are written for this study and are not in
``data/corpora/teaching.json``.  Recognition: 1, 2, 3 and 5 taught views against new views.
Manipulation: `--scenes` seeded scenes of 3 catalogue objects and the tray; the 3 objects are
named by teaching, "to stow the X: step 1 pick up the X, step 2 put it in the box" and
"to tidy up: step 1 stow the A, step 2 stow the B, step 3 stow the C" are taught, then
"tidy up" runs on the simulated Panda.  Writes benchmarks/results/teaching_study.json.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from machine import write_result

from vlgrasp.data.synthetic.generate import _client
from vlgrasp.tabletop.scene import TableScene
from vlgrasp.teaching.appearance.network import load_embedder
from vlgrasp.teaching.appearance.recognition import Scene
from vlgrasp.teaching.appearance.views import novel_specs, render_group, render_views
from vlgrasp.teaching.build import build_teaching_session

NAMES = ("glorp", "vint", "mosk", "trabe", "quell", "zib", "frannel", "pock", "yemble",
         "dravit", "slune", "ombra", "kesh", "tullo", "brisk", "wendle", "carro", "fipp",
         "nolt", "gastro")
CATEGORIES = ("tool", "toy", "fruit", "animal", "vehicle")
ASK = ("what's this thing?", "tell me the name of this one", "do you recognise this?",
       "which object am i showing you?", "what do we call this object?",
       "name the thing i am pointing at")
YES_NO = ("is a {x} a kind of {c}?", "would you call the {x} a {c}?",
          "is the {x} some sort of {c}?", "is the {x} a {c}?")
KIND = ("what sort of thing is the {x}?", "what is the {x} a type of?",
        "to which category does the {x} belong?", "what kind of object is a {x}?")
WHICH = ("which one is a {c}: the {a} or the {b}?", "of the {a} and the {b}, which is the {c}?",
         "which is the {c}, the {a} or the {b}?")
MISSING_SAID = (
    "there are a {a}, a {b} and a {c}; you can only see the {b} and the {c}; which one is "
    "missing?",
    "on the table were a {a}, a {b} and a {c}. now you see the {b} and the {c}. which is gone?")
MISSING_SEEN = ("i placed a {a}, a {b} and a {c} here; which of them is not there?",
                "there should be a {a}, a {b} and a {c}; which one can you not see?")


def _layout(table, specs, rng):
    rgb, depth, world, pairs = render_group(table, specs, rng)
    return Scene(rgb, depth, world), {k: o.id for o, k in pairs}


def perception_set(table, emb, set_index: int, seed: int, phrases_per_set: int, rng) -> dict:
    """One set of 10 taught objects: the teaching protocol and the three tasks."""
    specs = novel_specs(rng, 14)
    taught, distractors = specs[:10], specs[10:]
    names = NAMES[10 * (set_index % 2):10 * (set_index % 2) + 10]
    cats = {n: CATEGORIES[i % len(CATEGORIES)] for i, n in enumerate(names)}
    s = build_teaching_session(Path(tempfile.mkdtemp()) / "memory.json", None, embedder=emb)
    groups = [list(range(0, 5)), list(range(5, 10))]
    corrections, first_unknown = 0, 0
    asked_first, asked = set(range(5, 10)), set()
    for _ in range(3):  # three taught views: three layouts
        for g in groups:
            scene, ids = _layout(table, [taught[i] for i in g], rng)
            s.set_scene(scene)
            for k, i in enumerate(g):
                if k not in ids:
                    continue
                if i in asked_first and i not in asked:
                    asked.add(i)
                    first_unknown += s.say("what is this?", ids[k])["reply"] == \
                        "I do not know this"
                s.say(f"this is a {names[i]}", ids[k])
    for i in sorted(asked_first):  # asked again after the explanation, in a new layout
        scene, ids = _layout(table, [taught[i], distractors[i % 4]], rng)
        s.set_scene(scene)
        if 0 in ids:
            corrections += s.say("what is this?", ids[0])["reply"].startswith(f"a {names[i]}")
    for n in names:
        s.say(f"a {n} is a {cats[n]}")
    results = {"task1": [], "task2": [], "task3": []}
    failures = []

    def score(task: str, phrase: str, got: str, ok: bool) -> None:
        results[task].append(bool(ok))
        if not ok:
            failures.append({"task": task, "say": phrase, "reply": got})

    per_task = phrases_per_set // 3
    while len(results["task1"]) < per_task:  # task 1: pointed, new layouts and viewpoints
        pick = list(rng.choice(10, size=3, replace=False))
        d = int(rng.integers(4))
        scene, ids = _layout(table, [taught[i] for i in pick] + [distractors[d]], rng)
        s.set_scene(scene)
        for k in range(4):
            if k in ids:
                want = f"a {names[pick[k]]}" if k < 3 else "I do not know this"
                q = str(rng.choice(ASK))
                got = s.say(q, ids[k])["reply"]
                score("task1", f"{q} (want {want})", got, got.startswith(want))
    while len(results["task2"]) < per_task:
        x, y = (names[int(i)] for i in rng.choice(10, size=2, replace=False))
        form = int(rng.integers(3))
        if form == 0:
            c = cats[x] if rng.random() < 0.5 else str(rng.choice(
                [c for c in CATEGORIES if c != cats[x]]))
            q = str(rng.choice(YES_NO)).format(x=x, c=c)
            got = s.say(q)["reply"]
            score("task2", q, got, got.startswith("yes" if c == cats[x] else "no"))
        elif form == 1:
            q = str(rng.choice(KIND)).format(x=x)
            got = s.say(q)["reply"]
            score("task2", q, got, got == f"a {x} is a {cats[x]}")
        elif cats[x] != cats[y]:
            a, b = (x, y) if rng.random() < 0.5 else (y, x)
            q = str(rng.choice(WHICH)).format(a=a, b=b, c=cats[x])
            got = s.say(q)["reply"]
            score("task2", q, got, got == f"the {x}")
    while len(results["task3"]) < per_task:
        pick = [int(i) for i in rng.choice(10, size=3, replace=False)]
        a, b, c = (names[i] for i in pick)
        if rng.random() < 0.5:
            q = str(rng.choice(MISSING_SAID)).format(a=a, b=b, c=c)
            got = s.say(q)["reply"]
        else:  # the robot must see which two are there
            scene, ids = _layout(table, [taught[pick[1]], taught[pick[2]]], rng)
            if len(ids) < 2:
                continue
            s.set_scene(scene)
            q = str(rng.choice(MISSING_SEEN)).format(a=a, b=b, c=c)
            got = s.say(q)["reply"]
        score("task3", q, got, got == f"the {a}")
    return {"results": results, "failures": failures, "first_unknown": first_unknown,
            "asked_first": 5, "self_corrections": corrections}


def recognition_curve(table, emb, views_list, rng, objects: int = 10, trials: int = 5) -> dict:
    """Accuracy of naming a new view of one of `objects` taught novel objects (an untaught
    answer counts wrong) with k taught views, and the share of untaught objects rejected."""
    specs = novel_specs(rng, objects + 10)
    v = render_views(table, specs[:objects], max(views_list) + 6, rng, group=1,
                     skip_failed=True)
    u = render_views(table, specs[objects:], 2, rng, group=1, skip_failed=True)
    import torch
    with torch.no_grad():
        z = emb.net(torch.from_numpy(v.crops)).numpy()
        zu = emb.net(torch.from_numpy(u.crops)).numpy()
    counts = np.bincount(v.identity, minlength=objects)
    usable = [i for i in range(objects) if counts[i] > max(views_list)]
    out = {"objects": len(usable)}
    for k in views_list:
        acc, rej = [], []
        for t in range(trials):
            r = np.random.default_rng([t, k])
            teach = {i: r.choice(np.nonzero(v.identity == i)[0], k, replace=False)
                     for i in usable}
            used = set(np.concatenate(list(teach.values())).tolist())
            for j in range(len(z)):
                if j in used or v.identity[j] not in teach:
                    continue
                sims = {i: float((z[teach[i]] @ z[j]).max()) for i in teach}
                best = max(sims, key=sims.get)
                acc.append(best == v.identity[j] and sims[best] >= emb.known_cosine)
            rej += [max(float((z[teach[i]] @ x).max()) for i in teach) < emb.known_cosine
                    for x in zu]
        out[str(k)] = {"accuracy": round(float(np.mean(acc)), 4), "n": len(acc),
                       "untaught_rejected": round(float(np.mean(rej)), 4)}
    return out


MANIPULATION_TYPES = ("cube", "cylinder", "box")


def manipulation(emb, scenes: int, seed: int) -> dict:
    from sim_grasp.teaching.execute import TeachingSimulation, catalogue_specs
    sim = TeachingSimulation()
    tasks, steps = [], []
    for n in range(scenes):
        rng = np.random.default_rng([seed, 26, n])
        rgb, depth, world = sim.build(catalogue_specs(rng, MANIPULATION_TYPES), rng)
        s = build_teaching_session(None, None, embedder=emb, executor=sim.executor(n),
                                   resolver="dcg")
        s.set_scene(Scene(rgb, depth, world))
        names = [str(x) for x in rng.choice(NAMES, size=3, replace=False)]
        objs = [o.id for o in world.objects if o.id != "tray"][:3]
        for name, oid in zip(names, objs, strict=False):
            s.say(f"this is a {name}", oid)
        s.say("to stow the cube: step 1 pick up the cube, step 2 put it in the box")
        s.say(f"to tidy up: step 1 stow the {names[0]}, step 2 stow the {names[1]}, "
              f"step 3 stow the {names[2]}")
        r = s.say("tidy up")
        plan = r["plan"]
        per_object = [all(p.get("outcome") == "success" for p in plan[2 * i:2 * i + 2])
                      and len(plan) == 6 for i in range(3)]
        steps += per_object
        tasks.append({"scene": n, "reply": r["reply"], "ok": all(per_object),
                      "steps": [(p["primitive"], p.get("object_id"), p.get("outcome"))
                                for p in plan]})
        print(f"scene {n}: {r['reply'][:100]}", flush=True)
    return {"scenes": scenes, "task_success": round(float(np.mean([t["ok"] for t in tasks])), 4),
            "step_success": round(float(np.mean(steps)), 4), "tasks": tasks}


def perception_study(emb, args) -> dict:
    """Tasks 1–3 over `args.sets` sets and the recognition curve."""
    table = TableScene(_client())
    t0 = time.perf_counter()
    sets = [perception_set(table, emb, i, args.seed, args.phrases,
                           np.random.default_rng([args.seed, 4, i])) for i in range(args.sets)]
    per_task = {t: [x for s in sets for x in s["results"][t]] for t in ("task1", "task2",
                                                                     "task3")}
    allp = [x for v in per_task.values() for x in v]
    perception = {t: {"accuracy": round(float(np.mean(v)), 4), "n": len(v)}
                  for t, v in per_task.items()}
    perception["overall"] = {"accuracy": round(float(np.mean(allp)), 4), "n": len(allp)}
    perception["self_correction"] = {
        "first_answer_unknown": sum(s["first_unknown"] for s in sets),
        "right_after_one_explanation": sum(s["self_corrections"] for s in sets),
        "of": sum(s["asked_first"] for s in sets)}
    perception["failures"] = [f for s in sets for f in s["failures"]]
    perception_s = time.perf_counter() - t0
    print({k: v for k, v in perception.items() if k != "failures"}, flush=True)
    partial = {"perception": perception, "perception_s": round(perception_s, 1)}
    write_result(args.name, {"args": vars(args), **partial, "recognition_by_views": None})
    curve = recognition_curve(table, emb, [1, 2, 3, 5], np.random.default_rng([args.seed, 7]))
    print(curve, flush=True)
    return {"perception": perception, "recognition_by_views": curve,
            "perception_s": round(perception_s, 1)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--appearance", default="runs/appearance/appearance.pt")
    p.add_argument("--sets", type=int, default=2)
    p.add_argument("--phrases", type=int, default=375, help="phrases per set")
    p.add_argument("--scenes", type=int, default=20)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--quick", action="store_true", help="1 set of 60 phrases, 3 scenes")
    p.add_argument("--skip-manipulation", action="store_true")
    p.add_argument("--skip-perception", action="store_true")
    p.add_argument("--name", default="teaching_study", help="results/<name>.json")
    args = p.parse_args()
    if args.quick:
        args.sets, args.phrases, args.scenes = 1, 60, 3
    emb = load_embedder(args.appearance)
    result = {"args": vars(args), "appearance": {"path": args.appearance, **emb.info,
                                                 "known_cosine": round(emb.known_cosine, 4)}}
    if not args.skip_perception:
        result.update(perception_study(emb, args))
    if not args.skip_manipulation:
        t1 = time.perf_counter()
        result["manipulation"] = manipulation(emb, args.scenes, args.seed)
        result["manipulation_s"] = round(time.perf_counter() - t1, 1)
    print(write_result(args.name + ("_quick" if args.quick else ""), result))


if __name__ == "__main__":
    main()
