"""The simulated Panda hand as the clearance check's boxes, and the executor's grasp-depth rule.

`panda_hand_volumes()` reads the geometry from the robot the simulator loads (`panda.PANDA_URDF`):
the finger and hand collision meshes (`meshes/collision/finger.obj`, `hand.obj`) and the URDF's
joint origins (`panda_finger_joint1` on the hand, `panda_grasptarget_hand` the tool point).  In
the finger's mesh frame y runs outwards from the pad face (the joint moves the pad to y =
opening / 2) and z down towards the tip; the finger's underside, seen along the closing axis, is
the lower envelope of its (y, z) convex hull, cut into bands of `BAND` (the pad, down to the tip,
is one band); the hand is its palm (the part within `PALM_FLAT` of its lowest point, narrower
than the hand) and the wider rest above it.  `executor_depth_rule()` is `grasp_executor`'s way
of placing an image grasp.  The
constants `vlgrasp.data.grasp.clearance.PANDA_HAND` / `PANDA_DEPTH_RULE` are these values,
written out so that `vlgrasp` needs no simulator (tests keep them equal).
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET

import numpy as np
from scipy.spatial import ConvexHull

from sim_grasp.robot import grasp_executor as ex
from sim_grasp.robot.panda import GRIPPER_MAX_OPENING, PANDA_URDF
from vlgrasp.data.grasp.clearance import CELL, Box, DepthRule, HandVolumes
from vlgrasp.tabletop.scene import TABLE_TOP_Z

BAND = 0.003  # m: the width of the finger's underside bands outside the pad
MERGE = 0.002  # m: neighbouring bands whose undersides differ less are one box
PALM_FLAT = 0.003  # m: the hand's vertices this close to its lowest point are the palm
# m the boxes grow by: a surface may lie anywhere in its 2 mm height-map cell
MARGIN = CELL


def mesh_vertices(name: str, urdf: str = PANDA_URDF) -> np.ndarray:
    """(V, 3) vertices of `meshes/collision/<name>.obj` beside `urdf`, in the link frame."""
    path = os.path.join(os.path.dirname(urdf), "meshes", "collision", f"{name}.obj")
    with open(path, encoding="utf-8") as f:
        rows = [line.split()[1:4] for line in f if line.startswith("v ")]
    if not rows:
        raise ValueError(f"{path}: no vertices")
    return np.asarray(rows, dtype=np.float64)


def joint_origin_z(joint: str, urdf: str = PANDA_URDF) -> float:
    """The z of `joint`'s origin in its parent link (m)."""
    for j in ET.parse(urdf).getroot().iter("joint"):
        if j.get("name") == joint:
            return float(j.find("origin").get("xyz").split()[2])
    raise ValueError(f"{urdf}: no joint {joint!r}")


def lowest_z(hull_yz: np.ndarray, y0: float, y1: float, step: float = 1e-4) -> float:
    """The largest z (lowest point: z points down the finger) of the convex polygon
    `hull_yz` (K, 2), vertices in order, over y ∈ [y0, y1]."""
    ys = np.linspace(y0, y1, max(int(np.ceil((y1 - y0) / step)) + 1, 2))  # (Y,)
    p, q = hull_yz, np.roll(hull_yz, -1, axis=0)  # edges (K, 2) → (K, 2)
    lo, hi = np.minimum(p[:, 0], q[:, 0]), np.maximum(p[:, 0], q[:, 0])
    span = np.where(hi > lo, q[:, 0] - p[:, 0], 1.0)
    t = (ys[:, None] - p[None, :, 0]) / span[None]  # (Y, K)
    z = p[None, :, 1] + t * (q[None, :, 1] - p[None, :, 1])
    on = (ys[:, None] >= lo[None] - 1e-12) & (ys[:, None] <= hi[None] + 1e-12)
    return float(np.where(on, z, -np.inf).max())


def panda_hand_volumes(urdf: str = PANDA_URDF) -> HandVolumes:
    """The hand's boxes in the grasp frame (see `vlgrasp.data.grasp.clearance.Box`)."""
    finger, hand = mesh_vertices("finger", urdf), mesh_vertices("hand", urdf)
    finger_z = joint_origin_z("panda_finger_joint1", urdf)  # finger frame in the hand frame
    tool_z = joint_origin_z("panda_grasptarget_hand", urdf)  # tool point in the hand frame
    yz = finger[:, 1:]
    hull = yz[ConvexHull(yz).vertices]  # (K, 2)
    tip = float(yz[:, 1].max())
    lower_half = yz[:, 1] > tip / 2
    pad = float(yz[lower_half, 0].max())  # the pad's outer face, near the tip
    y_max = float(yz[:, 0].max())
    edges = [0.0, pad, *np.arange(pad + BAND, y_max, BAND)[:-1], y_max]
    if y_max - edges[-2] < BAND / 2 and len(edges) > 3:
        edges.pop(-2)  # no sliver of a band at the outer face
    bands = []  # (y0, y1, lowest z) of the underside
    for y0, y1 in zip(edges[:-1], edges[1:], strict=True):
        z = lowest_z(hull, y0, y1)
        if bands and abs(bands[-1][2] - z) < MERGE:
            bands[-1] = (bands[-1][0], y1, max(bands[-1][2], z))
        else:
            bands.append((y0, y1, z))
    across = float(np.abs(finger[:, 0]).max())
    boxes = [Box("finger pad" if k == 0 else "finger body", (_mm(y0), _mm(y1)), _mm(across),
                 _mm(tool_z - (finger_z + z)), True) for k, (y0, y1, z) in enumerate(bands)]
    # The hand: its underside (the palm, which the fingers leave) is narrower across than its
    # top; symmetric along the axis, since the executor may turn the hand by π about its axis.
    half = _mm(np.abs(hand[:, 1]).max())
    low = hand[:, 2] >= hand[:, 2].max() - PALM_FLAT
    core = float(np.abs(hand[low, 0]).max())
    outside = np.abs(hand[:, 0]) > core
    palm = Box("palm", (-half, half), _mm(core), _mm(tool_z - hand[:, 2].max()), False)
    sides = Box("hand", (-half, half), _mm(np.abs(hand[:, 0]).max()),
                _mm(tool_z - hand[outside, 2].max()), False)
    return HandVolumes(tuple(boxes) + (palm, sides), margin=MARGIN)


def _mm(x) -> float:
    """Metres rounded to 0.1 mm (the meshes' precision)."""
    return round(float(x), 4)


def executor_depth_rule() -> DepthRule:
    """`grasp_executor.grasp_pose`'s rule of placing an image grasp, as a `DepthRule`."""
    g = ex.GRIPPER
    return DepthRule(table_z=TABLE_TOP_Z, below_top=(ex.GRASP_DEPTH_MIN, ex.GRASP_DEPTH_MAX),
                     fraction=0.5, z_min=ex.Z_MIN, tip_below_tool=ex.FINGERTIP_BELOW_EE,
                     tip_clearance=ex.TABLE_CLEARANCE, opening_margin=ex.OPENING_MARGIN,
                     max_opening=GRIPPER_MAX_OPENING, jaw=g.jaw,
                     floor_thickness=g.finger_thickness + ex.FINGER_FOOTPRINT_MARGIN,
                     floor_jaw=g.jaw + ex.FINGER_FOOTPRINT_MARGIN)
