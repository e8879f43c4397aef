"""Grasp planners: callables `(rgb, depth, text, camera) -> grasp`, and a registry by name.

A grasp is a mapping with keys `x`, `y` (px), `theta` (rad, anticlockwise in the image) and
`width` (px at the object's top depth), as `vlgrasp.langgrasp.predictor` predictors return
it; extra keys (`quality`) are kept in the trial log.  The trial runner knows only the callable.

The `oracle` is privileged: it answers from the trial's ground truth, which the runner hands it
through `set_truth(scene)` before each call (a planner without `set_truth` never sees it).

With `clearance=True` (the default) the oracle, neural and DCG planners choose among candidates
— the referred object's labelled grasps, or the decoder's `top_k` peaks each at its angle and
turned by `choice.ANGLE_OFFSETS_DEG` and opened by `choice.WIDTH_SCALES` — by quality ×
clearance (`vlgrasp.data.grasp.clearance`: the hand's volumes swept down to the pose against the
robot's own depth view), and raise `NoClearGrasp` with a sentence when every candidate on the
referred object collides. The oracle's and the neural planner's `plan_clutter` (what clutter
removal calls, where any object will do) then move on to another object whose grasp is clear,
the highest first. `clearance=False` keeps the earlier choice (the best candidate, unchecked)
so that runs compare with and without the check.

Other resolvers (the DCG planner) join with `@register("name")` on a factory taking keyword
arguments; `make_planner(name, **kwargs)` builds one.  Planners must be picklable so that
trials can run in worker processes.
"""

from __future__ import annotations

import inspect
import zlib
from collections.abc import Callable
from typing import Any

import numpy as np

from sim_grasp.robot.grasp_executor import rect_to_grasp
from vlgrasp.core.world import Camera
from vlgrasp.data.grasp.choice import (
    blocked_sentence,
    choose,
    height_blobs,
    least_blocked,
    rows_from_dicts,
    with_angles,
    with_widths,
)
from vlgrasp.data.grasp.clearance import prepare_view
from vlgrasp.data.synthetic.generate import points_world

Planner = Callable[[np.ndarray, np.ndarray, str, Camera], Any]
PLANNERS: dict[str, Callable[..., Planner]] = {}
CHECKPOINT_PLANNERS = ("neural", "dcg")  # the planners that take a `ckpt`
CLEARANCE_PLANNERS = ("oracle", "neural", "dcg")  # the planners with a `clearance` switch
TOP_K = 10  # decoder peaks a planner weighs (each at five angles and three openings)
HEIGHT_BIN = 0.02  # m: clear grasps whose tool heights share a bin rank by score, higher bins first
RETRY_M = 0.02  # m: a clutter grasp after a failure keeps a finger's width from the failed one
# In clutter removal, when no object has a clear grasp: refuse (`NoClearGrasp`: the round ends;
# the default — the decoder's least blocked grasps mostly collide) or grasp the least blocked
# candidate anyway (a finger that grazes a light neighbour sometimes still lifts the object).
WHEN_BLOCKED = ("refuse", "least")


class NoClearGrasp(RuntimeError):
    """Every candidate on the object collides; the message is one sentence for people."""


class Refusal(RuntimeError):
    """The resolver refused the command (the package's convention: no `object_ids`, a
    `refusal` sentence for people); the message is that sentence, `confidence` the
    resolver's.  A trial outcome of its own (`refused`), not a planner's error."""

    def __init__(self, sentence: str, confidence: float | None = None):
        super().__init__(sentence)
        self.sentence, self.confidence = sentence, confidence


def clear_choice(rows: np.ndarray, depth: np.ndarray, camera: Camera, what: str,
                 view=None) -> dict:
    """The best clear grasp of candidate rows (N, 5) ``(x, y, θ, w, quality)`` px as a
    planner's grasp mapping (with its `clearance_mm` and how many `candidates` were weighed);
    `NoClearGrasp` naming `what` when none is clear.  ``view``: `prepare_view`'s, if made."""
    view = view if view is not None else prepare_view(depth, camera.K_array(),
                                                      camera.T_array())
    picked = choose(view, rows)
    if picked.index is None:
        raise NoClearGrasp(blocked_sentence(picked.clearance, what))
    return _grasp_of(rows[picked.index], picked.clearance.clearance_mm[picked.index], len(rows))


def highest_clear(rows: np.ndarray, depth: np.ndarray, camera: Camera, view=None) -> dict:
    """Of candidate rows (N, 5) anywhere in the scene, the best clear one on the highest
    objects (tool heights binned by `HEIGHT_BIN`, then quality × clearance): the top of a pile
    first.  `NoClearGrasp` when none is clear."""
    view = view if view is not None else prepare_view(depth, camera.K_array(),
                                                      camera.T_array())
    picked = choose(view, rows)
    if picked.index is None:
        raise NoClearGrasp(blocked_sentence(picked.clearance, "any object"))
    c = picked.clearance
    clear = np.flatnonzero(~c.collides)
    level = np.floor(c.z_tool[clear] / HEIGHT_BIN)
    k = clear[np.lexsort((-picked.score[clear], -level))[0]]
    return _grasp_of(rows[k], c.clearance_mm[k], len(rows))


def least_blocked_choice(rows: np.ndarray, view, why: str) -> tuple[dict, int]:
    """When no candidate of rows (N, 5) is clear: (the grasp mapping of the one that collides
    least, carrying ``blocked`` = `why`; its row); `NoClearGrasp(why)` when none has a pose."""
    picked = choose(view, rows)
    try:
        k = least_blocked(picked, rows)
    except ValueError:
        raise NoClearGrasp(why) from None
    grasp = _grasp_of(rows[k], picked.clearance.clearance_mm[k], len(rows))
    return {**grasp, "blocked": why}, k


def _check_when_blocked(value: str) -> str:
    if value not in WHEN_BLOCKED:
        raise ValueError(f"when_blocked must be one of {', '.join(WHEN_BLOCKED)}, got {value!r}")
    return value


def _variants(rows: np.ndarray) -> np.ndarray:
    """The decoder's grasps (N, 5) at five angles and three openings each (`choice`)."""
    return with_widths(with_angles(rows))


def away_from(rows: np.ndarray, failed: list[dict], depth: np.ndarray, camera: Camera
              ) -> np.ndarray:
    """The candidate rows (N, 5) px whose centres lie at least `RETRY_M` (at the depth seen
    under each failed grasp, through the camera's focal length) from every grasp of `failed`
    ({x, y, ...} px), in their order."""
    rows = np.asarray(rows, np.float64).reshape(-1, 5)
    fx = float(camera.K_array()[0, 0])
    keep = np.ones(len(rows), dtype=bool)
    for g in failed:
        col = int(np.clip(round(g["x"]), 0, depth.shape[1] - 1))
        row = int(np.clip(round(g["y"]), 0, depth.shape[0] - 1))
        z = float(depth[row, col])
        radius = RETRY_M * fx / z if np.isfinite(z) and z > 0 else 0.0  # px
        keep &= np.hypot(rows[:, 0] - g["x"], rows[:, 1] - g["y"]) >= radius
    return rows[keep]


def _grasp_of(row, clearance_mm: float, candidates: int) -> dict:
    x, y, theta, w, q = (float(v) for v in row)
    return {"x": x, "y": y, "theta": theta, "width": w, "quality": q,
            "clearance_mm": round(float(clearance_mm), 1), "candidates": int(candidates)}


def _ranked_rects(rects) -> np.ndarray:
    """Labelled rectangles (M, 5), best first → candidate rows (M, 5) whose quality falls
    from 1 to 1/2 with the rank (the label order still counts, clearance can overrule it)."""
    r = np.asarray(rects, np.float64).reshape(-1, 5)
    q = 1.0 - 0.5 * np.arange(len(r)) / max(len(r), 1)
    return np.column_stack([r[:, :4], q])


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
    the executor, not the language); with `clearance`, the best clear one of its labels."""

    def __init__(self, clearance: bool = True, when_blocked: str = "refuse"):
        self.clearance = bool(clearance)
        self.when_blocked = _check_when_blocked(when_blocked)
        self._scene = None

    def set_truth(self, scene) -> None:
        """Receive the trial's `TrialScene` (its `grasps`: the referred object's rectangles;
        a clutter view also lists `objects`, the highest first)."""
        self._scene = scene

    def _take(self):
        scene, self._scene = self._scene, None  # one trial's truth serves one call
        if scene is None or len(np.asarray(scene.grasps)) == 0:
            raise RuntimeError("oracle planner called without ground truth")
        return scene

    def __call__(self, rgb, depth, text, camera):
        scene = self._take()
        if not self.clearance:
            return rect_to_grasp(np.asarray(scene.grasps)[0])
        return clear_choice(_ranked_rects(scene.grasps), depth, camera, "the referred object")

    def plan_clutter(self, rgb, depth, text, camera):
        """Clutter removal: the view's objects in its order (the highest first, rotated past
        the failures in a row), the first whose labels hold a clear grasp; when none has one,
        as `when_blocked` says.  A view in which no object has a labelled grasp (what is left
        lies where the label sampler finds none) leaves the oracle nothing to execute, with
        or without the check: `NoClearGrasp`, which ends the round, not an attempt."""
        if self._scene is not None and len(np.asarray(self._scene.grasps)) == 0:
            self._scene = None
            raise NoClearGrasp("No object in view has a labelled grasp for the oracle.")
        scene = self._take()
        if not self.clearance:
            return rect_to_grasp(np.asarray(scene.grasps)[0])
        view = prepare_view(depth, camera.K_array(), camera.T_array())
        why, objects = [], getattr(scene, "objects", [(scene.target, scene.grasps)])
        for index, rects in objects:
            try:
                grasp = clear_choice(_ranked_rects(rects), depth, camera, f"object {index}",
                                     view)
            except NoClearGrasp as e:
                why.append(str(e))
                continue
            return {**grasp, "object": int(index), "passed_over": len(why)}
        sentence = (f"No object has a clear grasp ({len(why)} tried); "
                    + (why[0] if why else ""))
        if self.when_blocked == "refuse":
            raise NoClearGrasp(sentence)
        rows = np.concatenate([_ranked_rects(r) for _, r in objects])
        owner = np.concatenate([[i] * len(r) for i, r in objects])
        grasp, k = least_blocked_choice(rows, view, sentence)
        return {**grasp, "object": int(owner[k]), "passed_over": len(why)}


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
    """A model checkpoint through `vlgrasp.inference.load_predictor(ckpt)`: the grounded box
    decides the object, the decoder's `top_k` grasps in it (at five angles each) are the
    candidates (module docstring).

    The predictor is loaded on first use (or by `load()`), in whichever process calls it: the
    planner pickles as its arguments only, so worker processes load their own copy.
    """

    def __init__(self, ckpt: str, clearance: bool = True, top_k: int = TOP_K,
                 when_blocked: str = "refuse"):
        self.ckpt = str(ckpt)
        self.clearance = bool(clearance)
        self.when_blocked = _check_when_blocked(when_blocked)
        self.top_k = int(top_k)
        if self.top_k < 1:
            raise ValueError(f"neural planner: top_k must be at least 1, got {top_k}")
        self._predictor = None
        self._failed: list[dict] = []

    def set_failed(self, grasps: list[dict]) -> None:
        """Clutter removal: the grasps {x, y, ...} px that failed in a row just before this
        one.  The model answers the same view the same way, so with the clearance check the
        next clutter grasp keeps `RETRY_M` away from each (as the oracle moves to its next
        object); unchecked, it repeats (the earlier planner)."""
        self._failed = list(grasps)

    def load(self):
        """Load the predictor now (errors surface here, not in the first trial)."""
        if self._predictor is None:
            from vlgrasp.langgrasp.predictor import (
                load_predictor,  # the model side, imported lazily
            )

            self._predictor = _with_peaks(load_predictor(self.ckpt), self.top_k)
        return self._predictor

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_predictor": None}

    def _answer(self, rgb, depth, text) -> dict:
        predictor = self.load()
        if "top_n" in inspect.signature(predictor.predict).parameters:
            return predictor.predict(rgb, depth, text, top_n=self.top_k)
        return predictor.predict(rgb, depth, text)

    def __call__(self, rgb, depth, text, camera):
        return self._plan(rgb, depth, text, camera, any_object=False)

    def plan_clutter(self, rgb, depth, text, camera):
        """Clutter removal: the referred object's best clear grasp or, when all its grasps
        collide, the decoder's grasps in every raised region of the depth (`height_blobs`),
        the best clear one on the highest objects; when none is clear, as `when_blocked`
        says."""
        return self._plan(rgb, depth, text, camera, any_object=True)

    def _plan(self, rgb, depth, text, camera, any_object: bool) -> dict:
        out = self._answer(rgb, depth, text)
        extras = {"box": out["box"], "confidence": out["confidence"]}
        if not self.clearance:  # the earlier planner: its best grasp, unchecked
            return {**out["grasp"], **extras}
        failed = self._failed if any_object else []
        rows = _variants(away_from(rows_from_dicts(out.get("grasps") or [out["grasp"]]),
                                   failed, depth, camera))
        view = prepare_view(depth, camera.K_array(), camera.T_array())
        try:
            return {**clear_choice(rows, depth, camera, "the referred object", view), **extras}
        except NoClearGrasp as blocked:
            if not any_object:
                raise
            found = [away_from(rows_from_dicts(self.load().grasps_in_box(rgb, depth, box,
                                                                         self.top_k)),
                               failed, depth, camera)
                     for box, _ in height_blobs(view)]
            others = np.concatenate([rows, *(_variants(f) for f in found)])
            try:
                grasp = highest_clear(others, depth, camera, view)
            except NoClearGrasp as nowhere:
                if self.when_blocked == "refuse":
                    raise
                grasp, _ = least_blocked_choice(others, view, str(nowhere))
            return {**grasp, **extras, "moved_on": str(blocked)}


def _with_peaks(predictor, top_k: int):
    """The predictor with its grasp post-processor keeping at least `top_k` peaks (it keeps
    `GraspPostProcessor.top_n`, 5 by default)."""
    post = getattr(getattr(predictor, "module", None), "grasp_post", None)
    if post is not None and getattr(post, "top_n", top_k) < top_k:
        post.top_n = top_k
    return predictor


@register("dcg")
class DCGPlanner:
    """A symbolic resolver (`vlgrasp.resolvers`: dcg or dcg-upup) picks the object
    from the trial's world model; the grasp is the checkpoint's grasp decoder run on that
    object's box (`ckpt`), or, without a checkpoint, the object's best labelled grasp.

    The world model and segmentation come through `set_truth(scene)` (the DCG assumes a
    perceived world model, DCG-UPUP §2); the referred object is never read.  With `clearance`
    the candidates (the decoder's `top_k` grasps at five angles, or the object's labels) are
    weighed by quality × clearance (module docstring).  A resolver's refusal raises
    `Refusal` with its sentence; every candidate colliding, `NoClearGrasp`.  When the resolver
    answers a hypothetical object (a ``hyp:`` id, action ``explore``: dcg-upup, DCG-UPUP Fig. 7) the
    planner asks the scene for the view after an exploratory move — `scene.next_view()`, None
    when there is none — and resolves again there, at most `MAX_VIEWS` times.  Pickles as its
    arguments only.
    """

    MAX_VIEWS = 8

    def __init__(self, ckpt: str | None = None, resolver: str = "dcg", clearance: bool = True,
                 top_k: int = TOP_K):
        self.ckpt = None if ckpt is None else str(ckpt)
        self.resolver_name = resolver
        self.clearance = bool(clearance)
        self.top_k = int(top_k)
        self._resolver = self._predictor = self._scene = None

    def __getstate__(self) -> dict:
        return {**self.__dict__, "_resolver": None, "_predictor": None, "_scene": None}

    def set_truth(self, scene) -> None:
        self._scene = scene

    def load(self):
        """Load the grasp decoder's checkpoint now, when there is one (its errors surface
        here, once, not in every trial)."""
        if self.ckpt and self._predictor is None:
            from vlgrasp.langgrasp.predictor import load_predictor

            self._predictor = _with_peaks(load_predictor(self.ckpt), self.top_k)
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
        if not answer["object_ids"] and answer.get("refusal"):
            raise Refusal(answer["refusal"], answer.get("confidence"))
        if len(answer["object_ids"]) != 1:
            raise RuntimeError(f"the resolver names {answer['object_ids']} "
                               f"(confidence {answer['confidence']}): no single object")
        object_id = answer["object_ids"][0]
        index = [o.id for o in scene.world.objects].index(object_id)
        rows = (self._decoder_rows(rgb, depth, scene.world.objects[index].bbox)
                if self.ckpt else self._labelled_rows(scene, index, depth, camera))
        if self.clearance:
            grasp = clear_choice(rows, depth, camera, f"{object_id}")
        else:
            grasp = dict(zip(("x", "y", "theta", "width", "quality"),
                             (float(v) for v in rows[0]), strict=True))
        return {**grasp, "object_id": object_id, "dcg_confidence": answer["confidence"]}

    @staticmethod
    def _labelled_rows(scene, index: int, depth, camera) -> np.ndarray:
        from vlgrasp.data.synthetic.grasps import sample_grasps

        rects = scene.grasps if index == scene.target else sample_grasps(
            points_world(camera, depth), scene.labels, index, camera,
            np.random.default_rng(index)).positive
        if len(rects) == 0:
            raise RuntimeError(f"object {index} has no labelled grasp")
        return _ranked_rects(rects)

    def _decoder_rows(self, rgb, depth, bbox) -> np.ndarray:
        grasps = self.load().grasps_in_box(rgb, depth, bbox,
                                           self.top_k if self.clearance else 1)
        if not grasps:
            raise RuntimeError("the grasp decoder found no grasp in the object's box")
        rows = rows_from_dicts(grasps)
        return _variants(rows) if self.clearance else rows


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
