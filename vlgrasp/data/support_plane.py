"""The supporting surface of a depth image, as a plane seen through an unknown pinhole camera.

A plane ``n · X = d`` in the CAMERA frame, seen through any pinhole camera, has an inverse depth
that is affine in the pixel coordinates: ``X = z K⁻¹ (u, v, 1)`` gives
``1 / z = (n · K⁻¹ (u, v, 1)) / d = a u + b v + c``.  So the table under a tilted camera (real
frames: Jacquard's renders, a RealSense on a tripod) is fitted without intrinsics as three
numbers, and its depth at every pixel is ``1 / (a u + b v + c)``.  A camera looking straight
down (the synthetic renders, the simulator) gives ``a = b = 0``: the plane is the table's one
distance, what the image median was before.

The fit is least squares on inverse depth, refitted on the pixels that do not stand above the
current plane by more than ``band`` metres: objects are nearer the camera than the surface
they stand on, so they leave the fit and the table stays.
"""

from __future__ import annotations

import numpy as np

BAND = 0.01  # m: a pixel this far above the plane is an object's, not the table's
ITERATIONS = 4  # refits; the plane settles in two or three on table-top scenes
STRIDE = 5  # every STRIDE-th pixel of each row and column enters the fit (speed, not accuracy)


def fit_support_plane(depth: np.ndarray, band: float = BAND, iterations: int = ITERATIONS,
                      stride: int = STRIDE) -> np.ndarray:
    """``(3,)`` coefficients ``(a, b, c)`` of the supporting plane's inverse depth
    ``1 / z = a u + b v + c`` (``u`` column, ``v`` row, pixels; ``z`` metres along the optical
    axis) of ``depth`` (H, W) metres, every pixel finite and > 0 (inpaint first).

    Falls back to the flat plane through the median (``a = b = 0``) when too few pixels stay
    on the plane to fit three numbers.  Raises ValueError for a depth that is not a 2-D image
    of positive finite metres.
    """
    depth = np.asarray(depth, dtype=np.float64)
    if depth.ndim != 2 or not np.all(np.isfinite(depth)) or np.any(depth <= 0):
        raise ValueError("fit_support_plane needs an (H, W) depth of finite metres > 0")
    v, u = np.mgrid[0:depth.shape[0]:stride, 0:depth.shape[1]:stride]
    z = depth[::stride, ::stride].ravel()
    A = np.stack([u.ravel(), v.ravel(), np.ones(z.size)], 1).astype(np.float64)  # (N, 3)
    flat = np.array([0.0, 0.0, 1.0 / np.median(depth)])
    keep = np.ones(z.size, dtype=bool)
    coef = flat
    for _ in range(iterations):
        if keep.sum() < 3:
            return flat
        coef, *_ = np.linalg.lstsq(A[keep], 1.0 / z[keep], rcond=None)
        on = A @ coef
        if np.any(on <= 0):  # the fit put the plane behind the camera somewhere: no plane
            return flat
        keep = z - 1.0 / on > -band  # at or below the plane, or less than `band` above it
    return coef


def plane_depth(coef: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``(H, W)`` metres: the depth of the plane ``1 / z = a u + b v + c`` at every pixel."""
    v, u = np.mgrid[0:shape[0], 0:shape[1]]
    return 1.0 / (coef[0] * u + coef[1] * v + coef[2])


def height_above_plane(depth: np.ndarray) -> np.ndarray:
    """``(H, W)`` metres each pixel lies nearer the camera than the supporting plane along its
    ray (positive above the table, about 0 on it): ``plane_depth − depth``."""
    depth = np.asarray(depth, dtype=np.float64)
    return plane_depth(fit_support_plane(depth), depth.shape) - depth
