"""Fixtures of the simulator's tests."""

from __future__ import annotations

import pytest

from sim_grasp.corrections.episode import Simulation
from sim_grasp.robot.engine import Engine
from vlgrasp.tabletop.scene import TableScene


@pytest.fixture(scope="module")
def table():
    """A table scene on its own PyBullet client, shared by a module's tests."""
    engine = Engine()
    yield TableScene(engine.client)
    engine.close()


@pytest.fixture(scope="module")
def grounder():
    """The corrections DCG (trained once, cached), for the corrections tests."""
    from vlgrasp.dcg.build import build_corrections_grounder

    return build_corrections_grounder()


@pytest.fixture(scope="module")
def sim():
    """A corrections `Simulation` shared by a module's tests (a module may define its own)."""
    s = Simulation()
    yield s
    s.close()
