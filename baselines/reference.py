"""The shaped altitude reference shared by the PID and the fuzzy cascade (two-degree-of-freedom control).

A set point is not stepped: the loop tracks a reference that starts at the altitude where the
episode begins and reaches the target along a critically damped second-order curve of bandwidth
w (it never overshoots). It is held as the offset d = h_target - r, with d(0) = e(0) (the initial
error) and d'' = -w^2 d - 2 w d', integrated by semi-implicit Euler (stable for w dt << 1).

The controllers' recurrent state is (N, 3): (integral of the tracking error, d, d').
"""

from __future__ import annotations

import numpy as np

__all__ = ["start_or_resume", "advance"]


def start_or_resume(state, episode_start, error: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(integral, d, d') for a batch: a new reference at ``error`` where ``state`` is None or
    ``episode_start`` is set, else the state carried over."""
    n = error.shape[0]
    if state is None:
        return np.zeros(n), error.astype(np.float64), np.zeros(n)
    memory = np.array(state, dtype=np.float64).reshape(n, 3)
    integral, d, d_rate = memory[:, 0], memory[:, 1], memory[:, 2]
    if episode_start is not None:
        start = np.asarray(episode_start, dtype=bool).reshape(n)
        integral = np.where(start, 0.0, integral)
        d = np.where(start, error, d)
        d_rate = np.where(start, 0.0, d_rate)
    return integral, d, d_rate


def advance(d: np.ndarray, d_rate: np.ndarray, w: float, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One step of the reference offset: (d, d', d'') after ``dt`` (d'' evaluated at the start)."""
    d_acc = -w * w * d - 2.0 * w * d_rate
    d_rate = d_rate + d_acc * dt
    return d + d_rate * dt, d_rate, d_acc
