"""The simulators taught actions run on (`vlgrasp teach --execute`), found as plugins.

`vlgrasp` imports no simulator (`sim_grasp` imports `vlgrasp`, never the reverse).  A package
with one registers its factory under the ``vlgrasp.simulators`` entry-point group — `sim_grasp`
registers ``panda``, its `TeachingSimulation`, in pyproject.toml::

    [project.entry-points."vlgrasp.simulators"]
    panda = "sim_grasp.teaching.execute:TeachingSimulation"

— and `load_simulator(name)` finds it with `importlib.metadata.entry_points`.  The factory is
called with no arguments; the simulator has ``rebuild(world) -> (rgb, depth, world)`` (the scene
rebuilt from a world model) and ``executor(seed)`` (the session's plan runner).
"""

from __future__ import annotations

from importlib.metadata import entry_points

GROUP = "vlgrasp.simulators"
DEFAULT = "panda"


def simulator_names() -> tuple[str, ...]:
    """The names registered under `GROUP` by the installed packages."""
    return tuple(sorted({ep.name for ep in entry_points(group=GROUP)}))


def load_simulator(name: str = DEFAULT):
    """The simulator factory registered as `name`; `RuntimeError` saying what to install when
    there is none, or when it cannot be imported."""
    found = [ep for ep in entry_points(group=GROUP) if ep.name == name]
    if not found:
        others = simulator_names()
        raise RuntimeError(
            f"no simulator {name!r} is installed (entry-point group {GROUP!r}"
            + (f" has {', '.join(others)}" if others else " is empty")
            + "); --execute needs the sim_grasp package: pip install -e . in the checkout")
    try:
        return found[0].load()
    except ImportError as e:
        raise RuntimeError(f"the simulator {name!r} ({found[0].value}) cannot be imported: "
                           f"{e}") from None
