"""The dynamic episode's table-top: catalogue objects on a grid of slots, plus containers.

Built on the synthetic scene builder (`TableScene`: the same table, object bodies, renderer
and camera conventions).  Objects stand on an 11 x 11 grid of slots 7.6 cm apart, each turned
by 0 or 90 degrees, so that up to 80 objects fit the table without touching; containers and
supports — an open `box`, a `bowl` and a flat `plate` — are static bodies that take a 2 x 2
block of slots and hold small objects on their `sub_slots` inside them (four in the square box
and on the plate, two side by side in the round bowl).

`build_table(n_objects, rng)` is a pure function of the count and the generator's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.tabletop import catalog
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import (
    SETTLE_STEPS,
    CameraSpec,
    PlacedObject,
    TableScene,
    turned_box,
)

GRID = 11
PITCH = 0.076  # m between slot centres
GRID_CENTRE = (0.5, 0.0)
MOVABLE_TYPES = ("cube", "cylinder", "mug", "duck", "teddy", "lego", "jenga", "domino")
CONTAINER_TYPES = ("box", "bowl", "plate")
CONTAINER_HALF = 0.068  # m: interior half-width of every container
SUB_SLOTS = ((-0.031, -0.031), (-0.031, 0.031), (0.031, -0.031), (0.031, 0.031))
# Four 5.8 cm objects cannot lie in the bowl's 6.8 cm radius without touching its wall (a 2 x 2
# block of 5.8 cm squares reaches 8.5 cm); two 5 cm ones side by side reach 6.2 cm.
BOWL_SUB_SLOTS = ((0.0, -0.031), (0.0, 0.031))
# m: objects whose footprint is smaller go into a container of that type
FITS_CONTAINER = {"box": 0.058, "plate": 0.058, "bowl": 0.050}
CLEAR_TOL = 0.0005  # m: the deepest contact a put-down may start from (PyBullet's margins)
NUDGE_STEP, NUDGE_MAX = 0.004, 0.024  # m: the grid of shifts `put_clear` tries around a spot
EPISODE_CAMERA = CameraSpec(width=192, height=192, fov_y_deg=45.0, eye=(0.5, 0.0, 1.15),
                            target=(0.5, 0.0, 0.0), up=(1.0, 0.0, 0.0))


def sub_slots(container_type: str) -> tuple[tuple[float, float], ...]:
    """The places (xy from the container's centre, m) a container of this type holds."""
    return BOWL_SUB_SLOTS if container_type == "bowl" else SUB_SLOTS


@dataclass
class Item:
    """An object of the episode: its id, words, body and where it rests (`slot` or container)."""

    id: str
    type: str
    color: str
    size: str
    placed: PlacedObject
    slot: tuple[int, int] | None = None
    container: str | None = None
    sub_slot: int | None = None

    @property
    def is_container(self) -> bool:
        return self.placed.spec.kind == "container"


def slot_xy(slot) -> np.ndarray:
    """World xy of a slot (row along x, column along y)."""
    r, c = slot
    half = (GRID - 1) / 2.0
    return np.array([GRID_CENTRE[0] + (r - half) * PITCH, GRID_CENTRE[1] + (c - half) * PITCH])


def block_xy(slot) -> np.ndarray:
    """Centre of the 2 x 2 block of slots whose lowest corner is `slot`."""
    return slot_xy(slot) + PITCH / 2.0


class EpisodeTable(TableScene):
    """`TableScene` with static containers and slot placement."""

    def add_container(self, type_: str, color: str, xy) -> PlacedObject:
        c = self.client
        rgba = (*catalog.COLORS[color], 1.0)
        shapes = _container_parts(type_)
        col = pb.createCollisionShapeArray(
            [s[0] for s in shapes], halfExtents=[s[1] for s in shapes],
            radii=[s[2] for s in shapes], lengths=[s[3] for s in shapes],
            collisionFramePositions=[s[4] for s in shapes], physicsClientId=c)
        vis = pb.createVisualShapeArray(
            [s[0] for s in shapes], halfExtents=[s[1] for s in shapes],
            radii=[s[2] for s in shapes], lengths=[s[3] for s in shapes],
            rgbaColors=[rgba] * len(shapes), visualFramePositions=[s[4] for s in shapes],
            physicsClientId=c)
        body = pb.createMultiBody(0, col, vis, basePosition=[xy[0], xy[1], 0.0],
                                  physicsClientId=c)
        pb.changeDynamics(body, -1, lateralFriction=1.0, physicsClientId=c)
        lo, hi = (np.asarray(v) for v in pb.getAABB(body, physicsClientId=c))
        spec = catalog.ObjectSpec(type_, color, "large", "container")
        placed = PlacedObject(spec, body, (lo + hi) / 2.0 - np.array([xy[0], xy[1], 0.0]),
                              hi - lo)
        self.objects.append(placed)
        return placed

    def add_movable(self, spec: catalog.ObjectSpec, xy, yaw: float, z_base: float = 0.0
                    ) -> PlacedObject:
        """Load `spec` and `put_clear` it at `xy` (`yaw` first, then turned a quarter)."""
        obj = self._load(spec)
        self.put_clear(obj, xy, (yaw, yaw + np.pi / 2), z_base)
        self.objects.append(obj)
        return obj

    def put(self, obj: PlacedObject, xy, yaw: float, z_base: float) -> None:
        """Rest `obj` just above height `z_base` at `xy` (its AABB centred there)."""
        c = self.client
        quat, lo, hi, offset = turned_box(c, obj, yaw)
        centre = np.array([xy[0], xy[1], z_base + 0.002 + (hi[2] - lo[2]) / 2.0])
        pb.resetBasePositionAndOrientation(obj.body, (centre + offset).tolist(), quat,
                                           physicsClientId=c)
        pb.resetBaseVelocity(obj.body, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def put_clear(self, obj: PlacedObject, xy, yaws, z_base: float,
                  within: tuple[np.ndarray, float] | None = None) -> float:
        """`put` `obj` at the pose nearest `xy` that touches nothing; its penetration (m).

        A dense grid of slots (a domino is longer than the pitch) and objects that slid while
        settling leave some spots too tight for the planned pose, so the candidates are each
        of `yaws` at `xy`, then at shifts of `NUDGE_STEP` up to `NUDGE_MAX`, nearest first;
        `within` = (world xy centre, half-width) keeps the object's box inside a container.
        Where no candidate is clear, the least penetrating one is kept (and returned)."""
        best, best_pen = None, np.inf
        for dxy in _nudges():
            for yaw in yaws:
                spot = np.asarray(xy, dtype=float) + dxy
                self.put(obj, spot, yaw, z_base)
                if within is not None and not self._inside(obj, *within):
                    continue
                pen = self.penetration(obj)
                if pen <= CLEAR_TOL:
                    return pen
                if pen < best_pen:
                    best, best_pen = (spot, yaw), pen
        if best is None:  # nothing fits `within`: the planned pose
            self.put(obj, xy, yaws[0], z_base)
            return self.penetration(obj)
        self.put(obj, best[0], best[1], z_base)
        return best_pen

    def _inside(self, obj: PlacedObject, centre, half: float) -> bool:
        lo, hi = pb.getAABB(obj.body, physicsClientId=self.client)
        return bool(np.all(np.asarray(lo[:2]) >= np.asarray(centre) - half)
                    and np.all(np.asarray(hi[:2]) <= np.asarray(centre) + half))

    def carry(self, obj: PlacedObject, p_world) -> None:
        """Hold `obj`'s box centre at `p_world` (the person's hand; no physics while carried)."""
        c = self.client
        pos, quat = pb.getBasePositionAndOrientation(obj.body, physicsClientId=c)
        centre, _ = obj.pose(c)
        new = np.asarray(pos) + (np.asarray(p_world) - centre)
        pb.resetBasePositionAndOrientation(obj.body, new.tolist(), quat, physicsClientId=c)
        pb.resetBaseVelocity(obj.body, [0, 0, 0], [0, 0, 0], physicsClientId=c)

    def settle(self, steps: int = SETTLE_STEPS // 2) -> None:
        for _ in range(steps):
            pb.stepSimulation(physicsClientId=self.client)

    def footprint(self, obj: PlacedObject) -> float:
        lo, hi = pb.getAABB(obj.body, physicsClientId=self.client)
        return float(max(np.subtract(hi, lo)[:2]))

    def penetration(self, obj: PlacedObject) -> float:
        """Deepest penetration (m, >= 0) of `obj` into any other object (the table aside)."""
        c = self.client
        lo, hi = pb.getAABB(obj.body, physicsClientId=c)
        near = {b for b, _ in pb.getOverlappingObjects(lo, hi, physicsClientId=c) or ()}
        worst = 0.0
        for other in self.objects:
            if other.body == obj.body or other.body not in near:
                continue
            for p in pb.getClosestPoints(obj.body, other.body, 0.0, physicsClientId=c):
                worst = max(worst, -p[8])
        return worst


def _nudges() -> np.ndarray:
    """(K, 2) xy shifts on a `NUDGE_STEP` grid within `NUDGE_MAX`, nearest first (0 first)."""
    k = int(round(NUDGE_MAX / NUDGE_STEP))
    g = np.arange(-k, k + 1) * NUDGE_STEP
    grid = np.stack(np.meshgrid(g, g, indexing="ij"), axis=-1).reshape(-1, 2)
    return grid[np.lexsort((grid[:, 1], grid[:, 0], np.hypot(grid[:, 0], grid[:, 1])))]


def _container_parts(type_: str) -> list[tuple]:
    """(geometry, half extents, radius, length, frame position) of a container's parts."""
    h = CONTAINER_HALF
    if type_ == "plate":
        return [(pb.GEOM_CYLINDER, [0, 0, 0], h + 0.004, 0.008, [0, 0, 0.004])]
    if type_ == "box":
        wall, height = 0.004, 0.034
        parts = [(pb.GEOM_BOX, [h + wall, h + wall, 0.0025], 0, 0, [0, 0, 0.0025])]
        for dx, dy, hx, hy in ((h + wall / 2, 0, wall / 2, h + wall), (-h - wall / 2, 0,
                               wall / 2, h + wall), (0, h + wall / 2, h + wall, wall / 2),
                               (0, -h - wall / 2, h + wall, wall / 2)):
            parts.append((pb.GEOM_BOX, [hx, hy, height / 2], 0, 0, [dx, dy, height / 2]))
        return parts
    if type_ == "bowl":
        parts = [(pb.GEOM_CYLINDER, [0, 0, 0], h, 0.005, [0, 0, 0.0025])]
        for k in range(12):
            a = 2 * np.pi * k / 12
            r = h + 0.004
            parts.append((pb.GEOM_BOX, [0.004, 0.019, 0.013], 0, 0,
                          [r * np.cos(a), r * np.sin(a), 0.013]))
        return parts
    raise ValueError(f"not a container type: {type_!r}; expected one of {CONTAINER_TYPES}")


def n_containers(n_objects: int) -> int:
    """Containers among `n_objects` objects: three, and one more per 20 objects."""
    return min(3 + n_objects // 20, n_objects - 1)


def build_table(table: EpisodeTable, n_objects: int, rng: np.random.Generator) -> list[Item]:
    """Reset `table` and fill it with `n_objects` objects (containers included); settle."""
    if n_objects < 2 or n_objects > 80:
        raise ValueError(f"--objects: {n_objects} is outside 2..80")
    table.reset()
    free = {(r, c) for r in range(GRID) for c in range(GRID)}
    items: list[Item] = []
    k = n_containers(n_objects)
    blocks = [(r, c) for r in range(0, GRID - 1, 3) for c in range(0, GRID - 1, 3)]
    for i, b in enumerate(rng.permutation(len(blocks))[:k]):
        slot = blocks[int(b)]
        type_ = CONTAINER_TYPES[i % len(CONTAINER_TYPES)]
        color = str(rng.choice(list(catalog.COLORS)))
        placed = table.add_container(type_, color, block_xy(slot))
        items.append(Item(f"obj{len(items)}", type_, color, "large", placed, slot=slot))
        free -= {(slot[0] + a, slot[1] + b2) for a in (0, 1) for b2 in (0, 1)}
    order = sorted(free)
    for j in rng.permutation(len(order))[: n_objects - k]:
        slot = order[int(j)]
        type_ = str(rng.choice(MOVABLE_TYPES))
        color = str(rng.choice(list(catalog.COLORS)))
        size = str(rng.choice(catalog.SIZES)) if type_ in ("cube", "cylinder", "lego") \
            else "small"
        spec = (catalog.primitive_spec(type_, color, size) if type_ in catalog.PRIMITIVES
                else catalog.mesh_spec(type_, color, size))
        yaw = float(rng.choice([0.0, np.pi / 2]))
        placed = table.add_movable(spec, slot_xy(slot), yaw)
        items.append(Item(f"obj{len(items)}", type_, color, size, placed, slot=slot))
    table.settle(SETTLE_STEPS)
    return items
