"""Stopping on the word: a commanded deceleration to rest within the Panda's joint limits.

On "stop" the arm must not jump to where it is measured (the commanded joints lead the
measured ones) nor keep its plan: from the commanded state (q0, v0) every joint decelerates
at a constant rate, all reaching zero velocity together at T = max_j |v0_j| / a_j, where
a_j = `STOP_DECEL_FRACTION` × the joint's acceleration limit — so no joint exceeds its
acceleration limit, and its speed only falls (it never exceeds the velocity it had).  The
target then stays at the reached position: the position motors hold it there.

`ACCEL_LIMIT` is the Franka Emika Panda's documented joint acceleration limit (the URDF
carries none); `stop_profile` is a pure function of the commanded state.
"""

from __future__ import annotations

import numpy as np

ACCEL_LIMIT = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s² (Franka datasheet)
STOP_DECEL_FRACTION = 0.5  # of the acceleration limit: a firm stop that does not jerk the load
HOLD_TIME = 1.0  # s the arm is held at rest after the stop, logged


def stop_duration(v0: np.ndarray, accel: np.ndarray) -> float:
    """Seconds to bring joint velocities `v0` (7,) to zero at most `accel` (7,) rad/s² each."""
    return float(np.max(np.abs(np.asarray(v0, float)) / np.asarray(accel, float)))


def stop_profile(q0: np.ndarray, v0: np.ndarray, dt: float,
                 accel: np.ndarray | None = None) -> np.ndarray:
    """Commanded joints (N, 7) at t = dt, 2·dt, … until rest: q0 + v0·t − ½·(v0 / T)·t²
    (every joint at a constant deceleration, the slowest-stopping one at its `accel`), the
    last row the rest position.  N ≥ 1 (the rest position itself when v0 is zero)."""
    accel = STOP_DECEL_FRACTION * ACCEL_LIMIT if accel is None else np.asarray(accel, float)
    q0, v0 = np.asarray(q0, float), np.asarray(v0, float)
    T = stop_duration(v0, accel)
    steps = max(1, int(np.ceil(T / dt)))
    t = np.minimum(np.arange(1, steps + 1) * dt, T)[:, None]  # (N, 1)
    decel = v0 / T if T > 0 else np.zeros_like(v0)
    return q0 + v0 * t - 0.5 * decel * t ** 2  # (N, 7)
