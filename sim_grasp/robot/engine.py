"""A thin wrapper over one PyBullet physics client: stepping, simulated time, contacts.

Everything in `sim_grasp` talks to PyBullet through one `Engine` (panda-gym's `PyBullet`, vgn's
`BtWorld`): it owns the client id, counts simulated time, and answers the contact queries that
the executor needs.  pybullet itself is imported only from `vlgrasp.tabletop.bullet`, which
silences its banner.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from vlgrasp.tabletop.bullet import pb

TIME_STEP = 1.0 / 240.0  # PyBullet's default; the scene builder settles at this rate
SOLVER_ITERATIONS = 150  # more than the default 50: firmer finger contacts while lifting


@dataclass(frozen=True)
class Contact:
    """One contact point between body `a` (link `link_a`) and body `b` (link `link_b`)."""

    a: int
    link_a: int
    b: int
    link_b: int
    normal_force: float  # N
    distance: float  # m, negative when penetrating


class Engine:
    """One PyBullet client (DIRECT by default: no window, TinyRenderer images).

    `Engine()` connects a new client; `Engine(client)` wraps an existing one without owning it
    (`close` then leaves it connected); `Engine(gui=True)` opens PyBullet's window instead.
    Simulated time `t` counts the steps taken through this wrapper since the last
    `reset_clock`.  Each of `observers` is called after every step (a trajectory or video
    recorder); it must not step the simulation itself.
    """

    def __init__(self, client: int | None = None, gui: bool = False):
        self.owns = client is None
        mode = pb.GUI if gui else pb.DIRECT
        self.client = pb.connect(mode) if client is None else client
        if self.client < 0:
            raise RuntimeError("PyBullet could not open its window (no display?)")
        self.steps = 0
        self.observers: list[Callable[[], None]] = []

    # -- time ---------------------------------------------------------------------------
    @property
    def t(self) -> float:
        """Simulated seconds since `reset_clock`."""
        return self.steps * TIME_STEP

    def reset_clock(self) -> None:
        self.steps = 0

    def configure(self) -> None:
        """Time step, solver iterations and gravity; call after every `resetSimulation`."""
        pb.setPhysicsEngineParameter(fixedTimeStep=TIME_STEP, numSolverIterations=SOLVER_ITERATIONS,
                                     physicsClientId=self.client)
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)

    def step(self, n: int = 1) -> None:
        """Advance the simulation by `n` fixed steps."""
        for _ in range(n):
            pb.stepSimulation(physicsClientId=self.client)
            self.steps += 1
            for observe in self.observers:
                observe()

    # -- state --------------------------------------------------------------------------
    def body_position(self, body: int) -> np.ndarray:
        """Base position (3,) of `body` in the world frame."""
        pos, _ = pb.getBasePositionAndOrientation(body, physicsClientId=self.client)
        return np.asarray(pos, dtype=np.float64)

    def aabb(self, body: int, link: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """World axis-aligned bounding box (lo (3,), hi (3,)) of one link of `body`."""
        lo, hi = pb.getAABB(body, link, physicsClientId=self.client)
        return np.asarray(lo), np.asarray(hi)

    def contacts(self, body: int, other: int | None = None) -> list[Contact]:
        """Contact points of `body` (with `other` only, when given) after the last step."""
        kw = {} if other is None else {"bodyB": other}
        points = pb.getContactPoints(bodyA=body, physicsClientId=self.client, **kw)
        return [Contact(p[1], p[3], p[2], p[4], float(p[9]), float(p[8])) for p in points]

    def bodies(self) -> set[int]:
        """Unique ids of every body in the simulation."""
        c = self.client
        return {pb.getBodyUniqueId(i, physicsClientId=c)
                for i in range(pb.getNumBodies(physicsClientId=c))}

    def within(self, body: int, other: int, distance: float, link: int | None = None) -> bool:
        """Whether `body` (its link `link` only, when given) is within `distance` m of
        `other` (closest points, so a contact that flickers between steps still counts)."""
        kw = {} if link is None else {"linkIndexA": link}
        return bool(pb.getClosestPoints(body, other, distance, physicsClientId=self.client,
                                        **kw))

    def close(self) -> None:
        """Disconnect the client when this wrapper opened it."""
        if self.owns and pb.isConnected(self.client):
            pb.disconnect(self.client)
