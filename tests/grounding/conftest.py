"""Fixtures of the grounding tests."""

from __future__ import annotations

import pytest
from dcg_helpers import session_cache


@pytest.fixture(scope="session")
def dcg_cache(tmp_path_factory):
    """The DCG grounders' model cache for this test session (one training per grounder)."""
    yield from session_cache(tmp_path_factory)
