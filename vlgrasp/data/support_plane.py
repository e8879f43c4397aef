"""The supporting surface of a depth image, as a plane seen through an unknown pinhole camera.

A plane ``n · X = d`` in the CAMERA frame, seen through any pinhole camera, has an inverse depth
that is affine in the pixel coordinates: ``X = z K⁻¹ (u, v, 1)`` gives
``1 / z = (n · K⁻¹ (u, v, 1)) / d = a u + b v + c``.  So the table under a tilted camera (real
frames: Jacquard's renders, a RealSense on a tripod) is fitted without intrinsics as three
numbers, and its depth at every pixel is ``1 / (a u + b v + c)``.  A camera looking straight
down (the synthetic renders, the simulator) gives ``a = b = 0``: the plane is the table's one
distance, what the image median was before.

The fit is RANSAC on inverse depth: planes through three random pixels, scored by how many
pixels lie within ``band`` metres of them (the table is the frame's dominant surface: a
one-sided fit drifts to whatever lies farthest, a floor beside the table), then least squares
on the best plane's inliers.  The random stream is seeded, so an image always gives the same
plane.
"""

from __future__ import annotations

import numpy as np

BAND = 0.01  # m: a pixel this near the plane is the table's
HYPOTHESES = 128  # RANSAC planes tried
REFITS = 2  # least-squares refits on the inliers
STRIDE = 5  # every STRIDE-th pixel of each row and column enters the fit (speed, not accuracy)
SEED = 0


def fit_support_plane(depth: np.ndarray, band: float = BAND, hypotheses: int = HYPOTHESES,
                      stride: int = STRIDE) -> np.ndarray:
    """``(3,)`` coefficients ``(a, b, c)`` of the supporting plane's inverse depth
    ``1 / z = a u + b v + c`` (``u`` column, ``v`` row, pixels; ``z`` metres along the optical
    axis) of ``depth`` (H, W) metres, every pixel finite and > 0 (inpaint first).

    Falls back to the flat plane through the median (``a = b = 0``) when no plane holds three
    pixels.  Raises ValueError for a depth that is not a 2-D image of positive finite metres.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.ndim != 2 or not np.all(np.isfinite(depth)) or np.any(depth <= 0):
        raise ValueError("fit_support_plane needs an (H, W) depth of finite metres > 0")
    v, u = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
    z = depth[::stride, ::stride].ravel()
    A = np.stack([u.ravel(), v.ravel(), np.ones(z.size)], 1).astype(np.float64)  # (N, 3)
    flat = np.array([0.0, 0.0, 1.0 / np.median(depth)])
    if z.size < 3:
        return flat
    coef = _best_hypothesis(A, z, band, hypotheses, flat)
    for _ in range(REFITS):
        inliers = _inliers(A, z, coef[None], band)[:, 0]
        if inliers.sum() < 3:
            break
        coef, *_ = np.linalg.lstsq(A[inliers], 1.0 / z[inliers], rcond=None)
    return coef if np.all(A @ coef > 0) else flat


def _inliers(A: np.ndarray, z: np.ndarray, coefs: np.ndarray, band: float) -> np.ndarray:
    """(N, P) bool: which of the N pixels lie within ``band`` m of each of the P planes
    ``coefs`` (P, 3) along their rays (a plane behind the camera there holds none)."""
    inv = A @ coefs.T  # (N, P)
    with np.errstate(divide="ignore"):
        return (inv > 0) & (np.abs(z[:, None] - 1.0 / inv) < band)


def _best_hypothesis(A, z, band, hypotheses, flat) -> np.ndarray:
    """The plane through three of the (N, 3) pixels ``A`` with the most inliers (the flat
    median plane competes too)."""
    rng = np.random.default_rng(SEED)
    picks = rng.integers(0, z.size, size=(hypotheses, 3))  # (Hy, 3)
    M = A[picks]  # (Hy, 3, 3)
    ok = np.abs(np.linalg.det(M)) > 1e-9
    coefs = np.linalg.solve(M[ok], (1.0 / z[picks[ok]])[..., None])[..., 0]  # (Hy', 3)
    coefs = np.concatenate([flat[None], coefs])  # (Hy'+1, 3)
    return coefs[int(np.argmax(_inliers(A, z, coefs, band).sum(axis=0)))]


def plane_depth(coef: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``(H, W)`` metres: the depth of the plane ``1 / z = a u + b v + c`` at every pixel."""
    v, u = np.mgrid[0:shape[0], 0:shape[1]]
    return 1.0 / (coef[0] * u + coef[1] * v + coef[2])


def height_above_plane(depth: np.ndarray) -> np.ndarray:
    """``(H, W)`` metres each pixel lies nearer the camera than the supporting plane along its
    ray (positive above the table, about 0 on it): ``plane_depth − depth``."""
    depth = np.asarray(depth, dtype=np.float64)
    return plane_depth(fit_support_plane(depth), depth.shape) - depth


def plane_frame(coef: np.ndarray, K: np.ndarray) -> np.ndarray:
    """``T_world_cam`` (4, 4) of a table frame on the plane ``1 / z = a u + b v + c`` seen
    through intrinsics ``K`` (3, 3): world z up (towards the camera), z = 0 on the plane,
    the origin below the camera's centre, world x along the camera's x projected onto it.

    ``1 / Z = a u + b v + c`` with ``u = fx X / Z + cx``, ``v = fy Y / Z + cy`` is the plane
    ``m · P_cam = 1``, ``m = (a fx, b fy, a cx + b cy + c)``: unit normal ``m / |m|`` (away
    from the camera), distance ``1 / |m|``.  ValueError when the plane does not face the
    camera (``m`` is zero) or the camera looks along it.
    """
    a, b, c = (float(v) for v in coef)
    fx, fy, cx, cy = K[0, 0], K[1, 1], K[0, 2], K[1, 2]
    m = np.array([a * fx, b * fy, a * cx + b * cy + c])
    norm = float(np.linalg.norm(m))
    if norm == 0.0 or not np.isfinite(norm):
        raise ValueError("plane_frame: no plane in front of the camera")
    n_away = m / norm  # (3,) camera frame
    z_world = -n_away  # up: from the table towards the camera
    x_cam = np.array([1.0, 0.0, 0.0])
    x_world = x_cam - (x_cam @ z_world) * z_world
    if np.linalg.norm(x_world) < 1e-6:  # the camera's x is the table's normal
        x_world = np.array([0.0, 1.0, 0.0]) - z_world[1] * z_world
    x_world /= np.linalg.norm(x_world)
    R_cam_world = np.column_stack([x_world, np.cross(z_world, x_world), z_world])  # (3, 3)
    T_cam_world = np.eye(4)
    T_cam_world[:3, :3], T_cam_world[:3, 3] = R_cam_world, n_away / norm  # origin on the plane
    T_world_cam = np.eye(4)
    T_world_cam[:3, :3] = R_cam_world.T
    T_world_cam[:3, 3] = -R_cam_world.T @ T_cam_world[:3, 3]
    return T_world_cam
