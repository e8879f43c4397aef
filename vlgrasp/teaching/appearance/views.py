"""Rendered views of table-top objects for learning and measuring the appearance embedding.

An *identity* is one `ObjectSpec` (shape or type, colour, size).  `render_views` builds a group
of identities together on the synthetic table `views` times, each time at new random positions
and yaws and from a slightly moved camera (a new viewpoint), and returns each visible object's
crop input (`appearance.object_crop`) with its identity index.  Everything is drawn from the
caller's `numpy.random.Generator`, so a view set is a pure function of its seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from vlgrasp.data.synthetic.generate import MIN_VISIBLE_PX, world_from_scene
from vlgrasp.tabletop.catalog import (
    COLORS,
    NOVEL_SHAPES,
    SEEN_SHAPES,
    SIZES,
    TYPES,
    ObjectSpec,
    mesh_spec,
    primitive_spec,
    shape_spec,
)
from vlgrasp.tabletop.catalog import PRIMITIVES as PRIMITIVE_TYPES
from vlgrasp.tabletop.scene import CameraSpec, TableScene
from vlgrasp.teaching.appearance.network import object_crop

EYE_JITTER = 0.05  # m: the camera moves this much in x and y between views
EYE_HEIGHT = (0.7, 0.8)  # m


@dataclass
class ViewSet:
    """`crops` (N, 4, H, W) float32 and `identity` (N,) int: which spec each crop shows."""

    crops: np.ndarray
    identity: np.ndarray
    specs: list[ObjectSpec]


def shape_key(spec: ObjectSpec) -> tuple:
    """What two identities share when they differ only in colour."""
    return (spec.type, spec.asset, spec.size)


def seen_specs(rng: np.random.Generator, n: int, twins: float = 0.5) -> list[ObjectSpec]:
    """`n` distinct identities of the training pool: catalogue types and seen random shapes.

    With probability `twins` an identity comes with a *colour twin* (the same shape and size
    in another colour), so that learning sees objects that only their colour tells apart."""
    out, keys = [], set()
    while len(out) < n:
        color, size = str(rng.choice(list(COLORS))), str(rng.choice(SIZES))
        if rng.random() < 0.5:
            spec = shape_spec(int(rng.choice(SEEN_SHAPES)), color, size)
        else:
            t = str(rng.choice(TYPES))
            spec = primitive_spec(t, color, size) if t in PRIMITIVE_TYPES else mesh_spec(
                t, color, size)
        key = (spec.type, spec.asset, spec.color, spec.size)
        if key in keys:
            continue
        keys.add(key)
        out.append(spec)
        if rng.random() < twins and len(out) < n:
            other = str(rng.choice([c for c in COLORS if c != color]))
            twin = (shape_spec(int(spec.asset.split("/")[1]), other, size) if spec.kind ==
                    "shape" else primitive_spec(spec.type, other, size) if spec.kind ==
                    "primitive" else mesh_spec(spec.type, other, size))
            tkey = (twin.type, twin.asset, twin.color, twin.size)
            if tkey not in keys:
                keys.add(tkey)
                out.append(twin)
    return out


def novel_specs(rng: np.random.Generator, n: int) -> list[ObjectSpec]:
    """`n` identities of distinct novel-split shapes (never in the training pool)."""
    shapes = rng.choice(NOVEL_SHAPES, size=n, replace=False)
    return [shape_spec(int(s), str(rng.choice(list(COLORS))), str(rng.choice(SIZES)))
            for s in shapes]


def jittered_camera(rng: np.random.Generator):
    """The dataset camera moved by up to `EYE_JITTER` and to a random height."""
    base = CameraSpec()
    dx, dy = rng.uniform(-EYE_JITTER, EYE_JITTER, size=2)
    eye = (base.eye[0] + dx, base.eye[1] + dy, float(rng.uniform(*EYE_HEIGHT)))
    target = (base.target[0] + dx, base.target[1] + dy, 0.0)
    return CameraSpec(eye=eye, target=target).camera()


def render_group(table: TableScene, specs: list[ObjectSpec], rng: np.random.Generator,
                 jitter: bool = True):
    """Build `specs` once at random poses; (rgb, depth, world, [(object, spec index)]).

    Layouts in which an object found no free spot or is barely visible are drawn again;
    `RuntimeError` when 20 draws give none."""
    for _ in range(20):
        camera = jittered_camera(rng) if jitter else CameraSpec().camera()
        if not table.build(list(specs), rng) or len(table.objects) != len(specs):
            continue
        rgb, depth, labels = table.render(camera)
        if all((labels == i).sum() >= MIN_VISIBLE_PX for i in range(len(specs))):
            world = world_from_scene(table, camera, labels)
            pairs = [(o, _spec_index(specs, p.spec))
                     for o, p in zip(world.objects, table.objects, strict=True)]
            return rgb, depth, world, pairs
    raise RuntimeError(f"no layout of {len(specs)} objects with all of them visible")


def _spec_index(specs: list[ObjectSpec], spec: ObjectSpec) -> int:
    return next(i for i, s in enumerate(specs) if s is spec)


def render_views(table: TableScene, specs: list[ObjectSpec], views: int,
                 rng: np.random.Generator, group: int = 4, skip_failed: bool = False) -> ViewSet:
    """`views` renders of every spec, built `group` at a time; with `skip_failed` a group
    that no layout shows whole is left out of that view (some random shapes roll away)."""
    crops, ids = [], []
    for g0 in range(0, len(specs), group):
        members = specs[g0:g0 + group]
        for _ in range(views):
            try:
                rgb, depth, _, pairs = render_group(table, members, rng)
            except RuntimeError:
                if not skip_failed:
                    raise
                continue
            for obj, k in pairs:
                crops.append(object_crop(rgb, depth, obj.bbox))
                ids.append(g0 + k)
    return ViewSet(np.stack(crops), np.asarray(ids), list(specs))
