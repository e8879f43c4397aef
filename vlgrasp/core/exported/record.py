"""An exported weights folder and its record: which files, their SHA-256, what made them.

Layout of a weights folder (`SHIPPED_DIR`, vlgrasp/weights/shipped, is the one the package
ships; `python -m vlgrasp.weights` writes it):

    model.safetensors       the Language-Grasp model's trained tensors (keys of `QueryModel`'s
                            state dict, ``net.*``), without the frozen MiniLM text encoder
    appearance.safetensors  the teaching appearance network's state dict
    record.json             `SCHEMA`: `files` {name: {sha256, bytes}}, the configs that rebuild
                            both networks, the training commit, the run's scores and the
                            re-score split with its intervals (docs/design.md, "Shipped weights")

The record is the folder's index: a loader reads it first and checks each file's SHA-256
against it before loading that file (`verify_file`).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from vlgrasp.core.io import read_json

SCHEMA = "vlgrasp.weights/1"
# package data of `vlgrasp.weights` (pyproject.toml), located from here as core/text_weights
# locates the MiniLM package
SHIPPED_DIR = Path(__file__).resolve().parents[2] / "weights" / "shipped"
RECORD = "record.json"
MODEL_FILE = "model.safetensors"
APPEARANCE_FILE = "appearance.safetensors"
REQUIRED_KEYS = ("schema", "files", "model", "appearance", "rescore")


class WeightsError(ValueError):
    """A weights folder is missing, its record is malformed, or a file fails its SHA-256."""


def sha256_file(path: Path) -> str:
    """Hex SHA-256 of a file's bytes, read in 1 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def file_entry(path: Path) -> dict:
    """The record's entry of one file: {sha256, bytes}."""
    return {"sha256": sha256_file(path), "bytes": path.stat().st_size}


def read_record(folder: Path) -> dict:
    """The record of a weights folder, checked for its schema and keys (WeightsError naming
    the file otherwise)."""
    path = Path(folder) / RECORD
    if not path.is_file():
        raise WeightsError(f"{path}: no weights record (export one with "
                           "`python -m vlgrasp.weights`)")
    try:
        record = read_json(path)
    except ValueError as exc:
        raise WeightsError(f"{path}: not readable JSON ({exc})") from None
    if not isinstance(record, dict) or record.get("schema") != SCHEMA:
        raise WeightsError(f"{path}: not a weights record (expected schema {SCHEMA!r})")
    missing = [k for k in REQUIRED_KEYS if k not in record]
    if missing:
        raise WeightsError(f"{path}: record lacks {missing}")
    return record


def verify_file(folder: Path, name: str, record: dict) -> Path:
    """The path of `name` in `folder` once its size and SHA-256 match the record's entry;
    WeightsError naming the file when it is absent, unrecorded or altered."""
    path = Path(folder) / name
    entry = record["files"].get(name)
    if entry is None:
        raise WeightsError(f"{path}: not listed in {Path(folder) / RECORD}")
    if not path.is_file():
        raise WeightsError(f"{path}: missing (listed in {Path(folder) / RECORD})")
    digest = sha256_file(path)
    if digest != entry["sha256"] or path.stat().st_size != entry["bytes"]:
        raise WeightsError(f"{path}: SHA-256 {digest[:16]}… does not match the record's "
                           f"{entry['sha256'][:16]}… ({Path(folder) / RECORD}): the file was "
                           "altered or belongs to another export")
    return path
