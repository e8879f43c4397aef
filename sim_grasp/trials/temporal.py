"""The `temporal` trial category: grasp what was said about a dynamic episode's history.

A temporal trial takes one LG-TAP episode folder (written by `python -m vlgrasp.lgtap.episodes`)
and one of its referring expressions.  The trial world is the episode's *final* scene — the
same table, containers and objects, each where the recording's last frame left it — rebuilt
from the episode's arguments (`episode.json`: object count, duration, rate, seed) by
`vlgrasp.lgtap.episodes.recorder.final_scene`, and checked against the recording: every object
must lie within `MATCH_TOL_M` of its last recorded position, or the trial fails naming the
object (an episode written by another version of the recorder).  The observation is the
episode's own camera; the command is the expression's text (`text`, the training phrasing); the
referred object is the expression's answer.  Only expressions with exactly one answer are
trials (a grasp takes one object), numbered in the order of `expressions.json`.

Scene ids are ``temporal/<index>``; the episode folder comes with the run (`RunOptions.episode`).
The planner sees the scene's `episode` folder (the `lgtap` planner grounds the text in it);
the world's truth (`truth.json`) is read here, by the simulator, never by a resolver.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim_grasp.scenes.trial_scene import Category, TrialScene, UnknownSceneError
from vlgrasp.core.io import read_json
from vlgrasp.core.world import Camera
from vlgrasp.data.synthetic.generate import points_world, world_from_scene
from vlgrasp.data.synthetic.grasps import sample_grasps
from vlgrasp.lgtap.episodes.reader import EPISODE_SCHEMA
from vlgrasp.lgtap.episodes.recorder import final_scene
from vlgrasp.lgtap.episodes.table import EpisodeTable

TEMPORAL = "temporal"
CATEGORY = Category(5, "grasp the object LG-TAP grounds in a dynamic episode's history",
                    False, (2, 80), paper="(LG-TAP has no grasp trials)")
MATCH_TOL_M = 0.005  # m: the rebuilt scene against the recording's last frame


@dataclass
class TemporalScene(TrialScene):
    """A `TrialScene` of an episode's final scene; `episode` is the folder, `time` the
    utterance time (the episode's end)."""

    episode: Path | None = None
    time: float | None = None


def temporal_scene_id(index: int) -> str:
    return f"{TEMPORAL}/{index}"


def is_temporal(sid: str) -> bool:
    return str(sid).startswith(f"{TEMPORAL}/")


def parse_temporal_id(sid: str) -> int:
    """The expression index of ``temporal/<index>``; `UnknownSceneError` otherwise."""
    parts = str(sid).split("/")
    if len(parts) != 2 or parts[0] != TEMPORAL or not parts[1].isdigit():
        raise UnknownSceneError(f"scene id {sid!r} is not {TEMPORAL}/<index>")
    return int(parts[1])


def single_expressions(episode: str | Path) -> list[dict]:
    """The episode's expressions with exactly one answer, in file order (the trials)."""
    path = Path(episode) / "expressions.json"
    if not path.is_file():
        raise UnknownSceneError(f"{path}: missing (not an LG-TAP episode folder)")
    data = read_json(path)
    return [e for e in data.get("expressions", []) if len(e.get("answer", ())) == 1]


def _meta(episode: Path) -> dict:
    path = episode / "episode.json"
    if not path.is_file():
        raise UnknownSceneError(f"{path}: missing (not an episode folder)")
    meta = read_json(path)
    if not isinstance(meta, dict) or meta.get("schema") != EPISODE_SCHEMA:
        raise UnknownSceneError(f"{path}: not a {EPISODE_SCHEMA} episode")
    return meta


def _check_against_recording(table: EpisodeTable, items, truth_path: Path) -> None:
    truth = read_json(truth_path)
    last = {o["id"]: np.asarray(o["track"][-1][1:], float) for o in truth["objects"]}
    for it in items:
        p, _ = it.placed.pose(table.client)
        gap = float(np.linalg.norm(np.asarray(p) - last[it.id]))
        if gap > MATCH_TOL_M:
            raise UnknownSceneError(f"{truth_path}: {it.id} rebuilt {gap * 100:.1f} cm from "
                                    "its last recorded position (another recorder version?)")


def load_temporal_scene(table: EpisodeTable, sid: str, episode: str | Path | None
                        ) -> TemporalScene:
    """Rebuild `episode`'s final scene on `table` for trial `sid` (see the module)."""
    if episode is None:
        raise UnknownSceneError(f"scene {sid!r}: a temporal trial needs an episode folder")
    episode = Path(episode)
    index = parse_temporal_id(sid)
    meta = _meta(episode)
    expressions = single_expressions(episode)
    if index >= len(expressions):
        raise UnknownSceneError(f"scene {sid!r}: {episode} has {len(expressions)} "
                                "single-answer expressions")
    expression = expressions[index]
    items = final_scene(table, int(meta["objects"]), float(meta["duration"]),
                        float(meta["rate"]), int(meta["seed"]))
    _check_against_recording(table, items, episode / "truth.json")
    camera = Camera.from_dict(meta["camera"], str(episode / "episode.json"))
    rgb, depth, labels = table.render(camera)
    target = [it.id for it in items].index(expression["answer"][0])
    world = world_from_scene(table, camera, labels)
    grasps = sample_grasps(points_world(camera, depth), labels, target, camera,
                           np.random.default_rng(index)).positive
    return TemporalScene(sid, TEMPORAL, camera, rgb, depth, labels, world, target,
                         expression["text"],
                         grasps, [o.body for o in table.objects], None, episode, None)


def context_scene(ctx, sid: str, episode: str | Path | None) -> TemporalScene:
    """`load_temporal_scene` on a trial process's simulator: its table becomes an
    `EpisodeTable` (a `TableScene` that also builds containers) on the same client."""
    if not isinstance(ctx.table, EpisodeTable):
        ctx.table = EpisodeTable(ctx.engine.client)
    return load_temporal_scene(ctx.table, sid, episode)
