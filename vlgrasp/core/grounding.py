"""The common resolver interface: `(utterance, observation) -> grounding dict`.

Evaluation, the `vlgrasp` command and the simulator take resolvers as callables (docs/design.md:
pass callables across boundaries).  A grounding dict has at least `object_ids`, `kind`,
`confidence`, `action` and `ms`.  A refusal — the sentence names what the observation does not
hold — has `object_ids` empty, `confident` false, a `confidence` below the resolver's threshold
and `refusal`: one sentence for people ("I do not see a banana here", "I do not know 'zorble'").

The types live here, below every system, so that each system can answer through them and
`vlgrasp.resolvers` (the registry of names) stays a leaf; `vlgrasp.resolvers` re-exports them.

Resolvers raise `ValueError` (with a message for people) on input they cannot read.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vlgrasp.core.world import World


@dataclass(frozen=True)
class Observation:
    """What a resolver sees: the world model, the RGB-D image when there is one, and the prior
    command (for corrections)."""

    world: World
    rgb: np.ndarray | None = None  # (H, W, 3) uint8
    depth: np.ndarray | None = None  # (H, W) float32 metres
    context: str | None = None


Resolver = Callable[[str, Observation], dict]


def images_for_world(world_path: str | Path) -> tuple[Path, Path]:
    """(rgb, depth) paths of a synthetic-dataset world: worlds/<stem>.json → images/<stem>.png,
    depth/<stem>.tiff next to it."""
    p = Path(world_path)
    root = p.parent.parent
    return root / "images" / f"{p.stem}.png", root / "depth" / f"{p.stem}.tiff"
