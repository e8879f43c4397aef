"""Taught names from appearance: which taught object, if any, a scene object looks like.

A scene object is embedded from its pixels (`AppearanceEmbedder`, inside its box) and compared
by cosine with every taught view; the best name is its name when the cosine reaches the
embedder's learnt `known_cosine`, otherwise the object is not known ("I do not know this").
The world's ``type`` is never read here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Scene:
    """What the session looks at: RGB (H, W, 3) uint8, depth (H, W) float32 m, the world."""

    rgb: np.ndarray
    depth: np.ndarray
    world: object  # vlgrasp.core.world.World

    def boxed(self):
        return [o for o in self.world.objects if o.bbox is not None]


def best_name(vector: np.ndarray, names: dict[str, dict]) -> tuple[str | None, float]:
    """(the taught name whose views are closest to `vector`, that cosine); (None, -1) when
    nothing is taught."""
    best, score = None, -1.0
    for name, entry in names.items():
        views = np.asarray(entry["views"], dtype=np.float32)
        if views.size == 0 or views.shape[1] != vector.shape[0]:
            continue
        s = float((views @ vector).max())
        if s > score:
            best, score = name, s
    return best, score


class Recogniser:
    """Embeds a scene's objects once and names them from the memory's taught views."""

    def __init__(self, embedder, names: dict[str, dict]):
        self.embedder, self.names = embedder, names
        self._cache: dict[int, dict[str, np.ndarray]] = {}

    def embeddings(self, scene: Scene) -> dict[str, np.ndarray]:
        """Object id → unit embedding, for every object of `scene` with a box."""
        key = id(scene)
        if key not in self._cache:
            objs = scene.boxed()
            vecs = self.embedder.embed(scene.rgb, scene.depth, [o.bbox for o in objs])
            self._cache = {key: {o.id: v for o, v in zip(objs, vecs, strict=True)}}
        return self._cache[key]

    def name_of(self, vector: np.ndarray) -> tuple[str | None, float]:
        name, score = best_name(vector, self.names)
        return (name if score >= self.embedder.known_cosine else None), score

    def names_in(self, scene: Scene) -> dict[str, str | None]:
        """Object id → its taught name or None."""
        return {oid: self.name_of(v)[0] for oid, v in self.embeddings(scene).items()}
