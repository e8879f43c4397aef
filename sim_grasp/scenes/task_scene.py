"""Manipulation scenes: objects laid out for pick / carry / place, from a seed or a world file.

`build_seed_scene(table, seed)` lays out a mug, a box and a cube: the mug on the robot's left
(world +y), the box between it and the right half, the cube nearer the robot on the right, with
seeded jitter of positions, turns, colours and sizes — so "move the mug to the right of the box"
carries the mug past the box, and "go over / behind / around the box" has a landmark on the way.
`build_world_scene(table, world)` rebuilds a `vlgrasp.world/1` file's objects (types, colours,
sizes, positions and turns about z); the synthetic dataset's `worlds/*.json` are valid inputs.

Object geometry is read from PyBullet (`ObjectGeometry`), so it follows the objects as they
move; spatial words are the world model's (docs/design.md): left = world +y, right = −y,
front = −x (nearer the robot), behind = +x.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.core.geometry import make_transform, quat_to_matrix
from vlgrasp.core.world import World
from vlgrasp.data.synthetic.generate import world_from_scene
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import (
    COLORS,
    MESHES,
    PRIMITIVES,
    SHAPE_MAX_EXTENT,
    ObjectSpec,
    mesh_spec,
    primitive_spec,
)
from vlgrasp.tabletop.scene import SETTLE_STEPS, TABLE_TOP_Z, CameraSpec, TableScene

SCENE_STREAM = 25  # keeps these layouts' random streams apart from other scene kinds
# world unit directions of the spatial words
DIRECTIONS = {"left": (0.0, 1.0), "right": (0.0, -1.0), "front": (-1.0, 0.0),
              "back": (1.0, 0.0), "behind": (1.0, 0.0)}
PLACE_GAP = 0.045  # m between the landmark's box and the placed object's box
OBSTACLE_MARGIN = 0.035  # m of clearance kept around every object
SCENE_CAMERA = CameraSpec()  # the dataset's camera: the world model's boxes are in its image


class SceneError(ValueError):
    """A world that cannot be built (unknown type, non-finite number, off the table)."""


@dataclass
class TaskScene:
    """A built scene: the world model and, per object id, its PyBullet body."""

    table: TableScene
    world: World
    bodies: dict[str, int]

    def geometry(self, object_id: str) -> ObjectGeometry:
        """The object's current pose and box (`KeyError` naming an unknown id)."""
        if object_id not in self.bodies:
            raise KeyError(f"no object {object_id!r} in the scene "
                           f"(objects: {', '.join(self.bodies)})")
        obj = self.table.objects[list(self.bodies).index(object_id)]
        return ObjectGeometry.of(self.table.client, obj, self.world.object(object_id).type)


@dataclass
class ObjectGeometry:
    """`T_world_obj` (the body's base frame), its box in that frame, and the world AABB."""

    type: str
    body: int
    T_world_obj: np.ndarray
    local_center: np.ndarray
    local_extent: np.ndarray
    aabb_lo: np.ndarray
    aabb_hi: np.ndarray

    @classmethod
    def of(cls, client: int, placed, type_: str) -> ObjectGeometry:
        pos, quat = pb.getBasePositionAndOrientation(placed.body, physicsClientId=client)
        lo, hi = pb.getAABB(placed.body, physicsClientId=client)
        return cls(type_, placed.body, make_transform(quat_to_matrix(quat), pos),
                   np.asarray(placed.local_center), np.asarray(placed.local_extent),
                   np.asarray(lo), np.asarray(hi))

    @property
    def centre_world(self) -> np.ndarray:
        return self.T_world_obj[:3, :3] @ self.local_center + self.T_world_obj[:3, 3]

    @property
    def top_z(self) -> float:
        return float(self.aabb_hi[2])

    @property
    def radius_xy(self) -> float:
        """Half the diagonal of the world footprint."""
        return 0.5 * float(np.hypot(*(self.aabb_hi - self.aabb_lo)[:2]))


def place_point(landmark: ObjectGeometry, held: ObjectGeometry, relation: str | None) -> np.ndarray:
    """World point (3,) under the held object's box centre when placed `relation` of the
    landmark ("on" / None: on its top; left / right / front / back: beside it on the table).
    The z is the support's height."""
    c = landmark.centre_world
    if relation in (None, "on", "above", "top"):
        return np.array([c[0], c[1], landmark.top_z])
    if relation not in DIRECTIONS:
        raise SceneError(f"no place {relation!r} of an object (known: on, "
                         f"{', '.join(DIRECTIONS)})")
    d = np.array([*DIRECTIONS[relation], 0.0])
    half_l = 0.5 * float(np.abs(d[:2]) @ (landmark.aabb_hi - landmark.aabb_lo)[:2])
    half_h = 0.5 * float(np.abs(d[:2]) @ (held.aabb_hi - held.aabb_lo)[:2])
    p = c + d * (half_l + PLACE_GAP + half_h)
    return np.array([p[0], p[1], TABLE_TOP_Z])


def region_box(landmark: ObjectGeometry, relation: str) -> tuple[np.ndarray, np.ndarray]:
    """World box (lo, hi) of the region `relation` of a landmark that a path may pass through:
    above (over its footprint, 6–20 cm over its top), or beside it (left / right / front /
    behind, 4–16 cm out, no higher than 12 cm over its top)."""
    lo, hi = landmark.aabb_lo.copy(), landmark.aabb_hi.copy()
    top = landmark.top_z
    if relation in ("above", "over", "top"):
        return (np.array([lo[0], lo[1], top + 0.06]), np.array([hi[0], hi[1], top + 0.20]))
    if relation not in DIRECTIONS:
        raise SceneError(f"no region {relation!r} of an object")
    axis = 0 if DIRECTIONS[relation][0] != 0 else 1
    sign = DIRECTIONS[relation][axis]
    r_lo, r_hi = lo.copy(), hi.copy()
    if sign > 0:
        r_lo[axis], r_hi[axis] = hi[axis] + 0.04, hi[axis] + 0.16
    else:
        r_lo[axis], r_hi[axis] = lo[axis] - 0.16, lo[axis] - 0.04
    r_lo[2], r_hi[2] = TABLE_TOP_Z + 0.02, top + 0.12
    return r_lo, r_hi


def _spec(type_: str, color: str, size: str):
    if type_ in PRIMITIVES:
        return primitive_spec(type_, color, size)
    if type_ in MESHES:
        return mesh_spec(type_, color, size)
    raise SceneError(f"object type {type_!r} cannot be built (known: "
                     f"{', '.join(PRIMITIVES + MESHES)})")


def _finish(table: TableScene, camera_spec: CameraSpec) -> TaskScene:
    for _ in range(SETTLE_STEPS):
        pb.stepSimulation(physicsClientId=table.client)
    camera = camera_spec.camera()
    _, _, labels = table.render(camera)
    world = world_from_scene(table, camera, labels)
    return TaskScene(table, world, {o.id: obj.body for o, obj in
                                    zip(world.objects, table.objects, strict=True)})


def build_seed_scene(table: TableScene, seed: int,
                     camera_spec: CameraSpec = SCENE_CAMERA) -> TaskScene:
    """The seeded mug / box / cube layout (module docstring); a pure function of `seed`."""
    rng = np.random.default_rng([int(seed), SCENE_STREAM])
    colors = list(COLORS)
    table.reset()
    layout = [("mug", (0.47, 0.17), 0.035), ("box", (0.52, 0.0), 0.02),
              ("cube", (0.36, -0.2), 0.03)]
    for type_, (x, y), jitter in layout:
        spec = _spec(type_, str(rng.choice(colors)), "small")
        xy = (x + rng.uniform(-jitter, jitter), y + rng.uniform(-jitter, jitter))
        # the mug's handle points away from the robot's path over the box (world +y ± 60°)
        yaw = (float(rng.uniform(-np.pi / 3, np.pi / 3)) if type_ == "mug"
               else float(rng.uniform(-0.4, 0.4)))
        table.place_at(spec, xy, yaw)
    return _finish(table, camera_spec)


def build_world_scene(table: TableScene, world: World, source: str = "world",
                      camera_spec: CameraSpec = SCENE_CAMERA) -> TaskScene:
    """The objects of a world model, rebuilt in PyBullet; `SceneError` naming `source` and
    the object when one cannot be."""
    table.reset()
    for i, o in enumerate(world.objects):
        where = f"{source}: objects[{i}] ({o.id})"
        values = list(o.position) + list(o.orientation or [0, 0, 0, 1])
        if not np.all(np.isfinite(np.asarray(values, dtype=float))):
            raise SceneError(f"{where}: non-finite position or orientation")
        q = o.orientation or [0.0, 0.0, 0.0, 1.0]
        yaw = float(pb.getEulerFromQuaternion(q)[2])
        color = o.color if o.color in COLORS else "white"
        size = o.size if o.size in ("small", "large") else "small"
        asset = str(o.extras.get("asset", ""))
        try:
            if asset.startswith("random_urdfs/"):  # the generator's shapes name their asset
                spec = ObjectSpec(o.type, color, size, "shape", asset=asset,
                                  scale=SHAPE_MAX_EXTENT[size])
            else:
                spec = _spec(o.type, color, size)
        except SceneError as e:
            raise SceneError(f"{where}: {e}") from None
        if abs(o.position[0] - 0.5) > 0.45 or abs(o.position[1]) > 0.45:
            raise SceneError(f"{where}: position {o.position} is off the table")
        table.place_at(spec, (float(o.position[0]), float(o.position[1])), yaw)
    scene = _finish(table, camera_spec)
    # keep the file's ids, so its commands' and corrections' object ids stay valid
    for rebuilt, original in zip(scene.world.objects, world.objects, strict=True):
        rebuilt.id = original.id
    scene.bodies = {o.id: obj.body for o, obj in zip(scene.world.objects, table.objects,
                                                     strict=True)}
    return scene
