"""Shared helpers of the DCG tests: a per-session model cache, so each grounder trains once.

`tests/grounding/conftest.py` turns `session_cache` into the `dcg_cache` fixture; a DCG test
module asks for it with ``pytestmark = pytest.mark.usefixtures("dcg_cache")`` (or as a
fixture argument).
"""

from __future__ import annotations

import os


def session_cache(tmp_path_factory):
    """Generator for a fixture: point the grounders' cache at this session's folder (never the
    user's own cache), restoring the environment afterwards."""
    path = tmp_path_factory.getbasetemp() / "dcg-cache"
    old = os.environ.get("VLGRASP_CACHE")
    os.environ["VLGRASP_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("VLGRASP_CACHE", None)
    else:
        os.environ["VLGRASP_CACHE"] = old
