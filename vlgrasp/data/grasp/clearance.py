"""Will a top-down parallel-jaw grasp reach its pose?  A clearance check against the depth image.

A candidate is an image grasp ``(x, y, θ, w)`` (px, θ anticlockwise-positive on screen, ``w`` the
opening at the object's top; docs/design.md).  `grasp_heights` places it in the world the way the
simulator's executor does (`sim_grasp.robot.grasp_executor.grasp_pose`, parameters in
`DepthRule`): the top of the object under the rectangle, the tool point below it, raised over
whatever lies under the finger pads while enough of the object stays between them.  `clearance`
then sweeps the hand's volumes (`HandVolumes`: the two fingers at the candidate's opening and the
palm above them) down the vertical column from the camera to that pose, against the robot's own
view back-projected to an orthographic height map (`HeightMap`), and returns each candidate's
vertical clearance in mm (the smallest, over the volumes, of the volume's bottom minus the
highest surface under its footprint; negative: the volume ends inside something) and the verdict
``collides = clearance < 0``.

Frames (named in the code): ``image`` px (x right, y down); ``cam`` OpenCV (z forward = depth);
``world`` (z up, the table top at ``DepthRule.table_z``); ``grasp`` — origin at the tool point,
``a`` the horizontal closing axis, ``c = z × a`` across it, heights in world z; ``map`` — the height
map's cells, ``(row, col) = floor((y, x) − origin) / cell``.  Everything is vectorised over
candidates (numpy); `prepare_view` does the per-image work once.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.ndimage import maximum_filter, minimum_filter

from vlgrasp.core.geometry import transform_points

__all__ = ["Box", "HandVolumes", "DepthRule", "HeightMap", "DepthView", "Clearance",
           "PANDA_HAND", "PANDA_DEPTH_RULE", "pixels_to_cam", "cam_to_pixels", "prepare_view",
           "grasp_heights", "clearance"]

FREE = -np.inf  # height of a cell with no surface (outside the view): nothing to hit
CELL = 0.002  # m: height-map cell, below the camera's ~2.6 mm pixel on the table
FILL_ITERS = 4  # 3×3 max-fills of empty cells: occluded strips next to tall objects
# Each sample reads the height map max-filtered over a window of k × k cells, so a few samples
# cover a volume: the fingers' windows are small (their edges matter), the palm's large.
FINGER_POOL = 4  # cells (8 mm)
PALM_POOL = 11  # cells (22 mm)
POOLS = (1, FINGER_POOL, PALM_POOL)  # the height map's layers
# (along, across) samples of the rectangle that finds the object's top, each reading the
# nearest depth of its 3 × 3 pixels (`DepthView.near`)
TOP_SAMPLES = (16, 3)
FLOOR_SAMPLES = (5, 6)  # (outward, across) pixels of each pad's footprint for the floor
ROUNDING_PX = 0.71  # px a sample moves when rounded to its pixel, at most


@dataclass(frozen=True)
class Box:
    """One volume of the hand in the grasp frame, open upwards to the camera (the approach
    sweeps it down from there).  ``along`` (m) runs along the closing axis: from the pad face
    outwards when ``from_pad`` (one box each side, moving with the opening), else from the grasp
    centre; ``across`` (m) is its half-width across the axis; ``bottom`` (m) its lowest point
    above the tool point (negative: below it)."""

    name: str
    along: tuple[float, float]
    across: float
    bottom: float
    from_pad: bool


@dataclass(frozen=True)
class HandVolumes:
    """The hand as boxes (`Box`), inflated by ``margin`` (m) on every side."""

    boxes: tuple[Box, ...]
    margin: float = 0.0

    def __post_init__(self):
        if not self.boxes or self.margin < 0:
            raise ValueError(f"HandVolumes: need at least one box and margin ≥ 0, got "
                             f"{len(self.boxes)} boxes, margin {self.margin}")
        for b in self.boxes:
            if not (b.along[1] > b.along[0] and b.across > 0):
                raise ValueError(f"HandVolumes: box {b.name!r} is empty: along {b.along}, "
                                 f"across {b.across}")


@dataclass(frozen=True)
class DepthRule:
    """How an image grasp becomes a tool height (the executor's rule; see the module
    docstring).  Metres; ``jaw`` the pad width that bounds the top-finding rectangle,
    ``floor_thickness`` / ``floor_jaw`` the pad footprint the floor is read in."""

    table_z: float
    below_top: tuple[float, float]  # tool point below the top: (min, max)
    fraction: float  # of the top's height above the table
    z_min: float  # lowest tool point
    tip_below_tool: float  # finger tips below the tool point, as the executor counts them
    tip_clearance: float  # kept between the tips and the floor under the pads
    opening_margin: float  # added to the grasp's width
    max_opening: float
    jaw: float
    floor_thickness: float
    floor_jaw: float
    floor_percentile: float = 95.0


# The Franka Hand of the simulator's `panda.urdf` (collision meshes finger.obj and hand.obj, joint
# origins): derived by `sim_grasp.robot.gripper_volumes.panda_hand_volumes`, whose test keeps
# these numbers equal.  The finger is a 17 mm pad down to the tip and a thicker body whose
# underside slopes up outwards; the palm's underside, 35 mm wide, is 39 mm above the tool point,
# the hand's wider sides 47 mm.
PANDA_HAND = HandVolumes(boxes=(
    Box("finger pad", (0.0, 0.0173), 0.0105, -0.0072, True),
    Box("finger body", (0.0173, 0.0203), 0.0105, 0.0023, True),
    Box("finger body", (0.0203, 0.0233), 0.0105, 0.0118, True),
    Box("finger body", (0.0233, 0.0264), 0.0105, 0.0213, True),
    Box("palm", (-0.104, 0.104), 0.0173, 0.039, False),
    Box("hand", (-0.104, 0.104), 0.0316, 0.0466, False),
), margin=0.002)

# `sim_grasp.robot.grasp_executor`'s constants (its test keeps them equal).
PANDA_DEPTH_RULE = DepthRule(table_z=0.0, below_top=(0.015, 0.035), fraction=0.5, z_min=0.015,
                             tip_below_tool=0.011, tip_clearance=0.004, opening_margin=0.01,
                             max_opening=0.08, jaw=0.02, floor_thickness=0.022,
                             floor_jaw=0.03)


# ----------------------------------------------------------------------------- pixels ↔ camera


def pixels_to_cam(uv, depth, K) -> np.ndarray:
    """Pixels ``uv`` (N, 2) (column, row) at camera depth ``depth`` (N,) m → cam points (N, 3)."""
    uv, d, K = np.asarray(uv, np.float64), np.asarray(depth, np.float64), np.asarray(K, float)
    x = (uv[:, 0] - K[0, 2] - K[0, 1] * (uv[:, 1] - K[1, 2]) / K[1, 1]) / K[0, 0]
    y = (uv[:, 1] - K[1, 2]) / K[1, 1]
    return np.stack([x * d, y * d, d], axis=-1)


def cam_to_pixels(p_cam, K) -> tuple[np.ndarray, np.ndarray]:
    """Cam points (N, 3) → pixels ``uv`` (N, 2) and depth (N,); NaN pixels where depth ≤ 0."""
    p, K = np.asarray(p_cam, np.float64), np.asarray(K, float)
    z = p[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        h = p @ K.T  # (N, 3)
        uv = h[:, :2] / z[:, None]
    uv[z <= 0] = np.nan
    return uv, z


# ----------------------------------------------------------------------------- the view


@dataclass(frozen=True)
class HeightMap:
    """World z (m) of the highest seen surface per ``cell`` square: cell (r, c) covers world
    x ∈ origin_x + [c, c+1)·cell, y ∈ origin_y + [r, r+1)·cell; `FREE` where nothing was seen.
    ``stack`` (len(POOLS), rows, cols) float32 holds it max-filtered over each of `POOLS`
    (k × k cells; the first, k = 1, is the map itself)."""

    stack: np.ndarray
    origin: tuple[float, float]
    cell: float

    @property
    def z(self) -> np.ndarray:
        return self.stack[0]


@dataclass(frozen=True)
class DepthView:
    """One observation ready for many candidates: ``depth`` (H, W) m (NaN: no reading),
    ``near`` (H, W) the nearest depth of each pixel's 3 × 3 neighbourhood, ``z_world`` (H, W)
    each pixel's world height, the camera and the `HeightMap`."""

    depth: np.ndarray
    near: np.ndarray
    z_world: np.ndarray
    K: np.ndarray
    T_world_cam: np.ndarray
    heights: HeightMap


def prepare_view(depth, K, T_world_cam, cell: float = CELL) -> DepthView:
    """Back-project ``depth`` (H, W) m through ``K`` (3, 3) and ``T_world_cam`` (4, 4) once."""
    depth = np.asarray(depth, np.float64)
    if depth.ndim != 2:
        raise ValueError(f"prepare_view: depth must be (H, W), got {depth.shape}")
    K, T = np.asarray(K, np.float64), np.asarray(T_world_cam, np.float64)
    H, W = depth.shape
    v, u = np.indices((H, W), dtype=np.float64)
    valid = np.isfinite(depth) & (depth > 0)
    d = np.where(valid, depth, np.nan)
    p_cam = pixels_to_cam(np.stack([u.ravel(), v.ravel()], -1), d.ravel(), K)  # (H*W, 3)
    p_world = transform_points(T, p_cam)  # (H*W, 3)
    z_world = p_world[:, 2].reshape(H, W)
    near = minimum_filter(np.where(valid, depth, np.inf), size=3, mode="nearest")
    return DepthView(d, near, z_world, K, T, _height_map(p_world[valid.ravel()], cell))


def _height_map(p_world: np.ndarray, cell: float) -> HeightMap:
    """The orthographic height map of world points (P, 3); empty cells next to seen ones are
    filled with their neighbours' maximum (what the camera cannot see behind a tall object may
    be as tall), the rest stay `FREE`."""
    if not len(p_world):
        return HeightMap(np.full((len(POOLS), 1, 1), FREE, np.float32), (0.0, 0.0), cell)
    origin = p_world[:, :2].min(axis=0) - cell
    rc = np.floor((p_world[:, [1, 0]] - origin[::-1]) / cell).astype(np.int64)  # (P, 2)
    z = np.full(tuple(rc.max(axis=0) + 2), FREE)  # (rows, cols)
    np.maximum.at(z, (rc[:, 0], rc[:, 1]), p_world[:, 2])
    for _ in range(FILL_ITERS):
        empty = z == FREE
        if not empty.any():
            break
        z = np.where(empty, maximum_filter(z, size=3, mode="constant", cval=FREE), z)
    stack = np.stack([z if k == 1 else maximum_filter(z, size=k, mode="constant", cval=FREE)
                      for k in POOLS]).astype(np.float32)
    return HeightMap(stack, (float(origin[0]), float(origin[1])), cell)


def _read(heights: HeightMap, p: np.ndarray, a: np.ndarray, along: np.ndarray,
          across: np.ndarray, pool: np.ndarray) -> np.ndarray:
    """Heights (N, S) read at the grasp-frame offsets ``along``, ``across`` (N or 1, S) m from
    the world points ``p`` (N, 2) on the axes ``a`` (N, 2) and ``c = z × a``, in the layers
    ``pool`` (S,) (indices into `POOLS`) of the stack; `FREE` off the map."""
    _, R, C = heights.stack.shape
    inv = 1.0 / heights.cell
    # In cells, float32: the (N, S) arrays are most of the time a candidate costs.
    px = ((p[:, 0] - heights.origin[0]) * inv).astype(np.float32)[:, None]  # (N, 1)
    py = ((p[:, 1] - heights.origin[1]) * inv).astype(np.float32)[:, None]
    ax, ay = a[:, 0:1].astype(np.float32), a[:, 1:2].astype(np.float32)  # (N, 1)
    u = (along * inv).astype(np.float32)
    v = (across * inv).astype(np.float32)
    col = np.floor(px + u * ax - v * ay).astype(np.int32)  # c = (-a_y, a_x)
    row = np.floor(py + u * ay + v * ax).astype(np.int32)
    inside = (row >= 0) & (row < R) & (col >= 0) & (col < C)
    flat = np.where(inside, (pool.astype(np.int32) * R + row) * C + col, 0)  # (N, S)
    return np.where(inside, heights.stack.reshape(-1)[flat], np.float32(FREE))


# ----------------------------------------------------------------------------- candidates → poses


def _centres(lo: float, hi: float, window: float) -> np.ndarray:
    """Centres of windows of ``window`` that cover [lo, hi] (one, at the middle, if it is
    shorter than a window)."""
    inner = (hi - lo) - window
    if inner <= 0:
        return np.array([(lo + hi) / 2])
    return np.linspace(lo + window / 2, hi - window / 2, int(np.ceil(inner / window)) + 1)


def _unit_grid(n_along: int, n_across: int) -> tuple[np.ndarray, np.ndarray]:
    """Offsets (along (S,), across (S,)) of an n_along × n_across grid over [-1/2, 1/2]²."""
    aa, bb = np.meshgrid(np.linspace(-0.5, 0.5, n_along), np.linspace(-0.5, 0.5, n_across),
                         indexing="ij")
    return aa.ravel(), bb.ravel()


def _inset(length_px):
    """A length (px) less the rounding of a sample to its pixel (up to √2 / 2 px each way), so
    that the pixels read lie inside the region the executor reads."""
    return np.maximum(length_px - 2 * ROUNDING_PX, 0.0)


def _pixels(image: np.ndarray, g: np.ndarray, along, across) -> np.ndarray:
    """The values (N, S) of ``image`` (H, W) at grasp-axis offsets ``along``, ``across``
    (N, S) px from each candidate's centre (the axis ``(cos θ, −sin θ)`` on screen); NaN off
    the image."""
    f32 = np.float32  # (N, S) arrays in float32: most of what a candidate costs
    c, s = np.cos(g[:, 2:3]).astype(f32), np.sin(g[:, 2:3]).astype(f32)  # (N, 1)
    along, across = np.asarray(along, f32), np.asarray(across, f32)
    col = np.rint(g[:, 0:1].astype(f32) + along * c + across * s).astype(np.int32)  # image x
    row = np.rint(g[:, 1:2].astype(f32) - along * s + across * c).astype(np.int32)  # y down
    H, W = image.shape
    inside = (col >= 0) & (col < W) & (row >= 0) & (row < H)
    flat = np.where(inside, row * W + col, 0)
    return np.where(inside, image.reshape(-1)[flat], np.nan)


def grasp_heights(view: DepthView, grasps, rule: DepthRule = PANDA_DEPTH_RULE) -> dict:
    """Image grasps (N, 4) ``(x, y, θ, w)`` → their world placement, by the executor's rule:

    ``p_world`` (N, 3) the top point under the centre, ``axis`` (N, 2) the world closing axis
    (unit, horizontal), ``opening`` (N,) m, ``z_tool`` (N,) the tool point's world z, ``valid``
    (N,) bool (centre on the image with a depth reading).  The top is the nearest depth in
    the w × jaw rectangle (a mug's rim, not its inside).
    """
    g = np.asarray(grasps, np.float64).reshape(-1, 4)
    n, fx = len(g), view.K[0, 0]
    H, W = view.depth.shape
    col, row = np.rint(g[:, 0]).astype(np.int64), np.rint(g[:, 1]).astype(np.int64)
    valid = (col >= 0) & (col < W) & (row >= 0) & (row < H) & (g[:, 3] > 0)
    d_c = np.full(n, np.nan)
    d_c[valid] = view.depth[row[valid], col[valid]]
    valid &= np.isfinite(d_c)
    d_c = np.where(valid, d_c, 1.0)
    axis_px = np.stack([np.cos(g[:, 2]), -np.sin(g[:, 2])], -1)  # (N, 2) image (x, y_down)

    def place(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        uv = np.concatenate([g[:, :2], g[:, :2] + axis_px])  # (2N, 2)
        p = transform_points(view.T_world_cam, pixels_to_cam(uv, np.concatenate([d, d]),
                                                             view.K))  # (2N, 3) world
        a = (p[n:] - p[:n])[:, :2]
        return p[:n], a / np.maximum(np.linalg.norm(a, axis=1, keepdims=True), 1e-12)

    p_c, a = place(d_c)
    # The top: the nearest depth in the w × jaw rectangle of pixels, as the executor reads it.
    jaw_px = np.maximum(rule.jaw * fx / d_c, 1.0)[:, None]  # (N, 1)
    ta, tb = _unit_grid(*TOP_SAMPLES)  # (S,)
    d_rect = _pixels(view.near, g, ta[None] * _inset(g[:, 3:4] - 2),
                     tb[None] * _inset(jaw_px - 2))  # (N, S): 3 × 3 windows in the rectangle
    d_top = np.fmin(d_c, np.min(np.where(np.isnan(d_rect), np.inf, d_rect), axis=1))
    p_top, a = place(d_top)
    opening = np.minimum(g[:, 3] * d_top / fx + rule.opening_margin, rule.max_opening)
    below = np.clip(rule.fraction * (p_top[:, 2] - rule.table_z), *rule.below_top)
    z_tool = np.maximum(p_top[:, 2] - below, rule.z_min)
    # Fingers that come down on a neighbour stop above it, as long as `below_top[0]` of the
    # object stays between them (the executor's `finger_floor`: a high percentile of the
    # heights its pixels under each pad's footprint see).
    to_px = (fx / d_top)[:, None]  # (N, 1)
    fo, fa = _unit_grid(*FLOOR_SAMPLES)
    out = opening[:, None] / 2 * to_px + (fo[None] + 0.5) * _inset(rule.floor_thickness * to_px)
    out += (rule.floor_thickness * to_px - _inset(rule.floor_thickness * to_px)) / 2  # (N, F)
    across = fa[None] * _inset(rule.floor_jaw * to_px)
    z_pads = _pixels(view.z_world, g, np.concatenate([out, -out], 1),
                     np.concatenate([across, across], 1))  # (N, 2F)
    z_pads = np.where(np.isnan(z_pads), rule.table_z - 1.0, z_pads)
    floor = np.percentile(z_pads, rule.floor_percentile, axis=1)
    z_clear = floor + rule.tip_below_tool + rule.tip_clearance
    lift = z_clear <= p_top[:, 2] - rule.below_top[0]
    z_tool = np.where(lift, np.maximum(z_tool, z_clear), z_tool)
    return {"p_world": p_top, "axis": a, "opening": opening, "z_tool": z_tool, "valid": valid}


# ----------------------------------------------------------------------------- the sweep


@dataclass(frozen=True)
class Clearance:
    """Per candidate: ``clearance_mm`` (N,) (−inf: no valid pose), ``collides`` (N,) bool,
    ``limit`` (N,) the name of the box with the least clearance, ``by_box`` {box name: (N,)
    mm} each named box's clearance, and the placement (``z_tool`` (N,) world m, ``opening``
    (N,) m)."""

    clearance_mm: np.ndarray
    collides: np.ndarray
    limit: np.ndarray
    z_tool: np.ndarray
    opening: np.ndarray
    by_box: dict


@dataclass(frozen=True)
class _Samples:
    """The hand as pooled samples in the grasp frame (S of them): ``along`` (S,) m, from the
    pad face outwards where ``sign`` is ±1 (the two fingers), from the centre where it is 0;
    ``across`` (S,) m; ``bottom`` (S,) m above the tool point, its box's (margin included);
    ``pool`` (S,) layer; ``name`` (S,) its box's."""

    along: np.ndarray
    sign: np.ndarray
    across: np.ndarray
    bottom: np.ndarray
    pool: np.ndarray
    name: np.ndarray


@lru_cache(maxsize=8)
def _samples(hand: HandVolumes, cell: float) -> _Samples:
    """Cover each box, grown by the margin, with pooled windows placed inside it (fingers:
    `FINGER_POOL`, both sides; the rest: `PALM_POOL`); a window's bottom is its box's."""
    rows = []
    m = hand.margin
    for b in hand.boxes:
        pool = FINGER_POOL if b.from_pad else PALM_POOL
        win = pool * cell
        for s in _centres(b.along[0] - m, b.along[1] + m, win):
            for t in _centres(-b.across - m, b.across + m, win):
                for sign in ((1.0, -1.0) if b.from_pad else (0.0,)):
                    rows.append((s, sign, t, b.bottom - m, POOLS.index(pool), b.name))
    along, sign, across, bottom, pool, name = zip(*rows, strict=True)
    return _Samples(np.array(along), np.array(sign), np.array(across), np.array(bottom),
                    np.array(pool, np.int64), np.array(name))


def clearance(view: DepthView, grasps, hand: HandVolumes = PANDA_HAND,
              rule: DepthRule = PANDA_DEPTH_RULE) -> Clearance:
    """The clearance of image grasps (N, 4) ``(x, y, θ, w)`` in ``view`` (module docstring)."""
    place = grasp_heights(view, grasps, rule)
    n = len(place["z_tool"])
    s = _samples(hand, view.heights.cell)
    half = place["opening"][:, None] / 2  # (N, 1)
    along = np.where(s.sign == 0, s.along, s.sign * (half + s.along))  # (N, S)
    top = _read(view.heights, place["p_world"][:, :2], place["axis"], along, s.across[None],
                s.pool)  # (N, S)
    gap = place["z_tool"][:, None] + s.bottom[None] - top  # (N, S) m
    worst = gap.argmin(axis=1)  # (N,)
    mm = np.where(place["valid"], gap[np.arange(n), worst] * 1000.0, -np.inf)
    by_box = {name: np.where(place["valid"], gap[:, s.name == name].min(axis=1) * 1000.0,
                             -np.inf) for name in dict.fromkeys(s.name.tolist())}
    return Clearance(mm, ~(mm >= 0), s.name[worst], place["z_tool"], place["opening"], by_box)
