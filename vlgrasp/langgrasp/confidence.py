"""How far to trust a grounding: a confidence in [0, 1] for each answered sentence.

Two signals, kept apart because one is learnt and one is a rule:

- **peak mass** (learnt calibration): the share of the box head's token weights within one
  cell of its top token — a grounding that has found its object puts its weight there.  It is
  mapped to the probability that the box is right (IoU ≥ 0.5) by Platt scaling,
  σ(a · logit(mass) + b), fitted on the validation split's answers during training
  (`fit_platt`).
- **known words** (a rule): the share of the sentence's words that occur in the training
  sentences (the checkpoint keeps their vocabulary).  A sentence made of words the model never
  read is trusted proportionally less, whatever its peak: the calibration was fitted on
  sentences of the training vocabulary and says nothing about the others.

confidence = calibrated peak mass × known share; `confident` when it reaches `threshold`.
A checkpoint without these (older, or trained without validation) answers with the raw peak
mass, and `calibrated: false`.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import torch

from vlgrasp.core.geometry import box_iou, xywh_to_xyxy

THRESHOLD = 0.5
_WORD = re.compile(r"[a-z0-9]+")


def words_of(sentence: str) -> list[str]:
    """Lower-case alphanumeric words, as the training sentences are compared."""
    return _WORD.findall(sentence.lower())


def vocabulary_of(sentences) -> list[str]:
    """The sorted set of words of `sentences`."""
    return sorted({w for s in sentences for w in words_of(s)})


def peak_mass(box_attention: torch.Tensor, grid: tuple[int, int], radius: int = 1) -> torch.Tensor:
    """(Q, N) token weights (rows sum to 1) on an (Hz, Wz) grid → (Q,) the weight within
    `radius` cells (Chebyshev) of each row's top token."""
    Hz, Wz = grid
    weights = box_attention.float().reshape(-1, Hz, Wz)  # (Q, Hz, Wz)
    top = weights.flatten(1).argmax(dim=1)  # (Q,)
    r, c = top // Wz, top % Wz
    rows = torch.arange(Hz, device=weights.device)[None, :, None]  # (1, Hz, 1)
    cols = torch.arange(Wz, device=weights.device)[None, None, :]  # (1, 1, Wz)
    near = ((rows - r[:, None, None]).abs() <= radius) & ((cols - c[:, None, None]).abs()
                                                          <= radius)
    return (weights * near).flatten(1).sum(dim=1)


def _logit(p: np.ndarray) -> np.ndarray:
    p = np.clip(p, 1e-4, 1 - 1e-4)
    return np.log(p / (1 - p))


def fit_platt(mass, correct) -> tuple[float, float]:
    """(a, b) of σ(a · logit(mass) + b) fitted to 0/1 `correct` by maximum likelihood (a few
    Newton steps with a small ridge, so a split where every answer is right or wrong still
    gives finite values)."""
    x, y = _logit(np.asarray(mass, dtype=float)), np.asarray(correct, dtype=float)
    X = np.stack([x, np.ones_like(x)], axis=1)  # (n, 2)
    w = np.array([1.0, 0.0])
    for _ in range(50):
        p = 1.0 / (1.0 + np.exp(-X @ w))
        grad = X.T @ (p - y) + 1e-2 * w
        hess = X.T @ (X * (p * (1 - p))[:, None]) + 1e-2 * np.eye(2)
        step = np.linalg.solve(hess, grad)
        w = w - step
        if np.abs(step).max() < 1e-8:
            break
    return float(w[0]), float(w[1])


@dataclass
class GroundingConfidence:
    """The trust of one grounding; see the module docstring.  `vocabulary` None: every word
    counts as known; `platt` None: the raw peak mass (uncalibrated)."""

    vocabulary: frozenset[str] | None = None
    platt: tuple[float, float] | None = None
    threshold: float = THRESHOLD

    def known(self, sentence: str) -> tuple[float, list[str]]:
        """(share of known words, the unknown ones)."""
        words = words_of(sentence)
        if self.vocabulary is None or not words:
            return 1.0, []
        unknown = [w for w in words if w not in self.vocabulary]
        return 1.0 - len(unknown) / len(words), unknown

    def __call__(self, sentence: str, mass: float) -> dict:
        share, unknown = self.known(sentence)
        if self.platt is None:
            p = float(mass)
        else:
            a, b = self.platt
            p = 1.0 / (1.0 + math.exp(-(a * float(_logit(np.array([mass]))[0]) + b)))
        confidence = p * share
        return {"confidence": round(confidence, 4), "confident": confidence >= self.threshold,
                "peak_mass": round(float(mass), 4), "known_words": round(share, 4),
                "unknown_words": unknown, "calibrated": self.platt is not None}

    def to_dict(self) -> dict:
        """Plain values, for the checkpoint (loads with `weights_only=True`)."""
        return {"vocabulary": None if self.vocabulary is None else sorted(self.vocabulary),
                "platt": None if self.platt is None else list(self.platt),
                "threshold": self.threshold}

    @classmethod
    def from_dict(cls, d: dict | None) -> GroundingConfidence:
        if not d:
            return cls()
        vocab = d.get("vocabulary")
        platt = d.get("platt")
        return cls(vocabulary=None if vocab is None else frozenset(vocab),
                   platt=None if platt is None else (float(platt[0]), float(platt[1])),
                   threshold=float(d.get("threshold", THRESHOLD)))


class Calibrator:
    """Collects (peak mass, right or wrong) of validation answers; `fit()` gives the Platt
    parameters, or None with fewer than `min_answers` of them."""

    def __init__(self, iou_threshold: float = 0.5, min_answers: int = 10):
        self.iou_threshold, self.min_answers = iou_threshold, min_answers
        self.mass: list[float] = []
        self.correct: list[bool] = []

    def update(self, mass: torch.Tensor, pred_xywh, true_xywh) -> None:
        """`mass` (Q,), predicted and true boxes (Q, 4) px [x, y, w, h]."""
        pred = xywh_to_xyxy(np.asarray(pred_xywh, dtype=float))
        true = xywh_to_xyxy(np.asarray(true_xywh, dtype=float))
        iou = np.diag(box_iou(pred, true))
        self.mass += mass.detach().float().cpu().tolist()
        self.correct += (iou >= self.iou_threshold).tolist()

    def fit(self) -> tuple[float, float] | None:
        if len(self.mass) < self.min_answers:
            return None
        return fit_platt(self.mass, self.correct)
