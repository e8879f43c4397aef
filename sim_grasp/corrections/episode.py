"""One corrections episode, end to end: scene → command → plan → execution → correction →
re-plan → measured properties (the body of `python -m sim_grasp.corrections`).

`run_episode(spec, grounder, folder)` returns the episode's JSON record (see
`python -m sim_grasp.corrections`) and writes `folder/<id>/trajectory.npz` and `path.png`.
Everything is a pure function of the spec: scenes are seeded, the optimiser has no randomness,
PyBullet steps deterministically.

A command naming an object the scene does not hold is refused before anything moves (the
record's `outcome` is `refused`, with the grounder's `refusal` sentence); a correction time
past the end of the planned motion is a `TimingError`.  A STOP correction's record carries
`stop` (the word, the commanded stop and the measured time to standstill, `standstill_s`).
"""

from __future__ import annotations

import io
import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_grasp.corrections.path_measures import measure, satisfied, standstill_s, tool_clearance
from sim_grasp.corrections.pick_place import KEEP_AWAY, OPTIMISED, PHASES, PlanFailure, TaskPlanner
from sim_grasp.corrections.plan_execution import TaskExecutor
from sim_grasp.corrections.task_terms import TaskError, apply_symbols, task_from_command
from sim_grasp.robot.engine import TIME_STEP, Engine
from sim_grasp.robot.panda import Q_HOME, PandaBody, PandaKinematics
from sim_grasp.scenes.task_scene import SceneError, build_seed_scene, build_world_scene
from vlgrasp.core.io import atomic_write_bytes
from vlgrasp.core.world import World, WorldSchemaError, load_world
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import TableScene

PHASE_NAMES = tuple(dict.fromkeys(p for ps in PHASES.values() for p in ps))


class SpecError(ValueError):
    """A bad episode: its message names the file and line (batch) or the argument."""


class TimingError(SpecError):
    """The correction's time is past the end of the planned motion (a usage error)."""


class Refused(Exception):  # noqa: N818 - a refusal is an answer, not a failure
    """The command names what the scene does not hold; `sentence` says so."""

    def __init__(self, sentence: str):
        super().__init__(sentence)
        self.sentence = sentence


@dataclass(frozen=True)
class EpisodeSpec:
    id: str
    command: str
    correction: str
    at: float | None = 0.3  # fraction of the planned duration
    at_s: float | None = None  # or seconds
    scene_seed: int | None = 0
    world: Path | None = None
    baseline_correction: str | None = None  # the baseline run's correction (None: none)
    at_phase: str | None = None  # `at` is a fraction of this phase (reach, carry …) instead
    at_s_name: str = "`at_s`"  # how an error names `at_s`: the argument or the batch line's key

    @classmethod
    def from_args(cls, args) -> EpisodeSpec:
        spec = cls(args.id or (f"seed{args.seed}" if args.world is None else args.world.stem),
                   args.command, args.correction, args.at, args.at_s,
                   None if args.world else args.seed, args.world, None, args.at_phase,
                   "--at-s")
        spec.check("the arguments")
        return spec

    def check(self, where: str) -> None:
        if self.at_s is None and not (self.at is not None and 0.0 < self.at <= 1.0):
            raise SpecError(f"{where}: `at` must be a fraction in (0, 1], got {self.at}")
        if self.at_s is not None and not (np.isfinite(self.at_s) and self.at_s >= 0):
            raise SpecError(f"{where}: `at_s` must be ≥ 0 seconds, got {self.at_s}")
        if self.world is None and (self.scene_seed is None or self.scene_seed < 0):
            raise SpecError(f"{where}: give a `world` file or a `scene_seed` ≥ 0")
        if not self.command or not str(self.command).strip():
            raise SpecError(f"{where}: a correction needs a running command (`command`)")
        if self.at_phase is not None and self.at_phase not in PHASE_NAMES:
            raise SpecError(f"{where}: `at_phase` {self.at_phase!r} is not one of "
                            f"{', '.join(PHASE_NAMES)}")
        if "/" in self.id or self.id in ("", ".", ".."):
            raise SpecError(f"{where}: `id` {self.id!r} must be a plain name")
        if self.world is not None:
            load_world_file(self.world, where)  # refused before any episode runs


def load_world_file(path: Path, where: str | None = None) -> World:
    """The world of `path`; a missing or malformed file (NaN included) raises `SpecError`
    naming it (after `where`, the argument or batch line that gave it)."""
    try:
        return load_world(path)
    except (OSError, WorldSchemaError, ValueError) as e:
        text = str(e) if str(path) in str(e) else f"{path}: {e}"
        raise SpecError(f"{where}: {text}" if where else text) from None


def read_batch(path: Path) -> list[EpisodeSpec]:
    """The episodes of a JSON Lines file; `SpecError` naming the file and line."""
    specs, seen = [], set()
    for n, line in enumerate(Path(path).read_text().splitlines(), 1):
        if not line.strip():
            continue
        where = f"{path}:{n}"
        try:
            d = json.loads(line)
        except ValueError as e:
            raise SpecError(f"{where}: not JSON ({e})") from None
        if not isinstance(d, dict):
            raise SpecError(f"{where}: expected an object")
        unknown = set(d) - {"id", "world", "scene_seed", "command", "correction", "at", "at_s",
                            "baseline_correction", "at_phase"}
        if unknown:
            raise SpecError(f"{where}: unknown keys {sorted(unknown)}")
        if ("world" in d) == ("scene_seed" in d):
            raise SpecError(f"{where}: give exactly one of `world` and `scene_seed`")
        for key in ("id", "command", "correction"):
            if not isinstance(d.get(key), str):
                raise SpecError(f"{where}: `{key}` must be a string")
        if d["id"] in seen:
            raise SpecError(f"{where}: duplicate id {d['id']!r}")
        seen.add(d["id"])
        world = None
        if "world" in d:
            world = Path(d["world"])
            world = world if world.is_absolute() else Path(path).parent / world
        seed = d.get("scene_seed")
        if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
            raise SpecError(f"{where}: `scene_seed` must be an integer")
        at, at_s = d.get("at", None if "at_s" in d else 0.3), d.get("at_s")
        for key, v in (("at", at), ("at_s", at_s)):
            if v is not None and (isinstance(v, bool) or not isinstance(v, int | float)):
                raise SpecError(f"{where}: `{key}` must be a number")
        spec = EpisodeSpec(d["id"], d["command"], d["correction"], at, at_s, seed, world,
                           d.get("baseline_correction"), d.get("at_phase"), f"{where}: `at_s`")
        spec.check(where)
        specs.append(spec)
    if not specs:
        raise SpecError(f"{path}: no episodes")
    return specs


class Simulation:
    """One PyBullet client with the Panda's kinematics, rebuilt per episode."""

    def __init__(self, gui: bool = False):
        self.engine = Engine(pb.connect(pb.GUI) if gui else None)
        self.engine.owns = True
        self.table = TableScene(self.engine.client)
        self.kin = PandaKinematics()

    def scene(self, spec: EpisodeSpec):
        if spec.world is not None:
            world = load_world_file(spec.world)
            try:
                scene = build_world_scene(self.table, world, str(spec.world))
            except SceneError as e:
                raise SpecError(str(e)) from None
        else:
            scene = build_seed_scene(self.table, int(spec.scene_seed))
        self.engine.configure()
        robot = PandaBody(self.engine, self.kin)
        return scene, robot

    def close(self) -> None:
        self.engine.close()


def _phase_seconds(arrays: dict) -> dict:
    """Simulated seconds spent in each phase."""
    phases, counts = np.unique(arrays["phase"], return_counts=True)
    return {str(p): round(float(c) * TIME_STEP, 3) for p, c in zip(phases, counts, strict=True)}


def _boxes(scene) -> dict:
    return {oid: (scene.geometry(oid).aabb_lo, scene.geometry(oid).aabb_hi)
            for oid in scene.bodies}


def _run(sim: Simulation, spec: EpisodeSpec, grounder, correction: str | None, video=None):
    """(episode, scene, task, at_s, boxes): one run of the spec with `correction` (None: the
    command alone)."""
    scene, robot = sim.scene(spec)
    world: World = scene.world
    refusal = grounder.refusal(spec.command, world)
    if refusal:
        raise Refused(refusal)
    context = grounder.context_symbols(spec.command, world)
    try:
        task = task_from_command(spec.command, world, context)
    except TaskError as e:
        raise SpecError(f"{spec.id}: {e}") from None
    planner = TaskPlanner(sim.kin, scene)
    try:
        plan = planner.plan(task, "reach", Q_HOME)
    except PlanFailure:
        plan = []
    at_s = spec.at_s
    total = sum(s.duration for s in plan)
    if at_s is not None and plan and at_s > total:
        raise TimingError(f"{spec.at_s_name} {at_s:g} s is past the end of the motion: the plan "
                          f"of {spec.command!r} lasts {total:.2f} s")
    if at_s is None:
        start, span = 0.0, sum(s.duration for s in plan)
        if spec.at_phase is not None:
            phases = [s.phase for s in plan]
            if spec.at_phase not in phases:
                raise SpecError(f"{spec.id}: the plan of {spec.command!r} has no "
                                f"{spec.at_phase} phase")
            k = phases.index(spec.at_phase)
            start, span = sum(s.duration for s in plan[:k]), plan[k].duration
        at_s = start + spec.at * span
    executor = TaskExecutor(sim.engine, robot, sim.kin, scene, planner,
                            camera_follow=video.capture if video else None)

    def correct(running):
        t0 = time.perf_counter()
        c = grounder.correct(spec.command, correction, world)
        info = {"ground_ms": round((time.perf_counter() - t0) * 1e3, 2),
                "heard_s": round(sim.engine.t, 3), **c.to_dict()}
        info.pop("phrases", None)
        if not c.confident or not c.symbols:
            info["message"] = ((c.message or "no planner symbol").removesuffix(
                "; the prior command stands") + "; the arm keeps its plan")
            info["replanned"] = False
            return None, info
        return apply_symbols(running, c.symbols), info

    boxes = _boxes(scene)
    episode = executor.run(task, at_s, correct if correction else None)
    return episode, scene, task, at_s, boxes


def refused_record(spec: EpisodeSpec, sentence: str) -> dict:
    """The record of a refused command: nothing planned, nothing executed (the resolvers'
    refusal keys: no objects, not confident, confidence 0, the sentence)."""
    return {"id": spec.id, "command": spec.command, "correction": spec.correction,
            "scene_seed": spec.scene_seed,
            "world": None if spec.world is None else str(spec.world),
            "object_ids": [], "confident": False, "confidence": 0.0, "refusal": sentence,
            "executed": False, "replanned": False, "success": False, "outcome": "refused",
            "detail": sentence}


def stop_record(arrays: dict, correction: dict, at_s: float) -> dict:
    """The stop of a STOP correction: when the word came and was heard, the commanded
    deceleration's length, and the measured seconds from the word to standstill."""
    return {"word_s": round(at_s, 4), "heard_s": correction.get("heard_s"),
            "commanded_stop_s": correction.get("stop_commanded_s"),
            "standstill_s": (None if (s := standstill_s(arrays["t"], arrays["qd"], at_s)) is None
                             else round(s, 4))}


def keep_away_record(arrays, split, base_arrays, base_start, boxes, away) -> dict:
    """Per object kept away from: the tool's smallest distance to its box after the correction,
    over the whole rest of the path (`path`) and over the optimised motions the keep-away term
    shapes (`optimised`; the Cartesian lines to the grasp and the place keep their paths), and
    the same of the uncorrected run from the same time (`baseline_*`) when there is one."""
    out = {}
    for oid in away:
        lo, hi = boxes[oid]
        d = {"path": tool_clearance(arrays, slice(split, None), lo, hi),
             "optimised": tool_clearance(arrays, slice(split, None), lo, hi, OPTIMISED)}
        if base_arrays is not None:
            d["baseline_path"] = tool_clearance(base_arrays, slice(base_start, None), lo, hi)
            d["baseline_optimised"] = tool_clearance(base_arrays, slice(base_start, None), lo,
                                                     hi, OPTIMISED)
        out[oid] = d
    return out


def run_episode(spec: EpisodeSpec, grounder, folder: Path, baseline: bool = True,
                gui: bool = False, video: bool = False, sim: Simulation | None = None,
                baselines: dict | None = None) -> dict:
    """Run `spec` (and its uncorrected baseline) and write its files; the JSON record.

    The baseline is skipped when the correction changed nothing (not re-planned: the run is its
    own baseline); `baselines` (a dict the caller keeps) shares baseline runs between specs of
    the same scene, command and baseline correction."""
    from sim_grasp.media.episode_pictures import VideoRecorder, plot_paths

    own = sim is None
    sim = sim or Simulation(gui)
    try:
        recorder = VideoRecorder(sim.engine.client) if video else None
        try:
            ep, scene, task, at_s, boxes = _run(sim, spec, grounder, spec.correction, recorder)
        except Refused as r:
            return refused_record(spec, r.sentence)
        base = None
        if baseline and (ep.correction.get("replanned") or spec.baseline_correction):
            key = (spec.scene_seed, str(spec.world), spec.command, spec.baseline_correction)
            if baselines is not None and key in baselines:
                base = baselines[key]
            else:
                base = _run(sim, spec, grounder, spec.baseline_correction)[0]
                if baselines is not None:
                    baselines[key] = base
    finally:
        if own:
            sim.close()
    arrays = ep.log.arrays()
    ci = ep.correction_index
    split = ci if ci >= 0 else len(arrays["t"])
    path_phases = ("carry",) if task.goal == "place" else ("reach",)
    held = task.object_id
    rec = {"id": spec.id, "command": spec.command, "correction": spec.correction,
           "scene_seed": spec.scene_seed, "world": None if spec.world is None else str(spec.world),
           "at": spec.at, "at_phase": spec.at_phase, "at_s": round(at_s, 3), "task": task.to_dict(),
           "corrected_task": ep.task.to_dict(),
           "symbols": ep.correction.get("symbols", []),
           "context": ep.correction.get("context", []),
           "merged": ep.correction.get("merged", []),
           "confidence": ep.correction.get("confidence"),
           "confident": ep.correction.get("confident"),
           "message": ep.correction.get("message", ""),
           "replanned": bool(ep.correction.get("replanned", False)),
           "success": ep.outcome == "success", "outcome": ep.outcome, "detail": ep.detail,
           "correction_index": ci,
           "before": measure(arrays, slice(0, split), boxes, held, path_phases),
           "after": measure(arrays, slice(split, None), boxes, held, path_phases),
           "grasp": ep.grasp, "ground_ms": ep.correction.get("ground_ms"),
           "replan_ms": (round(ep.correction["replan_ms"], 2)
                         if "replan_ms" in ep.correction else None),
           "plan_ms": round(ep.plan_ms, 2),
           "motion_s": _phase_seconds(base.log.arrays() if base is not None else arrays)}
    b, start = None, 0
    if base is not None:
        b = base.log.arrays()
        start = int(np.searchsorted(b["t"], arrays["t"][split] if split < len(arrays["t"])
                                    else b["t"][-1]))
        rec["baseline"] = {"correction": spec.baseline_correction,
                           "success": base.outcome == "success", "outcome": base.outcome,
                           "after": measure(b, slice(start, None), boxes, held, path_phases),
                           "whole": measure(b, slice(0, None), boxes, held, path_phases),
                           "grasp": base.grasp}
        rec["satisfied"] = (satisfied("", rec["symbols"], rec["after"],
                                      rec["baseline"]["after"], ep.grasp)
                            if rec["replanned"] else None)
    if ep.correction.get("stopped"):
        rec["stop"] = stop_record(arrays, ep.correction, at_s)
        rec["after"]["standstill_s"] = rec["stop"]["standstill_s"]
        rec["satisfied"] = satisfied("", rec["symbols"], rec["after"], {}, ep.grasp)
    away = [oid for oid, region in ep.task.penalties if region in KEEP_AWAY and oid in boxes]
    if away:
        rec["keep_away"] = keep_away_record(arrays, split, b, start, boxes, away)
    out = Path(folder) / spec.id
    out.mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    np.savez_compressed(buf, t=arrays["t"], q=arrays["q"], qd=arrays["qd"], q_cmd=arrays["q_cmd"],
                        ee_pose=arrays["ee_pose"], object_pose=arrays["object_pose"],
                        phase=arrays["phase"], correction_index=np.int64(ci))
    atomic_write_bytes(out / "trajectory.npz", buf.getvalue())
    plot_paths(out / "path.png", arrays, split,
               base.log.arrays() if base is not None else None, boxes, spec)
    rec["trajectory"] = str(out / "trajectory.npz")
    if recorder is not None:
        rec["video"] = str(recorder.write(out / "episode"))
    return rec
