"""Fixtures of the simulator's tests."""

from __future__ import annotations

import pytest

from sim_grasp.robot.engine import Engine
from vlgrasp.tabletop.scene import TableScene


@pytest.fixture(scope="module")
def table():
    """A table scene on its own PyBullet client, shared by a module's tests."""
    engine = Engine()
    yield TableScene(engine.client)
    engine.close()
