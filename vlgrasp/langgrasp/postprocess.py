"""Post-processors: grasp heatmaps → ranked grasps, ranked grasps → verified grasps, normalised
boxes → COCO pixel boxes.

Each runs under ``torch.no_grad()``; none is part of the model (DETR's ``PostProcess`` split):
:class:`VerifierPostProcessor` receives the grasp verifier it runs.

:class:`GraspPostProcessor` follows GR-ConvNet's ``post_process_output`` + ``detect_grasps``:
Gaussian-smooth Q, take local maxima at least ``min_distance`` apart, keep the best ``top_n``,
and read the angle and width maps at each peak. Two deliberate choices:

* Flat tops. A smoothed ground-truth Q map (see :mod:`vlgrasp.data.grasp.maps`) is exactly flat
  wherever the blur window lies inside a grasp's centre region, so "the" maximum there is float
  noise. Each peak is therefore moved to the middle of its flat top (the connected pixels within
  ``_PLATEAU_TOL`` of its value), and the whole flat top counts as one peak.
* Jaw size. The maps carry no jaw size; ``h = w / 2`` (GR-ConvNet's habit).

Grasps belong to the object asked about: given a ``region`` (:func:`box_pixels`, the query's box,
and where a caller knows it the workspace), peaks are looked for inside it only. The decoder's Q
is not zero outside the box — on real frames, unlike the synthetic ones it learnt from, its best
peaks can lie on other objects — so the box is enforced here, not trusted to the maps.
"""

from __future__ import annotations

import math

import numpy as np
import torch
import torch.nn.functional as F

from vlgrasp.core.box_ops import box_cxcywh_to_xyxy
from vlgrasp.core.geometry import wrap_half_pi_tensor

__all__ = [
    "GraspPostProcessor", "BoxPostProcessor", "box_pixels", "find_peaks", "gaussian_blur",
    "gaussian_kernel1d", "verify_grasps", "VerifierPostProcessor",
]

# Smoothed Q values closer than this to a peak's value belong to the peak's flat top. A flat top
# wobbles by float32 rounding (~1e-7); stepping off it drops by the outermost kernel tap
# (~7e-5 for sigma = 2), so 1e-5 separates the two.
_PLATEAU_TOL = 1e-5
_TRUNCATE = 4.0  # kernel radius in sigmas (scipy / skimage default)


def gaussian_kernel1d(sigma: float, dtype=torch.float32, device=None) -> torch.Tensor:
    """Normalised ``(2r + 1,)`` Gaussian, ``r = round(4 sigma)``; ``sigma <= 0`` → ``[1]``."""
    if sigma <= 0:
        return torch.ones(1, dtype=dtype, device=device)
    radius = int(_TRUNCATE * sigma + 0.5)
    x = torch.arange(-radius, radius + 1, dtype=torch.float64)
    k = torch.exp(-0.5 * (x / sigma) ** 2)
    return (k / k.sum()).to(dtype=dtype, device=device)


def gaussian_blur(maps: torch.Tensor, sigma: float) -> torch.Tensor:
    """Separable Gaussian blur of ``(B, C, H, W)`` maps, edge pixels replicated; same shape."""
    k = gaussian_kernel1d(sigma, maps.dtype, maps.device)  # (K,)
    if k.numel() == 1:
        return maps.clone()
    r = k.numel() // 2
    b, c, h, w = maps.shape
    x = maps.reshape(b * c, 1, h, w)
    x = F.conv2d(F.pad(x, (r, r, 0, 0), mode="replicate"), k.view(1, 1, 1, -1))  # (BC, 1, H, W)
    x = F.conv2d(F.pad(x, (0, 0, r, r), mode="replicate"), k.view(1, 1, -1, 1))  # (BC, 1, H, W)
    return x.reshape(b, c, h, w)


def _plateau(q: np.ndarray, row: int, col: int) -> np.ndarray:
    """``(H, W)`` bool: pixels 8-connected to ``(row, col)`` within ``_PLATEAU_TOL`` of its value.

    Connected components come from ``scipy.ndimage.label`` (one C pass over the map), so even
    an untrained, flat map costs one pass per peak.
    """
    from scipy import ndimage

    labels, _ = ndimage.label(q >= q[row, col] - _PLATEAU_TOL, structure=np.ones((3, 3), bool))
    return labels == labels[row, col]


def _middle(comp: np.ndarray) -> tuple[int, int]:
    """The pixel of ``comp`` nearest its centroid (inside it even when ``comp`` is not convex)."""
    rows, cols = np.nonzero(comp)  # (P,), (P,)
    d = (rows - rows.mean()) ** 2 + (cols - cols.mean()) ** 2  # (P,)
    k = int(d.argmin())
    return int(rows[k]), int(cols[k])


def find_peaks(q: torch.Tensor, top_n: int, min_distance: int,
               min_quality: float = 0.0) -> list[tuple[int, int]]:
    """Best-first ``(row, col)`` local maxima of one ``(H, W)`` map, at most ``top_n``.

    A candidate is a pixel equal to the maximum of its ``(2d + 1)²`` window (``d`` =
    ``min_distance``) with value ``> min_quality``. Accepted peaks sit in the middle of their
    flat tops, and any two are more than ``min_distance`` apart (Chebyshev distance).
    Candidates are found with torch; the bookkeeping runs in numpy (torch's CPU `nonzero` on
    large boolean maps was most of the evaluation time).
    """
    d = int(min_distance)
    # The (2d + 1)² window maximum as a column then a row maximum: the same values at
    # 2 (2d + 1) instead of (2d + 1)² comparisons a pixel.
    pooled = F.max_pool2d(q[None, None], (2 * d + 1, 1), stride=1, padding=(d, 0))
    pooled = F.max_pool2d(pooled, (1, 2 * d + 1), stride=1, padding=(0, d))[0, 0]  # (H, W)
    qn = q.detach().float().cpu().numpy()
    cand = ((q == pooled) & (q > min_quality)).cpu().numpy()
    rows, cols = np.nonzero(cand)  # (C,), (C,)
    order = np.argsort(-qn[rows, cols], kind="stable")
    rows, cols = rows[order], cols[order]
    peaks: list[tuple[int, int]] = []
    while rows.size and len(peaks) < top_n:
        comp = _plateau(qn, int(rows[0]), int(cols[0]))  # (H, W)
        row, col = _middle(comp)
        peaks.append((row, col))
        far = np.maximum(np.abs(rows - row), np.abs(cols - col)) > d  # (C,)
        keep = far & ~comp[rows, cols]
        rows, cols = rows[keep], cols[keep]
    return peaks


def _check_maps(quality, cos2, sin2, width) -> None:
    for name, t in (("quality", quality), ("cos2", cos2), ("sin2", sin2), ("width", width)):
        if t.dim() != 4 or t.shape[1] != 1 or t.shape != quality.shape:
            raise ValueError(f"GraspPostProcessor: {name} must be (B, 1, H, W) like quality "
                             f"{tuple(quality.shape)}, got {tuple(t.shape)}")


def box_pixels(boxes: torch.Tensor, height: int, width: int) -> torch.Tensor:
    """Normalised (cx, cy, w, h) boxes (Q, 4) → (Q, 1, H, W) bool: the pixels (centres at
    integer coordinates, `vlgrasp.core.geometry`) inside each box's ``[x0, x1] × [y0, y1]``
    px, the box :class:`BoxPostProcessor` reports (so a grasp from inside it lies in the
    reported box)."""
    scale = torch.tensor([width, height, width, height], dtype=torch.float32,
                         device=boxes.device)
    x0, y0, x1, y1 = (box_cxcywh_to_xyxy(boxes.detach().float()) * scale).unbind(-1)  # (Q,)
    cols = torch.arange(width, device=boxes.device, dtype=torch.float32)  # (W,)
    rows = torch.arange(height, device=boxes.device, dtype=torch.float32)  # (H,)
    inside_x = (cols[None] >= x0[:, None]) & (cols[None] <= x1[:, None])  # (Q, W)
    inside_y = (rows[None] >= y0[:, None]) & (rows[None] <= y1[:, None])  # (Q, H)
    return (inside_y[:, :, None] & inside_x[:, None, :]).unsqueeze(1)  # (Q, 1, H, W)


class GraspPostProcessor:
    """Grasp heatmaps → best-first grasps per image.

    Args:
        sigma: Gaussian smoothing of Q, px (GR-ConvNet: 2); 0 disables it.
        top_n: grasps returned per image at most (fewer when Q has fewer peaks).
        min_distance: peaks are more than this many px apart (Chebyshev).
        width_scale: px of opening at ``width == 1`` (150 in the Language-Grasp paper).
        min_quality: a peak's smoothed Q must exceed this (GR-ConvNet's ``threshold_abs`` is
            0.2; 0 keeps every peak above an all-zero background).
        smooth_angle: also smooth cos2/sin2 with ``sigma`` before reading the angle (GR-ConvNet
            smooths its angle image). Off by default: the angle is read at the peak pixel.
            Width is never smoothed — a blur would pull it towards the background's 0.
    """

    def __init__(self, sigma: float = 2.0, top_n: int = 5, min_distance: int = 4,
                 width_scale: float = 150.0, min_quality: float = 0.0,
                 smooth_angle: bool = False):
        if top_n < 1 or min_distance < 0 or sigma < 0:
            raise ValueError(f"GraspPostProcessor: need top_n >= 1, min_distance >= 0, "
                             f"sigma >= 0; got {top_n}, {min_distance}, {sigma}")
        self.sigma = float(sigma)
        self.top_n = int(top_n)
        self.min_distance = int(min_distance)
        self.width_scale = float(width_scale)
        self.min_quality = float(min_quality)
        self.smooth_angle = bool(smooth_angle)

    @torch.no_grad()
    def __call__(self, quality: torch.Tensor, cos2: torch.Tensor, sin2: torch.Tensor,
                 width: torch.Tensor, region: torch.Tensor | None = None) -> list[torch.Tensor]:
        """Maps ``(B, 1, H, W)`` (quality and width in [0, 1], cos2/sin2 in [-1, 1]) → a list of
        ``B`` float tensors ``(N_b, 6)`` = ``(x, y, theta, w, h, quality)``, best first.

        ``x, y`` are the peak's column and row, ``theta = atan2(sin2, cos2) / 2`` in
        [-pi/2, pi/2), ``w = width * width_scale`` px, ``h = w / 2``, ``quality`` the smoothed Q.
        With ``region`` ``(B, 1, H, W)`` bool, every peak lies inside it (Q is smoothed over the
        whole map first, so the region's edge does not bend it); none when it is empty.
        """
        _check_maps(quality, cos2, sin2, width)
        q = gaussian_blur(quality.float(), self.sigma)[:, 0]  # (B, H, W)
        if region is not None:
            if region.shape != quality.shape:
                raise ValueError(f"GraspPostProcessor: region must be (B, 1, H, W) like quality "
                                 f"{tuple(quality.shape)}, got {tuple(region.shape)}")
            q = q.masked_fill(~region[:, 0].to(q.device, torch.bool), float("-inf"))
        c, s = cos2.float(), sin2.float()
        if self.smooth_angle:
            c, s = gaussian_blur(c, self.sigma), gaussian_blur(s, self.sigma)
        theta = wrap_half_pi_tensor(0.5 * torch.atan2(s[:, 0], c[:, 0]))  # (B, H, W)
        opening = width.float()[:, 0] * self.width_scale  # (B, H, W)
        return [self._grasps(q[b], theta[b], opening[b]) for b in range(q.shape[0])]

    def _grasps(self, q: torch.Tensor, theta: torch.Tensor, opening: torch.Tensor):
        """One image's ``(H, W)`` maps → ``(N, 6)`` grasps."""
        peaks = find_peaks(q, self.top_n, self.min_distance, self.min_quality)
        if not peaks:
            return q.new_zeros((0, 6))
        rc = torch.tensor(peaks, device=q.device)  # (N, 2) (row, col)
        r, col = rc[:, 0], rc[:, 1]
        w = opening[r, col]  # (N,)
        return torch.stack([col.to(q.dtype), r.to(q.dtype), theta[r, col], w, w / 2, q[r, col]],
                           dim=1)  # (N, 6)


class BoxPostProcessor:
    """Box-head output → COCO ``[x, y, w, h]`` pixel boxes clamped to the image."""

    @torch.no_grad()
    def __call__(self, pred_boxes: torch.Tensor, sizes) -> torch.Tensor:
        """``pred_boxes (B, 4)`` normalised ``(cx, cy, w, h)``, ``sizes (B, 2)`` image
        ``(W, H)`` px → ``(B, 4)`` ``[x, y, w, h]`` px inside ``[0, W] × [0, H]``."""
        sizes = torch.as_tensor(sizes, dtype=pred_boxes.dtype, device=pred_boxes.device)
        batch = pred_boxes.shape[0] if pred_boxes.dim() == 2 else -1
        if pred_boxes.dim() != 2 or pred_boxes.shape[1] != 4 or sizes.shape != (batch, 2):
            raise ValueError(f"BoxPostProcessor: need pred_boxes (B, 4) and sizes (B, 2), got "
                             f"{tuple(pred_boxes.shape)} and {tuple(sizes.shape)}")
        scale = sizes.repeat(1, 2)  # (B, 4) (W, H, W, H)
        xyxy = box_cxcywh_to_xyxy(pred_boxes) * scale  # (B, 4)
        xyxy = torch.minimum(xyxy.clamp(min=0), scale)  # (B, 4)
        return torch.cat([xyxy[:, :2], xyxy[:, 2:] - xyxy[:, :2]], dim=1)  # (B, 4)


@torch.no_grad()
def verify_grasps(grasps: list[torch.Tensor], score, num_angles: int = 24,
                  peaks: int = 1) -> list[torch.Tensor]:
    """Each query's first `peaks` grasps re-angled by a verifier; the rest unchanged.

    `grasps`: a list of (N_q, 6) `(x, y, theta, w, h, quality)` best first (the
    :class:`GraspPostProcessor`'s rows, image px). `score(rows (K,) long, centres (K, 2) px, theta
    (K,) rad) → logit (K,)` judges candidate grasps of query `rows[k]` (e.g.
    `vlgrasp.langgrasp.refinement.grasp_verifier.GraspVerifier` on that query's depth and box). Each
    kept peak is tried at `num_angles` angles evenly over [-π/2, π/2) and takes the angle of the
    highest logit. Its opening stays the decoder's width at the peak (and h = w / 2): on the demo's
    held-out splits that scores higher than the verifier's own width read-out (an auxiliary training
    target), and it leaves the fingers more room in the simulated trials. `quality` stays the
    decoder's Q, and the peaks keep their order.
    """
    if num_angles < 1 or peaks < 1:
        raise ValueError(f"verify_grasps: need num_angles >= 1 and peaks >= 1, got "
                         f"{num_angles}, {peaks}")
    fan = torch.arange(num_angles, dtype=torch.float32) * (math.pi / num_angles) - math.pi / 2
    kept = [min(len(g), peaks) for g in grasps]  # peaks tried per query
    if not sum(kept):
        return grasps
    rows = torch.repeat_interleave(torch.arange(len(grasps)), torch.tensor(kept))  # (K,)
    centres = torch.cat([g[:k, :2].float() for g, k in zip(grasps, kept, strict=True)])
    theta = fan.repeat(len(rows))  # (K·A,)
    logit = score(rows.repeat_interleave(num_angles),
                  centres.repeat_interleave(num_angles, dim=0), theta)
    best = fan[logit.float().view(len(rows), num_angles).argmax(1)]  # (K,) the chosen angles
    out = [g.clone() for g in grasps]
    for g, chosen in zip(out, best.split(kept), strict=True):
        g[:len(chosen), 2] = chosen.to(g.dtype)  # query-ordered, as `rows` is
    return out


class VerifierPostProcessor:
    """Ranked grasps → the same grasps with their first peaks re-angled by a grasp verifier.

    Args:
        verifier: a `vlgrasp.langgrasp.refinement.grasp_verifier.GraspVerifier` (its `angles` and
            `peaks` set the fan of angles and how many peaks are tried), or None: grasps pass
            unchanged.

    Runs after :class:`GraspPostProcessor`, on the queries' depth and boxes; see
    :func:`verify_grasps` for what a verified grasp keeps of the decoder's.
    """

    def __init__(self, verifier=None):
        self.verifier = verifier

    @torch.no_grad()
    def __call__(self, depth: torch.Tensor, boxes: torch.Tensor, grasps: list[torch.Tensor]
                 ) -> list[torch.Tensor]:
        """`grasps` (a (N, 6) tensor per query, best first, image px) of the queries with
        `depth` (Q, 1, H, W) and `boxes` (Q, 4) normalised cxcywh, re-angled by the verifier
        (on the CPU); unchanged without one, and for whole-image regions (the grasp
        benchmarks): the verifier learnt patches scaled to one object's box."""
        v = self.verifier
        if v is None:
            return grasps
        objects = ((boxes[:, 2] < 1) | (boxes[:, 3] < 1)).nonzero().squeeze(1).cpu()
        if len(objects) < len(boxes):
            picked = self(depth[objects], boxes[objects], [grasps[i] for i in objects])
            out = [g.cpu() for g in grasps]
            for j, i in enumerate(objects.tolist()):
                out[i] = picked[j]
            return out

        def score(rows: torch.Tensor, centres: torch.Tensor, theta: torch.Tensor):
            rows = rows.to(depth.device)
            out = v(depth, rows, boxes[rows], centres.to(depth.device), theta.to(depth.device))
            return out["logit"].cpu()

        return verify_grasps([g.cpu() for g in grasps], score, v.angles, v.peaks)
