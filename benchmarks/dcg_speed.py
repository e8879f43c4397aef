"""DCG inference time per utterance (parse included) against world size, and training time.

    python benchmarks/dcg_speed.py [--sizes 10 20 30 40 50 60 70 80] [--utterances 40]

The same utterances (from the referring corpus) are grounded in random table-top worlds of 10…80
objects (jittered grid, catalog types / colours / sizes, boxes in a 224² image); the median ms per
utterance at each size and its ratio to the 10-object median are reported beside the linear
reference (size / 10).  Also: the corrections DCG's ms per correction (the corrections paper reports
23.6 ms), the DCG-UPUP ms (its paper reports 3.32 s), and each model's training time (cache off).
`dcg` is the shipped grounder (lemmas, spelling, MiniLM similarity, operators), `dcg_lexical` the
same with DCG-UPUP's lexical features alone, both on the same utterances and worlds in one run;
`dcg_people` times the shipped grounder on the held-out paraphrases
(`data/corpora/heldout/referring.jsonl`: unseen words, typos, several sentences) after one warm-up
pass, so MiniLM encodings come from the similarity cache as they would in use.  Writes
benchmarks/results/dcg_speed.json, with the 1-minute load average at the start and the end (timings
on a busy machine are not the grounder's).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path

import numpy as np
from machine import write_result

from vlgrasp.core.world import Camera, World, WorldObject
from vlgrasp.dcg.build import (
    REFERRING,
    build_corrections_grounder,
    build_dcg_grounder,
    build_upup_grounder,
    load_corpora,
)
from vlgrasp.dcg.corpora.corrections import CONTEXTS, SPECS, build_worlds
from vlgrasp.tabletop.catalog import COLORS, SIZES, TYPES

IMAGE = 224
ROOT = Path(__file__).resolve().parents[1]


def random_world(n: int, rng: np.random.Generator) -> World:
    """`n` objects with 12-px boxes on a jittered grid of a 224² image."""
    side = int(np.ceil(np.sqrt(n)))
    step = IMAGE / side
    cells = rng.permutation(side * side)[:n]
    objects = []
    for i, cell in enumerate(cells):
        u = (cell % side + 0.5) * step + rng.uniform(-0.2, 0.2) * step
        v = (cell // side + 0.5) * step + rng.uniform(-0.2, 0.2) * step
        objects.append(WorldObject(
            id=f"obj{i}", type=str(rng.choice(TYPES)), color=str(rng.choice(list(COLORS))),
            size=str(rng.choice(SIZES)), position=[0.5, 0.0, 0.02], orientation=None,
            extent=None, bbox=[round(u - 6, 1), round(v - 6, 1), 12, 12]))
    camera = Camera(IMAGE, IMAGE, np.eye(3).tolist(), np.eye(4).tolist())
    return World(time=0.0, camera=camera, robot_base=None, objects=objects)


def time_sizes(grounder, texts, sizes, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    rows = []
    for n in sizes:
        worlds = [random_world(n, rng) for _ in range(3)]
        ms = [grounder.ground(t, worlds[i % 3]).ms for i, t in enumerate(texts)]
        rows.append({"objects": n, "median_ms": round(statistics.median(ms), 3),
                     "p90_ms": round(float(np.percentile(ms, 90)), 3)})
    base = rows[0]["median_ms"]
    for r in rows:
        r["ratio_to_smallest"] = round(r["median_ms"] / base, 2)
        r["linear_ratio"] = round(r["objects"] / rows[0]["objects"], 2)
    return rows


def time_corrections(grounder) -> float:
    worlds = build_worlds()
    ms = [grounder.correct(CONTEXTS[s.world], s.text, worlds[s.world]).ms for s in SPECS]
    return round(statistics.median(ms), 3)


def training_seconds() -> dict:
    out = {}
    for name, build in (("dcg", lambda: build_dcg_grounder(use_cache=False)),
                        ("corrections", lambda: build_corrections_grounder(use_cache=False)),
                        ("dcg_upup", lambda: build_upup_grounder(use_cache=False))):
        t0 = time.perf_counter()
        build()
        out[name] = round(time.perf_counter() - t0, 2)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sizes", type=int, nargs="+", default=[10, 20, 30, 40, 50, 60, 70, 80])
    p.add_argument("--utterances", type=int, default=40)
    p.add_argument("--seed", type=int, default=0)
    args = p.parse_args()
    load_start = os.getloadavg()[0]  # the machine may be shared: say how busy it was
    corpus = load_corpora([REFERRING], ("test",))[0]
    texts = [e.utterance for e in corpus.examples[: args.utterances]]
    dcg, upup = build_dcg_grounder(), build_upup_grounder()
    lexical = build_dcg_grounder(generalise="off")
    people = [json.loads(line)["text"] for line in
              (ROOT / "data" / "corpora" / "heldout" / "referring.jsonl").read_text(
                  encoding="utf-8").splitlines()[: args.utterances]]
    for t in texts[:5] + people:  # warm caches of imports / lexicon / word similarity
        for g in (dcg, lexical):
            g.ground(t, random_world(10, np.random.default_rng(0)))
    result = {"utterances": len(texts), "dcg": time_sizes(dcg, texts, args.sizes, args.seed),
              "dcg_lexical": time_sizes(lexical, texts, args.sizes, args.seed),
              "dcg_people": time_sizes(dcg, people, args.sizes[:1] + args.sizes[-1:],
                                       args.seed),
              "dcg_people_lexical": time_sizes(lexical, people,
                                               args.sizes[:1] + args.sizes[-1:], args.seed),
              "dcg_upup": time_sizes(upup.dcg, texts, args.sizes[:1] + args.sizes[-1:],
                                     args.seed),
              "corrections_median_ms": time_corrections(build_corrections_grounder()),
              "training_seconds": training_seconds(),
              "load_average_1m": {"start": load_start, "end": os.getloadavg()[0]},
              "paper": {"003_ms_per_correction": 23.6, "001_s_per_upup_inference": 3.32,
                        "001_training_s": 34.97}}
    for r, q in zip(result["dcg"], result["dcg_lexical"], strict=True):
        print(f"{r['objects']:3d} objects: {r['median_ms']:7.3f} ms median "
              f"(×{r['ratio_to_smallest']} vs linear ×{r['linear_ratio']}); lexical only "
              f"{q['median_ms']:7.3f} ms")
    print("people:", result["dcg_people"], "lexical:", result["dcg_people_lexical"])
    print(f"corrections: {result['corrections_median_ms']} ms median; training s: "
          f"{result['training_seconds']}")
    print(f"wrote {write_result('dcg_speed', result)}")


if __name__ == "__main__":
    main()
