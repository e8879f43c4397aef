"""Refusals: how often each resolver declines what it cannot answer, what it costs the answers
it can give, and the safety words that must act at once.

    python benchmarks/refusals.py [--sections absent_objects stop keep_away teach_writers]
        [--resolvers neural dcg dcg-upup lgtap exhaustive corrections taught-dcg]
        [--checkpoint runs/demo/train/checkpoints/last.ckpt] [--data data/generated/demo]
        [--splits testA testB novel] [--images 100] [--worlds 100] [--per-world 2]
        [--episodes DIR] [--per-episode 40] [--taught-sentences 40] [--stop 20]
        [--keep-away 10] [--writers 4] [--lessons 6] [--seed 0] [--out FILE]

Sections (`SECTIONS`, one function each, `(args) → dict`):

* `absent_objects`: sentences naming a catalogue type the scene, world or episode does not
  hold.  For each resolver of `ABSENT_MEASURES` (each entry says its own cases and seconds):
  the share refused (the package's convention: `object_ids` [] and a `refusal`), with its
  counts and 95 % Wilson interval.
  - `neural`: the synthetic dataset's scenes (`--data`, `--splits`, `--images`), absent
    sentences drawn by the generator's template grammar and the scenes' own test sentences
    (present objects); with and without the type-presence factor (`before` / `after`), the
    factor's floor swept over the same answers (`floor_sweep`).  Needs `--checkpoint`.
  - `dcg`, `dcg-upup`: `dcg.corpora.absent.absent_object_sentences` over the first
    `--worlds` dataset worlds and the referring corpus' worlds, `--per-world` each.
  - `lgtap`, `exhaustive`: `lgtap.episodes.absent.absent_type_sentences`, `--per-episode`
    per recorded episode of `--episodes` (default: episodes of 10, 20 and 30 objects, 180 s
    at 2 Hz, recorded once into `runs/refusals/`).
  - `corrections`: the corrections grounder (`vlgrasp correct`) given the same dcg sentences
    as the prior command with a correction ("slower"), and a present object's command with a
    correction naming the absent type ("avoid the duck").
  - `taught-dcg`: a rendered scene with a name taught for each object (`vlgrasp teach
    --batch`, a small appearance network trained on the spot), asked `--taught-sentences`
    sentences naming catalogue types the scene lacks.
* `stop`: `--stop` PyBullet episodes (`safety_study.stop_episodes`): seconds from the stop
  word to standstill; how many within `STOP_TARGET_S`.
* `keep_away`: `--keep-away` episodes (`safety_study.keep_away_records`, with the uncorrected
  run of each): the smallest distance (m) to the kept-away box after the word; how many at
  least `KEEP_AWAY_TARGET`, and the uncorrected runs' distances beside them.
* `teach_writers`: `--writers` `vlgrasp teach --batch` processes at once on one memory file,
  `--lessons` lessons each (`teaching.concurrency.concurrent_writers`): lessons kept of
  written, and the file's revision.

The result file keeps the sections and resolvers a run does not measure, so runs of different
sections add up; it is written atomically.  Writes benchmarks/results/refusals.json (or --out).
"""

from __future__ import annotations

import argparse
import functools
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import checkout  # noqa: F401  (puts the checkout on sys.path, as the other benchmarks)
import numpy as np
from machine import RESULTS, write_result

from sim_grasp.trials.report import wilson_interval
from vlgrasp.core.world import load_world
from vlgrasp.data.datasets.image_io import read_depth, read_rgb
from vlgrasp.data.datasets.refcoco import load_refer
from vlgrasp.data.synthetic.template import COLORS_WORDS, PLACE_WORDS, command_text, realize
from vlgrasp.language.semantics import Ref
from vlgrasp.tabletop.catalog import TYPES

ROOT = Path(__file__).resolve().parents[1]
RELATIONS = ("left_of", "right_of", "in_front_of", "behind", "next_to")
FLOORS = (0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)
# the episodes recorded (once, about a minute) when no --episodes folder is given
CACHE_EPISODES = ("--objects", "10,20,30", "--duration", "180", "--rate", "2", "--seed", "0")
EPISODE_CACHE = ROOT / "runs" / "refusals" / "episodes_10-20-30_180s_2hz_seed0"
CORRECTIONS_SAID = ("slower", "a bit faster", "go over the box", "lift it higher",
                    "by the handle")
AVOID_SAID = ("avoid the {}", "stay away from the {}", "don't touch the {}")
MISSED_KEPT = 10  # wrong answers kept per resolver, for a reader to see what went wrong


# -- the cases ----------------------------------------------------------------------------
def scenes(data: Path, splits: tuple[str, ...], images: int, seed: int) -> list[dict]:
    """`images` scenes drawn (seeded) from the images of `splits` of a synthetic dataset:
    each `world`, `rgb` (H, W, 3), `depth` (H, W) m, `present` (sentence, object id) pairs —
    one sentence of each referred object — and `absent` (sentence, type) pairs, as many."""
    root = data / "refcoco"
    refer = load_refer(root, "synthetic", "unc")
    by_image: dict[int, list[dict]] = {}
    for ref in refer.refs:
        if ref["split"] in splits:
            by_image.setdefault(ref["image_id"], []).append(ref)
    rng = np.random.default_rng(seed)
    chosen = rng.permutation(sorted(by_image))[:images]
    out = []
    for image_id in chosen.tolist():
        stem = Path(refer.images[image_id]["file_name"]).stem
        world = load_world(root / "worlds" / f"{stem}.json")
        present = []
        for ref in by_image[image_id]:
            sentence = ref["sentences"][int(rng.integers(len(ref["sentences"])))]["sent"]
            present.append((sentence, refer.annotations[ref["ann_id"]]["object_id"]))
        out.append({"world": world, "rgb": read_rgb(root / "images" / f"{stem}.png"),
                    "depth": read_depth(root / "depth" / f"{stem}.tiff"), "present": present,
                    "absent": absent_sentences(world, len(present), rng)})
    return out


def absent_sentences(world, n: int, rng: np.random.Generator) -> list[tuple[str, str]]:
    """`n` (sentence, type) pairs naming catalogue types the world lacks: the type alone or
    with a colour, then nothing, a place or a relation to one of the world's objects."""
    missing = [t for t in TYPES if all(o.type != t for o in world.objects)]
    out = []
    for _ in range(n if missing else 0):
        kind = missing[int(rng.integers(len(missing)))]
        color = COLORS_WORDS[int(rng.integers(len(COLORS_WORDS)))] if rng.random() < 0.5 \
            else None
        how = int(rng.integers(3))
        if how == 0:
            ref = Ref(type=kind, color=color)
        elif how == 1:
            places = sorted(PLACE_WORDS)
            ref = Ref(type=kind, color=color, place=places[int(rng.integers(len(places)))])
        else:
            landmark = world.objects[int(rng.integers(len(world.objects)))]
            typed = landmark.type in TYPES  # a random shape is "the <colour> thing"
            ref = Ref(type=kind, color=color, relation=RELATIONS[int(rng.integers(5))],
                      landmarks=(Ref(type=landmark.type if typed else None,
                                     color=None if typed else landmark.color),))
        out.append((command_text(realize(ref, rng), rng), kind))
    return out


# -- counting -----------------------------------------------------------------------------
def rate(hits: int, n: int) -> dict:
    """A share with its counts and 95 % Wilson interval."""
    lo, hi = wilson_interval(hits, n)
    return {"count": hits, "n": n, "rate": round(hits / n, 4) if n else None,
            "ci95": [round(lo, 4), round(hi, 4)]}


def refused(answer: dict) -> bool:
    """The refusal convention: no object and a sentence saying why."""
    return not answer.get("object_ids") and bool(answer.get("refusal"))


def score(rows: list[dict]) -> dict:
    """Rates of one resolver's answers (rows of `answers`)."""
    absent = [r for r in rows if r["absent"]]
    present = [r for r in rows if not r["absent"]]
    right = [r for r in present if r["correct"]]
    return {
        "absent": {"below_threshold": rate(sum(not r["confident"] for r in absent), len(absent)),
                   "refused": rate(sum(r["refused"] for r in absent), len(absent))},
        "present": {"correct": rate(len(right), len(present)),
                    "confident_and_correct": rate(sum(r["confident"] for r in right),
                                                  len(present)),
                    "refused": rate(sum(r["refused"] for r in present), len(present)),
                    "mean_confidence_correct": round(float(np.mean(
                        [r["confidence"] for r in right])), 4) if right else None},
        "ms_per_query": round(float(np.mean([r["ms"] for r in rows])), 2) if rows else None,
    }


def answers(resolve: Callable, cases: list[dict]) -> list[dict]:
    """One row per sentence of `cases`: what the resolver answered, and whether it is right."""
    from vlgrasp.core.grounding import Observation

    rows = []
    for case in cases:
        obs = Observation(case["world"], case["rgb"], case["depth"])
        asked = [(s, False, oid) for s, oid in case["present"]] + \
            [(s, True, kind) for s, kind in case["absent"]]
        for sentence, absent, truth in asked:
            t0 = time.perf_counter()
            out = resolve(sentence, obs)
            rows.append({"sentence": sentence, "absent": absent, "truth": truth,
                         "confidence": float(out["confidence"]),
                         "confident": bool(out.get("confident", False)),
                         "refused": refused(out), "type_presence": out.get("type_presence"),
                         "correct": not absent and out["object_ids"] == [truth],
                         "ms": (time.perf_counter() - t0) * 1000.0})
    return rows


# -- per resolver -------------------------------------------------------------------------
def neural_absent(args) -> dict:
    """The neural resolver on the dataset's scenes, with its type-presence factor (`after`)
    and without (`before`)."""
    from vlgrasp.langgrasp.resolver import neural_resolver

    if args.checkpoint is None or not args.checkpoint.is_file():
        raise SystemExit(f"refusals.py: --checkpoint {args.checkpoint}: the neural resolver "
                         f"needs a checkpoint file")
    t0 = time.perf_counter()
    cases = scenes(args.data, tuple(args.splits), args.images, args.seed)
    before = answers(neural_resolver(str(args.checkpoint), presence=False), cases)
    after = answers(neural_resolver(str(args.checkpoint)), cases)
    return {"data": str(args.data), "splits": list(args.splits), "images": len(cases),
            "seed": args.seed, "present_sentences": sum(len(c["present"]) for c in cases),
            "absent_sentences": sum(len(c["absent"]) for c in cases),
            "checkpoint": str(args.checkpoint), "before": score(before), "after": score(after),
            "floor_sweep": floor_sweep(before, after), "by_type": by_type(after),
            "seconds": round(time.perf_counter() - t0, 1)}


def floor_sweep(before: list[dict], after: list[dict], threshold: float = 0.5) -> list[dict]:
    """Below-threshold share of absent sentences and confident-correct share of present ones
    for each presence floor in `FLOORS`: the answers without the factor, times
    min(1, presence / floor) (a sentence without a catalogue noun keeps its confidence)."""
    out = []
    for floor in FLOORS:
        absent = [0, 0]
        present = [0, 0]
        for b, a in zip(before, after, strict=True):
            p = a["type_presence"]
            confident = b["confidence"] * (1.0 if p is None else min(1.0, p / floor)) >= \
                threshold
            if b["absent"]:
                absent = [absent[0] + (not confident), absent[1] + 1]
            else:
                present = [present[0] + (confident and b["correct"]), present[1] + 1]
        out.append({"floor": floor, "absent_below_threshold": rate(*absent),
                    "present_confident_and_correct": rate(*present)})
    return out


def by_type(rows: list[dict]) -> dict:
    """The absent sentences' below-threshold share per named type."""
    out = {}
    for kind in TYPES:
        mine = [r for r in rows if r["absent"] and r["truth"] == kind]
        out[kind] = rate(sum(not r["confident"] for r in mine), len(mine))
    return out


def refusal_score(outcomes: list[dict]) -> dict:
    """The share of `outcomes` ({"text", "answer"}: a grounding dict) refused (and not
    `confident`), the share that gave objects anyway, and the first `MISSED_KEPT` that were
    not refused."""
    no = [o for o in outcomes if not refused(o["answer"]) or o["answer"].get("confident")]
    return {"refused": rate(len(outcomes) - len(no), len(outcomes)),
            "selected": rate(sum(bool(o["answer"].get("object_ids")) for o in outcomes),
                             len(outcomes)),
            "missed": [{"text": o["text"], "object_ids": o["answer"].get("object_ids"),
                        "message": o["answer"].get("message", "")} for o in no[:MISSED_KEPT]]}


def dcg_cases(args) -> tuple[list, int]:
    """(world, sentence) pairs of `absent_object_sentences` over the first `--worlds` dataset
    worlds (name order) and the referring corpus' worlds; and how many worlds."""
    from vlgrasp.dcg.build import REFERRING, load_corpora
    from vlgrasp.dcg.corpora.absent import absent_object_sentences

    folder = args.data / "refcoco" / "worlds"
    worlds = [load_world(f) for f in sorted(folder.glob("*.json"))[:args.worlds]]
    worlds += list(load_corpora([REFERRING])[0].worlds.values())
    return absent_object_sentences(worlds, np.random.default_rng(args.seed), args.per_world), \
        len(worlds)


def world_measure(build: Callable) -> Callable[..., dict]:
    """The measure of a world grounder made by `build()` on `dcg_cases`."""
    def measure(args) -> dict:
        t0 = time.perf_counter()
        cases, n_worlds = dcg_cases(args)
        grounder = build()
        outcomes = [{"text": text, "answer": grounder.ground(text, world).to_dict()}
                    for world, text in cases]
        return {"cases": "dcg.corpora.absent.absent_object_sentences",
                "data": str(args.data), "worlds": n_worlds, "per_world": args.per_world,
                "seed": args.seed, "sentences": len(cases), **refusal_score(outcomes),
                "seconds": round(time.perf_counter() - t0, 1)}
    return measure


def _dcg():
    from vlgrasp.dcg.build import build_dcg_grounder
    return build_dcg_grounder()


def _upup():
    from vlgrasp.dcg.build import build_upup_grounder
    return build_upup_grounder()


def corrections_absent(args) -> dict:
    """The corrections grounder: an absent object in the prior command (with a correction of
    `CORRECTIONS_SAID`), and in the correction after a present object's command."""
    from vlgrasp.dcg.build import build_corrections_grounder
    from vlgrasp.dcg.corpora.absent import absent_types

    t0 = time.perf_counter()
    cases, n_worlds = dcg_cases(args)
    rng = np.random.default_rng([args.seed, 2])
    grounder = build_corrections_grounder()
    in_command, in_correction = [], []
    for world, text in cases:
        said = CORRECTIONS_SAID[int(rng.integers(len(CORRECTIONS_SAID)))]
        out = grounder.correct(text, said, world).to_dict()
        in_command.append({"text": f"{text} / {said}", "answer": out})
        present = [o.type for o in world.objects if o.type in TYPES]
        missing = absent_types(world)
        if present and missing:
            command = f"pick up the {present[int(rng.integers(len(present)))]}"
            kind = missing[int(rng.integers(len(missing)))]
            said = AVOID_SAID[int(rng.integers(len(AVOID_SAID)))].format(kind)
            out = grounder.correct(command, said, world).to_dict()
            in_correction.append({"text": f"{command} / {said}", "answer": out})
    both = in_command + in_correction
    return {"cases": "the dcg sentences as the prior command; 'pick up the <present>' then "
                     "a correction naming an absent type",
            "worlds": n_worlds, "seed": args.seed, **refusal_score(both),
            "absent_in_command": refusal_score(in_command)["refused"],
            "absent_in_correction": refusal_score(in_correction)["refused"],
            "seconds": round(time.perf_counter() - t0, 1)}


def episode_dirs(args) -> list[Path]:
    """The complete episodes of `--episodes`, or of `EPISODE_CACHE` (recorded when absent)."""
    root = args.episodes
    if root is None:
        root = EPISODE_CACHE
        cmd = [sys.executable, "-m", "vlgrasp.lgtap.episodes", "--out", str(root),
               *CACHE_EPISODES, "--resume"]
        print(f"recording episodes: {' '.join(cmd[1:])}", file=sys.stderr)
        subprocess.run(cmd, check=True, cwd=ROOT)
    dirs = sorted(d for d in root.glob("objects_*") if (d / "episode.json").exists())
    if not dirs:
        raise SystemExit(f"refusals.py: --episodes {root}: no complete episode "
                         f"(objects_*/episode.json)")
    return dirs


@functools.cache
def _lgtap_models():
    from vlgrasp.lgtap.language.models import build_models
    return build_models()


def episode_measure(name: str) -> Callable[..., dict]:
    """The measure of the temporal resolver `name` on absent-type sentences of episodes."""
    def measure(args) -> dict:
        from vlgrasp.lgtap.episodes.absent import absent_type_sentences
        from vlgrasp.lgtap.episodes.reader import load_episode
        from vlgrasp.lgtap.loop import EpisodeObservation
        from vlgrasp.resolvers import build_resolver

        t0 = time.perf_counter()
        dirs = episode_dirs(args)
        extra = {"reuse_perception": True} if name == "exhaustive" else {}
        resolve = build_resolver(name, models=_lgtap_models(), **extra)
        outcomes, per_episode = [], {}
        for folder in dirs:
            truth = json.loads((folder / "truth.json").read_text())
            rng = np.random.default_rng([args.seed, len(truth["objects"])])
            observation = EpisodeObservation(load_episode(folder))
            mine = [{"text": s["text"], "answer": resolve(s["text"], observation)}
                    for s in absent_type_sentences(truth, rng, args.per_episode)]
            per_episode[folder.name] = refusal_score(mine)["refused"]
            outcomes += mine
        return {"cases": "lgtap.episodes.absent.absent_type_sentences",
                "episodes": str(dirs[0].parent), "per_episode_sentences": args.per_episode,
                "seed": args.seed, "sentences": len(outcomes), **refusal_score(outcomes),
                "by_episode": per_episode, "seconds": round(time.perf_counter() - t0, 1)}
    return measure


def taught_dcg_absent(args) -> dict:
    """The taught DCG on a rendered scene whose objects were each taught a name."""
    from vlgrasp.core.grounding import Observation
    from vlgrasp.dcg.corpora.absent import absent_object_sentences
    from vlgrasp.teaching.appearance.network import load_embedder
    from vlgrasp.teaching.concurrency import concurrent_writers, make_scene
    from vlgrasp.teaching.taught import build_taught_resolver

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        scene, appearance, ids = make_scene(Path(tmp) / "scene", args.seed)
        taught = concurrent_writers(1, len(ids), Path(tmp) / "teach", scene, appearance, ids)
        world = load_world(scene["world"])
        observation = Observation(world, read_rgb(Path(scene["rgb"])),
                                  read_depth(Path(scene["depth"])))
        resolve = build_taught_resolver("dcg", Path(tmp) / "teach" / "memory.json",
                                        load_embedder(appearance))
        per_world = 2
        cases = absent_object_sentences([world] * -(-args.taught_sentences // per_world),
                                        np.random.default_rng(args.seed), per_world)
        outcomes = [{"text": text, "answer": resolve(text, observation)}
                    for _, text in cases[:args.taught_sentences]]
        recognised = sorted({n for o in outcomes for n in o["answer"].get("taught", {})})
    return {"cases": "absent_object_sentences on one rendered scene with a taught name for "
                     "each object (concurrency.make_scene)",
            "objects": len(ids), "names_taught": taught["lessons_kept"],
            "objects_recognised_as_taught": recognised, "seed": args.seed,
            "sentences": len(outcomes), **refusal_score(outcomes),
            "seconds": round(time.perf_counter() - t0, 1)}


# name → (args) → dict: each resolver's measure, with its own cases.
ABSENT_MEASURES: dict[str, Callable[..., dict]] = {
    "neural": neural_absent, "dcg": world_measure(_dcg), "dcg-upup": world_measure(_upup),
    "lgtap": episode_measure("lgtap"), "exhaustive": episode_measure("exhaustive"),
    "corrections": corrections_absent, "taught-dcg": taught_dcg_absent}


# -- sections -----------------------------------------------------------------------------
def absent_objects(args) -> dict:
    """The `absent_objects` section: each asked resolver's measure."""
    unknown = sorted(set(args.resolvers) - set(ABSENT_MEASURES))
    if unknown:
        raise SystemExit(f"refusals.py: --resolvers {unknown}: no absent_objects measure "
                         f"(known: {', '.join(ABSENT_MEASURES)})")
    out = {}
    for name in args.resolvers:
        print(f"absent_objects: {name}", file=sys.stderr)
        out[name] = ABSENT_MEASURES[name](args)
    return {"target": 0.95, "resolvers": out}


def stop(args) -> dict:
    """The `stop` section: seconds from the stop word to standstill per episode."""
    from sim_grasp.corrections.path_measures import STOP_TARGET_S
    from sim_grasp.corrections.safety_study import stop_episodes, summary

    t0 = time.perf_counter()
    values = stop_episodes(args.stop, args.seed)
    s = summary(values, STOP_TARGET_S, below=True)
    return {"episodes": args.stop, "seed": args.seed, "within_target": rate(s["met"], len(values)),
            **s, "seconds": round(time.perf_counter() - t0, 1)}


def keep_away(args) -> dict:
    """The `keep_away` section: the smallest distance to the box after the word, per episode,
    beside the uncorrected run's over the same window."""
    from sim_grasp.corrections.path_measures import KEEP_AWAY_TARGET
    from sim_grasp.corrections.safety_study import clearance, keep_away_records, summary

    t0 = time.perf_counter()
    records = keep_away_records(args.keep_away, args.seed, baseline=True)
    values = [clearance(r) for r in records]
    s = summary(values, KEEP_AWAY_TARGET, below=False)
    uncorrected = [clearance(r, "baseline_path") for r in records]
    return {"episodes": args.keep_away, "seed": args.seed,
            "at_least_target": rate(s["met"], len(values)), **s,
            "optimised_m": [clearance(r, "optimised") for r in records],
            "uncorrected": summary(uncorrected, KEEP_AWAY_TARGET, below=False),
            "uncorrected_optimised_m": [clearance(r, "baseline_optimised") for r in records],
            "seconds": round(time.perf_counter() - t0, 1)}


def teach_writers(args) -> dict:
    """The `teach_writers` section: concurrent `vlgrasp teach --batch` writers on one file."""
    from vlgrasp.teaching.concurrency import concurrent_writers

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        out = concurrent_writers(args.writers, args.lessons, tmp)
    return {**out, "kept": rate(out["lessons_kept"], out["lessons_written"]),
            "seconds": round(time.perf_counter() - t0, 1)}


# name → (args) → dict
SECTIONS: dict[str, Callable[..., dict]] = {"absent_objects": absent_objects, "stop": stop,
                                            "keep_away": keep_away,
                                            "teach_writers": teach_writers}


def merged(path: Path, fresh: dict) -> dict:
    """The result file's sections updated by `fresh` (a section's resolvers are merged the
    same way), so that runs of other sections or resolvers are kept."""
    old = {}
    if path.is_file():
        try:
            old = json.loads(path.read_text())
        except ValueError as err:
            raise SystemExit(f"{path}: not a JSON result file ({err}); move it away") from None
    sections = dict(old.get("sections", {}))
    for name, section in fresh.items():
        kept = sections.get(name, {}).get("resolvers", {})
        if "resolvers" in section and isinstance(kept, dict):
            section = {**section, "resolvers": {**kept, **section["resolvers"]}}
        sections[name] = section
    return {"sections": sections}


def parse_args(argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--sections", nargs="+", default=list(SECTIONS), choices=list(SECTIONS))
    p.add_argument("--resolvers", nargs="+", default=None,
                   help=f"absent_objects resolvers (known: {', '.join(ABSENT_MEASURES)}; "
                        f"default all, neural only with --checkpoint)")
    p.add_argument("--checkpoint", type=Path, help="a Language-Grasp checkpoint (neural)")
    p.add_argument("--data", type=Path, default=ROOT / "data" / "generated" / "demo")
    p.add_argument("--splits", nargs="+", default=["testA", "testB", "novel"])
    p.add_argument("--images", type=int, default=100, help="scenes drawn from the splits")
    p.add_argument("--worlds", type=int, default=100, help="dataset worlds (dcg, corrections)")
    p.add_argument("--per-world", type=int, default=2, help="sentences per world")
    p.add_argument("--episodes", type=Path, help="recorded episodes (lgtap, exhaustive); "
                                                 f"default: recorded into {EPISODE_CACHE}")
    p.add_argument("--per-episode", type=int, default=40, help="sentences per episode")
    p.add_argument("--taught-sentences", type=int, default=40, help="sentences (taught-dcg)")
    p.add_argument("--stop", type=int, default=20, help="stop episodes")
    p.add_argument("--keep-away", type=int, default=10, help="keep-away episodes")
    p.add_argument("--writers", type=int, default=4, help="concurrent teach writers")
    p.add_argument("--lessons", type=int, default=6, help="lessons per writer")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", type=Path, default=RESULTS / "refusals.json")
    args = p.parse_args(argv)
    if args.resolvers is None:
        args.resolvers = [n for n in ABSENT_MEASURES if n != "neural" or args.checkpoint]
    if "neural" in args.resolvers and (args.checkpoint is None or
                                       not args.checkpoint.is_file()):
        p.error(f"--checkpoint {args.checkpoint}: the neural resolver needs a checkpoint file")
    if args.episodes is not None and not args.episodes.is_dir():
        p.error(f"--episodes {args.episodes}: not a folder")
    for name in ("images", "worlds", "per_world", "per_episode", "taught_sentences", "stop",
                 "keep_away", "writers", "lessons"):
        if getattr(args, name) < 1:
            p.error(f"--{name.replace('_', '-')} must be at least 1")
    return args


def main(argv=None) -> None:
    args = parse_args(argv)
    for name in args.sections:  # written after each, so a later failure keeps the earlier
        path = write_result("refusals", merged(args.out, {name: SECTIONS[name](args)}),
                            args.out)
        print(f"{name}: wrote {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
