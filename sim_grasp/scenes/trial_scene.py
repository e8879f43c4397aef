"""Trial scenes: the synthetic generator's table-top, a referred object and its command.

A scene is named by a *scene id* and is a pure function of it:

* `<category>/<seed>/<index>` — a fresh scene of one of the four generalisation tests of the
  Language-Grasp paper's Table I (`CATEGORIES`), drawn from
  `default_rng([seed, SIM_STREAM, code, index])`;
* `dataset/<seed>/<index>` — scene `index` of the synthetic dataset generated with `seed` (the
  generator's default `max_objects` and image size), rebuilt exactly as
  `vlgrasp.data.synthetic.generate.generate_scene` builds it.

Both are built by the dataset's own `TableScene`, catalogue and camera.  The referred object is
one that has ground-truth grasps and a clear-cut referring expression (`choose_expressions`);
the command is that expression as a person types it — in the training grammar
(`expressions.command_text`) or, for the categories with `heldout_phrasing`, in the held-out
grammar (`phrasing.grammar("heldout")`, for evaluation only), from a stream of its own so
that the scene and the referent stay those of the same id in the training grammar.
`new_commands` is `seen`'s scenes and referents in held-out words.  Everything is chosen
before any planner runs, so every planner faces the same trials.

`noisy_view` re-observes a built scene through a `SensorNoise` (the clean-sensor trial is the
same scene and command).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim_grasp.robot.sensors import SensorNoise
from vlgrasp.core.world import Camera, World
from vlgrasp.data.synthetic.expressions import choose_expressions
from vlgrasp.data.synthetic.generate import (
    MAX_TRIES,
    MIN_VISIBLE_PX,
    GeneratorConfig,
    build_random_scene,
    points_world,
    split_of,
    world_from_scene,
)
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.data.synthetic.phrasing import grammar, phrase
from vlgrasp.language.semantics import Ref
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import ObjectSpec, sample_spec
from vlgrasp.tabletop.scene import CameraSpec, TableScene

SIM_STREAM = 5  # keeps trial random streams apart from the dataset's ([seed, index], …)
PHRASING_STREAM = 6  # the held-out grammar's words: apart from the scene's stream
DATASET = "dataset"


@dataclass(frozen=True)
class Category:
    """One generalisation test: which object pool, how many objects, which poses."""

    code: int
    description: str
    novel: bool  # the held-out shape pool (never in the training splits)
    objects: tuple[int, int]  # inclusive range of the number of objects
    unseen_pose: bool = False  # objects tipped onto a side or upside down
    paper: str = ""  # the Language-Grasp paper's Table I, real robot, 20 trials
    heldout_phrasing: bool = False  # commands in the held-out grammar (never in training)
    layout: int | None = None  # the scenes of the category with this code (default: own)

    @property
    def layout_code(self) -> int:
        return self.code if self.layout is None else self.layout


CATEGORIES: dict[str, Category] = {
    # `seen` keeps the training grammar: the control for `new_commands` (same scenes).
    "seen": Category(0, "seen objects, commands in the training grammar", False, (2, 5),
                     paper="16/20 (the paper's row is new_commands)"),
    "unseen": Category(1, "new language commands for unseen objects", True, (2, 5),
                       paper="13/20", heldout_phrasing=True),
    "clutter": Category(2, "grasp unseen objects in the clutter", True, (6, 8), paper="18/20"),
    "unseen_pose": Category(3, "grasp known objects with unseen poses", False, (2, 5),
                            unseen_pose=True, paper="15/20"),
    "new_commands": Category(4, "new language commands for seen objects", False, (2, 5),
                             paper="16/20", heldout_phrasing=True, layout=0),
}

# Resting poses the generator never makes (it only turns objects about z): on a side, on an
# end, upside down.
TIPS = ((np.pi / 2, 0.0), (-np.pi / 2, 0.0), (0.0, np.pi / 2), (0.0, -np.pi / 2), (np.pi, 0.0))


class UnknownSceneError(ValueError):
    """A scene id that names no scene (malformed, unknown category, negative index)."""


@dataclass
class TrialScene:
    """A built scene ready for a trial: the observation, the command and the ground truth.

    `grasps` (N, 5) are the referred object's ground-truth rectangles (best first) in the
    observation's image; `bodies[i]` is the PyBullet body of `world.objects[i]`.
    """

    scene_id: str
    category: str
    camera: Camera
    rgb: np.ndarray  # (H, W, 3) uint8
    depth: np.ndarray  # (H, W) float32 m
    labels: np.ndarray  # (H, W) int16, object index or -1
    world: World
    target: int  # index into world.objects / bodies
    text: str
    grasps: np.ndarray
    bodies: list[int]
    ref: Ref | None = None  # the description the command says


def scene_id(category: str, seed: int, index: int) -> str:
    """The id of fresh scene `index` of `category` for `seed`."""
    return f"{category}/{seed}/{index}"


def parse_scene_id(sid: str) -> tuple[str, int, int]:
    """(category or `dataset`, seed, index) of a scene id; `UnknownSceneError` otherwise."""
    parts = str(sid).split("/")
    if len(parts) != 3:
        raise UnknownSceneError(f"scene id {sid!r} is not <category>/<seed>/<index>")
    kind, seed_text, index_text = parts
    if kind not in CATEGORIES and kind != DATASET:
        raise UnknownSceneError(f"scene id {sid!r}: unknown category {kind!r} "
                                f"(known: {', '.join([*CATEGORIES, DATASET])})")
    try:
        seed, index = int(seed_text), int(index_text)
    except ValueError as e:
        raise UnknownSceneError(f"scene id {sid!r}: seed and index must be integers") from e
    if seed < 0 or index < 0:
        raise UnknownSceneError(f"scene id {sid!r}: seed and index must be ≥ 0")
    return kind, seed, index


def tipped(spec: ObjectSpec, rng: np.random.Generator) -> ObjectSpec:
    """`spec` turned onto a random one of `TIPS` (applied after its own base rotation)."""
    roll, pitch = TIPS[int(rng.integers(len(TIPS)))]
    q_tip = pb.getQuaternionFromEuler([roll, pitch, 0.0])
    q_own = pb.getQuaternionFromEuler(spec.rpy)
    _, q = pb.multiplyTransforms([0, 0, 0], q_tip, [0, 0, 0], q_own)
    return replace(spec, rpy=tuple(float(a) for a in pb.getEulerFromQuaternion(q)))


def build_category_scene(table: TableScene, camera: Camera, category: Category,
                         rng: np.random.Generator):
    """Draw and settle a scene of `category` (the generator's `build_random_scene` with the
    category's object count and poses); returns (rgb, depth, labels)."""
    lo, hi = category.objects
    for _ in range(MAX_TRIES):
        n = int(rng.integers(lo, hi + 1))
        specs = [sample_spec(rng, category.novel) for _ in range(n)]
        if category.unseen_pose:
            specs = [tipped(s, rng) for s in specs]
        if not table.build(specs, rng) or len(table.objects) < lo:
            continue
        rgb, depth, labels = table.render(camera)
        counts = np.bincount(labels.reshape(-1) + 1, minlength=len(table.objects) + 1)[1:]
        if np.all(counts >= MIN_VISIBLE_PX):
            return rgb, depth, labels
    raise RuntimeError(f"no usable {category.description!r} scene in {MAX_TRIES} draws")


def _choose_target(table: TableScene, camera: Camera, rgb, depth, labels, rng):
    """(world, target index, text, grasps) for a graspable, describable object, or None."""
    world = world_from_scene(table, camera, labels)
    cloud = points_world(camera, depth)
    for i in rng.permutation(len(table.objects)):
        grasps = sample_grasps(cloud, labels, int(i), camera, rng)
        if len(grasps.positive) == 0:
            continue
        sentences = choose_expressions(world, world.objects[int(i)], rng, count=1)
        if sentences:
            ref, _, raw = sentences[0]
            return world, int(i), raw, grasps.positive, ref
    return None


TRIAL_CAMERA = CameraSpec()  # the dataset's camera


def load_scene(table: TableScene, sid: str, camera_spec: CameraSpec = TRIAL_CAMERA,
               max_redraws: int = 10) -> TrialScene:
    """Build the scene `sid` on `table` and choose its referred object and command.

    A fresh scene whose objects are all ungraspable or indescribable is redrawn (from the same
    stream, so still a pure function of the id); a dataset scene cannot be, and raises
    `UnknownSceneError` naming it.
    """
    kind, seed, index = parse_scene_id(sid)
    camera = camera_spec.camera()
    if kind == DATASET:
        cfg = GeneratorConfig(seed=seed)
        rng = np.random.default_rng([seed, index])
        novel = split_of(seed, index) == "novel"
        rgb, depth, labels = build_random_scene(rng, novel, cfg.max_objects, table, camera)
        chosen = _choose_target(table, camera, rgb, depth, labels, rng)
        category = "unseen" if novel else "seen"
    else:
        cat = CATEGORIES[kind]
        rng = np.random.default_rng([seed, SIM_STREAM, cat.layout_code, index])
        chosen = None
        for _ in range(max_redraws):
            rgb, depth, labels = build_category_scene(table, camera, cat, rng)
            chosen = _choose_target(table, camera, rgb, depth, labels, rng)
            if chosen:
                break
        category = kind
    if chosen is None:
        raise UnknownSceneError(f"scene {sid!r} has no graspable, describable object")
    world, target, text, grasps, ref = chosen
    if kind != DATASET and CATEGORIES[kind].heldout_phrasing:
        rng_words = np.random.default_rng([seed, PHRASING_STREAM, index])
        text = phrase(grammar("heldout"), ref, rng_words, world)
    return TrialScene(sid, category, camera, rgb, depth, labels, world, target, text, grasps,
                      [o.body for o in table.objects], ref)


def noisy_view(table: TableScene, scene: TrialScene, noise: SensorNoise) -> TrialScene:
    """`scene` (built on `table`) observed through `noise`: rendered from the true camera,
    depth corrupted; `camera` stays the calibrated one the robot believes.  The referred
    object's labelled grasps are re-found in the new image (the oracle's grasp lies on the
    pixels it sees); a scene is returned unchanged when `noise` is off."""
    if not noise.active:
        return scene
    rng = noise.rng(scene.scene_id)
    true_camera = noise.true_camera(scene.camera, rng)
    rgb, depth, labels = table.render(true_camera)
    found = sample_grasps(points_world(true_camera, depth), labels, scene.target, true_camera,
                          np.random.default_rng(0)).positive
    grasps = found if len(found) else scene.grasps  # target out of the true view: keep them
    return replace(scene, rgb=rgb, depth=noise.corrupt_depth(depth, rng), labels=labels,
                   grasps=grasps)
