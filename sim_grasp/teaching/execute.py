"""Taught composites executed in the simulator: a scene with a tray, and the plan runner.

`TeachingSimulation` owns one PyBullet client.  `build(specs, rng)` lays the objects out on
the synthetic table (the dataset's `TableScene`), adds an open tray (world object ``tray``,
type ``box``: the "box" things are put in) and returns the observation the session sees — RGB,
depth and the `vlgrasp.world/1` model — with the body of every object.  `rebuild(world)`
makes the same from a world file (the objects' type, colour, size and asset), so `vlgrasp teach
--execute` can act on a saved scene.  `executor()` gives the session's callable: a plan (one
dict a primitive step) → one outcome a step, run by `PrimitiveRunner` on a Panda added to the
scene; a failed step ends the plan (the rest is reported ``skipped``).
"""

from __future__ import annotations

import numpy as np

from sim_grasp.robot.engine import Engine
from sim_grasp.robot.panda import PandaBody, PandaKinematics
from sim_grasp.teaching.primitives import PrimitiveRunner, add_tray, observe
from vlgrasp.core.world import World, WorldObject
from vlgrasp.data.synthetic.generate import world_from_scene
from vlgrasp.tabletop.catalog import (
    COLORS,
    MESH_ASSETS,
    PRIMITIVES,
    ObjectSpec,
    mesh_spec,
    primitive_spec,
    shape_spec,
)
from vlgrasp.tabletop.scene import CameraSpec, TableScene

TRAY_ID = "tray"
TRAY_XY = (0.5, 0.2)  # the tray's centre: image left of the objects' area
OBJECTS_CENTER = (0.5, -0.07)
OBJECTS_HALF = 0.12


class TeachingSimulation:
    """One simulator for teaching scenes (see the module docstring)."""

    def __init__(self, camera_spec: CameraSpec | None = None):
        self.engine = Engine()
        self.table = TableScene(self.engine.client)
        self.kin = PandaKinematics()
        self.camera = (camera_spec or CameraSpec()).camera()
        self.bodies: dict[str, int] = {}

    def build(self, specs: list[ObjectSpec], rng: np.random.Generator, tries: int = 10):
        """Lay out `specs` and a tray; (rgb, depth, world).  `RuntimeError` when no layout
        settles in `tries` draws."""
        for _ in range(tries):
            if self.table.build(list(specs), rng, center=OBJECTS_CENTER, half=OBJECTS_HALF):
                break
        else:
            raise RuntimeError(f"no settled layout of {len(specs)} objects in {tries} draws")
        return self._finish()

    def rebuild(self, world: World):
        """The scene of a saved world: each object at its position and orientation."""
        self.table.reset()
        self.table.objects = []
        from vlgrasp.tabletop.bullet import pb
        specs = []
        for o in world.objects:
            if o.id == TRAY_ID:
                continue
            spec = spec_of(o)
            placed = self.table._load(spec)
            pb.resetBasePositionAndOrientation(placed.body, o.position, o.orientation or
                                               [0, 0, 0, 1], physicsClientId=self.engine.client)
            self.table.objects.append(placed)
            specs.append(spec)
        return self._finish()

    def _finish(self):
        client = self.engine.client
        tray = add_tray(client, TRAY_XY)
        rgb, depth, seg = observe(client, self.camera)
        labels = np.full(seg.shape, -1, np.int16)
        for i, obj in enumerate(self.table.objects):
            labels[seg == obj.body] = i
        world = world_from_scene(self.table, self.camera, labels)
        ys, xs = np.nonzero(seg == tray)
        lo, hi = self.engine.aabb(tray)
        world.objects.append(WorldObject(
            id=TRAY_ID, type="box", color="white", size="large",
            position=[round(float(v), 4) for v in (lo + hi) / 2.0], orientation=[0, 0, 0, 1],
            extent=[round(float(v), 4) for v in hi - lo],
            bbox=[int(xs.min()), int(ys.min()), int(np.ptp(xs) + 1), int(np.ptp(ys) + 1)],
            extras={"container": True}))
        self.bodies = {o.id: p.body for o, p in zip(world.objects, self.table.objects,
                                                   strict=False)}
        self.bodies[TRAY_ID] = tray
        self.engine.configure()
        self.engine.reset_clock()
        self.robot = PandaBody(self.engine, self.kin)
        return rgb, depth, world

    def executor(self, seed: int = 0):
        """The session's plan runner on the current scene."""
        runner = PrimitiveRunner(self.engine, self.robot, self.kin, self.camera, self.bodies,
                                 seed)

        def execute(plan: list[dict], scene) -> list[dict]:
            out = []
            for step in plan:
                if out and out[-1]["outcome"] not in ("success",):
                    out.append({"outcome": "skipped", "detail": "an earlier step failed"})
                    continue
                r = runner.run(step["primitive"], step.get("object_id"),
                               step.get("target_id"), step.get("place"))
                out.append(r.to_dict())
            return out

        return execute


def catalogue_specs(rng: np.random.Generator, types: tuple[str, ...],
                    n: int = 3) -> list[ObjectSpec]:
    """`n` primitive objects of distinct colours, each of a type drawn from `types` and a
    random size (the teaching study's and the demo's manipulation scenes)."""
    colours = rng.choice(list(COLORS), size=n, replace=False)
    return [primitive_spec(str(rng.choice(types)), str(c), str(rng.choice(("small", "large"))))
            for c in colours]


def spec_of(obj: WorldObject) -> ObjectSpec:
    """The catalogue spec that builds a world object (type, colour, size, asset)."""
    color, size = obj.color or "white", obj.size or "small"
    asset = obj.extras.get("asset", "")
    if obj.type in PRIMITIVES:
        return primitive_spec(obj.type, color, size)
    if obj.type in MESH_ASSETS:
        return mesh_spec(obj.type, color, size)
    if isinstance(asset, str) and asset.startswith("random_urdfs/"):
        return shape_spec(int(asset.split("/")[1]), color, size)
    raise ValueError(f"object {obj.id!r}: cannot rebuild type {obj.type!r} in the simulator")
