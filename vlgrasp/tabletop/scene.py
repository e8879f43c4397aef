"""The PyBullet table-top shared by the dataset generator and the simulator
(`sim_grasp.scenes.trial_scene`).

World frame: metres, z up, the table surface at z = 0, the robot base at the origin facing +x,
the workspace a square around `WORKSPACE_CENTER`.  The default camera looks straight down from
above the workspace with image "up" along world +x, so that image *left* is world +y and image
*front* (larger row) is nearer the robot, as docs/design.md's spatial words require.

`TableScene` owns nothing but a PyBullet client id: building is deterministic given the specs and
the `numpy.random.Generator`, because every build starts from `resetSimulation`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet_data

from vlgrasp.core.geometry import intrinsics_from_fov, invert_transform, look_at_transform
from vlgrasp.core.world import Camera
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.catalog import ObjectSpec

TABLE_TOP_Z = 0.0
TABLE_HALF = (0.45, 0.45, 0.02)
TABLE_RGBA = (0.55, 0.42, 0.30, 1.0)
WORKSPACE_CENTER = (0.5, 0.0)
WORKSPACE_HALF = 0.2
ROBOT_BASE = (0.0, 0.0, 0.0)
SETTLE_STEPS = 240  # 1 s at PyBullet's 240 Hz default
MIN_GAP = 0.02  # free space between footprints: room for a finger (no interpenetration)
NEAR, FAR = 0.05, 3.0


@dataclass(frozen=True)
class CameraSpec:
    """A pinhole camera looking from `eye` at `target`; `up` is the image's up direction."""

    width: int = 224
    height: int = 224
    fov_y_deg: float = 45.0
    eye: tuple[float, float, float] = (0.5, 0.0, 0.75)
    target: tuple[float, float, float] = (0.5, 0.0, 0.0)
    up: tuple[float, float, float] = (1.0, 0.0, 0.0)

    def camera(self) -> Camera:
        K = intrinsics_from_fov(self.width, self.height, self.fov_y_deg)
        T_world_cam = look_at_transform(self.eye, self.target, self.up)
        return Camera(self.width, self.height, K.tolist(), T_world_cam.tolist())


def view_matrix(T_world_cam: np.ndarray) -> list[float]:
    """PyBullet's column-major view matrix for an OpenCV camera pose `T_world_cam`."""
    # OpenGL looks along -z with y up: T_world_gl = T_world_cam · diag(1, -1, -1).
    T_world_gl = np.asarray(T_world_cam, dtype=float) @ np.diag([1.0, -1.0, -1.0, 1.0])
    return invert_transform(T_world_gl).flatten(order="F").tolist()


def projection_matrix(K: np.ndarray, width: int, height: int) -> list[float]:
    """The OpenGL projection whose pixel centres match `K` (pixel centres at integers)."""
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    P = np.zeros((4, 4))
    P[0, 0] = 2.0 * fx / width
    P[0, 2] = 1.0 - 2.0 * (cx + 0.5) / width
    P[1, 1] = 2.0 * fy / height
    P[1, 2] = 2.0 * (cy + 0.5) / height - 1.0
    P[2, 2] = -(FAR + NEAR) / (FAR - NEAR)
    P[2, 3] = -2.0 * FAR * NEAR / (FAR - NEAR)
    P[3, 2] = -1.0
    return P.flatten(order="F").tolist()


@dataclass
class PlacedObject:
    """An object in the scene: its spec, PyBullet body and box in its body frame."""

    spec: ObjectSpec
    body: int
    local_center: np.ndarray  # (3,) OBB centre in the body frame
    local_extent: np.ndarray  # (3,) OBB size in the body frame

    def pose(self, client: int) -> tuple[np.ndarray, np.ndarray]:
        """(centre_world (3,), quaternion xyzw (4,)) of the object's bounding box."""
        pos, quat = pb.getBasePositionAndOrientation(self.body, physicsClientId=client)
        R = np.asarray(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.asarray(pos) + R @ self.local_center, np.asarray(quat)


_NATIVE_EXTENT: dict[str, float] = {}  # random_urdf asset → largest extent at scale 1


def asset_path(asset: str) -> str:
    """Absolute path of a pybullet_data asset (no reliance on the client's search path)."""
    return str(Path(pybullet_data.getDataPath(), asset))


def turned_box(client: int, obj: PlacedObject, yaw: float):
    """Turn `obj` to `yaw` rad about z (on top of its spec's rpy) at the parking spot below the
    table and measure it: (world quaternion, AABB lo (3,), AABB hi (3,), the base position
    relative to the AABB centre (3,)) — what placing it by its box centre needs."""
    q_yaw = pb.getQuaternionFromEuler([0.0, 0.0, yaw])
    q_rpy = pb.getQuaternionFromEuler(obj.spec.rpy)
    _, quat = pb.multiplyTransforms([0, 0, 0], q_yaw, [0, 0, 0], q_rpy)
    pb.resetBasePositionAndOrientation(obj.body, [0, 0, -2], quat, physicsClientId=client)
    lo, hi = (np.asarray(v) for v in pb.getAABB(obj.body, physicsClientId=client))
    return quat, lo, hi, np.array([0.0, 0.0, -2.0]) - (lo + hi) / 2.0


class TableScene:
    """Builds, settles and renders table-top scenes on one PyBullet client."""

    def __init__(self, client: int):
        self.client = client
        self.objects: list[PlacedObject] = []
        self.table = -1

    # -- building ------------------------------------------------------------------------
    def reset(self) -> None:
        """Empty the world and put the table back."""
        c = self.client
        pb.resetSimulation(physicsClientId=c)
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        centre = (WORKSPACE_CENTER[0], WORKSPACE_CENTER[1], TABLE_TOP_Z - TABLE_HALF[2])
        col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=TABLE_HALF, physicsClientId=c)
        vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=TABLE_HALF, rgbaColor=TABLE_RGBA,
                                   physicsClientId=c)
        self.table = pb.createMultiBody(0, col, vis, basePosition=centre, physicsClientId=c)
        pb.changeDynamics(self.table, -1, lateralFriction=1.0, physicsClientId=c)
        self.objects = []

    def build(self, specs: list[ObjectSpec], rng: np.random.Generator,
              center=WORKSPACE_CENTER, half: float = WORKSPACE_HALF) -> bool:
        """Place `specs` at random non-overlapping poses, settle them, and check the result.

        An object with no free spot left is dropped.  Returns False (scene unusable, caller
        redraws) when an object left the workspace, sank into the table or touches another
        object after settling.
        """
        self.measure(specs)
        self.reset()
        footprints: list[tuple[float, float, float]] = []
        for spec in specs:
            obj = self._load(spec)
            yaw = float(rng.uniform(-np.pi, np.pi))
            if self._place(obj, yaw, rng, footprints, center, half):
                self.objects.append(obj)
            else:  # no free spot left: the scene gets one object fewer
                pb.removeBody(obj.body, physicsClientId=self.client)
        for _ in range(SETTLE_STEPS):
            pb.stepSimulation(physicsClientId=self.client)
        return self._settled_ok(center, half)

    def measure(self, specs: list[ObjectSpec]) -> None:
        """Measure the shapes among `specs` now; call before `reset`, so that a cache miss
        (a body made and removed) leaves no trace in the built scene's body ids."""
        for spec in specs:
            if spec.kind == "shape":
                self._native_extent(spec.asset)

    def load(self, spec: ObjectSpec) -> PlacedObject:
        """Create `spec`'s body out of sight (below the table) without placing it or adding it
        to `objects`: for callers that place objects their own way (the simulator's piles).
        `measure` the specs first."""
        return self._load(spec)

    def _load(self, spec: ObjectSpec) -> PlacedObject:
        c = self.client
        if spec.kind == "primitive":
            body = self._primitive_body(spec)
        else:
            scale = spec.scale
            if spec.kind == "shape":
                scale = spec.scale / self._native_extent(spec.asset)
            body = pb.loadURDF(asset_path(spec.asset), [0, 0, -2], globalScaling=scale,
                               physicsClientId=c)
        pb.changeVisualShape(body, -1, rgbaColor=spec.rgba, textureUniqueId=-1,
                             physicsClientId=c)
        pb.changeDynamics(body, -1, lateralFriction=1.0, rollingFriction=0.002,
                          spinningFriction=0.002, physicsClientId=c)
        pb.resetBasePositionAndOrientation(body, [0, 0, -2], [0, 0, 0, 1], physicsClientId=c)
        lo, hi = (np.asarray(v) for v in pb.getAABB(body, physicsClientId=c))
        lo, hi = lo - (0, 0, -2), hi - (0, 0, -2)
        return PlacedObject(spec, body, (lo + hi) / 2.0, hi - lo)

    def _primitive_body(self, spec: ObjectSpec) -> int:
        c = self.client
        if spec.type in ("cube", "box"):
            half = [d / 2.0 for d in spec.dims]
            col = pb.createCollisionShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_BOX, halfExtents=half, physicsClientId=c)
            volume = float(np.prod(spec.dims))
        elif spec.type == "cylinder":
            r, h = spec.dims
            col = pb.createCollisionShape(pb.GEOM_CYLINDER, radius=r, height=h, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_CYLINDER, radius=r, length=h, physicsClientId=c)
            volume = np.pi * r * r * h
        else:
            (r,) = spec.dims
            col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=r, physicsClientId=c)
            vis = pb.createVisualShape(pb.GEOM_SPHERE, radius=r, physicsClientId=c)
            volume = 4.0 / 3.0 * np.pi * r**3
        mass = 600.0 * volume  # a light plastic: 600 kg/m³
        return pb.createMultiBody(mass, col, vis, basePosition=[0, 0, -2], physicsClientId=c)

    def _native_extent(self, asset: str) -> float:
        if asset not in _NATIVE_EXTENT:
            body = pb.loadURDF(asset_path(asset), [0, 0, -4], physicsClientId=self.client)
            lo, hi = pb.getAABB(body, physicsClientId=self.client)
            _NATIVE_EXTENT[asset] = float(max(np.subtract(hi, lo)[:2]))
            pb.removeBody(body, physicsClientId=self.client)
        return _NATIVE_EXTENT[asset]

    def _place(self, obj: PlacedObject, yaw: float, rng, footprints, center, half) -> bool:
        """Drop `obj` just above the table at a free spot; record its footprint circle."""
        c = self.client
        quat, lo, hi, offset = turned_box(c, obj, yaw)
        radius = 0.5 * float(np.hypot(*(hi - lo)[:2]))
        for _ in range(60):
            xy = np.asarray(center, dtype=float) + (rng.uniform(-half, half, size=2)
                                                    if half > 0 else 0.0)
            if all(np.hypot(*(xy - f[:2])) >= radius + f[2] + MIN_GAP for f in footprints):
                z_center = TABLE_TOP_Z + 0.002 + (hi[2] - lo[2]) / 2.0
                base = np.array([xy[0], xy[1], z_center]) + offset
                pb.resetBasePositionAndOrientation(obj.body, base.tolist(), quat,
                                                   physicsClientId=c)
                footprints.append((float(xy[0]), float(xy[1]), radius))
                return True
        return False

    def place_at(self, spec: ObjectSpec, xy, yaw: float) -> PlacedObject:
        """Load `spec` resting just above the table with its bounding-box centre at `xy`
        (world) turned `yaw` rad about z, and add it to `objects` (after `reset`; step the
        simulation to settle).  For scenes laid out by hand rather than drawn."""
        obj = self._load(spec)
        footprints: list = []
        if not self._place(obj, yaw, None, footprints, xy, 0.0):
            raise RuntimeError(f"could not place {spec.type} at {xy}")
        self.objects.append(obj)
        return obj

    def _settled_ok(self, center, half) -> bool:
        """Every object rests on the table (sunk in it by < 4 mm), near the workspace, and
        clear of every other object."""
        c = self.client
        margin = half + 0.06
        for i, obj in enumerate(self.objects):
            pos, _ = pb.getBasePositionAndOrientation(obj.body, physicsClientId=c)
            if np.any(np.abs(np.asarray(pos[:2]) - center) > margin):
                return False
            contacts = pb.getClosestPoints(obj.body, self.table, 0.001, physicsClientId=c)
            if not contacts or min(p[8] for p in contacts) < -0.004:
                return False
            for other in self.objects[i + 1:]:
                if pb.getClosestPoints(obj.body, other.body, 0.002, physicsClientId=c):
                    return False
        return True

    # -- observing -----------------------------------------------------------------------
    def render(self, camera: Camera) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """RGB (H,W,3) uint8, depth (H,W) float32 metres (camera z), labels (H,W) int16.

        `labels` holds the index into `self.objects` of the object seen at each pixel, -1 for
        the table and background.
        """
        K, T_world_cam = camera.K_array(), camera.T_array()
        w, h = camera.width, camera.height
        _, _, rgba, zbuf, seg = pb.getCameraImage(
            w, h, view_matrix(T_world_cam), projection_matrix(K, w, h),
            renderer=pb.ER_TINY_RENDERER, physicsClientId=self.client)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(h, w, 4)[:, :, :3].copy()
        zbuf = np.asarray(zbuf, dtype=np.float64).reshape(h, w)
        depth = (FAR * NEAR / (FAR - (FAR - NEAR) * zbuf)).astype(np.float32)  # (H, W)
        seg = np.asarray(seg, dtype=np.int64).reshape(h, w)
        labels = np.full((h, w), -1, dtype=np.int16)
        for i, obj in enumerate(self.objects):
            labels[seg == obj.body] = i
        return rgb, depth, labels
