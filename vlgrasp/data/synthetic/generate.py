"""One synthetic scene, end to end: build, render, label, describe, write its files.

`generate_scene(cfg, index, out)` is a pure function of `(cfg.seed, index)`: it draws from
`numpy.random.default_rng([seed, index])`, starts PyBullet from `resetSimulation`, writes its
image files atomically and returns a JSON-able record (written last, atomically, by the caller),
so scenes can be made in any order, by any number of workers, and resumed.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np

from vlgrasp.core.geometry import (
    depth_to_points_cam,
    invert_transform,
    make_transform,
    transform_points,
)
from vlgrasp.core.world import Camera, World, WorldObject, save_world
from vlgrasp.data.datasets import image_io
from vlgrasp.data.datasets.cornell import write_cornell_sample
from vlgrasp.data.datasets.cornell_frames import SYNTHETIC_CAMERA_EYE, SYNTHETIC_FOV_Y_DEG
from vlgrasp.data.datasets.jacquard import write_jacquard_sample
from vlgrasp.data.synthetic.expressions import choose_expressions
from vlgrasp.data.synthetic.grasps import GraspLabels, sample_grasps
from vlgrasp.data.synthetic.phrasing import PHRASINGS
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import PRIMITIVES, SHAPE_PROB, TYPES, sample_spec
from vlgrasp.tabletop.scene import ROBOT_BASE, WORKSPACE_CENTER, CameraSpec, TableScene

SPLITS = ("train", "val", "testA", "testB", "novel")
SPLIT_FRACTIONS = (0.70, 0.08, 0.08, 0.08, 0.06)
MAX_TRIES = 30
MIN_VISIBLE_PX = 20
DECIMALS = 6


@dataclass(frozen=True)
class GeneratorConfig:
    """Everything a dataset depends on; stored in the dataset's manifest.json."""

    seed: int = 0
    scenes: int = 100
    size: int = 224
    max_objects: int = 8
    expressions: int = 3
    # Extra sentences per known object of a *train* scene naming it with the generic noun
    # ("the second object from the left"): the novel split's only form of words, which the
    # unknown shapes alone (~12 % of objects) teach too seldom.
    generic_expressions: int = 0
    # Chance that an object of a known scene is a seen random_urdfs shape (type `unknown`):
    # the only objects like the novel split's, whose sizes and grasps it learns from.
    shape_prob: float = SHAPE_PROB
    jacquard_every: int = 10
    jacquard_size: int = 1024
    cornell_every: int = 50
    # The grammar that words the sentences (`vlgrasp.data.synthetic.phrasing`): `template`,
    # `rich` (more words and constructions, for training) or `heldout` (evaluation only).
    phrasing: str = "template"

    def __post_init__(self):
        if not 0.0 <= self.shape_prob <= 1.0:
            raise ValueError(f"shape_prob must lie in [0, 1], got {self.shape_prob!r}")
        if self.phrasing not in PHRASINGS:
            raise ValueError(f"phrasing must be one of {PHRASINGS}, got {self.phrasing!r}")

    def to_dict(self) -> dict:
        return asdict(self)


def split_of(seed: int, index: int) -> str:
    """The split of scene `index`, from its own random stream (independent of the scene)."""
    u = np.random.default_rng([seed, index, 1]).random()
    return SPLITS[int(np.searchsorted(np.cumsum(SPLIT_FRACTIONS), u, side="right").clip(0, 4))]


def stem_of(index: int) -> str:
    return f"synthetic_{index:06d}"


_CLIENT: int | None = None


def _client() -> int:
    """This process's PyBullet client (DIRECT: no window, TinyRenderer images)."""
    global _CLIENT
    if _CLIENT is None:
        _CLIENT = pb.connect(pb.DIRECT)
    return _CLIENT


def build_random_scene(rng: np.random.Generator, novel: bool, max_objects: int,
                       scene: TableScene, camera: Camera, center=WORKSPACE_CENTER,
                       half: float | None = None, shape_prob: float = SHAPE_PROB):
    """Draw object specs and a layout until the settled scene is usable; then render it.

    Returns (rgb, depth, labels) and leaves the scene built.  Raises RuntimeError after
    `MAX_TRIES` unusable draws (never seen with the default workspace).  `shape_prob`: see
    `sample_spec`.
    """
    kw = {} if half is None else {"half": half}
    for _ in range(MAX_TRIES):
        n = int(rng.integers(1, max_objects + 1))
        specs = [sample_spec(rng, novel, shape_prob) for _ in range(n)]
        if not scene.build(specs, rng, center=center, **kw):
            continue
        rgb, depth, labels = scene.render(camera)
        counts = np.bincount(labels.reshape(-1) + 1, minlength=n + 1)[1:]
        if np.all(counts >= MIN_VISIBLE_PX):
            return rgb, depth, labels
    raise RuntimeError(f"no usable scene in {MAX_TRIES} draws")


def world_from_scene(scene: TableScene, camera: Camera, labels: np.ndarray,
                     time: float = 0.0) -> World:
    """The `vlgrasp.world/1` model of a built scene: ids obj0…, bboxes from `labels`."""
    objects = []
    for i, obj in enumerate(scene.objects):
        centre, quat = obj.pose(scene.client)
        ys, xs = np.nonzero(labels == i)
        bbox = [int(xs.min()), int(ys.min()), int(xs.max() - xs.min() + 1),
                int(ys.max() - ys.min() + 1)]
        objects.append(WorldObject(
            id=f"obj{i}", type=obj.spec.type, color=obj.spec.color, size=obj.spec.size,
            position=_round(centre), orientation=_round(quat), extent=_round(obj.local_extent),
            bbox=bbox, extras={"asset": obj.spec.asset} if obj.spec.asset else {}))
    return World(time=time, camera=_round_camera(camera), robot_base=list(ROBOT_BASE),
                 objects=objects)


def _round(v) -> list[float]:
    return [round(float(x), DECIMALS) + 0.0 for x in np.asarray(v).reshape(-1)]


def _round_camera(camera: Camera) -> Camera:
    K = [_round(r) for r in camera.K]
    T = [_round(r) for r in camera.T_world_cam]
    return Camera(camera.width, camera.height, K, T)


def points_world(camera: Camera, depth: np.ndarray) -> np.ndarray:
    """Rendered depth (H, W) → world points (H, W, 3)."""
    p_cam = depth_to_points_cam(camera.K_array(), depth).reshape(-1, 3)  # (H*W, 3)
    return transform_points(camera.T_array(), p_cam).reshape(*depth.shape, 3)


def polygon(mask: np.ndarray) -> list[list[float]]:
    """COCO polygon segmentation of a binary mask (outer contours, ≥ 3 points each)."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL,
                                   cv2.CHAIN_APPROX_SIMPLE)
    return [c.reshape(-1).astype(float).tolist() for c in contours if len(c) >= 3]


def _targets(split: str, world: World) -> list[WorldObject]:
    """Objects that get referring expressions: testA refers to primitive shapes and testB to
    household objects (RefCOCO's testA/testB split people from other objects the same way)."""
    if split == "testA":
        return [o for o in world.objects if o.type in PRIMITIVES]
    if split == "testB":
        return [o for o in world.objects if o.type not in PRIMITIVES]
    return list(world.objects)


def generate_scene(cfg: GeneratorConfig, index: int, out: Path) -> dict:
    """Make scene `index` under `out` (refcoco/, jacquard/, cornell/) and return its record."""
    rng = np.random.default_rng([cfg.seed, index])
    split = split_of(cfg.seed, index)
    scene = TableScene(_client())
    camera = CameraSpec(width=cfg.size, height=cfg.size).camera()
    rgb, depth, labels = build_random_scene(rng, split == "novel", cfg.max_objects, scene,
                                            camera, shape_prob=cfg.shape_prob)
    world = world_from_scene(scene, camera, labels)
    cloud = points_world(camera, depth)
    grasps = [sample_grasps(cloud, labels, i, camera, rng) for i in range(len(scene.objects))]
    stem = stem_of(index)
    root = out / "refcoco"
    image_io.write_rgb(root / "images" / f"{stem}.png", rgb)
    image_io.write_depth(root / "depth" / f"{stem}.tiff", depth)
    image_io.write_mask(root / "masks" / f"{stem}.png", (labels + 1).astype(np.uint8))
    save_world(root / "worlds" / f"{stem}.json", world)
    record = {
        "index": index, "split": split, "stem": stem, "width": cfg.size, "height": cfg.size,
        "objects": [_object_record(o, labels == i, g)
                    for i, (o, g) in enumerate(zip(world.objects, grasps, strict=True))],
        "refs": [],
    }
    for target in _targets(split, world):
        sentences = choose_expressions(world, target, rng, cfg.expressions,
                                       phrasing=cfg.phrasing)
        if split == "train" and cfg.generic_expressions and target.type in TYPES:
            sentences += choose_expressions(world, target, rng, cfg.generic_expressions,
                                            generic=True, phrasing=cfg.phrasing)
        if sentences:
            record["refs"].append({"object_id": target.id,
                                   "sentences": [[s, r] for _, s, r in sentences]})
    record["jacquard"] = _jacquard(cfg, index, rng, scene, out)
    record["cornell"] = _cornell(cfg, index, rng, scene, out)
    return record


def _object_record(obj: WorldObject, mask: np.ndarray, g: GraspLabels) -> dict:
    return {"object_id": obj.id, "type": obj.type, "bbox": obj.bbox,
            "area": int(mask.sum()), "segmentation": polygon(mask),
            "grasps": [_round(r) for r in g.positive]}


def _single_object(scene: TableScene, rng, size: tuple[int, int], eye_height: float,
                   fov: float):
    """Rebuild one of the scene's objects alone at the workspace centre and render it."""
    spec = scene.objects[int(rng.integers(len(scene.objects)))].spec
    camera = CameraSpec(width=size[0], height=size[1], fov_y_deg=fov,
                        eye=(WORKSPACE_CENTER[0], WORKSPACE_CENTER[1], eye_height)).camera()
    for _ in range(MAX_TRIES):
        if scene.build([spec], rng, half=0.02):
            break
    rgb, depth, labels = scene.render(camera)
    cloud = points_world(camera, depth)
    return camera, rgb, depth, labels, sample_grasps(cloud, labels, 0, camera, rng)


def _jacquard(cfg: GeneratorConfig, index: int, rng, scene: TableScene, out: Path):
    if cfg.jacquard_every <= 0 or index % cfg.jacquard_every:
        return None
    s = cfg.jacquard_size
    _, rgb, depth, labels, g = _single_object(scene, rng, (s, s), 0.45, 30.0)
    name = f"s{index:06d}"
    write_jacquard_sample(out / "jacquard", name, 0, rgb, depth,
                          ((labels == 0) * 255).astype(np.uint8), g.positive)
    return name


def cornell_T_robot_cam(camera: Camera) -> np.ndarray:
    """The Cornell camera's pose in the robot-base frame, from the scene's own camera pose:
    ``T_robot_cam = T_world_robot⁻¹ · T_world_cam``, the robot base at ``ROBOT_BASE`` facing
    world +x (the identity rotation). For the export's camera it is the documented
    :data:`vlgrasp.data.datasets.cornell_frames.SYNTHETIC_T_ROBOT_CAM`."""
    T_world_robot = make_transform(np.eye(3), ROBOT_BASE)
    return invert_transform(T_world_robot) @ camera.T_array()


def _cornell(cfg: GeneratorConfig, index: int, rng, scene: TableScene, out: Path):
    if cfg.cornell_every <= 0 or index % cfg.cornell_every:
        return None
    camera, rgb, depth, labels, g = _single_object(
        scene, rng, (640, 480), SYNTHETIC_CAMERA_EYE[2], SYNTHETIC_FOV_Y_DEG)
    p_cam = depth_to_points_cam(camera.K_array(), depth).reshape(-1, 3)
    valid = np.isfinite(p_cam).all(axis=1) & (depth.reshape(-1) > 0)
    # Real Cornell files hold robot-base-frame points, so the export writes them so too.
    p_robot = transform_points(cornell_T_robot_cam(camera), p_cam[valid])
    j = index // cfg.cornell_every
    write_cornell_sample(out / "cornell", j, rgb, p_robot, np.nonzero(valid)[0],
                         g.positive, g.negative)
    return j
