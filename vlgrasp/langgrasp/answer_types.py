"""What the answered place shows: the token attribute head's category probabilities at a box.

`AnswerTypes.of(predictor)` reads the head of a predictor's model; `Predictor.predict` passes
its probabilities to `GroundingConfidence` (the type-presence factor), so every caller of the
query path — `vlgrasp predict`, the neural resolver, the simulator's planners — gets the same
confidence and refusal.
"""

from __future__ import annotations

import numpy as np
import torch

from vlgrasp.langgrasp.confidence import categories_for, type_probs_at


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
