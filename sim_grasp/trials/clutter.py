"""Clutter removal (vgn's protocol, Breyer et al. 2020): grasp a pile or a packed scene clear.

    python -m sim_grasp.trials --task clutter-removal --scene pile|packed --objects 5 \
        --rounds 100 --planner oracle|random|neural [--ckpt C] [--budget B] [--seed S]

A *round* builds one scene of `objects` known objects — a **pile** (dropped one by one over a
12 cm square from above the heap, in random orientations, each settled by physics before the
next falls: they touch and stack) or a **packed** scene (upright, at random free spots of a
26 cm square, `MIN_GAP` apart) — and then repeats: render the top-down RGB-D view (robot out of
sight), ask the planner for a grasp on `prompt`, execute it (`GraspExecutor.execute_any`: any
object lifted and held between both fingers through the hold is a success), remove the held
object, let the rest settle and remove what fell off the table.  The round ends when the table
is clear, after two failed grasps in a row, or after `budget` grasps.  The planner is asked
through its `plan_clutter` when it has one (any object will do: a planner whose referred object
has no clear grasp moves on to another, `sim_grasp.trials.planners`); a planner that finds no
clear grasp anywhere refuses (`NoClearGrasp`): nothing moves, and the round ends
`no_clear_grasp` — asked again, it would see the same scene (with `when_blocked="least"` it
grasps the least blocked candidate instead, and its record says `blocked`).

Metrics (vgn's two): **grasp success rate** = successful grasps / attempted grasps and
**percent cleared** = objects removed by grasps / objects in the scene, per round and pooled
over the rounds.  A round is named `<scene>/<objects>/<seed>/<index>` and is a pure function of
that id and the planner (`--scene-id` re-runs one).  The oracle grasps the highest object (the
top of the pile first) by its best labelled grasp, the next one after a failure (with its
clearance check: the first object in that order with a clear labelled grasp); other planners
see only the image and the prompt.  A refusal is not a grasp: it counts in `refusals`, not in
the attempts.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from sim_grasp.media.recording import VIDEO_FPS, write_video
from sim_grasp.robot.grasp_executor import (
    SUCCESS,
    GraspExecutor,
    ImageGrasp,
    TrialFailure,
    grasp_pose,
)
from sim_grasp.robot.panda import PandaBody
from sim_grasp.scenes.trial_scene import UnknownSceneError, noisy_view
from sim_grasp.trials import report
from sim_grasp.trials.planners import NoClearGrasp
from sim_grasp.trials.runner import RunOptions, TrialContext
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.generate import points_world
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import sample_spec
from vlgrasp.tabletop.scene import (
    SETTLE_STEPS,
    TABLE_HALF,
    TABLE_TOP_Z,
    WORKSPACE_CENTER,
    CameraSpec,
    TableScene,
)

SCENES = {"pile": 0, "packed": 1}  # their codes in the random stream
CLUTTER_STREAM = 7  # apart from the single-grasp trials' streams
PILE_HALF = 0.06  # m: a pile's objects fall over a 12 cm square
PILE_DROP_CLEARANCE = (0.02, 0.06)  # m above the heap's top each object starts
PILE_DROP_STEPS = 120  # 0.5 s of fall and settle per object
PACKED_HALF = 0.13  # m: a packed scene's objects stand in a 26 cm square
MAX_DRAWS = 30
SETTLE_AFTER_GRASP = 120  # steps (0.5 s) for the rest to settle after a removal
FELL_BELOW = TABLE_TOP_Z - 0.05  # m: an object this low has fallen off the table
DEFAULT_PROMPT = "Pick up the object."  # the training grammar's generic noun, no place
MAX_FAILURES_IN_A_ROW = 2
ROUND_CAMERA = CameraSpec()  # the dataset's camera, as the single-grasp trials
NO_CLEAR_GRASP = "no_clear_grasp"  # the planner's refusal: no grasp moved the arm
CHOICE_KEYS = ("clearance_mm", "candidates", "object", "passed_over", "moved_on", "blocked")


def round_id(scene: str, objects: int, seed: int, index: int) -> str:
    return f"{scene}/{objects}/{seed}/{index}"


def parse_round_id(rid: str) -> tuple[str, int, int, int]:
    """(scene, objects, seed, index) of a round id; `UnknownSceneError` otherwise."""
    parts = str(rid).split("/")
    if len(parts) != 4 or parts[0] not in SCENES:
        raise UnknownSceneError(f"round id {rid!r} is not <pile|packed>/<objects>/<seed>/<i>")
    try:
        objects, seed, index = (int(p) for p in parts[1:])
    except ValueError as e:
        raise UnknownSceneError(f"round id {rid!r}: objects, seed and index are integers") from e
    if objects < 1 or seed < 0 or index < 0:
        raise UnknownSceneError(f"round id {rid!r}: objects ≥ 1, seed and index ≥ 0")
    return parts[0], objects, seed, index


def build_pile(table: TableScene, specs, rng: np.random.Generator) -> bool:
    """Drop `specs` one by one over the workspace centre; False when one left the table."""
    table.measure(specs)
    table.reset()
    c = table.client
    for spec in specs:
        obj = table.load(spec)
        quat = pb.getQuaternionFromEuler(rng.uniform(-np.pi, np.pi, size=3).tolist())
        pb.resetBasePositionAndOrientation(obj.body, [0, 0, -2], quat, physicsClientId=c)
        lo, hi = (np.asarray(v) for v in pb.getAABB(obj.body, physicsClientId=c))
        heap_top = max([TABLE_TOP_Z] + [pb.getAABB(o.body, physicsClientId=c)[1][2]
                                        for o in table.objects])
        xy = np.asarray(WORKSPACE_CENTER) + rng.uniform(-PILE_HALF, PILE_HALF, size=2)
        z_low = heap_top + rng.uniform(*PILE_DROP_CLEARANCE)
        base = np.array([xy[0], xy[1], z_low - lo[2] - 2.0])  # lo is measured at z = -2
        pb.resetBasePositionAndOrientation(obj.body, base.tolist(), quat, physicsClientId=c)
        table.objects.append(obj)
        for _ in range(PILE_DROP_STEPS):
            pb.stepSimulation(physicsClientId=c)
    for _ in range(SETTLE_STEPS):
        pb.stepSimulation(physicsClientId=c)
    return all(on_table(table, o.body) for o in table.objects)


def build_packed(table: TableScene, specs, rng: np.random.Generator) -> bool:
    """Stand `specs` upright in a small square; False unless every one found a spot."""
    ok = table.build(specs, rng, center=WORKSPACE_CENTER, half=PACKED_HALF)
    return ok and len(table.objects) == len(specs)


def on_table(table: TableScene, body: int) -> bool:
    pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=table.client)
    inside = (abs(pos[0] - WORKSPACE_CENTER[0]) <= TABLE_HALF[0]
              and abs(pos[1] - WORKSPACE_CENTER[1]) <= TABLE_HALF[1])
    return inside and pos[2] > FELL_BELOW


def build_round(table: TableScene, rid: str) -> None:
    """Build round `rid`'s scene on `table` (a pure function of the id)."""
    kind, objects, seed, index = parse_round_id(rid)
    rng = np.random.default_rng([seed, CLUTTER_STREAM, SCENES[kind], objects, index])
    build = build_pile if kind == "pile" else build_packed
    for _ in range(MAX_DRAWS):
        specs = [sample_spec(rng, novel=False) for _ in range(objects)]
        if build(table, specs, rng):
            return
    raise RuntimeError(f"no usable {kind} of {objects} objects in {MAX_DRAWS} draws")


@dataclass
class ClutterView:
    """One grasp's observation, as the planners' `set_truth` expects a scene: `grasps` are the
    labelled grasps of `target`, the highest object that has any (the oracle's choice);
    `objects` lists every object with labelled grasps as (index, grasps), `target` first and
    then on in the oracle's order."""

    scene_id: str
    camera: Camera
    rgb: np.ndarray
    depth: np.ndarray
    labels: np.ndarray
    text: str
    target: int
    grasps: np.ndarray
    bodies: list[int]
    objects: list = field(default_factory=list)
    failed: list = field(default_factory=list)  # this streak's failed grasps {x, y, ...} px


def observe(table: TableScene, camera: Camera, sid: str, prompt: str, options: RunOptions,
            skip: int = 0) -> ClutterView:
    """The view for the next grasp.  The oracle's object is the highest with labelled grasps
    or, after `skip` failures in a row, the `skip`-th next one: labels come from what the
    camera sees, and an object hidden under the chosen one can block its grasp — the same
    grasp asked again would fail again."""
    rgb, depth, labels = table.render(camera)
    cloud = points_world(camera, depth)
    height = np.where(np.isfinite(cloud[..., 2]), cloud[..., 2], -np.inf)
    tops = [float(height[labels == i].max()) if np.any(labels == i) else -np.inf
            for i in range(len(table.objects))]
    candidates = []
    for i in np.argsort(tops)[::-1]:
        if np.isfinite(tops[i]):
            found = sample_grasps(cloud, labels, int(i), camera, np.random.default_rng(0))
            if len(found.positive):
                candidates.append((int(i), found.positive))
    first = skip % len(candidates) if candidates else 0
    ordered = candidates[first:] + candidates[:first]
    target, grasps = ordered[0] if candidates else (-1, np.zeros((0, 5)))
    view = ClutterView(sid, camera, rgb, depth, labels, prompt, target, grasps,
                       [o.body for o in table.objects], ordered)
    return noisy_view(table, view, options.noise) if target >= 0 else view


def grasp_once(ctx: TrialContext, planner, options: RunOptions, view: ClutterView,
               name: str, frames: list) -> dict:
    """One attempt: plan, convert, execute on a freshly loaded Panda; the attempt's record."""
    attempt: dict = {"outcome": None, "detail": "", "grasp": None, "held": None}
    if hasattr(planner, "set_truth"):
        planner.set_truth(view)
    if hasattr(planner, "set_failed"):  # the same view would give the same failed grasp
        planner.set_failed(view.failed)
    plan = getattr(planner, "plan_clutter", planner)
    try:
        raw = plan(view.rgb.copy(), view.depth.copy(), view.text, view.camera)
        grasp = ImageGrasp.parse(raw)
        attempt["grasp"] = {k: round(v, 3) for k, v in grasp.as_dict().items()}
        attempt.update({k: raw[k] for k in CHOICE_KEYS if isinstance(raw, dict) and k in raw})
        pose = grasp_pose(grasp, view.depth, view.camera)
    except NoClearGrasp as e:
        return {**attempt, "outcome": NO_CLEAR_GRASP, "detail": str(e)}
    except TrialFailure as e:
        return {**attempt, "outcome": e.reason, "detail": e.detail}
    except Exception as e:
        return {**attempt, "outcome": "planner_error", "detail": f"{type(e).__name__}: {e}"}
    robot = PandaBody(ctx.engine, ctx.kin)
    names = {o.body: f"obj{i}" for i, o in enumerate(ctx.table.objects)}
    try:
        with options.recorder(ctx, robot) as recorder:
            result = GraspExecutor(ctx.engine, robot, ctx.kin).execute_any(
                pose, view.bodies, names)
        frames.extend(recorder.frames)
        attempt.update(options.save(recorder, name, video=False))
    finally:
        pb.removeBody(robot.body, physicsClientId=ctx.engine.client)
    held = names.get(result.held) if result.held is not None else None
    return {**attempt, "outcome": result.outcome, "detail": result.detail, "held": held,
            "lift_m": round(result.lift_m, 4), "held_body": result.held}


def run_round(ctx: TrialContext, planner, options: RunOptions, index: int, rid: str,
              budget: int, prompt: str):
    """One round → (record, first view, last after-frame); never raises for bad input."""
    record: dict = {"trial": index, "scene_id": rid, "objects": 0, "attempts": 0,
                    "successes": 0, "removed": 0, "fell_off": 0, "refusals": 0, "end": None,
                    "grasps": [], "text": prompt}
    blank = np.full((report.FRAME_PX, report.FRAME_PX, 3), 200, np.uint8)
    try:
        build_round(ctx.table, rid)
    except (UnknownSceneError, RuntimeError) as e:
        end = "unknown_scene" if isinstance(e, UnknownSceneError) else "error"
        record.update(end=end, outcome=end, detail=str(e))
        return record, blank, blank
    ctx.engine.configure()
    ctx.engine.reset_clock()
    camera = ROUND_CAMERA.camera()
    record["objects"] = len(ctx.table.objects)
    first, frames, in_a_row, streak = None, [], 0, []
    while True:
        if not ctx.table.objects:
            record["end"] = "cleared"
            break
        if in_a_row >= MAX_FAILURES_IN_A_ROW or record["attempts"] >= budget:
            record["end"] = "two_failures" if in_a_row >= MAX_FAILURES_IN_A_ROW else "budget"
            break
        k = record["attempts"]
        view = observe(ctx.table, camera, f"{rid}/{k}", prompt, options, skip=in_a_row)
        view.failed = list(streak)
        first = first if first is not None else view.rgb
        attempt = grasp_once(ctx, planner, options, view, f"{index:04d}_{k:02d}", frames)
        if attempt["outcome"] == NO_CLEAR_GRASP:  # nothing moved: the same view, the same answer
            record["refusals"] += 1
            record["grasps"].append(attempt)
            record["end"] = NO_CLEAR_GRASP
            break
        record["attempts"] += 1
        held = attempt.pop("held_body", None)
        if attempt["outcome"] == SUCCESS:
            record["successes"] += 1
            record["removed"] += 1
            in_a_row, streak = 0, []
            _remove(ctx.table, held)
        else:
            in_a_row += 1
            if attempt["grasp"] is not None:
                streak.append(attempt["grasp"])
        ctx.engine.step(SETTLE_AFTER_GRASP)
        for obj in [o for o in ctx.table.objects if not on_table(ctx.table, o.body)]:
            record["fell_off"] += 1
            _remove(ctx.table, obj.body)
        record["grasps"].append(attempt)
    record["outcome"] = record["end"]
    record["cleared"] = round(record["removed"] / max(record["objects"], 1), 4)
    if options.video:
        path = write_video(options.out / "videos" / f"{index:04d}.{options.video}", frames,
                           VIDEO_FPS)
        record["video"] = str(path) if path else None
    after = report.fit(ctx.table.render(ctx.after_camera)[0])
    return record, report.fit(first if first is not None else blank), after


def _remove(table: TableScene, body: int) -> None:
    pb.removeBody(body, physicsClientId=table.client)
    table.objects = [o for o in table.objects if o.body != body]


def summarize_rounds(records: list[dict]) -> dict:
    """vgn's metrics pooled over rounds, with the success rate's Wilson 95 % interval."""
    attempts = sum(r["attempts"] for r in records)
    successes = sum(r["successes"] for r in records)
    objects = sum(r["objects"] for r in records)
    removed = sum(r["removed"] for r in records)
    lo, hi = report.wilson_interval(successes, attempts)
    ends: dict[str, int] = {}
    for r in records:
        ends[r["end"]] = ends.get(r["end"], 0) + 1
    failures: dict[str, int] = {}
    for r in records:
        for g in r["grasps"]:
            if g["outcome"] not in (SUCCESS, NO_CLEAR_GRASP):
                failures[g["outcome"]] = failures.get(g["outcome"], 0) + 1
    seconds = [r["seconds"] for r in records if "seconds" in r]
    return {"rounds": len(records), "attempts": attempts, "successes": successes,
            "success_rate": round(successes / attempts, 4) if attempts else 0.0,
            "ci95": [round(lo, 4), round(hi, 4)], "objects": objects, "removed": removed,
            "percent_cleared": round(100.0 * removed / objects, 2) if objects else 0.0,
            "fell_off": sum(r["fell_off"] for r in records),
            "refusals": sum(r.get("refusals", 0) for r in records),
            "ends": dict(sorted(ends.items())),
            "failures": dict(sorted(failures.items())),
            "seconds_per_round": round(float(np.mean(seconds)), 3) if seconds else 0.0}
