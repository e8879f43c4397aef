"""Evaluation metrics: the rectangle (Jaccard) grasp metric, J@k, referring-box accuracy, and
the Wilson interval of a measured rate.

Pure numpy (torch tensors are accepted and converted). The comparisons are options because the
literature differs: the rectangle metric is usually "angle < 30° and IoU > 0.25" (strict both
ways, docs/design.md), referring accuracy "IoU ≥ 0.5" (docs/design.md) though the Language-Grasp
paper says "exceeds 0.5".

Ties. A value within ``TIE_TOL`` of its threshold counts as EQUAL to it, so a hand-built case on
the edge (an angle of exactly 30°, an IoU of exactly 0.25) answers by the strict / non-strict flag
rather than by the rounding of the angle wrap or the polygon clipping.

Meters accumulate plain counts; every value of ``state()`` is a sum, so adding two states key by
key (or an all-reduce over processes) merges them. ``synced()`` does the all-reduce under
torch.distributed (DDP), so N processes report the metric one process would over their data.
"""

from __future__ import annotations

import math

import numpy as np

from vlgrasp.core.geometry import angle_diff, box_iou, rect_iou, xywh_to_xyxy

__all__ = [
    "TIE_TOL", "passes", "rectangle_match", "grasp_hits", "grounding_iou", "grounding_hit",
    "GroundingMeter", "GraspMeter", "Z_95", "wilson_interval",
]

TIE_TOL = 1e-9


def _np(a) -> np.ndarray:
    """numpy float64 view of an array-like or a (CPU or device) torch tensor."""
    if hasattr(a, "detach"):
        a = a.detach().cpu().numpy()
    return np.asarray(a, dtype=np.float64)


def passes(value: float, threshold: float, strict: bool, above: bool) -> bool:
    """``value > threshold`` (``above``) or ``value < threshold``; ``strict=False`` adds equality.

    Values within :data:`TIE_TOL` of the threshold count as equal to it.
    """
    gap = (value - threshold) if above else (threshold - value)
    return bool(gap > TIE_TOL if strict else gap >= -TIE_TOL)


def rectangle_match(pred, gts, angle_threshold_deg: float = 30.0, iou_threshold: float = 0.25,
                    iou_strict: bool = True, angle_strict: bool = True) -> bool:
    """Is grasp ``pred`` correct by the rectangle metric?

    Args:
        pred: ``(5,)`` (or longer; extra entries such as a score are ignored) rectangle
            ``(x, y, theta, w, h)``, px and rad.
        gts: ``(M, 5)`` ground-truth rectangles; ``M = 0`` → ``False``.
        angle_threshold_deg, iou_threshold: the metric's limits (30°, 0.25).
        angle_strict: ``diff < limit`` when True, ``diff ≤ limit`` when False.
        iou_strict: ``IoU > limit`` when True, ``IoU ≥ limit`` when False.

    Returns:
        True when, against SOME single ground truth, both the π-periodic angle difference and
        the rectangle IoU pass.
    """
    p = _np(pred).reshape(-1)[:5]
    g = _np(gts).reshape(-1, 5)  # (M, 5); an empty input gives (0, 5)
    limit = math.radians(angle_threshold_deg)
    diffs = np.atleast_1d(angle_diff(p[2], g[:, 2]))  # (M,)
    for gt, diff in zip(g, diffs, strict=True):
        if not passes(float(diff), limit, angle_strict, above=False):
            continue  # the angle test is cheap; skip the polygon clipping
        if passes(rect_iou(p, gt), iou_threshold, iou_strict, above=True):
            return True
    return False


def grasp_hits(preds, gts, k=(1, 5), **thresholds) -> dict[str, bool]:
    """J@k for one image: ``{"j<k>": any of the top k predictions matches}``.

    ``preds`` is ``(N, 5+)`` best first (e.g.
    :class:`vlgrasp.langgrasp.postprocess.GraspPostProcessor`'s rows); ``N`` may be 0 or below
    ``k``. ``thresholds`` go to :func:`rectangle_match`.
    """
    p = _np(preds)
    p = p.reshape(-1, p.shape[-1]) if p.size else np.zeros((0, 5))
    ks = sorted(int(v) for v in k)
    matches = [rectangle_match(row, gts, **thresholds) for row in p[:max(ks, default=0)]]
    return {f"j{v}": any(matches[:v]) for v in ks}


def grounding_iou(pred_xywh, gt_xywh) -> np.ndarray:
    """IoU of COCO ``[x, y, w, h]`` boxes elementwise: ``(N, 4), (N, 4) → (N,)``, ``(4,)`` → ()."""
    p, g = _np(pred_xywh), _np(gt_xywh)
    if p.shape != g.shape or p.shape[-1:] != (4,):
        raise ValueError(f"grounding boxes need equal (..., 4) shapes, got {p.shape}, {g.shape}")
    a, b = xywh_to_xyxy(p.reshape(-1, 4)), xywh_to_xyxy(g.reshape(-1, 4))
    iou = np.array([box_iou(x, y) for x, y in zip(a, b, strict=True)], dtype=np.float64)
    return iou.reshape(p.shape[:-1])


def grounding_hit(pred_xywh, gt_xywh, iou_threshold: float = 0.5, strict: bool = False) -> bool:
    """Referring-box correctness of one ``(4,)`` COCO box: IoU ≥ 0.5 (``strict``: > 0.5)."""
    return passes(float(grounding_iou(pred_xywh, gt_xywh)), iou_threshold, strict, above=True)


def _ratio(count: float, n: int) -> float:
    # An empty meter has no accuracy: NaN, never a misleading 0 (check "n").
    return count / n if n else float("nan")


class GroundingMeter:
    """Referring accuracy and mean IoU over boxes; ``compute()`` → ``{"acc", "miou", "n"}``."""

    def __init__(self, iou_threshold: float = 0.5, strict: bool = False):
        self.iou_threshold = float(iou_threshold)
        self.strict = bool(strict)
        self.reset()

    def reset(self) -> None:
        self.hits, self.iou_sum, self.n = 0, 0.0, 0

    def update(self, pred_xywh, gt_xywh) -> np.ndarray:
        """Add ``(4,)`` or ``(N, 4)`` box pairs (COCO px); returns their IoUs ``(N,)``."""
        iou = np.atleast_1d(grounding_iou(pred_xywh, gt_xywh)).reshape(-1)  # (N,)
        self.hits += sum(passes(v, self.iou_threshold, self.strict, above=True) for v in iou)
        self.iou_sum += float(iou.sum())
        self.n += len(iou)
        return iou

    def compute(self) -> dict[str, float]:
        return {"acc": _ratio(self.hits, self.n), "miou": _ratio(self.iou_sum, self.n),
                "n": self.n}

    def _settings(self) -> tuple:
        return self.iou_threshold, self.strict

    def merge(self, other: GroundingMeter) -> GroundingMeter:
        """Add ``other``'s counts in place (same thresholds required); returns ``self``."""
        _same_settings(self, other)
        self.hits += other.hits
        self.iou_sum += other.iou_sum
        self.n += other.n
        return self

    def state(self) -> dict[str, float]:
        return {"hits": self.hits, "iou_sum": self.iou_sum, "n": self.n}

    def synced(self) -> GroundingMeter:
        """A meter of the counts summed over all ranks (a copy in one process); every rank
        must call it (a collective)."""
        from vlgrasp.core.distributed import all_reduce_sums

        return GroundingMeter.from_state(all_reduce_sums(self.state()),
                                         iou_threshold=self.iou_threshold, strict=self.strict)

    @classmethod
    def from_state(cls, state: dict, **settings) -> GroundingMeter:
        """A meter holding ``state`` (e.g. summed over processes); ``settings`` as ``__init__``."""
        meter = cls(**settings)
        meter.hits, meter.n = int(state["hits"]), int(state["n"])
        meter.iou_sum = float(state["iou_sum"])
        return meter


class GraspMeter:
    """J@k over images; ``compute()`` → ``{"j1", "j5", "n"}`` (one ``"j<k>"`` per ``k``).

    ``thresholds`` (``angle_threshold_deg``, ``iou_threshold``, ``iou_strict``,
    ``angle_strict``) go to :func:`rectangle_match`.
    """

    def __init__(self, k=(1, 5), **thresholds):
        self.k = tuple(sorted(int(v) for v in k))
        self.thresholds = dict(thresholds)
        self.reset()

    def reset(self) -> None:
        self.counts = {f"j{v}": 0 for v in self.k}
        self.n = 0

    def update(self, preds, gts) -> dict[str, bool]:
        """Add one image: ``preds (N, 5+)`` best first, ``gts (M, 5)``; returns its hits."""
        hits = grasp_hits(preds, gts, k=self.k, **self.thresholds)
        for key, hit in hits.items():
            self.counts[key] += int(hit)
        self.n += 1
        return hits

    def compute(self) -> dict[str, float]:
        return {**{key: _ratio(c, self.n) for key, c in self.counts.items()}, "n": self.n}

    def _settings(self) -> tuple:
        return self.k, sorted(self.thresholds.items())

    def merge(self, other: GraspMeter) -> GraspMeter:
        """Add ``other``'s counts in place (same k and thresholds required); returns ``self``."""
        _same_settings(self, other)
        for key, c in other.counts.items():
            self.counts[key] += c
        self.n += other.n
        return self

    def state(self) -> dict[str, int]:
        return {**self.counts, "n": self.n}

    def synced(self) -> GraspMeter:
        """A meter of the counts summed over all ranks (a copy in one process); every rank
        must call it (a collective)."""
        from vlgrasp.core.distributed import all_reduce_sums

        return GraspMeter.from_state(all_reduce_sums(self.state()), k=self.k,
                                     **self.thresholds)

    @classmethod
    def from_state(cls, state: dict, **settings) -> GraspMeter:
        """A meter holding ``state``; ``settings`` as ``__init__`` (``k`` and thresholds)."""
        meter = cls(**settings)
        meter.counts = {key: int(state[key]) for key in meter.counts}
        meter.n = int(state["n"])
        return meter


def _same_settings(a, b) -> None:
    if type(a) is not type(b) or a._settings() != b._settings():
        raise ValueError(f"cannot merge meters with different settings: {a._settings()} vs "
                         f"{b._settings()}")


Z_95 = 1.959963984540054  # two-sided 95 % normal quantile


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion; (0, 1) when `n` is 0."""
    if n == 0:
        return 0.0, 1.0
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return max(0.0, centre - half), min(1.0, centre + half)
