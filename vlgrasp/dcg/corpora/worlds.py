"""Hand-built table-top worlds (no physics): objects placed on the table, boxes projected into
the dataset generator's default top-down camera, so the worlds look like generated ones."""

from __future__ import annotations

import itertools

import numpy as np

from vlgrasp.core.geometry import project_points
from vlgrasp.core.world import World, WorldObject
from vlgrasp.tabletop.scene import ROBOT_BASE, CameraSpec

DECIMALS = 4


def place_object(object_id: str, type_: str, color: str | None, size: str | None,
                 xy: tuple[float, float], extent: tuple[float, float, float],
                 camera, **extras) -> WorldObject:
    """An upright object of `extent` (m) standing on the table at world `xy`."""
    x, y = xy
    dx, dy, dz = extent
    centre = np.array([x, y, dz / 2.0])
    corners = np.array([centre + np.array([sx * dx, sy * dy, sz * dz]) / 2.0
                        for sx, sy, sz in itertools.product((-1, 1), repeat=3)])
    uv, _ = project_points(camera.K_array(), camera.T_array(), corners)
    (u0, v0), (u1, v1) = uv.min(axis=0), uv.max(axis=0)
    bbox = [int(np.floor(u0)), int(np.floor(v0)), int(np.ceil(u1 - u0)), int(np.ceil(v1 - v0))]
    return WorldObject(id=object_id, type=type_, color=color, size=size,
                       position=[round(float(c), DECIMALS) for c in centre],
                       orientation=[0.0, 0.0, 0.0, 1.0],
                       extent=[round(float(e), DECIMALS) for e in extent], bbox=bbox,
                       extras=extras)


def table_world(objects: list[WorldObject], camera=None, time: float = 0.0) -> World:
    """A world with the default camera and robot base."""
    camera = camera or default_camera()
    return World(time=time, camera=camera, robot_base=list(ROBOT_BASE), objects=objects)


def default_camera():
    cam = CameraSpec().camera()
    cam.K = [[round(float(v), 6) for v in row] for row in cam.K]
    cam.T_world_cam = [[round(float(v), 6) + 0.0 for v in row] for row in cam.T_world_cam]
    return cam


def scatter(rng: np.random.Generator, n: int, centre=(0.5, 0.0), half: float = 0.17,
            gap: float = 0.08, tries: int = 200) -> list[tuple[float, float]]:
    """`n` table positions at least `gap` apart (fewer if the square is too full)."""
    out: list[tuple[float, float]] = []
    for _ in range(tries):
        if len(out) == n:
            break
        p = (centre[0] + rng.uniform(-half, half), centre[1] + rng.uniform(-half, half))
        if all(np.hypot(p[0] - q[0], p[1] - q[1]) >= gap for q in out):
            out.append(p)
    return out
