"""The picture of one prediction on its frame: the workspace outline, the referred box, each
grasp's rectangle and its two fingers' footprints, ranked.

A finger's footprint is where a parallel-jaw finger pad lands: just outside each end of the
opening, `FINGER_THICK_M` along the grasp axis and `FINGER_WIDTH_M` across it (a Franka
Panda's pads) when the grasp has a metric pose, else the rectangle's jaw size across and an
eighth of the opening along.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from vlgrasp.data.visualize import GREEN, RED, YELLOW, draw_box, draw_grasps

FINGER_WIDTH_M = 0.02
FINGER_THICK_M = 0.01
CYAN = (0, 200, 255)
MAGENTA = (255, 0, 200)  # a colliding grasp's footprints
WORKSPACE = (255, 255, 255)

__all__ = ["draw_prediction", "finger_footprints"]


def finger_footprints(grasp: dict, fx: float | None = None) -> np.ndarray:
    """(2, 4, 2) px corners of the two finger pads of a grasp {x, y, theta, width[, pose]};
    `fx` (px) sizes them in metres at the pose's depth when the grasp has a pose."""
    x, y, t, w = (float(grasp[k]) for k in ("x", "y", "theta", "width"))
    pose = grasp.get("pose")
    if pose is not None and fx is not None:
        thick, across = (v * fx / pose["depth_m"] for v in (FINGER_THICK_M, FINGER_WIDTH_M))
    else:
        thick, across = max(2.0, w / 8), max(2.0, w / 2)
    axis = np.array([math.cos(t), -math.sin(t)])  # y-down pixels (vlgrasp.core.geometry)
    normal = np.array([axis[1], -axis[0]])
    pads = []
    for side in (-1.0, 1.0):
        inner = np.array([x, y]) + side * axis * w / 2
        outer = inner + side * axis * thick
        pads.append([inner - normal * across / 2, outer - normal * across / 2,
                     outer + normal * across / 2, inner + normal * across / 2])
    return np.asarray(pads)  # (2, 4, 2)


def draw_prediction(rgb: np.ndarray, result: dict, workspace: np.ndarray | None = None,
                    fx: float | None = None) -> np.ndarray:
    """A copy of the (H, W, 3) uint8 `rgb` with the workspace mask's outline (white), the
    referred `box` (green), each of `grasps` (red, jaws yellow) with its finger footprints
    (half-transparent: cyan when its clearance check passed or was not run, magenta when the
    hand collides) and rank, and `no_grasp` written when there is none."""
    out = rgb.copy()
    if workspace is not None:
        contours, _ = cv2.findContours(workspace.astype(np.uint8), cv2.RETR_EXTERNAL,
                                       cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(out, contours, -1, WORKSPACE, 1, cv2.LINE_AA)
    out = draw_box(out, result["box"], GREEN)
    grasps = result.get("grasps") or []
    if grasps:
        pads = out.copy()
        for g in grasps:
            colour = MAGENTA if (g.get("clearance") or {}).get("collides") else CYAN
            for pad in finger_footprints(g, fx):
                cv2.fillConvexPoly(pads, np.round(pad).astype(np.int32), colour, cv2.LINE_AA)
        out = cv2.addWeighted(pads, 0.5, out, 0.5, 0.0)
        rects = [[g["x"], g["y"], g["theta"], g["width"], g["width"] / 2] for g in grasps]
        out = draw_grasps(out, rects, RED, YELLOW)
        for rank, g in enumerate(grasps, start=1):
            cv2.putText(out, str(rank), (int(g["x"]) + 4, int(g["y"]) - 4),
                        cv2.FONT_HERSHEY_SIMPLEX, 0.5, RED, 1, cv2.LINE_AA)
    elif result.get("no_grasp"):
        cv2.putText(out, result["no_grasp"], (8, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.5, RED, 1,
                    cv2.LINE_AA)
    return out
