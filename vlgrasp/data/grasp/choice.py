"""Choosing a grasp among candidates by quality × clearance (`clearance.clearance`).

A candidate row is ``(x, y, θ, w, quality)`` in image px (docs/design.md conventions).
`with_angles` adds each candidate turned by ``ANGLE_OFFSETS_DEG`` (the decoder's angle is one
reading of a π-periodic map; a turned jaw may slip past a neighbour), its quality scaled down
linearly with the turn; `with_widths` adds it opened wider by ``WIDTH_SCALES`` (a decoder's
width short of the object puts the pads on its top), its quality scaled by ``WIDTH_QUALITY``.
`choose` scores every candidate by ``quality · min(clearance, CLEAR_MM) / CLEAR_MM`` — a
colliding one scores 0 and is never chosen — and returns the best index, or None with
`blocked_sentence` saying why. `height_blobs` proposes other objects from the depth alone
(connected regions above the table, highest first) for a planner that may grasp any object, as
clutter removal does. Pure functions over numpy arrays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from vlgrasp.core.geometry import wrap_half_pi
from vlgrasp.data.grasp.clearance import (
    PANDA_DEPTH_RULE,
    PANDA_HAND,
    Clearance,
    DepthRule,
    DepthView,
    HandVolumes,
    clearance,
)

__all__ = ["CLEAR_MM", "ANGLE_OFFSETS_DEG", "WIDTH_SCALES", "Choice", "with_angles",
           "with_widths", "choose",
           "blocked_sentence", "least_blocked", "height_blobs", "rows_from_dicts"]

# mm: at least this much clearance ranks a grasp by its quality alone (a grasp at its lowest
# tool height keeps 5.8 mm between the pads and the table: the table must not rank it down)
CLEAR_MM = 5.0
ANGLE_OFFSETS_DEG = (0.0, -15.0, 15.0, -30.0, 30.0)
ANGLE_FALLOFF_DEG = 90.0  # a turn by this much would leave no quality
WIDTH_SCALES = (1.0, 1.3, 1.6)
WIDTH_QUALITY = (1.0, 0.9, 0.8)  # the quality kept by each of WIDTH_SCALES
BLOB_MIN_HEIGHT = 0.01  # m above the table: a pixel of some object
BLOB_MIN_PX = 30  # smaller regions are noise


@dataclass(frozen=True)
class Choice:
    """The outcome of `choose`: ``index`` of the chosen row (None: every candidate collides),
    ``score`` (N,) and the candidates' `Clearance`."""

    index: int | None
    score: np.ndarray
    clearance: Clearance


def rows_from_dicts(grasps: list[dict]) -> np.ndarray:
    """Planner grasp mappings {x, y, theta, width, quality} → rows (N, 5)."""
    return np.array([[g["x"], g["y"], g["theta"], g["width"], g.get("quality", 1.0)]
                     for g in grasps], dtype=np.float64).reshape(-1, 5)


def with_angles(rows, offsets_deg=ANGLE_OFFSETS_DEG) -> np.ndarray:
    """Rows (N, 5) → (N·A, 5): each row turned by every offset (A of them; the first row of
    each group is the offset listed first), quality × (1 − |offset| / ANGLE_FALLOFF_DEG)."""
    r = np.asarray(rows, np.float64).reshape(-1, 5)
    off = np.deg2rad(np.asarray(offsets_deg, np.float64))  # (A,)
    out = np.repeat(r[:, None, :], len(off), axis=1)  # (N, A, 5)
    out[..., 2] = wrap_half_pi(r[:, None, 2] + off[None])
    out[..., 4] *= np.clip(1.0 - np.abs(np.rad2deg(off)) / ANGLE_FALLOFF_DEG, 0.0, 1.0)
    return out.reshape(-1, 5)


def with_widths(rows, scales=WIDTH_SCALES, quality=WIDTH_QUALITY) -> np.ndarray:
    """Rows (N, 5) → (N·len(scales), 5): each row with its width times every scale (the first
    of each group the first scale), quality times the scale's `quality`."""
    r = np.asarray(rows, np.float64).reshape(-1, 5)
    if len(scales) != len(quality):
        raise ValueError(f"with_widths: {len(scales)} scales but {len(quality)} qualities")
    out = np.repeat(r[:, None, :], len(scales), axis=1)  # (N, W, 5)
    out[..., 3] *= np.asarray(scales, np.float64)[None]
    out[..., 4] *= np.asarray(quality, np.float64)[None]
    return out.reshape(-1, 5)


def choose(view: DepthView, rows, hand: HandVolumes = PANDA_HAND,
           rule: DepthRule = PANDA_DEPTH_RULE) -> Choice:
    """The best clear candidate of ``rows`` (N, 5) in ``view`` (module docstring)."""
    r = np.asarray(rows, np.float64).reshape(-1, 5)
    c = clearance(view, r[:, :4], hand, rule)
    weight = np.where(c.collides, 0.0, np.clip(c.clearance_mm / CLEAR_MM, 0.0, 1.0))
    # A grasp exactly at 0 mm is clear but weighs 0: keep it above every colliding one.
    score = np.where(c.collides, -1.0, np.maximum(r[:, 4], 0.0) * weight + 1e-9)
    index = int(np.argmax(score)) if len(r) and score.max() >= 0 else None
    return Choice(index, score, c)


def least_blocked(picked: Choice, rows) -> int:
    """The candidate that collides least (largest clearance, then quality) — for a planner that
    must grasp something when nothing is clear; `ValueError` when no candidate has a pose."""
    c, r = picked.clearance, np.asarray(rows, np.float64).reshape(-1, 5)
    if not len(r) or not np.isfinite(c.clearance_mm).any():
        raise ValueError("least_blocked: no candidate has a pose")
    return int(np.lexsort((-r[:, 4], -c.clearance_mm))[0])


def blocked_sentence(c: Clearance, what: str = "the referred object") -> str:
    """One sentence for people: why no candidate on ``what`` is clear."""
    if not len(c.clearance_mm):
        return f"I have no grasp on {what}"
    k = int(np.argmax(c.clearance_mm))
    if not np.isfinite(c.clearance_mm[k]):
        return f"I cannot place a grasp on {what}: no depth under its candidates"
    return (f"Every grasp on {what} collides: the best of {len(c.clearance_mm)} candidates "
            f"puts the {c.limit[k]} {-c.clearance_mm[k]:.0f} mm into something")


def height_blobs(view: DepthView, table_z: float = PANDA_DEPTH_RULE.table_z,
                 min_height: float = BLOB_MIN_HEIGHT, min_px: int = BLOB_MIN_PX
                 ) -> list[tuple[list[float], float]]:
    """Connected image regions higher than ``min_height`` above the table, highest first:
    ``([x, y, w, h] px box, top z m)`` each (objects touching in a pile are one region)."""
    z = np.where(np.isfinite(view.z_world), view.z_world, table_z)  # (H, W)
    labels, n = ndimage.label(z > table_z + min_height)
    found = []
    for k, sl in enumerate(ndimage.find_objects(labels), start=1):
        mask = labels[sl] == k
        if mask.sum() < min_px:
            continue
        rows, cols = sl
        box = [float(cols.start), float(rows.start), float(cols.stop - cols.start),
               float(rows.stop - rows.start)]
        found.append((box, float(z[sl][mask].max())))
    return sorted(found, key=lambda b: -b[1])
