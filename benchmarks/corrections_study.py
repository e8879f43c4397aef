"""The corrections study (Broad et al. §6): corrections spoken mid-motion on the simulated Panda.

    python benchmarks/corrections_study.py [--episodes 40] [--quick] [--skip-loo]

For each correction type — speed, orientation, position, grasp point — `--episodes` seeded scenes
(`sim_grasp.scenes.task_scene.build_seed_scene`), each run with the correction and without it
(`sim_grasp.corrections.episode.run_episode`).  A correction is *grounded right* when the
corrections DCG's symbols contain the type's expected symbol; it is *satisfied* when the measured
property moved as asked (`sim_grasp.corrections.path_measures.satisfied`) and the task still
succeeded.  Reported per type: grounded right, satisfied among those, task success overall, the
median grounding and re-planning ms and the median planned carry (or reach) duration; plus the
corrections paper's leave-one-out of the corrections DCG over its corpus
(`benchmarks/dcg_accuracy.corrections_report`; the paper: 16 of 28).  `--quick` runs 10 episodes per
type.  Episodes are written as they finish to benchmarks/results/corrections_study_episodes.jsonl (a
rerun resumes); the summary goes to benchmarks/results/corrections_study.json.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

from machine import RESULTS, write_result
from tqdm import tqdm

from sim_grasp.corrections.episode import EpisodeSpec, Simulation, run_episode

# type → (command, at_phase, at, [(correction, expected (kind, type, value|landmark),
#                                    baseline correction)])
STUDY = {
    "speed": ("move the cube to the left", "carry", 0.15, [
        ("slowly", ("constraint", "velocity", "low"), None),
        ("go faster", ("constraint", "velocity", "high"), None),
        ("go slower", ("constraint", "velocity", "low"), None),
        ("move faster", ("constraint", "velocity", "high"), None)]),
    # the upright constraint on a detour that tilts the hand (baseline: the detour alone)
    "orientation": ("move the cube to the left", "carry", 0.15, [
        ("go over the box. keep it upright.", ("constraint", "orientation", "upright"),
         "go over the box."),
        ("keep it upright. go over the box.", ("constraint", "orientation", "upright"),
         "go over the box.")]),
    "position": ("move the cube to the left", "carry", 0.15, [
        ("go over the box", ("cost", "reward", "above"), None),
        ("go behind the box", ("cost", "reward", "back"), None),
        ("go above the box", ("cost", "reward", "above"), None),
        ("go around the box", ("cost", "reward", "around"), None)]),
    "grasp": ("pick up the mug", "reach", 0.3, [
        ("by the handle", ("goal", "grasp", "handle"), None),
        ("from the side", ("goal", "grasp", "side"), None),
        ("grab it by the handle", ("goal", "grasp", "handle"), None),
        ("pick it up from the side", ("goal", "grasp", "side"), None)]),
}


def grounded_right(symbols: list[dict], expected: tuple[str, str, str]) -> bool:
    kind, type_, detail = expected
    return any(s["symbol"] == kind and s.get("type") == type_
               and detail in (s.get("value"), s.get("landmark")) for s in symbols)


def episodes(n: int, types=tuple(STUDY)):
    """(type, expected symbol, spec), the types interleaved so that a partial run covers all."""
    for seed in range(n):
        for kind, (command, phase, at, wordings) in STUDY.items():
            if kind not in types:
                continue
            text, expected, base = wordings[seed % len(wordings)]
            yield kind, expected, EpisodeSpec(f"{kind}-{seed}", command, text, at, None, seed,
                                              None, base, phase)


def summarise(records: list[dict]) -> dict:
    out = {}
    for kind in STUDY:
        rs = [r for r in records if r["type"] == kind]
        if not rs:
            continue
        right = [r for r in rs if r["grounded_right"]]
        sat = [r for r in right if r.get("satisfied") and r["success"]]
        ground = [r["ground_ms"] for r in rs if r.get("ground_ms") is not None]
        replan = [r["replan_ms"] for r in rs if r.get("replan_ms") is not None]
        entry = {"episodes": len(rs), "grounded_right": len(right),
                 "satisfied": len(sat),
                 "satisfied_share": round(len(sat) / len(right), 4) if right else None,
                 "task_success": round(sum(r["success"] for r in rs) / len(rs), 4),
                 "baseline_success": round(sum(r["baseline_success"] for r in rs) / len(rs), 4),
                 "ground_ms_median": round(statistics.median(ground), 2) if ground else None,
                 "replan_ms_median": round(statistics.median(replan), 2) if replan else None,
                 "motion_s_median": round(statistics.median(r["motion_s"] for r in rs), 3),
                 "outcomes": {o: sum(r["outcome"] == o for r in rs)
                              for o in sorted({r["outcome"] for r in rs})}}
        if kind == "speed":
            for value, name in (("low", "slower"), ("high", "faster")):
                ratios = [r["speed_ratio"] for r in right if r["expected"][2] == value
                          and r["speed_ratio"] is not None]
                entry[f"{name}_peak_ratio_median"] = (round(statistics.median(ratios), 3)
                                                      if ratios else None)
        if kind == "orientation":
            exceeded = [r for r in right if (r["baseline_tilt"] or 0) > 10.0]
            entry["baseline_tilt_over_10deg"] = len(exceeded)
            entry["held_within_10deg_where_exceeded"] = sum(
                (r["tilt"] or 99) <= 10.0 for r in exceeded)
        out[kind] = entry
    return out


def compact(kind, expected, rec: dict) -> dict:
    after, base = rec["after"], rec.get("baseline", {}).get("after", {})
    phase = "carry" if rec["task"]["goal"] == "place" else "reach"
    return {"type": kind, "id": rec["id"], "correction": rec["correction"],
            "expected": list(expected), "symbols": rec["symbols"],
            "confident": rec["confident"], "grounded_right": grounded_right(rec["symbols"],
                                                                            expected),
            "replanned": rec["replanned"], "success": rec["success"], "outcome": rec["outcome"],
            "baseline_success": rec.get("baseline", {}).get("success", rec["success"]),
            "satisfied": rec.get("satisfied"), "ground_ms": rec["ground_ms"],
            "replan_ms": rec["replan_ms"],
            "speed_ratio": (round(after["peak_speed"] / base["peak_speed"], 4)
                            if after.get("peak_speed") and base.get("peak_speed") else None),
            "tilt": after.get("max_tilt_deg"), "baseline_tilt": base.get("max_tilt_deg"),
            "sides": after.get("sides"), "baseline_sides": base.get("sides"),
            "grasp": rec["grasp"].get("part"), "motion_s": rec["motion_s"].get(phase, 0.0)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--episodes", type=int, default=40, help="episodes per type (default 40)")
    p.add_argument("--quick", action="store_true", help="10 episodes per type")
    p.add_argument("--skip-loo", action="store_true", help="no leave-one-out of the DCG")
    p.add_argument("--fresh", action="store_true", help="ignore episodes already written")
    p.add_argument("--name", default="corrections_study",
                   help="results name: results/<name>.json and <name>_episodes.jsonl")
    p.add_argument("--summarise", action="store_true",
                   help="run no episode: summarise those already written")
    p.add_argument("--types", nargs="+", choices=tuple(STUDY), default=tuple(STUDY),
                   help="correction types to run (default: all)")
    args = p.parse_args()
    n = 10 if args.quick else args.episodes
    from vlgrasp.dcg.build import build_corrections_grounder

    RESULTS.mkdir(parents=True, exist_ok=True)
    partial = RESULTS / f"{args.name}_episodes.jsonl"
    done = {}
    if partial.exists() and not args.fresh:
        for line in partial.read_text().splitlines():
            r = json.loads(line)
            done[r["id"]] = r
    grounder = build_corrections_grounder()
    sim = Simulation()
    t0 = time.perf_counter()
    todo = [] if args.summarise else [e for e in episodes(n, args.types)
                                      if e[2].id not in done]
    baselines: dict = {}  # speed and position episodes of a seed share their baseline
    # --fresh starts the file again: appending would leave the old run's rows beside the new
    mode = "w" if args.fresh and not args.summarise else "a"
    with tempfile.TemporaryDirectory() as tmp, open(partial, mode) as log:
        for kind, expected, spec in tqdm(todo, desc="episodes", file=sys.stderr):
            rec = run_episode(spec, grounder, Path(tmp), sim=sim, baselines=baselines)
            row = compact(kind, expected, rec)
            done[spec.id] = row
            log.write(json.dumps(row) + "\n")
            log.flush()
    sim.close()
    wanted = {e[2].id for e in episodes(n, args.types)}
    records = [r for i, r in done.items() if i in wanted]
    result = {"protocol": f"{n} seeded episodes per type, each with and without the "
                          "correction (benchmarks/corrections_study.py)",
              "episodes_per_type": n, "episodes_run": len(records), "quick": bool(args.quick),
              "types": summarise(records),
              "run_seconds": round(time.perf_counter() - t0, 1)}
    if not args.skip_loo:
        from dcg_accuracy import corrections_report

        result["dcg_leave_one_out"] = corrections_report()
    path = write_result(args.name, result)
    print(json.dumps(result["types"], indent=1))
    print(f"-> {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
