"""Where the package's caches live: ``$VLGRASP_CACHE``, by default ``~/.cache/vlgrasp/dcg``.

Every cache (the trained DCGs of `dcg.build`, the word similarities of `dcg.words.similarity`,
LG-TAP's models, the teaching act classifier) is a file in this folder and only an
optimisation: a cache that cannot be read or written is simply rebuilt.  The folder is read at
each call, so a test (or a run) may point ``$VLGRASP_CACHE`` elsewhere at any time.
"""

from __future__ import annotations

import os
from pathlib import Path


def cache_dir() -> Path:
    return Path(os.environ.get("VLGRASP_CACHE", Path.home() / ".cache" / "vlgrasp" / "dcg"))
