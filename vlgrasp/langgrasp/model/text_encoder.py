"""Text branch (Language-Grasp §3.2.1): BERT with its tokenizer, [CLS]/[SEP], 40-token segments.

A sentence longer than one segment is split into consecutive segments of `max_len - 2` word pieces,
each wrapped in [CLS] … [SEP] and encoded separately; their token features are concatenated
(Language-Grasp §5.3), so nothing is silently truncated.  A linear projection maps BERT's width (384
for the shipped MiniLM, 768 for bert-base) to the fusion width.
"""

from __future__ import annotations

import os
from pathlib import Path

import torch
from torch import nn

from vlgrasp.core.text_weights import default_bert_path


class TextEncoder(nn.Module):
    """BERT → projected token features.

    `tokenize(texts)` returns `input_ids`, `attention_mask` of shape (B, S·max_len), S the
    largest segment count in the batch; `forward` returns `features` (B, S·max_len, out_dim)
    and `mask` (B, S·max_len) bool, True on real tokens.
    """

    def __init__(self, bert: nn.Module, tokenizer, out_dim: int, max_len: int = 40,
                 max_segments: int = 16, freeze: bool = False, train_layers: int = 0):
        super().__init__()
        if max_len < 3:
            raise ValueError(f"max_len must leave room for [CLS] and [SEP], got {max_len}")
        layers = bert.encoder.layer
        if not 0 <= train_layers <= len(layers):
            raise ValueError(f"train_layers must lie in [0, {len(layers)}] (BERT's layers), "
                             f"got {train_layers}")
        self.bert = bert
        self.tokenizer = tokenizer
        self.max_len = max_len
        self.max_segments = max_segments
        self.hidden = int(bert.config.hidden_size)
        self.proj = nn.Sequential(nn.Linear(self.hidden, out_dim), nn.LayerNorm(out_dim))
        # `frozen`: no BERT weight trains, so its features are a function of the sentence
        # (the text cache and eval-mode BERT rely on it).
        self.frozen = freeze and train_layers == 0
        if freeze:
            for p in self.bert.parameters():
                p.requires_grad_(False)
            for layer in list(layers)[len(layers) - train_layers:]:
                for p in layer.parameters():
                    p.requires_grad_(True)

    def segments(self, text: str) -> list[list[int]]:
        """Word-piece ids of `text` in segments of at most `max_len - 2`, with [CLS]/[SEP]."""
        if not isinstance(text, str) or not text.strip():
            raise ValueError(f"empty instruction {text!r}: give the robot a sentence")
        ids = self.tokenizer(text, add_special_tokens=False)["input_ids"]
        if not ids:
            raise ValueError(f"instruction {text!r} has no tokens")
        step = self.max_len - 2
        chunks = [ids[i:i + step] for i in range(0, len(ids), step)]
        if len(chunks) > self.max_segments:
            raise ValueError(f"instruction of {len(ids)} word pieces needs {len(chunks)} segments "
                             f"of {self.max_len}; at most {self.max_segments} are allowed")
        cls, sep = self.tokenizer.cls_token_id, self.tokenizer.sep_token_id
        return [[cls, *c, sep] for c in chunks]

    def tokenize(self, texts: list[str]) -> dict[str, torch.Tensor]:
        """Pad every sentence to the batch's segment count, each segment to `max_len`."""
        segs = [self.segments(t) for t in texts]
        n_seg = max(len(s) for s in segs)
        ids = torch.zeros(len(texts), n_seg, self.max_len, dtype=torch.long)  # (B, S, L)
        mask = torch.zeros_like(ids)
        for b, sentence in enumerate(segs):
            for s, piece in enumerate(sentence):
                ids[b, s, :len(piece)] = torch.tensor(piece)
                mask[b, s, :len(piece)] = 1
        return {"input_ids": ids.flatten(1), "attention_mask": mask.flatten(1)}

    def bert_features(self, input_ids: torch.Tensor, attention_mask: torch.Tensor) -> torch.Tensor:
        """BERT's last hidden states per segment, concatenated: (B, S·max_len, hidden)."""
        B = input_ids.shape[0]
        ids = input_ids.view(-1, self.max_len)  # (B·S, L)
        mask = attention_mask.view(-1, self.max_len)
        live = mask.any(dim=1)  # padding segments are skipped, their features zero
        out = torch.zeros(ids.shape[0], self.max_len, self.hidden, device=ids.device)
        if live.any():
            # Word pieces are left-aligned: past the longest segment every position is padding,
            # which the attention mask hides from the real tokens, so BERT runs on the real
            # width only (the same features; most sentences fill a fraction of `max_len`).
            width = int(mask.sum(dim=1).max())
            with torch.set_grad_enabled(torch.is_grad_enabled() and not self.frozen):
                hidden = self.bert(input_ids=ids[live, :width], attention_mask=mask[live, :width])
            out = out.to(hidden.last_hidden_state.dtype)
            out[live, :width] = hidden.last_hidden_state
        return out.view(B, -1, self.hidden)

    def project(self, bert_features: torch.Tensor, attention_mask: torch.Tensor) -> dict:
        """Projected features (B, L, out_dim) and the bool mask of real tokens."""
        return {"features": self.proj(bert_features), "mask": attention_mask.bool()}

    def forward(self, input_ids: torch.Tensor, attention_mask: torch.Tensor) -> dict:
        return self.project(self.bert_features(input_ids, attention_mask), attention_mask)


def build_text_encoder(bert_path: str | os.PathLike | None = None, out_dim: int = 256,
                       max_len: int = 40, max_segments: int = 16,
                       freeze: bool = False, train_layers: int = 0) -> TextEncoder:
    """A `TextEncoder` over a local BERT directory (default: the shipped MiniLM).

    Loading is offline (`local_files_only`): a path that does not hold a BERT checkpoint is an
    error naming the path, never a download.
    """
    from transformers import BertModel, BertTokenizerFast

    path = Path(bert_path) if bert_path else default_bert_path()
    if not (path / "config.json").is_file():
        raise FileNotFoundError(f"{path}: no BERT checkpoint here (config.json missing)")
    bert = BertModel.from_pretrained(str(path), local_files_only=True, add_pooling_layer=False)
    tokenizer = BertTokenizerFast.from_pretrained(str(path), local_files_only=True)
    return TextEncoder(bert, tokenizer, out_dim, max_len, max_segments, freeze, train_layers)
