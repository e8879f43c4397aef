"""A simulated 2-D object detector: the renderer's segmentation, made as imperfect as a real one.

Per frame, every object with at least `MIN_PIXELS` visible pixels gives a detection — its
class (`type`), `color`, COCO box `[x, y, w, h]` px and a `score` — except that, drawn from the
episode's seeded generator:

* a detection is **missed** with probability `MISS_RATE`;
* its class is **confused** with another class with probability `CONFUSION_RATE`;
* each box coordinate is **jittered** by N(0, `BOX_JITTER_PX`²) px;
* true detections score U(0.6, 0.99); **false positives** — Poisson(`FALSE_POSITIVES`) per
  frame, a random small box of a random class and colour — score U(0.3, 0.7).

Detections carry no identity and no 3-D position: the perception recovers those from depth.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MIN_PIXELS = 4
MISS_RATE = 0.03
CONFUSION_RATE = 0.02
BOX_JITTER_PX = 0.7
FALSE_POSITIVES = 0.25


@dataclass(frozen=True)
class DetectorModel:
    """The detector's error rates (the module docstring's defaults)."""

    miss_rate: float = MISS_RATE
    confusion_rate: float = CONFUSION_RATE
    box_jitter_px: float = BOX_JITTER_PX
    false_positives: float = FALSE_POSITIVES
    min_pixels: int = MIN_PIXELS

    def to_dict(self) -> dict:
        return {"miss_rate": self.miss_rate, "confusion_rate": self.confusion_rate,
                "box_jitter_px": self.box_jitter_px, "false_positives": self.false_positives,
                "min_pixels": self.min_pixels}


def detect(labels: np.ndarray, words: list[tuple[str, str]], classes: tuple[str, ...],
           colors: tuple[str, ...], rng: np.random.Generator,
           model: DetectorModel = DetectorModel()) -> list[dict]:
    """Detections of one frame.

    `labels` (H, W): index into `words` of the object seen at each pixel, -1 elsewhere;
    `words[i]` = (type, colour) of object i.  Returns dicts `{"type", "color", "bbox", "score"}`.
    """
    h, w = labels.shape
    out = []
    flat = labels.ravel()
    ids = np.unique(flat[flat >= 0])
    for i in ids:
        rows, cols = np.nonzero(labels == i)
        if len(rows) < model.min_pixels:
            continue
        draws = rng.random(2)
        jitter = rng.normal(0.0, model.box_jitter_px, size=4)
        score = float(rng.uniform(0.6, 0.99))
        if draws[0] < model.miss_rate:
            continue
        type_, color = words[int(i)]
        if draws[1] < model.confusion_rate:
            type_ = str(rng.choice([c for c in classes if c != type_]))
        x0, y0 = cols.min() + jitter[0], rows.min() + jitter[1]
        x1, y1 = cols.max() + 1 + jitter[2], rows.max() + 1 + jitter[3]
        out.append(_detection(type_, color, x0, y0, x1, y1, w, h, score))
    for _ in range(int(rng.poisson(model.false_positives))):
        bw, bh = rng.uniform(5, 14, size=2)
        x0, y0 = rng.uniform(0, w - bw), rng.uniform(0, h - bh)
        out.append(_detection(str(rng.choice(classes)), str(rng.choice(colors)), x0, y0,
                              x0 + bw, y0 + bh, w, h, float(rng.uniform(0.3, 0.7))))
    return out


def _detection(type_, color, x0, y0, x1, y1, w, h, score) -> dict:
    x0, y0 = float(np.clip(x0, 0, w - 1)), float(np.clip(y0, 0, h - 1))
    x1, y1 = float(np.clip(x1, x0 + 1, w)), float(np.clip(y1, y0 + 1, h))
    return {"type": type_, "color": color,
            "bbox": [round(x0, 1), round(y0, 1), round(x1 - x0, 1), round(y1 - y0, 1)],
            "score": round(score, 3)}
