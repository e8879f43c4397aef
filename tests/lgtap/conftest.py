"""Fixtures of the LG-TAP tests: two tiny recorded episodes per session, the trained DCGs."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def tiny_episode(tmp_path_factory):
    """An 8-object, 40 s, 1 Hz episode (four scripted events), recorded once."""
    from vlgrasp.lgtap.episodes.recorder import record_episode

    folder = tmp_path_factory.mktemp("lgtap") / "ep"
    return record_episode(folder, 8, 40.0, 1.0, seed=3)


@pytest.fixture(scope="session")
def cylinder_episode(tmp_path_factory):
    """A 10-object, 40 s, 1 Hz episode: three cylinders of which two move, two mugs that do
    not, two cubes, the three containers; no duck, teddy, lego, jenga or domino."""
    from vlgrasp.lgtap.episodes.recorder import record_episode

    folder = tmp_path_factory.mktemp("lgtap") / "cylinders"
    return record_episode(folder, 10, 40.0, 1.0, seed=7)


@pytest.fixture(scope="session")
def models():
    from vlgrasp.lgtap.language.models import build_models

    return build_models()
