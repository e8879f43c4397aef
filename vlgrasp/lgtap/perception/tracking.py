"""Multi-object tracking: Hungarian assignment and a constant-velocity Kalman filter per track.

Each frame's 3-D observations are assigned to the tracks' predicted positions by
`scipy.optimize.linear_sum_assignment` on the Euclidean distance to the prediction or to the
last sample, whichever is nearer (plus `TYPE_PENALTY` when the class differs from the track's,
which absorbs the detector's rare confusions; a different colour is never the same object),
gated at `GATE` metres plus `MAX_SPEED` times the time since the track was last seen (0.22 m
at 2 Hz).  The filter is a few lines of numpy rather than filterpy: the model is one fixed
6-state constant-velocity system, and numpy keeps the time step signed, which lets LG-TAP
track *backwards* from the utterance — each extension of its window continues the same tracks
into the past without reprocessing a frame.

Track birth: an unassigned observation starts a tentative track, confirmed after
`CONFIRM_HITS` consecutive hits (one-frame false positives never become objects).  Death: a
confirmed track missed `MAX_MISSES` frames in a row is closed — it keeps its history but takes
no more observations.  `world(t)` turns the confirmed tracks into a `vlgrasp.world/1` world
whose objects carry their state history in `history` ([[t, x, y, z], ...], ascending).
"""

from __future__ import annotations

import functools
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize

from vlgrasp.core.world import Camera, World, WorldObject
from vlgrasp.lgtap.perception.lifting import Observation3D

GATE = 0.07  # m, plus MAX_SPEED per second since the track was last seen
MAX_SPEED = 0.3  # m/s: a hand carries an object at ~0.25 m/s
TYPE_PENALTY = 0.08  # m added when the class differs
LAST_SEEN_CAP = 0.1  # m
CONFIRM_HITS = 2
MAX_MISSES = 10
MEAS_SIGMA = 0.012  # m, the depth centroid's noise (box jitter, occluding hands)
ACCEL_SIGMA = 1.0  # m/s², how abruptly a hand starts and stops


@dataclass
class Track:
    """One tracked object: Kalman state, class votes and sampled history."""

    id: int
    x: np.ndarray  # (6,) position, velocity (world)
    P: np.ndarray  # (6, 6)
    t: float
    types: Counter = field(default_factory=Counter)
    colors: Counter = field(default_factory=Counter)
    extents: list = field(default_factory=list)
    samples: list = field(default_factory=list)  # [(t, p_world (3,))]
    hits: int = 1
    misses: int = 0
    confirmed: bool = False
    closed: bool = False
    bbox: tuple | None = None
    bbox_t: float = -np.inf

    @property
    def type(self) -> str:
        return self.types.most_common(1)[0][0]

    @property
    def color(self) -> str | None:
        return self.colors.most_common(1)[0][0]


@functools.lru_cache(maxsize=64)
def _model(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, Q) of the constant-velocity model over `dt` (cached: frames share one period)."""
    F = np.eye(6)
    F[:3, 3:] = dt * np.eye(3)
    a = abs(dt)
    q = ACCEL_SIGMA ** 2
    Q = np.zeros((6, 6))
    Q[:3, :3] = (a ** 4 / 4) * q * np.eye(3)
    Q[:3, 3:] = Q[3:, :3] = (a ** 3 / 2) * q * np.eye(3)
    Q[3:, 3:] = (a ** 2) * q * np.eye(3)
    return F, Q


def predict(x: np.ndarray, P: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Constant-velocity prediction over a signed `dt` (s)."""
    F, Q = _model(round(float(dt), 6))
    return F @ x, F @ P @ F.T + Q


def update(x: np.ndarray, P: np.ndarray, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Kalman update with a position measurement `z` (3,)."""
    H = np.hstack([np.eye(3), np.zeros((3, 3))])
    S = H @ P @ H.T + (MEAS_SIGMA ** 2) * np.eye(3)
    K = P @ H.T @ np.linalg.inv(S)
    x = x + K @ (z - H @ x)
    P = (np.eye(6) - K @ H) @ P
    return x, P


class Tracker:
    """Tracks through a sequence of frames, in either time direction (see the module)."""

    def __init__(self, gate: float = GATE, confirm_hits: int = CONFIRM_HITS,
                 max_misses: int = MAX_MISSES):
        self.gate = gate
        self.confirm_hits = confirm_hits
        self.max_misses = max_misses
        self.tracks: list[Track] = []
        self._next = 0
        self.frames = 0

    def step(self, t: float, observations: list[Observation3D]) -> None:
        """Assign one frame's observations at time `t` and update the tracks."""
        self.frames += 1
        live = [k for k in self.tracks if not k.closed]
        preds = [predict(k.x, k.P, t - k.t) for k in live]
        assigned_tracks, assigned_obs = set(), set()
        if live and observations:
            cost = self._cost(live, preds, observations)
            gates = [self.gate + MAX_SPEED * abs(t - k.t) for k in live]
            rows, cols = scipy.optimize.linear_sum_assignment(cost)
            for i, j in zip(rows, cols, strict=True):
                if cost[i, j] > gates[i]:
                    continue
                k, (xp, Pp) = live[i], preds[i]
                k.x, k.P = update(xp, Pp, observations[j].p_world)
                self._record(k, t, observations[j])
                k.hits += 1
                k.misses = 0
                k.confirmed = k.confirmed or k.hits >= self.confirm_hits
                assigned_tracks.add(i)
                assigned_obs.add(j)
        for i, k in enumerate(live):
            if i in assigned_tracks:
                continue
            k.misses += 1
            if not k.confirmed:
                k.closed = True  # a tentative track missed: a false positive
            elif k.misses > self.max_misses:
                k.closed = True
        for j, o in enumerate(observations):
            if j not in assigned_obs:
                self._birth(t, o)
        self.tracks = [k for k in self.tracks if k.confirmed or not k.closed]

    @staticmethod
    def _cost(live, preds, observations) -> np.ndarray:
        """(tracks, observations) assignment cost: distance to the prediction or to where
        the track was last seen, whichever is nearer (a noisy velocity must not carry a
        resting object's gate away from it), + the class penalty; other colours 1e6."""
        obs = np.stack([o.p_world for o in observations])  # (M, 3)
        pred = np.stack([xp[:3] for xp, _ in preds])  # (N, 3)
        last = np.stack([k.samples[-1][1] for k in live])  # (N, 3)
        # Where it was last seen costs the predicted step on top (capped): a moving track
        # keeps its prediction when another object passes its last place (crossings).
        step = np.minimum(np.linalg.norm(pred - last, axis=1), LAST_SEEN_CAP)[:, None]
        d = np.minimum(np.linalg.norm(pred[:, None] - obs[None], axis=2),
                       np.linalg.norm(last[:, None] - obs[None], axis=2) + step)
        types = np.asarray([k.type for k in live])[:, None]
        colors = np.asarray([str(k.color) for k in live])[:, None]
        d = d + TYPE_PENALTY * (types != np.asarray([o.type for o in observations])[None])
        d[colors != np.asarray([str(o.color) for o in observations])[None]] = 1e6
        return d

    def _record(self, k: Track, t: float, o: Observation3D) -> None:
        k.t = t
        k.types[o.type] += 1
        k.colors[o.color] += 1
        k.extents.append(o.extent)
        k.samples.append((t, k.x[:3].copy()))
        if t >= k.bbox_t:  # the box of the latest sample (tracking may run backwards)
            k.bbox, k.bbox_t = o.bbox, t

    def _birth(self, t: float, o: Observation3D) -> None:
        x = np.concatenate([o.p_world, np.zeros(3)])
        P = np.diag([MEAS_SIGMA ** 2] * 3 + [0.5 ** 2] * 3)
        k = Track(self._next, x, P, t)
        self._next += 1
        self._record(k, t, o)
        k.confirmed = self.confirm_hits <= 1
        self.tracks.append(k)

    def confirmed(self) -> list[Track]:
        return [k for k in self.tracks if k.confirmed]

    def world(self, time: float, camera: Camera | None) -> World:
        """The confirmed tracks as a `vlgrasp.world/1` world at `time` (see the module)."""
        objects = []
        for k in sorted(self.confirmed(), key=lambda k: k.id):
            samples = sorted(k.samples, key=lambda s: s[0])
            hist = [[round(t, 3), *(round(float(v), 4) for v in p)] for t, p in samples]
            ext = np.median(np.asarray(k.extents), axis=0)
            objects.append(WorldObject(
                id=f"trk{k.id}", type=k.type, color=k.color, size=None,
                position=hist[-1][1:], orientation=None,
                extent=[round(float(v), 4) for v in ext],
                bbox=[float(v) for v in k.bbox] if k.bbox is not None else None,
                extras={"history": hist}))
        return World(time=time, camera=camera, robot_base=[0.0, 0.0, 0.0], objects=objects)
