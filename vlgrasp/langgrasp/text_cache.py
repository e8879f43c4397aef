"""Frozen-BERT feature cache: a frozen text branch gives the same hidden states for the same
sentence every epoch, so they are computed once and kept (bf16, real tokens only).  The
trainable projection still runs on every call."""

from __future__ import annotations

import torch

from vlgrasp.langgrasp.model.text_encoder import TextEncoder


class TextFeatureCache:
    """`__call__(encoder, sentences)` → `{"features" (Q, L, D), "mask" (Q, L)}` like
    `TextEncoder.forward`, with BERT run only for sentences not seen before."""

    def __init__(self, dtype: torch.dtype = torch.bfloat16, batch_size: int = 64):
        self.store: dict[str, torch.Tensor] = {}
        self.dtype = dtype
        self.batch_size = batch_size

    def fill(self, encoder: TextEncoder, sentences: list[str], device=None) -> None:
        """Compute and keep the features of the `sentences` not seen before."""
        # Similar lengths batched together: BERT runs on each batch's longest sentence.
        missing = sorted((s for s in dict.fromkeys(sentences) if s not in self.store), key=len)
        for i in range(0, len(missing), self.batch_size):
            chunk = missing[i:i + self.batch_size]
            tok = encoder.tokenize(chunk)
            ids, mask = tok["input_ids"].to(device), tok["attention_mask"].to(device)
            with torch.no_grad():
                hidden = encoder.bert_features(ids, mask)  # (n, L, H)
            for j, s in enumerate(chunk):
                self.store[s] = hidden[j][mask[j].bool()].to(self.dtype).cpu()

    def __call__(self, encoder: TextEncoder, sentences: list[str], device=None) -> dict:
        self.fill(encoder, sentences, device)
        rows = [self.store[s] for s in sentences]
        L = max(r.shape[0] for r in rows)
        feats = torch.zeros(len(rows), L, rows[0].shape[1], device=device)  # (Q, L, H)
        mask = torch.zeros(len(rows), L, dtype=torch.bool, device=device)
        for i, r in enumerate(rows):
            feats[i, :len(r)] = r.to(device=device, dtype=feats.dtype)
            mask[i, :len(r)] = True
        return encoder.project(feats, mask)


def text_cache_for(encoder: TextEncoder, enabled: bool = True) -> TextFeatureCache | None:
    """The cache a model's text branch gets in training and in prediction alike: one only when
    asked for and when BERT is frozen (a trained BERT's features change every step)."""
    return TextFeatureCache() if enabled and encoder.frozen else None
