"""Load the shipped weights: the Language-Grasp `QueryModel` and the appearance embedder.

`shipped_checkpoint()` / `shipped_appearance()` are the paths the package passes around for
them (`vlgrasp.weights.resolve`); every loader of the package takes those paths
(`vlgrasp.langgrasp.checkpoint.load_module`, `vlgrasp.teaching.appearance.network.
load_embedder` read the exported format of `vlgrasp.core.exported`).  `load_shipped_module`
and `load_shipped_embedder` are those loaders with the shipped folder as default: the file's
SHA-256 is checked against the record before anything is loaded (a `WeightsError` naming the
file on mismatch), the model is rebuilt from the recorded config with the MiniLM text encoder
from its package (its fingerprint checked against the record) and the stored tensors are cast
back to float32.
"""

from __future__ import annotations

from pathlib import Path

from vlgrasp.core.exported.record import (
    APPEARANCE_FILE,
    MODEL_FILE,
    SHIPPED_DIR,
    read_record,
)


def shipped_checkpoint(folder: Path = SHIPPED_DIR) -> Path:
    """The shipped model file (WeightsError when the package holds no weights)."""
    read_record(folder)
    return Path(folder) / MODEL_FILE


def shipped_appearance(folder: Path = SHIPPED_DIR) -> Path:
    """The shipped appearance network file (WeightsError when the package holds none)."""
    read_record(folder)
    return Path(folder) / APPEARANCE_FILE


def load_shipped_module(path: Path | None = None, verify: bool = True,
                        normalise: bool = True):
    """The `QueryModel` of a weights folder's model file (default: the shipped one), in eval
    mode.  `verify` False skips the file's SHA-256 check (for a copy altered on purpose); the
    text encoder's fingerprint is always checked.  `normalise` as in `QueryModel`."""
    from vlgrasp.langgrasp.checkpoint import load_exported

    return load_exported(path or shipped_checkpoint(), verify=verify, normalise=normalise)


def load_shipped_embedder(path: Path | None = None, verify: bool = True):
    """The `AppearanceEmbedder` of a weights folder's appearance file (default: the shipped
    one); `verify` as in `load_shipped_module`."""
    from vlgrasp.teaching.appearance.network import load_exported_embedder

    return load_exported_embedder(path or shipped_appearance(), verify=verify)
