"""The teaching memory: what the user taught, kept in one JSON file across sessions.

Schema ``vlgrasp.teaching_memory/1``::

    {"schema": "vlgrasp.teaching_memory/1", "version": 1, "revision": 14, "embedder": "<id>",
     "names":      {"flurb": {"views": [[...unit vector...], ...]}},
     "categories": {"flurb": ["tool"], "tool": ["thing"]},
     "actions":    {"clear": {"params": ["cube"], "steps": [{"verb": "pick up",
                              "args": ["cube"]}, ...], "text": "to clear the cube: ..."}}}

`version` is the file *format* (1); `revision` counts the writes (each `MemoryFile.update`
adds one; older files without it read as 0).  `names` hold appearance embeddings of pointed objects
(never the world's ``type``); `embedder` identifies the network that computed them, because
views of another network cannot be compared.  Every change goes through `MemoryFile.update`:
under an exclusive ``<path>.lock`` (the `filelock` library) it re-reads the file, applies the
change to what is on disk now (so a second writer's changes are kept), counts the write and
writes the result atomically (temporary file + rename: an interrupted write keeps the
previous file).  A file of a newer version, or one that does not parse, is refused with a
message naming it, and is never overwritten.
"""

from __future__ import annotations

import copy
import os
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

from filelock import FileLock, Timeout

from vlgrasp.core.io import atomic_write_json, read_json

SCHEMA = "vlgrasp.teaching_memory/1"
VERSION = 1
LOCK_TIMEOUT = 60.0  # s to wait for another writer before giving up with a clear error


class MemoryError_(ValueError):
    """A memory file that cannot be used; the message names the file and the reason."""


@dataclass
class Memory:
    """The taught knowledge (see the module docstring for the layout)."""

    names: dict[str, dict] = field(default_factory=dict)
    categories: dict[str, list[str]] = field(default_factory=dict)
    actions: dict[str, dict] = field(default_factory=dict)
    embedder: str = ""
    revision: int = 0  # writes so far (`MemoryFile.update` counts them)

    def to_dict(self) -> dict:
        return {"schema": SCHEMA, "version": VERSION, "revision": self.revision,
                "embedder": self.embedder, "names": self.names,
                "categories": self.categories, "actions": self.actions}

    @classmethod
    def from_dict(cls, d, source: str = "memory") -> Memory:
        """Validate a memory document; `MemoryError_` names what is wrong."""
        if not isinstance(d, dict) or d.get("schema") != SCHEMA:
            raise MemoryError_(f"{source}: not a teaching memory file (expected schema "
                               f"{SCHEMA!r})")
        version = d.get("version")
        if not isinstance(version, int) or isinstance(version, bool):
            raise MemoryError_(f"{source}: 'version' must be an integer")
        if version > VERSION:
            raise MemoryError_(f"{source}: memory version {version} is newer than this "
                               f"program reads ({VERSION}); upgrade vlgrasp, the file is "
                               f"left untouched")
        revision = _count(d, "revision", source)
        names = _mapping(d, "names", source)
        for name, entry in names.items():
            views = entry.get("views") if isinstance(entry, dict) else None
            if not isinstance(views, list) or not all(
                    isinstance(v, list) and v and all(isinstance(x, int | float) for x in v)
                    for v in views):
                raise MemoryError_(f"{source}: names[{name!r}].views: expected a list of "
                                   f"number lists")
        categories = _mapping(d, "categories", source)
        for name, cats in categories.items():
            if not isinstance(cats, list) or not all(isinstance(c, str) for c in cats):
                raise MemoryError_(f"{source}: categories[{name!r}]: expected a list of words")
        actions = _mapping(d, "actions", source)
        for verb, a in actions.items():
            if not (isinstance(a, dict) and isinstance(a.get("params"), list)
                    and isinstance(a.get("steps"), list) and all(
                        isinstance(s, dict) and isinstance(s.get("verb"), str)
                        and isinstance(s.get("args"), list) for s in a["steps"])):
                raise MemoryError_(f"{source}: actions[{verb!r}]: expected params and steps "
                                   f"[{{verb, args}}]")
        embedder = d.get("embedder", "")
        if not isinstance(embedder, str):
            raise MemoryError_(f"{source}: 'embedder' must be text")
        return cls(copy.deepcopy(names), copy.deepcopy(categories), copy.deepcopy(actions),
                   embedder, revision)

    def forget(self, word: str) -> list[str]:
        """Remove everything taught about `word` (a name, a category, an action); returns what
        was removed, as ``kind:word`` strings."""
        removed = []
        if self.names.pop(word, None) is not None:
            removed.append(f"name:{word}")
        if self.actions.pop(word, None) is not None:
            removed.append(f"action:{word}")
        if self.categories.pop(word, None) is not None:
            removed.append(f"category-of:{word}")
        for name, cats in list(self.categories.items()):
            if word in cats:
                cats.remove(word)
                removed.append(f"category:{name}→{word}")
                if not cats:
                    del self.categories[name]
        return removed


def _count(d: dict, key: str, source: str) -> int:
    """The non-negative integer `d[key]` (0 when absent)."""
    value = d.get(key, 0)
    if not isinstance(value, int) or isinstance(value, bool) or value < 0:
        raise MemoryError_(f"{source}: {key!r} must be a non-negative integer, got {value!r}")
    return value


def _mapping(d: dict, key: str, source: str) -> dict:
    value = d.get(key, {})
    if not isinstance(value, dict):
        raise MemoryError_(f"{source}: {key!r} must be an object, got {type(value).__name__}")
    return value


class MemoryFile:
    """A memory on disk (or in memory only when `path` is None)."""

    def __init__(self, path: str | os.PathLike | None):
        self.path = Path(path) if path is not None else None
        self._memory = Memory()
        if self.path is not None:
            self._check_writable()
            self._memory = self._read()

    @property
    def memory(self) -> Memory:
        return self._memory

    def reload(self) -> Memory:
        """Re-read the file (another process may have taught something)."""
        if self.path is not None:
            self._memory = self._read()
        return self._memory

    def update(self, change: Callable[[Memory], object]):
        """Apply `change` to the memory as it is on disk now, under the lock, count the write
        (`Memory.revision`) and save; returns `change`'s result.

        When `change` raises, nothing is written and the memory stays as it was."""
        if self.path is None:
            trial = copy.deepcopy(self._memory)
            result = change(trial)
            trial.revision += 1
            self._memory = trial
            return result
        with self._locked():
            trial = self._read()
            result = change(trial)
            trial.revision += 1
            atomic_write_json(self.path, trial.to_dict())
            self._memory = trial
        return result

    @contextmanager
    def _locked(self):
        lock = FileLock(f"{self.path}.lock", timeout=LOCK_TIMEOUT)
        try:
            lock.acquire()
        except Timeout:
            raise MemoryError_(f"{self.path}: another program has held {lock.lock_file} for "
                               f"over {LOCK_TIMEOUT:.0f} s; try again when it is done") from None
        try:
            yield
        finally:
            lock.release()

    def _read(self) -> Memory:
        if not self.path.exists():
            return Memory()
        try:
            return Memory.from_dict(read_json(self.path), str(self.path))
        except MemoryError_:
            raise
        except ValueError as e:  # read_json names the line and column
            raise MemoryError_(f"{e} (the memory file is corrupt; it is left untouched)") \
                from None

    def _check_writable(self) -> None:
        p = self.path
        if p.is_dir():
            raise MemoryError_(f"{p}: is a folder, not a memory file")
        folder = p.parent if str(p.parent) else Path(".")
        if not folder.is_dir():
            raise MemoryError_(f"{p}: its folder {folder} does not exist")
        if p.exists() and not os.access(p, os.W_OK):
            raise MemoryError_(f"{p}: the memory file is read-only")
