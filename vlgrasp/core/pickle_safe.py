"""Restricted unpickling for untrusted annotation files (the refer API's ``refs(*).p``).

A pickle can name any importable callable and run it while loading. The refer API's files hold
only plain containers and scalars, so everything beyond those is refused: ``find_class`` admits
``set`` and ``frozenset`` from ``builtins`` (``__builtin__`` in Python-2 pickles) and nothing else,
and persistent ids are refused too.
"""

from __future__ import annotations

import pickle
from pathlib import Path

ALLOWED_GLOBALS = frozenset(
    {
        ("builtins", "set"),
        ("builtins", "frozenset"),
        ("__builtin__", "set"),
        ("__builtin__", "frozenset"),
    }
)


class RefusedGlobalError(pickle.UnpicklingError):
    """A pickle asked for a global (class or function) outside ``ALLOWED_GLOBALS``."""


class RestrictedUnpickler(pickle.Unpickler):
    """Unpickler that builds plain containers and scalars only.

    ``find_class`` raises ``RefusedGlobalError`` (a ``pickle.UnpicklingError``) whose message
    names the refused ``module.name``; ``persistent_load`` refuses every persistent id.
    """

    def find_class(self, module: str, name: str):
        if (module, name) in ALLOWED_GLOBALS:
            return set if name == "set" else frozenset
        raise RefusedGlobalError(f"refused global {module}.{name}")

    def persistent_load(self, pid):
        raise RefusedGlobalError(f"refused persistent id {pid!r}")


def decode_bytes(value):
    """Return ``value`` with every ``bytes`` (keys included) decoded to ``str``, recursively.

    Each byte string is decoded on its own: UTF-8 first, Latin-1 when it is not valid UTF-8, so
    UTF-8 text reads as the text Python 2 printed (``b"caf\\xc3\\xa9"`` → ``"café"``) and no byte
    string is lost.
    """
    if isinstance(value, bytes):
        try:
            return value.decode("utf-8")
        except UnicodeDecodeError:
            return value.decode("latin1")
    if isinstance(value, dict):
        return {decode_bytes(k): decode_bytes(v) for k, v in value.items()}
    if isinstance(value, list):
        return [decode_bytes(v) for v in value]
    if isinstance(value, tuple):
        return tuple(decode_bytes(v) for v in value)
    if isinstance(value, (set, frozenset)):
        return type(value)(decode_bytes(v) for v in value)
    return value


def load_pickle(path: str | Path):
    """Load the pickle at ``path`` with ``RestrictedUnpickler`` and return its bytes-decoded value.

    Python-2 ``str`` objects are read as ``bytes`` (``encoding="bytes"``) and, like any other
    ``bytes``, decoded by ``decode_bytes`` one string at a time — UTF-8, else Latin-1 — so UTF-8
    text in a Python-2 pickle does not turn into mojibake (``"cafÃ©"``).

    Raises:
        FileNotFoundError: ``path`` does not exist.
        ValueError: ``"<path>: refused global <module>.<name> ..."`` when the pickle holds
            anything but plain containers and scalars; ``"<path>: not a pickle ..."`` when the
            file is not a pickle or is truncated.
    """
    path = Path(path)
    with open(path, "rb") as f:
        try:
            value = RestrictedUnpickler(f, encoding="bytes").load()
        except RefusedGlobalError as err:
            raise ValueError(f"{path}: {err} (only plain containers and scalars load)") from err
        except Exception as err:  # any malformed stream: EOFError, UnpicklingError, KeyError, ...
            raise ValueError(
                f"{path}: not a pickle or truncated ({type(err).__name__}: {err})"
            ) from err
    return decode_bytes(value)
