"""The tensors of an exported weights file: read after their SHA-256 check, and fingerprinted.

`read_verified(path, verify)` returns (record, tensors) of one file of a weights folder — the
folder's record read first, the file's SHA-256 checked against it unless `verify` is False —
and `tensors_sha256` fingerprints a set of tensors (the record keeps the frozen text
encoder's, so a loader notices another version of its package).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import torch

from vlgrasp.core.exported.record import WeightsError, read_record, verify_file


def read_tensors(path: Path) -> dict[str, torch.Tensor]:
    """The tensors of a safetensors file, on the CPU (WeightsError naming it when unreadable)."""
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    try:
        return load_file(str(path), device="cpu")
    except (SafetensorError, OSError, ValueError) as exc:
        raise WeightsError(f"{path}: not a readable safetensors file ({exc})") from None


def read_verified(path: str | Path, verify: bool = True) -> tuple[dict, dict[str, torch.Tensor]]:
    """(record, tensors) of the weights file `path`, its SHA-256 checked against the record
    of its folder first unless `verify` is False (WeightsError naming the file otherwise)."""
    path = Path(path)
    record = read_record(path.parent)
    if verify:
        verify_file(path.parent, path.name, record)
    elif not path.is_file():
        raise WeightsError(f"{path}: missing")
    return record, read_tensors(path)


def tensors_sha256(state: dict[str, torch.Tensor], keys: list[str]) -> str:
    """A fingerprint of the tensors `keys` of `state`: SHA-256 over each sorted key, its
    dtype, shape and bytes."""
    h = hashlib.sha256()
    for key in sorted(keys):
        t = state[key].detach().cpu().contiguous()
        h.update(f"{key}|{t.dtype}|{tuple(t.shape)}|".encode())
        h.update(t.reshape(-1).view(torch.uint8).numpy().tobytes() if t.numel() else b"")
    return h.hexdigest()
