"""Scoring against `truth.json` (evaluation only; no resolver imports this module).

`track_to_truth` names the true object each track followed — the one whose true position is
within `MATCH_M` of the track's samples most often — so that a resolver's track ids can be
compared with an expression's answer ids.  `id_switches` counts, per true object and over the
frames, how often the track that follows it changes (LG-TAP's tracking failures); `coverage` is
the share of (object, frame) pairs that some track followed.
"""

from __future__ import annotations

from collections import Counter

import numpy as np

MATCH_M = 0.04
MATCH_Z = 0.05


def _truth_positions(truth: dict):
    """(ids, times (F,), positions (N, F, 3), types (N,))."""
    ids = [o["id"] for o in truth["objects"]]
    tracks = [np.asarray(o["track"], dtype=float) for o in truth["objects"]]
    types = np.asarray([o["type"] for o in truth["objects"]])
    return ids, tracks[0][:, 0], np.stack([t[:, 1:4] for t in tracks]), types


def _samples(world_objects):
    for o in world_objects:
        for t, x, y, z in o.extras.get("history", []):
            yield o.id, o.type, float(t), np.array([x, y, z])


def _nearest(truth_p, times, types, type_: str, t: float, p: np.ndarray):
    """(index of the true object of `type_` the sample lies on, frame index); a container and
    its contents share x, y, so only objects of the track's class compete."""
    f = int(np.argmin(np.abs(times - t)))
    d = np.linalg.norm(truth_p[:, f, :2] - p[:2], axis=1)
    d[types != type_] = np.inf
    d[np.abs(truth_p[:, f, 2] - p[2]) > MATCH_Z] = np.inf  # carried over a twin
    i = int(np.argmin(d))
    return (i, f) if d[i] < MATCH_M else (None, f)


def track_to_truth(world_objects, truth: dict) -> dict[str, str]:
    ids, times, pos, types = _truth_positions(truth)
    votes: dict[str, Counter] = {}
    for tid, type_, t, p in _samples(world_objects):
        i, _ = _nearest(pos, times, types, type_, t, p)
        if i is not None:
            votes.setdefault(tid, Counter())[ids[i]] += 1
    return {tid: c.most_common(1)[0][0] for tid, c in votes.items()}


def id_switches(world_objects, truth: dict) -> dict:
    """{"switches", "coverage", "objects"} of a tracked world against the truth."""
    ids, times, pos, types = _truth_positions(truth)
    follower: dict[tuple[int, int], str] = {}
    for tid, type_, t, p in _samples(world_objects):
        i, f = _nearest(pos, times, types, type_, t, p)
        if i is not None:
            follower.setdefault((i, f), tid)
    switches = 0
    for i in range(len(ids)):
        seq = [follower[(i, f)] for f in range(len(times)) if (i, f) in follower]
        switches += sum(a != b for a, b in zip(seq, seq[1:], strict=False))
    frames_seen = {f for (_, f) in follower}
    covered = len(follower) / max(1, len(ids) * len(frames_seen))
    return {"switches": switches, "coverage": round(covered, 4), "objects": len(ids)}


def answer_correct(object_ids, world_objects, truth: dict, answer) -> bool:
    """Do the resolver's track ids name exactly the expression's answer objects?"""
    mapping = track_to_truth(world_objects, truth)
    got = [mapping.get(i) for i in object_ids]
    return None not in got and sorted(got) == sorted(answer) and len(set(got)) == len(got)


def answer_from_output(out: dict, truth: dict, t: float) -> list:
    """The true ids of a resolver's answer: each answered object (type, position at the
    utterance time `t`) is the true object of its type within `MATCH_M` there (or None)."""
    ids, times, pos, types = _truth_positions(truth)
    got = []
    for o in out.get("objects", []):
        i, _ = _nearest(pos, times, types, o["type"], t, np.asarray(o["position"], float))
        got.append(ids[i] if i is not None else None)
    return got
