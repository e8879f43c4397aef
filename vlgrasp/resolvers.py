"""The one registry of reference resolvers: a name → the ``"module:factory"`` that makes it.

A resolver is a callable ``(utterance, observation) -> grounding dict`` (`vlgrasp.core.grounding`:
`Observation`, `Resolver`, re-exported here).  `build_resolver(name, **options)` imports the
factory registered as `name` and calls it with `options`; `resolver_names(family)` lists the
names, in registration order, that the commands offer as ``choices``.  The factories are
imported only when built, so this module imports no system and `vlgrasp --help` stays fast;
each system keeps its factory in its own folder.  Three families, by what a resolver observes:

* ``world`` (`Observation` of a world model): ``dcg`` the table-top referring DCG;
  ``dcg-upup`` DCG-UPUP-Away (option `memory_path`, learned symbols); ``neural`` a
  Language-Grasp `checkpoint`, its box mapped to the world object of highest IoU
  (`vlgrasp.langgrasp.resolver`) — `vlgrasp ground`, the simulator's `dcg` planner;
* ``episode`` (`vlgrasp.lgtap.loop.EpisodeObservation`): ``lgtap``, ``exhaustive``,
  ``exhaustive-ssp`` — `vlgrasp ground --episode`, the `lgtap` planner, the LG-TAP study;
* ``taught`` (`Observation` with RGB-D, words taught at run time): ``taught-dcg``,
  ``taught-appearance``, ``taught-neural``, each built with `memory_path` and `embedder`
  (and `dcg_base` / `checkpoint`) — `teaching.taught.build_taught_resolver(kind, ...)`; their
  kinds (dcg, appearance, neural) are the choices of `vlgrasp teach --resolver`.

Adding a resolver is one file and one line.  The file, in its system's folder (say
``vlgrasp/dcg/first.py``, a baseline that answers the world's first object)::

    def first_resolver(count: int = 1):
        def resolve(utterance, observation):
            ids = [o.id for o in observation.world.objects[:count]]
            return {"object_ids": ids, "kind": None, "confidence": 1.0 if ids else 0.0,
                    "action": "none", "ms": 0.0}
        return resolve

and its line in `RESOLVERS` below (or ``register_resolver("first", ...)`` from outside)::

    "first": ("vlgrasp.dcg.first:first_resolver", WORLD),

— then ``build_resolver("first", count=2)`` makes it, and ``vlgrasp ground --resolver first``
(the `world` family's choices), the simulator's ``dcg`` planner (``resolver="first"``) and
`resolver_names()` know it.

Unknown names and options a factory does not take are `ValueError`s listing what is known;
resolvers raise `ValueError` (with a message for people) on input they cannot read.
"""

from __future__ import annotations

import importlib
import inspect

from vlgrasp.core.grounding import Observation, Resolver, images_for_world

__all__ = ["EPISODE", "FAMILIES", "RESOLVERS", "TAUGHT", "TAUGHT_PREFIX", "WORLD",
           "Observation", "Resolver", "build_resolver", "images_for_world",
           "register_resolver", "resolver_names"]

WORLD, EPISODE, TAUGHT = "world", "episode", "taught"
FAMILIES = (WORLD, EPISODE, TAUGHT)
TAUGHT_PREFIX = "taught-"  # a taught resolver is `taught-<kind>`; `vlgrasp teach` takes <kind>

# name → ("module:factory", family); the order is the order commands list them in.
RESOLVERS: dict[str, tuple[str, str]] = {
    "dcg": ("vlgrasp.dcg.build:build_dcg_grounder", WORLD),
    "dcg-upup": ("vlgrasp.dcg.build:build_upup_grounder", WORLD),
    "neural": ("vlgrasp.langgrasp.resolver:neural_resolver", WORLD),
    "lgtap": ("vlgrasp.lgtap.loop:lgtap_resolver", EPISODE),
    "exhaustive": ("vlgrasp.lgtap.loop:exhaustive_resolver", EPISODE),
    "exhaustive-ssp": ("vlgrasp.lgtap.loop:exhaustive_ssp_resolver", EPISODE),
    "taught-dcg": ("vlgrasp.teaching.taught:taught_dcg_resolver", TAUGHT),
    "taught-appearance": ("vlgrasp.teaching.taught:taught_appearance_resolver", TAUGHT),
    "taught-neural": ("vlgrasp.teaching.taught:taught_neural_resolver", TAUGHT),
}


def register_resolver(name: str, target: str, family: str = WORLD,
                      replace: bool = False) -> None:
    """Register the factory at `target` (``"package.module:function"``, imported when built)
    as `name` of `family`; a name already taken is refused unless `replace`."""
    module, _, attr = target.partition(":")
    if not module or not attr:
        raise ValueError(f"resolver target {target!r} is not 'module:factory'")
    if family not in FAMILIES:
        raise ValueError(f"unknown resolver family {family!r}; expected one of "
                         f"{', '.join(FAMILIES)}")
    if name in RESOLVERS and not replace:
        raise ValueError(f"resolver {name!r} is already registered ({RESOLVERS[name][0]})")
    RESOLVERS[name] = (target, family)


def resolver_names(*families: str) -> tuple[str, ...]:
    """The registered names (of `families` only, when given), in registration order."""
    return tuple(n for n, (_, f) in RESOLVERS.items() if not families or f in families)


def build_resolver(name: str, **options) -> Resolver:
    """The resolver called `name`, made by its factory from `options`."""
    if name not in RESOLVERS:
        raise ValueError(f"unknown resolver {name!r}; expected one of "
                         f"{', '.join(resolver_names())}")
    target = RESOLVERS[name][0]
    module, _, attr = target.partition(":")
    factory = getattr(importlib.import_module(module), attr)
    try:
        inspect.signature(factory).bind(**options)
    except TypeError as e:  # an option it does not take, or one it needs and lacks
        raise ValueError(f"resolver {name!r}: {e} ({target})") from None
    return factory(**options)
