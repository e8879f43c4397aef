"""How far to trust a grounding: a confidence in [0, 1] for each answered sentence.

Three signals, kept apart because each is learnt or ruled differently:

- **peak mass** (learnt calibration): the share of the box head's token weights within one
  cell of its top token — a grounding that has found its object puts its weight there.  It is
  mapped to the probability that the box is right (IoU ≥ 0.5) by Platt scaling,
  σ(a · logit(mass) + b), fitted on the validation split's answers during training
  (`fit_platt`).
- **known words** (a rule): the share of the sentence's words that occur in the training
  sentences (the checkpoint keeps their vocabulary).  A sentence made of words the model never
  read is trusted proportionally less, whatever its peak: the calibration was fitted on
  sentences of the training vocabulary and says nothing about the others.  Words are runs of
  letters or digits in any script, each CJK character, and runs of other symbols (emoji):
  text the training sentences never held counts as unknown, not as nothing.
- **type presence** (learnt, given by the caller): the token attribute head's probability that
  the answered place shows the catalogue type the sentence names ("the red *mug* …", its
  first noun; generic nouns — "thing", "object" — name none).  The box head is trained on
  sentences whose object is always there, so its peak is as sharp on a cube for "the duck"
  when no duck is in the image; the attribute head was trained to say what each token lies on
  and does not read the sentence.  Its factor is min(1, p / `presence_floor`).

- **unplaced words** (a rule, given by the caller): words that nothing of the language knows —
  not the lexicon, not a misspelling of it, not the POS grammar, not WordNet
  (`vlgrasp.langgrasp.normalise`).  Such a word may be the very object asked for ("the
  blicket left of the mug"): the model grounds the words it knows and its peak says nothing
  about the one it does not, so each such word multiplies the confidence by
  `UNPLACED_FACTOR`, below the threshold — never a confident answer.

confidence = calibrated peak mass × known share × presence factor × unplaced factor;
`confident` when it reaches `threshold`.  An unconfident answer gets a `refusal` for people
where a reason is known: a word nothing knows ("I do not know 'blicket'"), the named type not
seen at the answer, its factor alone below `threshold` ("I do not see a mug here"), or words
never read ("I do not know 'zorble'").  A checkpoint without a calibration
(older, or trained without validation) answers with the raw peak mass, and `calibrated:
false`; without type probabilities (the caller has no attribute head) the factor is 1.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np
import torch

from vlgrasp.core.geometry import box_iou, xywh_to_xyxy
from vlgrasp.data.synthetic.template import NOUNS
from vlgrasp.tabletop.catalog import TYPES, UNKNOWN

THRESHOLD = 0.5
# At and above this attribute-head probability of the named type the answer keeps its whole
# confidence.  The head mistakes look-alikes (cube / lego, duck / teddy, box / domino) on a
# quarter of the object tokens, so an absent type often reaches 0.3-0.6 on one of them.
# Chosen on the validation split (benchmarks/refusals.py's `floor_sweep`, 30 scenes, 136
# absent sentences, demo checkpoint): 0.9 puts as many absent sentences below the threshold
# as 1.0 (96 %) and keeps more present answers confident and right (75 % against 70 %).
PRESENCE_FLOOR = 0.9
# Per word nothing knows (module docstring): below THRESHOLD, so one such word leaves no answer
# confident whatever its peak.
UNPLACED_FACTOR = 0.4
# The attribute head's category classes of the synthetic layout: sorted COCO ids (the export's
# `CATEGORY_IDS`), then the background class.  A checkpoint records no names of its own.
SYNTHETIC_CATEGORIES = TYPES + (UNKNOWN,)
_CJK = "\u3040-\u30ff\u3400-\u4dbf\u4e00-\u9fff\uf900-\ufaff\uac00-\ud7af"
_ASCII_PUNCT = "!-/:-@\\[-`{-~"
# A CJK character alone (those scripts put no spaces between words), a run of letters or
# digits of any other script, or a run of other symbols (emoji); ASCII punctuation and "_" are
# dropped, so an ASCII sentence splits as the training sentences always did ([a-z0-9]+).
_WORD = re.compile(f"[{_CJK}]|[^\\W_{_CJK}]+|[^\\w\\s{_ASCII_PUNCT}]+")
_NOUN_OF = {w: t for t, ws in NOUNS.items() for w in ws}  # "teddy bear" → "teddy"; "thing" → None
_LONGEST_NOUN = max(len(w.split()) for w in _NOUN_OF)


def words_of(sentence: str) -> list[str]:
    """Lower-case words (see `_WORD`), as the training sentences are compared."""
    return _WORD.findall(sentence.lower())


def named_type(sentence: str) -> tuple[str, str] | None:
    """(catalogue type, the noun as said) of the sentence's first noun — the referred object's
    in every phrasing the generator writes ("the cube left of the mug" → ("cube", "cube")) —
    or None when that noun is generic ("the thing left of the mug") or there is none."""
    words = words_of(sentence)
    for i in range(len(words)):
        for n in range(_LONGEST_NOUN, 0, -1):
            noun = " ".join(words[i:i + n])
            if noun in _NOUN_OF:
                kind = _NOUN_OF[noun]
                return None if kind is None else (kind, noun)
    return None


def categories_for(num_classes: int) -> tuple[str, ...] | None:
    """The category names of an attribute head with `num_classes` classes (background
    included): the synthetic layout's when the count fits it, else None (unknown names)."""
    return SYNTHETIC_CATEGORIES if num_classes == len(SYNTHETIC_CATEGORIES) + 1 else None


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


def type_probs_at(category_logits: torch.Tensor, grid: tuple[int, int], box_xywh,
                  image_size: tuple[int, int], categories: tuple[str, ...],
                  radius: int = 1) -> dict[str, float]:
    """{category name: probability} at an answer: the attribute head's softmax over its
    classes (N, C) logits on an (Hz, Wz) grid, each category's highest probability on the
    cells within `radius` (Chebyshev) of the cell holding the centre of `box_xywh` (px, in an
    image of `image_size` = (H, W)).  The window, not the one cell, because a small object's
    centre may fall on a cell that mostly shows the table (the head's background class)."""
    Hz, Wz = grid
    H, W = image_size
    x, y, w, h = (float(v) for v in box_xywh)
    row = min(max(int((y + h / 2) * Hz / H), 0), Hz - 1)
    col = min(max(int((x + w / 2) * Wz / W), 0), Wz - 1)
    probs = category_logits.float().softmax(dim=-1).reshape(Hz, Wz, -1)  # (Hz, Wz, C)
    window = probs[max(row - radius, 0):row + radius + 1, max(col - radius, 0):col + radius + 1]
    best = window.flatten(0, 1).max(dim=0).values  # (C,)
    return {name: float(best[i]) for i, name in enumerate(categories)}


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
    counts as known; `platt` None: the raw peak mass (uncalibrated); `presence_floor`: the
    type probability that keeps the whole confidence; `unplaced_factor`: the factor of each
    word nothing knows."""

    vocabulary: frozenset[str] | None = None
    platt: tuple[float, float] | None = None
    threshold: float = THRESHOLD
    presence_floor: float = PRESENCE_FLOOR
    unplaced_factor: float = UNPLACED_FACTOR

    def known(self, sentence: str) -> tuple[float, list[str]]:
        """(share of known words, the unknown ones)."""
        words = words_of(sentence)
        if self.vocabulary is None or not words:
            return 1.0, []
        unknown = [w for w in words if w not in self.vocabulary]
        return 1.0 - len(unknown) / len(words), unknown

    def __call__(self, sentence: str, mass: float, type_probs: dict[str, float] | None = None,
                 unplaced: tuple[str, ...] | list[str] | None = None) -> dict:
        """The confidence of an answer with peak mass `mass` to `sentence` (the words the
        model read).  `type_probs`: the attribute head's probability of each category name at
        the answered place, or None (no factor).  `unplaced`: the words nothing of the
        language knows (`Normalised.unknown`), or None: no such check was made.

        Keys: `confidence`, `confident`, `peak_mass`, `known_words`, `unknown_words`,
        `calibrated`; with `type_probs` and a catalogue noun, `named_type` and
        `type_presence` (its probability); with `unplaced`, `unknown` (those words); when
        unconfident for a known reason, `refusal`."""
        share, unknown = self.known(sentence)
        unplaced = list(dict.fromkeys(unplaced)) if unplaced is not None else None
        if self.platt is None:
            p = float(mass)
        else:
            a, b = self.platt
            p = 1.0 / (1.0 + math.exp(-(a * float(_logit(np.array([mass]))[0]) + b)))
        confidence = p * share
        result = {"peak_mass": round(float(mass), 4), "known_words": round(share, 4),
                  "unknown_words": unknown, "calibrated": self.platt is not None}
        named = named_type(sentence) if type_probs is not None else None
        seen = True
        if named is not None and named[0] in type_probs:
            presence = float(type_probs[named[0]])
            factor = min(1.0, presence / self.presence_floor)
            confidence *= factor
            seen = factor >= self.threshold  # below it, no box could make the answer confident
            result.update(named_type=named[0], type_presence=round(presence, 4))
        if unplaced is not None:
            confidence *= self.unplaced_factor ** len(unplaced)
            result["unknown"] = unplaced
            result["unknown_words"] = list(dict.fromkeys(unknown + unplaced))
        confident = confidence >= self.threshold
        result = {"confidence": round(confidence, 4), "confident": confident, **result}
        if not confident and unplaced:
            result["refusal"] = "I do not know " + ", ".join(f"'{w}'" for w in unplaced)
        elif not confident and not seen:
            result["refusal"] = f"I do not see {_article(named[1])} {named[1]} here"
        elif not confident and unknown:
            result["refusal"] = "I do not know " + ", ".join(f"'{w}'" for w in unknown)
        return result

    def to_dict(self) -> dict:
        """Plain values, for the checkpoint (loads with `weights_only=True`)."""
        return {"vocabulary": None if self.vocabulary is None else sorted(self.vocabulary),
                "platt": None if self.platt is None else list(self.platt),
                "threshold": self.threshold, "presence_floor": self.presence_floor}

    @classmethod
    def from_dict(cls, d: dict | None) -> GroundingConfidence:
        if not d:
            return cls()
        vocab = d.get("vocabulary")
        platt = d.get("platt")
        return cls(vocabulary=None if vocab is None else frozenset(vocab),
                   platt=None if platt is None else (float(platt[0]), float(platt[1])),
                   threshold=float(d.get("threshold", THRESHOLD)),
                   presence_floor=float(d.get("presence_floor", PRESENCE_FLOOR)))


def _article(noun: str) -> str:
    return "an" if noun[:1] in "aeiou" else "a"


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

class AnswerTypes:
    """`(rgb (H, W, 3) uint8, box_xywh px) → {category: probability}`: the token attribute
    head of a predictor's model at an answered box (`type_probs_at`).  The head is the
    training aid that labels every visual token with what it lies on; it reads no sentence.

    Build with `AnswerTypes.of(predictor)`, None where the model has no such head or its
    categories are not the catalogue's."""

    def __init__(self, net, categories: tuple[str, ...]):
        self.net, self.categories = net, categories

    @classmethod
    def of(cls, predictor) -> AnswerTypes | None:
        net = getattr(getattr(predictor, "module", None), "net", None)
        head = getattr(net, "attribute_head", None)
        if head is None or "category" not in head.heads:
            return None
        categories = categories_for(head.heads["category"].out_features)
        return None if categories is None else cls(net, categories)

    @torch.no_grad()
    def __call__(self, rgb: np.ndarray, box_xywh) -> dict[str, float]:
        from vlgrasp.data.transforms import rgb_to_tensor

        images = rgb_to_tensor(rgb)[None].to(self.net.device)  # (1, 3, H, W)
        out = self.net.classify_tokens(images)  # attr_category (1, N, C), grid (Hz, Wz)
        return type_probs_at(out["attr_category"][0], out["grid"], box_xywh, rgb.shape[:2],
                             self.categories)
