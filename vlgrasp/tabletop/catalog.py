"""The object vocabulary of the synthetic table-top: types, colours, sizes and their assets.

Every resolver, corpus and dataset of the package speaks these words (docs/design.md, world model).
An `ObjectSpec` is everything needed to build one object in PyBullet; `sample_spec` draws one
from a pool with a caller-supplied `numpy.random.Generator`, so a scene is a pure function of
its seed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COLORS: dict[str, tuple[float, float, float]] = {
    "red": (0.85, 0.10, 0.10),
    "green": (0.10, 0.65, 0.15),
    "blue": (0.10, 0.25, 0.90),
    "yellow": (0.95, 0.85, 0.10),
    "orange": (1.00, 0.50, 0.05),
    "purple": (0.55, 0.15, 0.70),
    "white": (0.95, 0.95, 0.95),
    "black": (0.08, 0.08, 0.08),
}
SIZES = ("small", "large")
PRIMITIVES = ("cube", "box", "cylinder", "sphere")
MESHES = ("mug", "duck", "teddy", "lego", "jenga", "domino")
TYPES = PRIMITIVES + MESHES
UNKNOWN = "unknown"

# COCO category ids of the RefCOCO-layout export; `unknown` holds the random_urdfs shapes.
CATEGORY_IDS = {name: i + 1 for i, name in enumerate(TYPES + (UNKNOWN,))}
SUPERCATEGORY = {**{t: "primitive" for t in PRIMITIVES}, **{t: "household" for t in MESHES},
                 UNKNOWN: "shape"}

# Primitive dimensions in metres per size: cube edge, box (x, y, z), cylinder (radius, height),
# sphere radius.  All fit the Panda's 0.08 m stroke across at least one axis.
_CUBE_EDGE = {"small": 0.035, "large": 0.05}
_BOX_DIMS = {"small": (0.03, 0.055, 0.035), "large": (0.04, 0.075, 0.045)}
_CYLINDER = {"small": (0.018, 0.05), "large": (0.025, 0.07)}
_SPHERE_R = {"small": 0.02, "large": 0.028}

# pybullet_data meshes: (urdf, base orientation rpy, globalScaling per size).  Scales chosen so the
# graspable width stays under the stroke (the mug body, the duck's body, the jenga block's side).
MESH_ASSETS: dict[str, tuple[str, tuple[float, float, float], dict[str, float]]] = {
    "mug": ("objects/mug.urdf", (0.0, 0.0, 0.0), {"small": 0.5, "large": 0.62}),
    "duck": ("duck_vhacd.urdf", (0.0, 0.0, 0.0), {"small": 0.55, "large": 0.7}),
    "teddy": ("teddy_vhacd.urdf", (0.0, 0.0, 0.0), {"small": 0.55, "large": 0.7}),
    "lego": ("lego/lego.urdf", (0.0, 0.0, 0.0), {"small": 1.2, "large": 1.7}),
    "jenga": ("jenga/jenga.urdf", (0.0, 0.0, 0.0), {"small": 0.5, "large": 0.7}),
    # The domino stands on its short edge in the URDF; lay it flat so a top grasp exists.
    "domino": ("domino/domino.urdf", (0.0, np.pi / 2, 0.0), {"small": 1.6, "large": 2.1}),
}

# random_urdfs/000..999: the first 800 may appear in training scenes as generic "objects";
# the last 200 are the held-out *novel* pool and appear only in the `novel` split.
SEEN_SHAPES = tuple(range(0, 800))
NOVEL_SHAPES = tuple(range(800, 1000))
SHAPE_MAX_EXTENT = {"small": 0.045, "large": 0.06}


@dataclass(frozen=True)
class ObjectSpec:
    """One object to build: its words (type, colour, size) and how to make it.

    `kind` is `primitive`, `mesh` or `shape` (a random_urdf); `dims` are the primitive's
    dimensions, `asset` the URDF path inside pybullet_data, `scale` its globalScaling, or for a
    shape the target largest extent in metres.
    """

    type: str
    color: str
    size: str
    kind: str
    dims: tuple[float, ...] = ()
    asset: str = ""
    scale: float = 1.0
    rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def rgba(self) -> tuple[float, float, float, float]:
        return (*COLORS[self.color], 1.0)


def primitive_spec(type_: str, color: str, size: str) -> ObjectSpec:
    """The spec of a primitive of the given words."""
    if type_ == "cube":
        dims: tuple[float, ...] = (_CUBE_EDGE[size],) * 3
    elif type_ == "box":
        dims = _BOX_DIMS[size]
    elif type_ == "cylinder":
        dims = _CYLINDER[size]
    elif type_ == "sphere":
        dims = (_SPHERE_R[size],)
    else:
        raise ValueError(f"not a primitive type: {type_!r}")
    return ObjectSpec(type_, color, size, "primitive", dims=dims)


def mesh_spec(type_: str, color: str, size: str) -> ObjectSpec:
    """The spec of a pybullet_data mesh object of the given words."""
    urdf, rpy, scales = MESH_ASSETS[type_]
    return ObjectSpec(type_, color, size, "mesh", asset=urdf, scale=scales[size], rpy=rpy)


def shape_spec(index: int, color: str, size: str) -> ObjectSpec:
    """A random_urdfs shape (type `unknown`), scaled to the size's largest extent."""
    asset = f"random_urdfs/{index:03d}/{index:03d}.urdf"
    return ObjectSpec(UNKNOWN, color, size, "shape", asset=asset, scale=SHAPE_MAX_EXTENT[size])


SHAPE_PROB = 0.12  # the generator's default share of seen random shapes in known scenes


def sample_spec(rng: np.random.Generator, novel: bool,
                shape_prob: float = SHAPE_PROB) -> ObjectSpec:
    """Draw one object: from the novel pool when `novel`, else from the known types.

    Known scenes mix primitives and meshes evenly and, with probability `shape_prob`, a seen
    random shape, so that generic words ("the red object") are learned before the novel split.
    """
    color = str(rng.choice(list(COLORS)))
    size = str(rng.choice(SIZES))
    if novel:
        return shape_spec(int(rng.choice(NOVEL_SHAPES)), color, size)
    if rng.random() < shape_prob:
        return shape_spec(int(rng.choice(SEEN_SHAPES)), color, size)
    type_ = str(rng.choice(TYPES))
    if type_ in PRIMITIVES:
        return primitive_spec(type_, color, size)
    return mesh_spec(type_, color, size)
