"""The demo's teaching session: names, a category and a composite action taught at run time,
and the action executed on the simulated Panda.

`teaching_session(out, clock, checkpoint)` trains a small appearance network (`APPEARANCE`;
kept and reused at `out/appearance.pt`), lays out three objects and a tray in the simulator
(`sim_grasp.teaching.execute`, seed `SEED`) and holds the dialogue of `SCRIPT`: an object asked
about before it is taught ("I do not know this"), two objects named by pointing, a category
taught and asked, a composite action taught with a catalogue noun and reused with a taught
name (argument substitution), a composite of composites invoked and executed with real
physics (grasp, carry, release into the tray), and an action never taught.  With the demo's
checkpoint one more sentence with a taught name goes to the neural resolver
(`teaching.taught`, "neural").  It answers `teaching` of the demo's summary: each line's
reply, what was learnt and its milliseconds, the executed steps' outcomes, `task_success`,
the network's record and the part's seconds.

Budget: with a budgeted `clock` the part runs only when the time left holds `ESTIMATE_S`
(the network's rendering and training plus the session, as a budgeted demo measured it, rounded
up: docs/experiments.md, "The teaching part inside a budgeted demo"); otherwise the summary says
it was skipped and why.  The demo's plan keeps
`ESTIMATE_S` aside for it.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

APPEARANCE = {"identities": 120, "views": 4, "steps": 300, "seed": 0}
SEED = 0
# (what is said, the index of the object pointed at or None)
SCRIPT = (
    ("what is this?", 0),
    ("this is a glorp", 0),
    ("this is a vint", 1),
    ("a glorp is a kind of toy", None),
    ("is the glorp a toy?", None),
    ("what is this?", 1),
    ("to stow the cube: step 1 pick up the cube, step 2 put it in the box", None),
    ("to tidy up: step 1 stow the glorp, step 2 stow the vint", None),
    ("tidy up", None),
    ("polish the vint", None),
)
NEURAL_SENTENCE = "pick up the vint"
ESTIMATE_S = 120.0  # s kept for the part: its measured time (docs/experiments.md), rounded up
# No box among the objects: "the box" of the taught action is the tray.
MANIPULATION_TYPES = ("cube", "cylinder")


def _embedder(path: Path):
    from vlgrasp.teaching.appearance.network import load_embedder
    from vlgrasp.teaching.appearance.train import build_embedder

    if path.is_file():
        return load_embedder(path)
    emb = build_embedder(APPEARANCE["identities"], APPEARANCE["views"], APPEARANCE["steps"],
                         APPEARANCE["seed"])
    emb.save(path)
    return emb


def teaching_session(out: Path, clock=None, checkpoint: Path | None = None,
                     embedder=None) -> dict:
    """Run `SCRIPT` (see the module) with its network under `out` (or `embedder`, one
    already trained); the summary's `teaching`."""
    left = float("inf") if clock is None or clock.budget_s is None else clock.left()
    if left < ESTIMATE_S:
        return {"skipped": f"the budget was spent ({max(left, 0.0):.0f} s left, "
                           f"~{ESTIMATE_S:.0f} s needed)"}
    from sim_grasp.teaching.execute import TeachingSimulation, catalogue_specs
    from vlgrasp.teaching.appearance.recognition import Scene
    from vlgrasp.teaching.build import build_teaching_session

    t0 = time.perf_counter()
    out.mkdir(parents=True, exist_ok=True)
    emb = embedder or _embedder(out / "appearance.pt")
    network_s = time.perf_counter() - t0
    sim = TeachingSimulation()
    rng = np.random.default_rng([SEED, 26])
    scene = Scene(*sim.build(catalogue_specs(rng, MANIPULATION_TYPES), rng))
    memory = out / "memory.json"
    memory.unlink(missing_ok=True)  # each demo teaches from nothing
    session = build_teaching_session(memory, None, embedder=emb, executor=sim.executor(SEED),
                                     resolver="dcg")
    session.set_scene(scene)
    objects = [o.id for o in scene.world.objects if o.id != "tray"]
    lines = []
    for text, k in SCRIPT:
        t, point = time.perf_counter(), objects[k] if k is not None else None
        r = session.say(text, point)
        lines.append({"say": text, "point": point, "reply": r["reply"], "learned": r["learned"],
                      "steps": [{key: p.get(key) for key in ("primitive", "object_id",
                                                             "outcome")}
                                for p in r["plan"]],
                      "ms": round((time.perf_counter() - t) * 1000.0, 1)})
    executed = next(line["steps"] for line in lines if line["say"] == "tidy up")
    part = {"lines": lines, "memory": str(memory),
            "task_success": bool(executed) and all(s["outcome"] == "success"
                                                   for s in executed),
            "steps_succeeded": sum(s["outcome"] == "success" for s in executed),
            "steps": len(executed), "network": {**emb.info, "ready_s": round(network_s, 1)}}
    if checkpoint is not None:
        part["neural"] = _neural_query(memory, emb, checkpoint, scene, objects[1])
    part["seconds"] = round(time.perf_counter() - t0, 1)
    return part


def _neural_query(memory: Path, emb, checkpoint: Path, scene, expected: str) -> dict:
    """`NEURAL_SENTENCE` through the neural resolver with the session's taught names."""
    from vlgrasp.resolvers import Observation
    from vlgrasp.teaching.taught import build_taught_resolver

    resolve = build_taught_resolver("neural", memory, emb, checkpoint=str(checkpoint))
    r = resolve(NEURAL_SENTENCE, Observation(scene.world, scene.rgb, scene.depth))
    return {"say": NEURAL_SENTENCE, "model_sentence": r.get("model_sentence"),
            "object_ids": r["object_ids"], "expected": expected,
            "right": r["object_ids"] == [expected], "reason": r.get("reason")}
