"""Atomic file writes, JSON reading with located errors, and root-confined path joins.

Writes go to a temporary file in the target's own directory, are fsync'ed, then renamed over the
target with ``os.replace``; an interrupted run therefore leaves either the old file or the new one,
never a truncated one (docs/design.md, "Speed, scale and faults").
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

__all__ = [
    "atomic_write_bytes",
    "atomic_write_text",
    "atomic_write_json",
    "read_json",
    "safe_join",
]


def _fsync_dir(directory: Path) -> None:
    """Flush the directory entry so the rename itself survives a crash (POSIX only)."""
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return  # e.g. Windows cannot open directories; the rename is still atomic there
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; create parent directories. Returns the path.

    The temporary file lives in the same directory so ``os.replace`` never crosses filesystems.
    On any failure the temporary file is removed and the previous content of ``path`` is kept.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp_name, path)
    except BaseException:
        try:
            os.unlink(tmp_name)
        except FileNotFoundError:
            pass
        raise
    _fsync_dir(path.parent)
    return path


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` as UTF-8 to ``path`` atomically (no newline translation)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def dumps_json(obj: Any, indent: int | None = None) -> str:
    """Deterministic JSON text: insertion key order, UTF-8 kept, fixed separators, final newline."""
    separators = (",", ": ") if indent is not None else (", ", ": ")
    text = json.dumps(
        obj, indent=indent, sort_keys=False, ensure_ascii=False, separators=separators,
        allow_nan=False,
    )
    return text + "\n"


def atomic_write_json(path: str | os.PathLike, obj: Any, indent: int | None = None) -> Path:
    """Serialise ``obj`` with :func:`dumps_json` and write it atomically.

    NaN / infinity are rejected (``ValueError``) because they are not JSON.
    """
    return atomic_write_text(path, dumps_json(obj, indent=indent))


def read_json(path: str | os.PathLike) -> Any:
    """Parse the JSON file at ``path``.

    Raises ``FileNotFoundError`` when it is missing and ``ValueError`` naming the file, line and
    column when it is malformed.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: line {e.lineno}, column {e.colno}: invalid JSON: {e.msg}") from e


def safe_join(root: str | os.PathLike, relative: str | os.PathLike) -> Path:
    """Join ``relative`` under ``root``; raise ``ValueError`` if the result would escape ``root``.

    Absolute paths, drive-qualified paths and any ``..`` that climbs above ``root`` are rejected.
    The check is lexical (symlinks are not resolved) so it also works for files not yet written.
    """
    rel = Path(relative)
    if rel.is_absolute() or rel.anchor or str(relative).startswith(("/", "\\")):
        raise ValueError(f"path {str(relative)!r} is absolute; expected a path under {root}")
    root_norm = os.path.normpath(os.path.abspath(root))
    joined = os.path.normpath(os.path.join(root_norm, rel))
    if os.path.commonpath([root_norm, joined]) != root_norm:
        raise ValueError(f"path {str(relative)!r} escapes its root {root}")
    # Keep the caller's root spelling (relative stays relative) in the returned path.
    return Path(os.path.normpath(os.path.join(root, rel)))
