"""Grasp poses on a named part of an object: top, side, handle (a mug's, from its mesh), bottom.

A grasp is a tool pose `T_world_grasp` (`panda_grasptarget`: z along the approach, y along the
fingers' closing axis) and the opening before closing.  Parts (Broad et al. §4.1.2: an object's
"type-specific landmarks"):

* top — straight down onto the top of the object's box, closing across its narrower horizontal
  side (for a mug, across the body, perpendicular to the handle);
* side — on the face away from the robot, the approach tilted `SIDE_TILT` from vertical
  towards the robot, closing horizontally; a mug's on the face opposite its handle (or up to
  `MUG_SIDE_TURNS` from it), so that the fingers close across the body, not onto the handle
  beside it (a face at 90° from the handle has the handle on its closing axis);
* handle — a mug's handle, found in its collision mesh as the vertices outside the body's
  radius: straight down onto the handle's top, closing across it;
* bottom — under an object resting on the table: no grasp (`PartError`).

`grasp_part(pose, geometry, mesh)` classifies a grasp that happened: the finger contacts'
midpoint near the handle is `handle`, an approach tilted more than `SIDE_MIN_TILT` is `side`,
otherwise `top`.
"""

from __future__ import annotations

import numpy as np

from sim_grasp.robot.panda import GRIPPER_MAX_OPENING
from sim_grasp.scenes.task_scene import ObjectGeometry
from vlgrasp.core.geometry import make_transform
from vlgrasp.tabletop.bullet import pb
from vlgrasp.tabletop.scene import TABLE_TOP_Z

PARTS = ("top", "side", "handle", "bottom")
TOP_DEPTH = (0.015, 0.03)  # m below the top: half the height, within these bounds
SIDE_TILT = np.deg2rad(40.0)
SIDE_MIN_TILT = np.deg2rad(20.0)
SIDE_INSET = 0.012  # m from the face inwards
# turns (rad) about z of the far face, tried in order
SIDE_TURNS = (0.0, np.pi / 4, -np.pi / 4, np.pi / 2, -np.pi / 2)
# a mug's: turns of the face opposite its handle, tried in order (the handle stays within 45°
# of the hand's side of the body, so at least 45° off the closing axis)
MUG_SIDE_TURNS = (0.0, np.pi / 8, -np.pi / 8, np.pi / 4, -np.pi / 4)
HANDLE_DEPTH = 0.012  # m below the handle's top
HANDLE_MARGIN = 0.004  # m beyond the body radius where the handle starts
OPENING_MARGIN = 0.02  # m wider than the part before closing
FINGERTIP_CLEARANCE = 0.015  # m: lowest tool height over the table


class PartError(ValueError):
    """A part the object has not (a handle on a cube) or that cannot be grasped (bottom)."""


def handle_of(body: int, client: int) -> tuple[np.ndarray, float, float] | None:
    """(centre (3,) in the body frame, top z, body radius) of a mug's handle from its
    collision mesh; None when the mesh has no part outside its body radius."""
    _, vertices = pb.getMeshData(body, -1, physicsClientId=client)
    v = np.asarray(vertices, dtype=float)
    if len(v) == 0:
        return None
    r = np.hypot(v[:, 0], v[:, 1])
    # the body's radius: the largest radius shared by most vertices (the handle is few)
    body_r = float(np.percentile(r, 60))
    handle = v[r > body_r + HANDLE_MARGIN]
    if len(handle) < 4:
        return None
    centre = handle.mean(axis=0)
    return centre, float(handle[:, 2].max()), body_r


def _pose(approach_world, closing_world, p_world) -> np.ndarray:
    z = approach_world / np.linalg.norm(approach_world)
    y = closing_world - (closing_world @ z) * z
    y /= np.linalg.norm(y)
    if y[1] > 0:  # of ±y, the one nearer the home pose's (world −y): less wrist turn
        y = -y
    return make_transform(np.column_stack([np.cross(y, z), y, z]), p_world)


def _turned(v: np.ndarray, angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])


def part_grasp(part: str, g: ObjectGeometry, client: int) -> list[tuple[np.ndarray, float]]:
    """Candidate (T_world_grasp (4, 4), opening m) for `part` of the object `g`, best first
    (the planner takes the first the arm reaches); `PartError` when there is none."""
    R, t = g.T_world_obj[:3, :3], g.T_world_obj[:3, 3]
    height = g.top_z - TABLE_TOP_Z
    handle = handle_of(g.body, client) if g.type == "mug" else None
    if part == "bottom":
        raise PartError(f"the {g.type}'s bottom rests on the table: no grasp reaches it")
    if part == "handle":
        if handle is None:
            raise PartError(f"a {g.type} has no handle")
        centre, top, _ = handle
        p = R @ np.array([centre[0], centre[1], top - HANDLE_DEPTH]) + t
        closing = R @ np.array([1.0, 0.0, 0.0])  # across the handle (its loop is in y-z)
        return [(_pose(np.array([0.0, 0.0, -1.0]), closing, p), 0.04)]
    if handle is not None:  # a mug: its body, not its handle-stretched box
        body_r = handle[2]
        c_obj, width = np.array([0.0, 0.0, 0.0]), 2.0 * body_r
        closing = R @ np.array([1.0, 0.0, 0.0])
    else:
        c_obj = g.local_center.copy()
        narrow = int(np.argmin(g.local_extent[:2]))
        width = float(g.local_extent[narrow])
        closing = R[:, narrow]
    c_world = R @ c_obj + t
    opening = float(min(width + OPENING_MARGIN, GRIPPER_MAX_OPENING))
    if part == "top":
        depth = float(np.clip(0.5 * height, *TOP_DEPTH))
        p = np.array([c_world[0], c_world[1], max(g.top_z - depth, FINGERTIP_CLEARANCE)])
        return [(_pose(np.array([0.0, 0.0, -1.0]), closing, p), opening)]
    if part == "side":
        radial = np.array([c_world[0], c_world[1], 0.0])
        radial /= np.linalg.norm(radial)
        if handle is not None:
            handle_dir = R @ np.array([handle[0][0], handle[0][1], 0.0])
            handle_dir /= np.linalg.norm(handle_dir)
            hs = [_turned(handle_dir, turn) for turn in MUG_SIDE_TURNS]
        else:
            hs = [-_turned(radial, turn) for turn in SIDE_TURNS]
        out = []
        for h in hs:  # the hand moves along h, onto the face at −h
            half = 0.5 * float(np.abs(h[:2]) @ (g.aabb_hi - g.aabb_lo)[:2])
            if handle is not None:
                half = handle[2]
            approach = np.cos(SIDE_TILT) * np.array([0.0, 0.0, -1.0]) + np.sin(SIDE_TILT) * h
            p = c_world - h * (half - SIDE_INSET)
            p[2] = max(TABLE_TOP_Z + 0.6 * height, FINGERTIP_CLEARANCE + 0.01)
            closing = np.cross(np.array([0.0, 0.0, 1.0]), h)
            width = (2.0 * handle[2] if handle is not None
                     else float(np.abs(closing[:2]) @ (g.aabb_hi - g.aabb_lo)[:2]))
            out.append((_pose(approach, closing, p),
                        float(min(width + OPENING_MARGIN, GRIPPER_MAX_OPENING))))
        return out
    raise PartError(f"unknown part {part!r} (known: {', '.join(PARTS)})")


def grasp_part(T_world_ee: np.ndarray, contacts_world: np.ndarray, g: ObjectGeometry,
               client: int) -> tuple[str, np.ndarray]:
    """(part name, grasp point (3,) world) of a closed grasp: the midpoint of the finger
    contacts (the tool point when there are none), classified as the module docstring says."""
    point = (contacts_world.mean(axis=0) if len(contacts_world) else T_world_ee[:3, 3].copy())
    if g.type == "mug":
        handle = handle_of(g.body, client)
        if handle is not None:
            centre, _, body_r = handle
            p_obj = g.T_world_obj[:3, :3].T @ (point - g.T_world_obj[:3, 3])
            if np.hypot(p_obj[0], p_obj[1]) > body_r + HANDLE_MARGIN:
                return "handle", point
    tilt = float(np.arccos(np.clip(-T_world_ee[2, 2], -1.0, 1.0)))
    return ("side" if tilt > SIDE_MIN_TILT else "top"), point
