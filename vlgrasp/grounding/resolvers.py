"""The common resolver interface: `(utterance, observation) -> grounding dict`.

Evaluation, the `vlgrasp` command and the simulator take resolvers as callables (docs/design.md:
pass callables across boundaries).  A grounding dict has at least `object_ids`, `kind`,
`confidence`, `action` and `ms`; `build_resolver(name, ...)` makes one:

* ``dcg``       the table-top referring DCG;
* ``dcg-upup``  DCG-UPUP-Away, optionally with a memory file of learned symbols;
* ``neural``    a Language-Grasp checkpoint through `vlgrasp.inference.load_predictor`: its
  referring box is mapped to the world object whose box overlaps it most (IoU); its
  `confidence` is the model's own trust in the box (`vlgrasp.inference.confidence`).

Resolvers raise `ValueError` (with a message for people) on input they cannot read.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vlgrasp.geometry import box_iou, xywh_to_xyxy
from vlgrasp.grounding.dcg.scene import build_scene
from vlgrasp.world import World

RESOLVERS = ("dcg", "dcg-upup", "neural")


@dataclass(frozen=True)
class Observation:
    """What a resolver sees: the world model, the RGB-D image when there is one, and the prior
    command (for corrections)."""

    world: World
    rgb: np.ndarray | None = None  # (H, W, 3) uint8
    depth: np.ndarray | None = None  # (H, W) float32 metres
    context: str | None = None


Resolver = Callable[[str, Observation], dict]


def build_resolver(name: str, checkpoint: str | None = None, memory: str | None = None,
                   **kw) -> Resolver:
    """The resolver called `name` (one of `RESOLVERS`)."""
    if name == "dcg":
        from vlgrasp.grounding.dcg.build import build_dcg_grounder
        return build_dcg_grounder(**kw)
    if name == "dcg-upup":
        from vlgrasp.grounding.dcg.build import build_upup_grounder
        return build_upup_grounder(memory_path=memory, **kw)
    if name == "neural":
        if not checkpoint:
            raise ValueError("the neural resolver needs a model checkpoint (--checkpoint)")
        return neural_resolver(checkpoint)
    raise ValueError(f"unknown resolver {name!r}; expected one of {', '.join(RESOLVERS)}")


def neural_resolver(checkpoint: str) -> Resolver:
    """Answer from a checkpoint: predicted box → the world object of highest IoU."""
    try:
        from vlgrasp.inference.predictor import load_predictor
    except ImportError as e:
        raise ValueError(f"the neural resolver needs vlgrasp.inference.predictor ({e})") from None
    predictor = load_predictor(checkpoint)

    def resolve(utterance: str, observation: Observation) -> dict:
        if observation.rgb is None or observation.depth is None:
            raise ValueError("the neural resolver needs the observation's RGB and depth images")
        t0 = time.perf_counter()
        pred = predictor.predict(observation.rgb, observation.depth, utterance)
        out = box_to_object(observation.world, pred["box"])
        # The model's own trust in its box (not the box's overlap with the chosen object).
        out.update(confidence=pred["confidence"], confident=pred["confident"],
                   unknown_words=pred["unknown_words"])
        out["ms"] = round((time.perf_counter() - t0) * 1000.0, 3)
        return out

    return resolve


def box_to_object(world: World, box_xywh) -> dict:
    """The grounding of a referring box: the object whose bbox has the highest IoU with it."""
    boxed = [o for o in world.objects if o.bbox is not None]
    result = {"object_ids": [], "kind": None, "confidence": 0.0, "action": "none",
              "box": [float(v) for v in box_xywh], "iou": 0.0, "phrases": []}
    if not boxed:
        return result
    ious = box_iou(xywh_to_xyxy(np.asarray([box_xywh], dtype=float)),
                   xywh_to_xyxy(np.asarray([o.bbox for o in boxed], dtype=float)))[0]
    best = int(np.argmax(ious))
    if ious[best] <= 0.0:
        return result
    obj = boxed[best]
    result.update(object_ids=[obj.id], kind=build_scene(world).by_id[obj.id].kind,
                  confidence=round(float(ious[best]), 4), iou=round(float(ious[best]), 4))
    return result


def images_for_world(world_path: str | Path) -> tuple[Path, Path]:
    """(rgb, depth) paths of a synthetic-dataset world: worlds/<stem>.json → images/<stem>.png,
    depth/<stem>.tiff next to it."""
    p = Path(world_path)
    root = p.parent.parent
    return root / "images" / f"{p.stem}.png", root / "depth" / f"{p.stem}.tiff"
