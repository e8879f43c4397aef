"""Grasp planners: callables `(rgb, depth, text, camera) -> grasp`, and a registry by name.

A grasp is a mapping with keys `x`, `y` (px), `theta` (rad, anticlockwise in the image) and
`width` (px at the object's top depth), as `vlgrasp.langgrasp.predictor` predictors return
it; extra keys (`quality`) are kept in the trial log.  The trial runner knows only the callable.

The `oracle` is privileged: it answers from the trial's ground truth, which the runner hands it
through `set_truth(scene)` before each call (a planner without `set_truth` never sees it).
Other resolvers (the DCG planner) join with `@register("name")` on a factory taking keyword
arguments; `make_planner(name, **kwargs)` builds one.  Planners must be picklable so that
trials can run in worker processes.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from sim_grasp.robot.grasp_executor import rect_to_grasp
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.generate import points_world

Planner = Callable[[np.ndarray, np.ndarray, str, Camera], Any]
PLANNERS: dict[str, Callable[..., Planner]] = {}
CHECKPOINT_PLANNERS = ("neural", "dcg")  # the planners that take a `ckpt`


def register(name: str):
    """Class or factory decorator: `make_planner(name, **kwargs)` calls it with the kwargs."""
    def decorate(factory):
        if name in PLANNERS:
            raise ValueError(f"planner {name!r} is already registered")
        PLANNERS[name] = factory
        return factory
    return decorate


def make_planner(name: str, **kwargs) -> Planner:
    """The planner registered as `name`; `KeyError` listing the known names otherwise."""
    if name not in PLANNERS:
        raise KeyError(f"unknown planner {name!r}; known: {', '.join(sorted(PLANNERS))}")
    return PLANNERS[name](**kwargs)


@register("oracle")
class OraclePlanner:
    """The best-ranked ground-truth grasp of the referred object (an upper bound that tests
    the executor, not the language)."""

    def __init__(self):
        self._grasps: np.ndarray | None = None

    def set_truth(self, scene) -> None:
        """Receive the trial's `TrialScene` (its `grasps`: the referred object's rectangles)."""
        self._grasps = np.asarray(scene.grasps)

    def __call__(self, rgb, depth, text, camera):
        if self._grasps is None or len(self._grasps) == 0:
            raise RuntimeError("oracle planner called without ground truth")
        grasps, self._grasps = self._grasps, None  # one trial's truth serves one call
        return rect_to_grasp(grasps[0])


@register("random")
class RandomPlanner:
    """A grasp at a random pixel above the table, random angle and width.

    Its random stream is seeded by `seed` and the observation itself (a hash of the image and
    the text), so the answer does not depend on which trials ran before in the same process.
    """

    MIN_HEIGHT = 0.005  # m above the table: pixels on some object
    WIDTH_PX = (15.0, 70.0)

    def __init__(self, seed: int = 0):
        self.seed = int(seed)

    def __call__(self, rgb, depth, text, camera):
        digest = zlib.crc32(np.ascontiguousarray(rgb).tobytes() + str(text).encode())
        rng = np.random.default_rng([self.seed, digest])
        height = points_world(camera, depth)[..., 2]
        rows, cols = np.nonzero(np.isfinite(height) & (height > self.MIN_HEIGHT))
        if len(rows) == 0:
            rows, cols = np.indices(depth.shape).reshape(2, -1)
        k = int(rng.integers(len(rows)))
        return {"x": float(cols[k]), "y": float(rows[k]),
                "theta": float(rng.uniform(-np.pi / 2, np.pi / 2)),
                "width": float(rng.uniform(*self.WIDTH_PX)), "quality": 0.0}


@register("neural")
class NeuralPlanner:
    """A model checkpoint through `vlgrasp.inference.load_predictor(ckpt)`.

    The predictor is loaded on first use (or by `load()`), in whichever process calls it: the
    planner pickles as its checkpoint path only, so worker processes load their own copy.
    """

    def __init__(self, ckpt: str):
        self.ckpt = str(ckpt)
        self._predictor = None

    def load(self):
        """Load the predictor now (errors surface here, not in the first trial)."""
        if self._predictor is None:
            from vlgrasp.langgrasp.predictor import (
                load_predictor,  # the model side, imported lazily
            )

            self._predictor = load_predictor(self.ckpt)
        return self._predictor

    def __getstate__(self) -> dict:
        return {"ckpt": self.ckpt, "_predictor": None}

    def __call__(self, rgb, depth, text, camera):
        out = self.load().predict(rgb, depth, text)
        return {**out["grasp"], "box": out["box"], "confidence": out["confidence"]}


@register("dcg")
class DCGPlanner:
    """A symbolic resolver (`vlgrasp.resolvers`: dcg or dcg-upup) picks the object
    from the trial's world model; the grasp is the checkpoint's grasp decoder run on that
    object's box (`ckpt`), or, without a checkpoint, the object's best labelled grasp.

    The world model and segmentation come through `set_truth(scene)` (the DCG assumes a
    perceived world model, DCG-UPUP §2); the referred object is never read.  When the resolver
    answers a hypothetical object (a ``hyp:`` id, action ``explore``: dcg-upup, DCG-UPUP Fig. 7) the
    planner asks the scene for the view after an exploratory move — `scene.next_view()`, None
    when there is none — and resolves again there, at most `MAX_VIEWS` times.  Pickles as its
    arguments only.
    """

    MAX_VIEWS = 8

    def __init__(self, ckpt: str | None = None, resolver: str = "dcg"):
        self.ckpt = None if ckpt is None else str(ckpt)
        self.resolver_name = resolver
        self._resolver = self._predictor = self._scene = None

    def __getstate__(self) -> dict:
        return {"ckpt": self.ckpt, "resolver_name": self.resolver_name, "_resolver": None,
                "_predictor": None, "_scene": None}

    def set_truth(self, scene) -> None:
        self._scene = scene

    def load(self):
        """Load the grasp decoder's checkpoint now, when there is one (its errors surface
        here, once, not in every trial)."""
        if self.ckpt and self._predictor is None:
            from vlgrasp.langgrasp.predictor import load_predictor

            self._predictor = load_predictor(self.ckpt)
        return self._predictor

    def __call__(self, rgb, depth, text, camera):
        from vlgrasp.resolvers import Observation, build_resolver

        scene, self._scene = self._scene, None
        if scene is None:
            raise RuntimeError("dcg planner called without the trial's world model")
        if self._resolver is None:
            self._resolver = build_resolver(self.resolver_name)
        answer = self._resolver(text, Observation(scene.world, rgb, depth))
        for _ in range(self.MAX_VIEWS):
            if not _explores(answer):
                break
            view = scene.next_view() if callable(getattr(scene, "next_view", None)) else None
            if view is None:
                raise RuntimeError(f"the resolver asks to explore for "
                                   f"{answer['object_ids'] or answer.get('best_guess')} and "
                                   f"the scene has no further view")
            scene, rgb, depth, camera = view, view.rgb, view.depth, view.camera
            answer = self._resolver(text, Observation(scene.world, rgb, depth))
        if _explores(answer):
            raise RuntimeError(f"no view of {self.MAX_VIEWS} shows {answer['object_ids']}")
        if len(answer["object_ids"]) != 1:
            raise RuntimeError(f"the resolver names {answer['object_ids']} "
                               f"(confidence {answer['confidence']}): no single object")
        index = [o.id for o in scene.world.objects].index(answer["object_ids"][0])
        grasp = (self._decoder_grasp(rgb, depth, scene.world.objects[index].bbox)
                 if self.ckpt else self._labelled_grasp(scene, index, depth, camera))
        return {**grasp, "object_id": answer["object_ids"][0],
                "dcg_confidence": answer["confidence"]}

    @staticmethod
    def _labelled_grasp(scene, index: int, depth, camera) -> dict:
        from vlgrasp.data.synthetic.grasps import sample_grasps

        rects = scene.grasps if index == scene.target else sample_grasps(
            points_world(camera, depth), scene.labels, index, camera,
            np.random.default_rng(index)).positive
        if len(rects) == 0:
            raise RuntimeError(f"object {index} has no labelled grasp")
        return rect_to_grasp(rects[0])

    def _decoder_grasp(self, rgb, depth, bbox) -> dict:
        from vlgrasp.langgrasp.predictor import load_predictor

        if self._predictor is None:
            self._predictor = load_predictor(self.ckpt)
        grasps = self._predictor.grasps_in_box(rgb, depth, bbox)
        if not grasps:
            raise RuntimeError("the grasp decoder found no grasp in the object's box")
        return grasps[0]


def _explores(answer: dict) -> bool:
    """Whether a resolver's answer asks for another view (a hypothetical object)."""
    return answer.get("action") == "explore" or any(
        str(i).startswith("hyp:") for i in answer.get("object_ids", []))


@register("lgtap")
class LGTAPPlanner:
    """A temporal resolver (`vlgrasp.resolvers`: lgtap, exhaustive or exhaustive-ssp) grounds
    the command in the trial's episode history (`scene.episode`, handed over by
    `set_truth`); the answered track's last perceived position, projected into the trial's
    view, picks the segment there (`_segment_at`), and the
    grasp is that segment's best labelled grasp (as the dcg planner without a checkpoint).
    The referred object and `truth.json` are never read.  Pickles as its arguments only."""

    SNAP_M = 0.05  # m: farther than this from every segment, the answer is not in view

    def __init__(self, resolver: str = "lgtap"):
        self.resolver_name = resolver
        self._resolver = self._scene = None
        self._episodes: dict = {}

    def __getstate__(self) -> dict:
        return {"resolver_name": self.resolver_name, "_resolver": None, "_scene": None,
                "_episodes": {}}

    def set_truth(self, scene) -> None:
        self._scene = scene

    def __call__(self, rgb, depth, text, camera):
        from vlgrasp.data.synthetic.grasps import sample_grasps
        from vlgrasp.lgtap.episodes.reader import load_episode
        from vlgrasp.lgtap.loop import EpisodeObservation
        from vlgrasp.resolvers import build_resolver

        scene, self._scene = self._scene, None
        if scene is None or getattr(scene, "episode", None) is None:
            raise RuntimeError("the lgtap planner grounds in an episode: run the temporal "
                               "category (--category temporal --episode DIR)")
        if self._resolver is None:
            self._resolver = build_resolver(self.resolver_name)
        key = str(scene.episode)
        if key not in self._episodes:
            self._episodes = {key: load_episode(scene.episode)}  # one episode at a time
        answer = self._resolver(text, EpisodeObservation(self._episodes[key], scene.time))
        if len(answer["objects"]) != 1:
            raise RuntimeError(f"the resolver names {answer['object_ids']} "
                               f"(confidence {answer['confidence']}): no single object")
        cloud = points_world(camera, depth)
        index = self._segment_at(answer["objects"][0]["position"], scene.labels, cloud)
        rects = sample_grasps(cloud, scene.labels, index, camera,
                              np.random.default_rng(index)).positive
        if len(rects) == 0:
            raise RuntimeError(f"the segment under {answer['object_ids'][0]} has no "
                               "labelled grasp")
        return {**rect_to_grasp(rects[0]), "track_id": answer["object_ids"][0],
                "lgtap_confidence": answer["confidence"], "lgtap_ms": answer["ms"]["total"]}

    def _segment_at(self, p_world, labels: np.ndarray, cloud: np.ndarray) -> int:
        """The segment whose visible points' centroid is nearest `p_world` (within
        `SNAP_M`): the perceived track and the trial's view are both seen from above."""
        p = np.asarray(p_world, float)
        best, index = np.inf, -1
        for k in np.unique(labels[labels >= 0]):
            pts = cloud[(labels == k) & np.all(np.isfinite(cloud), axis=-1)]
            if len(pts):
                d = float(np.linalg.norm(pts.mean(axis=0) - p))
                best, index = (d, int(k)) if d < best else (best, index)
        if index < 0 or best > self.SNAP_M:
            raise RuntimeError(f"no object in the view within {self.SNAP_M * 100:.0f} cm of "
                               f"the answer at {list(p_world)}")
        return index
