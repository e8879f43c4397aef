"""Boxes, planar grasp rectangles, rigid transforms and pinhole cameras — small pure functions.

Conventions (docs/design.md):

* Image pixel ``(x, y)`` = (column, row), origin top-left, y pointing down; pixel centres sit at
  integer coordinates. Boxes ``xyxy`` / ``xywh`` / ``cxcywh`` are in pixels unless named ``_norm``.
* Grasp rectangle ``(x, y, theta, w, h)``: centre px, ``theta`` rad in [-pi/2, pi/2), positive
  ANTICLOCKWISE as seen in the image, so the grasp axis points along ``(cos t, -sin t)`` in
  (x, y_down) coordinates; ``w`` = opening width along that axis, ``h`` = jaw size across it.
* 3-D: metres, right-handed. ``T_a_b`` maps points in frame b to frame a: ``p_a = T_a_b @ p_b``.
  Cameras are OpenCV: x right, y down, z forward; depth = z in the camera frame.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "xywh_to_xyxy", "xyxy_to_xywh", "xyxy_to_cxcywh", "cxcywh_to_xyxy",
    "normalize_cxcywh", "denormalize_cxcywh", "box_iou", "box_giou",
    "wrap_half_pi", "wrap_half_pi_tensor", "angle_diff",
    "rect_to_corners", "corners_to_rect", "rects_to_corners", "corners_to_rects",
    "jacquard_to_rect", "rect_to_jacquard", "rect_iou",
    "make_transform", "invert_transform", "transform_points", "quat_to_matrix",
    "matrix_to_quat", "look_at_transform",
    "project_points", "backproject_pixels", "depth_to_points_cam", "intrinsics_from_fov",
    "pixel_length_to_metres", "metres_to_pixel_length",
]

# ----------------------------------------------------------------------------- boxes


def _f(a) -> np.ndarray:
    return np.asarray(a, dtype=np.float64)


def xywh_to_xyxy(box_xywh) -> np.ndarray:
    """``(..., 4)`` COCO ``[x, y, w, h]`` → ``[x0, y0, x1, y1]``."""
    b = _f(box_xywh)
    return np.concatenate([b[..., :2], b[..., :2] + b[..., 2:]], axis=-1)


def xyxy_to_xywh(box_xyxy) -> np.ndarray:
    """``(..., 4)`` ``[x0, y0, x1, y1]`` → ``[x, y, w, h]``."""
    b = _f(box_xyxy)
    return np.concatenate([b[..., :2], b[..., 2:] - b[..., :2]], axis=-1)


def xyxy_to_cxcywh(box_xyxy) -> np.ndarray:
    """``(..., 4)`` ``[x0, y0, x1, y1]`` → ``[cx, cy, w, h]``."""
    b = _f(box_xyxy)
    return np.concatenate([(b[..., :2] + b[..., 2:]) / 2, b[..., 2:] - b[..., :2]], axis=-1)


def cxcywh_to_xyxy(box_cxcywh) -> np.ndarray:
    """``(..., 4)`` ``[cx, cy, w, h]`` → ``[x0, y0, x1, y1]``."""
    b = _f(box_cxcywh)
    half = b[..., 2:] / 2
    return np.concatenate([b[..., :2] - half, b[..., :2] + half], axis=-1)


def normalize_cxcywh(box_cxcywh_px, width: float, height: float) -> np.ndarray:
    """Pixel ``(cx, cy, w, h)`` → fractions of the image size (DETR's box-head target)."""
    return _f(box_cxcywh_px) / np.array([width, height, width, height], dtype=np.float64)


def denormalize_cxcywh(box_norm, width: float, height: float) -> np.ndarray:
    """Inverse of :func:`normalize_cxcywh`."""
    return _f(box_norm) * np.array([width, height, width, height], dtype=np.float64)


def _pairwise(a_xyxy, b_xyxy):
    """Promote (4,) inputs to (1, 4) and remember which result axes to squeeze."""
    a, b = _f(a_xyxy), _f(b_xyxy)
    squeeze = tuple(i for i, x in enumerate((a, b)) if x.ndim == 1)
    return np.atleast_2d(a), np.atleast_2d(b), squeeze


def _area(b: np.ndarray) -> np.ndarray:
    return np.clip(b[..., 2] - b[..., 0], 0, None) * np.clip(b[..., 3] - b[..., 1], 0, None)


def _iou_union(a: np.ndarray, b: np.ndarray):
    lt = np.maximum(a[:, None, :2], b[None, :, :2])
    rb = np.minimum(a[:, None, 2:], b[None, :, 2:])
    wh = np.clip(rb - lt, 0, None)
    inter = wh[..., 0] * wh[..., 1]
    union = _area(a)[:, None] + _area(b)[None, :] - inter
    # Two empty boxes have no overlap to speak of: IoU 0 rather than 0/0.
    iou = np.divide(inter, union, out=np.zeros_like(inter), where=union > 0)
    return iou, union


def box_iou(a_xyxy, b_xyxy) -> np.ndarray:
    """Pairwise IoU: ``(N, 4), (M, 4) → (N, M)``; a ``(4,)`` input drops its axis (two → scalar)."""
    a, b, squeeze = _pairwise(a_xyxy, b_xyxy)
    iou, _ = _iou_union(a, b)
    return np.squeeze(iou, axis=squeeze) if squeeze else iou


def box_giou(a_xyxy, b_xyxy) -> np.ndarray:
    """Pairwise generalised IoU in [-1, 1]; shapes as :func:`box_iou`."""
    a, b, squeeze = _pairwise(a_xyxy, b_xyxy)
    iou, union = _iou_union(a, b)
    lt = np.minimum(a[:, None, :2], b[None, :, :2])
    rb = np.maximum(a[:, None, 2:], b[None, :, 2:])
    wh = np.clip(rb - lt, 0, None)
    hull = wh[..., 0] * wh[..., 1]
    penalty = np.divide(hull - union, hull, out=np.zeros_like(hull), where=hull > 0)
    giou = iou - penalty
    return np.squeeze(giou, axis=squeeze) if squeeze else giou


# ----------------------------------------------------------------------------- angles


def wrap_half_pi(theta):
    """Map angles (rad) to [-pi/2, pi/2): grasp angles are pi-periodic (a jaw is symmetric)."""
    t = (np.asarray(theta, dtype=np.float64) + np.pi / 2) % np.pi - np.pi / 2
    # Float rounding can land exactly on +pi/2; fold it onto the closed end of the range.
    t = np.where(t >= np.pi / 2, t - np.pi, t)
    return float(t) if t.ndim == 0 else t


def wrap_half_pi_tensor(theta):
    """The torch twin of :func:`wrap_half_pi`: a tensor of angles (rad) → [-pi/2, pi/2), same
    dtype and device (``atan2 / 2`` can return exactly +pi/2). Tensor methods only, so this
    module needs no torch import."""
    t = (theta + math.pi / 2).remainder(math.pi) - math.pi / 2
    return (t - math.pi).where(t >= math.pi / 2, t)


def angle_diff(theta_a, theta_b):
    """pi-periodic absolute angle difference in [0, pi/2] (89° vs -89° → 2°)."""
    d = np.abs(wrap_half_pi(_f(theta_a) - _f(theta_b)))
    return float(d) if np.ndim(d) == 0 else d


# ----------------------------------------------------------------------------- grasp rectangles


def rects_to_corners(rects) -> np.ndarray:
    """``(N, 5)`` rects ``(x, y, theta, w, h)`` → ``(N, 4, 2)`` image corners ``(x, y)``.

    Corner order (Cornell's): corner0→corner1 runs along the grasp axis (length ``w``, direction
    ``(cos t, -sin t)`` in y-down pixels), corner1→corner2 runs across it (length ``h``), and the
    four go round counter-clockwise on screen as Cornell's README lists them and its files hold
    them (negative shoelace area in ``(x, y)`` pixel coordinates, as in ``pcd0132cpos.txt``).
    """
    r = _f(rects).reshape(-1, 5)
    c, t, w, h = r[:, :2], r[:, 2], r[:, 3:4], r[:, 4:5]
    axis = np.stack([np.cos(t), -np.sin(t)], axis=-1)  # anticlockwise-positive in a y-down image
    # The axis turned by 90° anticlockwise on screen, so corner1 → corner2 turns left: the
    # corners run counter-clockwise, as in the real files.
    across = np.stack([-np.sin(t), -np.cos(t)], axis=-1)
    c0 = c - axis * w / 2 - across * h / 2
    c1 = c0 + axis * w
    c2 = c1 + across * h
    c3 = c0 + across * h
    return np.stack([c0, c1, c2, c3], axis=1)


def corners_to_rects(corners) -> np.ndarray:
    """``(N, 4, 2)`` corners (first edge along the grasp axis) → ``(N, 5)`` rects.

    Centre = mean of the corners; ``theta = wrap(atan2(-(y1-y0), x1-x0))``; ``w = |c1-c0|``,
    ``h = |c2-c1|`` (GR-ConvNet's reading of Cornell files).
    """
    p = _f(corners).reshape(-1, 4, 2)
    e01, e12 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 1]
    theta = wrap_half_pi(np.arctan2(-e01[:, 1], e01[:, 0]))
    centre = p.mean(axis=1)
    w, h = np.linalg.norm(e01, axis=1), np.linalg.norm(e12, axis=1)
    return np.column_stack([centre, np.atleast_1d(theta), w, h])


def rect_to_corners(x: float, y: float, theta: float, w: float, h: float) -> np.ndarray:
    """One rectangle → ``(4, 2)`` corners; see :func:`rects_to_corners`."""
    return rects_to_corners([[x, y, theta, w, h]])[0]


def corners_to_rect(corners) -> tuple[float, float, float, float, float]:
    """``(4, 2)`` corners → ``(x, y, theta, w, h)``; see :func:`corners_to_rects`."""
    return tuple(float(v) for v in corners_to_rects(corners)[0])


def jacquard_to_rect(row5) -> np.ndarray:
    """Jacquard ``x;y;theta_deg;w;h`` (θ clockwise-positive, degrees) → rect with θ rad here.

    Accepts ``(5,)`` or ``(N, 5)``; returns the same shape.
    """
    r = _f(row5).copy()
    r[..., 2] = wrap_half_pi(-np.deg2rad(r[..., 2]))
    return r


def rect_to_jacquard(rect5) -> np.ndarray:
    """Inverse of :func:`jacquard_to_rect`: θ rad anticlockwise → degrees, Jacquard's sign."""
    r = _f(rect5).copy()
    r[..., 2] = -np.rad2deg(r[..., 2])
    return r


def _shoelace(poly: np.ndarray) -> float:
    """Signed polygon area (positive when the vertices turn left in x-right/y-up terms)."""
    if len(poly) < 3:
        return 0.0
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _clip_convex(subject: np.ndarray, clip: np.ndarray) -> np.ndarray:
    """Sutherland–Hodgman: the part of ``subject`` inside convex ``clip`` (both positive area)."""
    out = subject
    for i in range(len(clip)):
        if len(out) == 0:
            break
        a, b = clip[i], clip[(i + 1) % len(clip)]
        edge = b - a
        side = edge[0] * (out[:, 1] - a[1]) - edge[1] * (out[:, 0] - a[0])  # >= 0: inside
        kept = []
        for j in range(len(out)):
            p, q, sp, sq = out[j], out[(j + 1) % len(out)], side[j], side[(j + 1) % len(out)]
            if sp >= 0:
                kept.append(p)
            if (sp >= 0) != (sq >= 0):
                kept.append(p + (q - p) * (sp / (sp - sq)))
        out = np.array(kept).reshape(-1, 2)
    return out


def _positive(poly: np.ndarray) -> np.ndarray:
    return poly if _shoelace(poly) >= 0 else poly[::-1]


def rect_iou(rect_a5, rect_b5) -> float:
    """Jaccard index of two rotated grasp rectangles (polygon intersection over union)."""
    a, b = _f(rect_a5), _f(rect_b5)
    # Rectangles whose circumscribed circles are apart cannot meet: 0 without the clipping
    # (most pairs of an evaluation: the labels of an object lie all around it).
    if math.hypot(a[0] - b[0], a[1] - b[1]) > 0.5 * (math.hypot(a[3], a[4])
                                                     + math.hypot(b[3], b[4])):
        return 0.0
    pa = _positive(rect_to_corners(*a))
    pb = _positive(rect_to_corners(*b))
    inter = abs(_shoelace(_clip_convex(pa, pb)))
    union = abs(_shoelace(pa)) + abs(_shoelace(pb)) - inter
    return inter / union if union > 0 else 0.0


# ----------------------------------------------------------------------------- rigid transforms


def make_transform(R, t) -> np.ndarray:
    """Rotation ``(3, 3)`` and translation ``(3,)`` → homogeneous ``(4, 4)``."""
    T = np.eye(4)
    T[:3, :3] = _f(R)
    T[:3, 3] = _f(t)
    return T


def invert_transform(T_a_b) -> np.ndarray:
    """``T_a_b`` → ``T_b_a`` using the rigid-motion inverse (Rᵀ, -Rᵀt), not a general inverse."""
    T = _f(T_a_b)
    R_t = T[:3, :3].T
    return make_transform(R_t, -R_t @ T[:3, 3])


def transform_points(T_a_b, p_b) -> np.ndarray:
    """Points ``(N, 3)`` (or ``(3,)``) in frame b → frame a."""
    T, p = _f(T_a_b), _f(p_b)
    return p @ T[:3, :3].T + T[:3, 3]


def quat_to_matrix(q_xyzw) -> np.ndarray:
    """Quaternion ``(qx, qy, qz, qw)`` (PyBullet order; normalised here) → rotation ``(3, 3)``."""
    q = _f(q_xyzw)
    n = np.linalg.norm(q)
    if not np.isfinite(n) or n == 0:
        raise ValueError(f"quaternion {q.tolist()} has no direction")
    x, y, z, w = q / n
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def matrix_to_quat(R) -> np.ndarray:
    """Rotation ``(3, 3)`` → unit quaternion ``(qx, qy, qz, qw)`` with ``qw >= 0``.

    Shepperd's method: divide by the largest of the four diagonal combinations for stability.
    """
    m = _f(R)
    tr = np.trace(m)
    cands = np.array([tr, m[0, 0], m[1, 1], m[2, 2]])
    k = int(np.argmax(cands))
    if k == 0:
        s = 2 * np.sqrt(1 + tr)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, s / 4]
    else:
        i = k - 1
        j, n = (i + 1) % 3, (i + 2) % 3
        s = 2 * np.sqrt(1 + m[i, i] - m[j, j] - m[n, n])
        q = [0.0, 0.0, 0.0, (m[n, j] - m[j, n]) / s]
        q[i] = s / 4
        q[j] = (m[j, i] + m[i, j]) / s
        q[n] = (m[n, i] + m[i, n]) / s
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def look_at_transform(eye_world, target_world, up_world) -> np.ndarray:
    """``T_world_cam`` of an OpenCV camera at ``eye_world`` looking at ``target_world``.

    z_cam points at the target; image up (= -y_cam) is ``up_world`` made orthogonal to z_cam.
    Raises ``ValueError`` when eye == target or ``up_world`` is parallel to the view direction.
    """
    eye = _f(eye_world)
    z = _f(target_world) - eye
    if np.linalg.norm(z) == 0:
        raise ValueError("look_at_transform: eye and target coincide")
    z /= np.linalg.norm(z)
    up = _f(up_world)
    up_perp = up - np.dot(up, z) * z
    if np.linalg.norm(up_perp) < 1e-12 * max(np.linalg.norm(up), 1.0):
        raise ValueError("look_at_transform: up_world is parallel to the view direction")
    y = -up_perp / np.linalg.norm(up_perp)
    x = np.cross(y, z)  # right-handed: x = y × z
    return make_transform(np.column_stack([x, y, z]), eye)


# ----------------------------------------------------------------------------- pinhole camera


def project_points(K, T_world_cam, p_world):
    """World points ``(N, 3)`` → pixels ``uv (N, 2)`` (column, row) and camera depth ``(N,)``.

    Points at or behind the camera plane (depth <= 0) get ``uv = nan``; their depth is returned.
    """
    p_cam = transform_points(invert_transform(T_world_cam), np.atleast_2d(_f(p_world)))
    depth = p_cam[:, 2]
    h = p_cam @ _f(K).T
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = h[:, :2] / depth[:, None]
    uv[depth <= 0] = np.nan
    return uv, depth


def backproject_pixels(K, T_world_cam, uv, depth) -> np.ndarray:
    """Pixels ``(N, 2)`` with camera depth ``(N,)`` (z, metres) → world points ``(N, 3)``."""
    uv = np.atleast_2d(_f(uv))
    rays = np.column_stack([uv, np.ones(len(uv))]) @ np.linalg.inv(_f(K)).T  # z = 1
    p_cam = rays * _f(depth).reshape(-1, 1)
    return transform_points(T_world_cam, p_cam)


def depth_to_points_cam(K, depth) -> np.ndarray:
    """Depth image ``(H, W)`` (z, metres) → camera-frame points ``(H, W, 3)``; pixel (u, v) at
    column u, row v."""
    d = _f(depth)
    v, u = np.indices(d.shape, dtype=np.float64)
    pix = np.stack([u, v, np.ones_like(u)], axis=-1)
    return (pix @ np.linalg.inv(_f(K)).T) * d[..., None]


def intrinsics_from_fov(width: int, height: int, fov_y_deg: float) -> np.ndarray:
    """``K`` for a symmetric frustum of vertical field of view ``fov_y_deg`` (PyBullet/OpenGL).

    ``fx = fy = (height / 2) / tan(fov_y / 2)`` (square pixels); the principal point is the
    image centre in integer-pixel-centre coordinates, ``((width-1)/2, (height-1)/2)``.
    """
    f = (height / 2) / np.tan(np.deg2rad(fov_y_deg) / 2)
    return np.array([[f, 0.0, (width - 1) / 2], [0.0, f, (height - 1) / 2], [0.0, 0.0, 1.0]])


def pixel_length_to_metres(length_px, depth, fx):
    """Image length (px) of a fronto-parallel segment at ``depth`` m → metres."""
    return _f(length_px) * _f(depth) / fx


def metres_to_pixel_length(length_m, depth, fx):
    """Metres of a fronto-parallel segment at ``depth`` m → image length (px)."""
    return _f(length_m) * fx / _f(depth)
