"""Action and observation layouts, the action-to-rotor-speed map, and the episode-end limits.

Action: four numbers in [-1, 1], one per rotor (rotor numbering of :mod:`quadhover_env.dynamics`),
mapped affinely onto the motor range [0, omega_max]:

    omega_i = (clip(a_i, -1, 1) + 1) / 2 * omega_max

With the paper's parameters omega_max = hover speed + 1000 rad/s = 1906.49 rad/s, so every single
output of the paper's fuzzy controllers (+-1000 rad/s about hover) is reachable and hover sits at
a = -0.0490. Sums beyond the range saturate at the motor limits, for every policy alike.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np


class O(IntEnum):  # noqa: E742  (O is the observation index, named and used like S in state.py)
    """Observation index."""

    EX = 0  # x - x_target, m (NED)
    EY = 1  # y - y_target, m
    EZ = 2  # z - z_target, m (NED: positive when below the target; the paper's eq 32 error)
    PHI = 3
    THETA = 4
    PSI = 5  # wrapped to [-pi, pi)
    VX = 6
    VY = 7
    VZ = 8
    P = 9
    Q = 10
    R = 11


N_OBS = len(O)
N_ACTION = 4

POSITION_LIMIT = 5.0
"""Episode ends ("out_of_bounds") when any position error exceeds this, m."""
VELOCITY_LIMIT = 20.0
"""... or any world velocity component exceeds this, m/s."""
RATE_LIMIT = 20.0
"""... or any body rate exceeds this, rad/s."""
TILT_LIMIT = 1.0
"""Episode ends ("tilt") when |roll| or |pitch| exceeds this, rad (57 deg)."""
IMPACT_SPEED_LIMIT = 1.0
"""Episode ends ("ground_impact") when the vehicle meets the ground faster than this, m/s."""

OBS_HIGH = np.array(
    [POSITION_LIMIT] * 3 + [np.pi] * 3 + [VELOCITY_LIMIT] * 3 + [RATE_LIMIT] * 3, dtype=np.float32
)
OBS_LOW = -OBS_HIGH

N_INTEGRAL = 3
"""Entries of the error integral (``error_integral=True``): the integrals of ``O.EX``, ``O.EY``, ``O.EZ``."""

INTEGRAL_LIMIT = 2.0
"""Each error-integral entry is clipped to +-this, m.s (anti-windup). 2 m.s holds the whole take-off of the
built-in scenarios (1 m of error decaying over ~2 s integrates to about 1 m.s) and, at the other end, a 1 cm
steady offset for 200 s: room for any integral a hover correction needs, while a vehicle stuck far from its
target (held on the ground, pushed by a steady wind) winds up no more than 2 s of a 1 m error."""


def observation_bounds(action_history: int = 0, error_integral: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) of the observation: the 12 of :class:`O`, then ``action_history`` past actions
    (4 each, in [-1, 1], newest first), then (``error_integral``) the 3 position-error integrals in
    +-:data:`INTEGRAL_LIMIT`."""
    high = np.concatenate([OBS_HIGH, np.ones(N_ACTION * action_history, dtype=np.float32),
                           np.full(N_INTEGRAL if error_integral else 0, INTEGRAL_LIMIT, dtype=np.float32)])
    return -high, high


TERMINATION_REASONS = ("", "tilt", "ground_impact", "out_of_bounds", "non_finite")
"""``info["termination"]`` by kernel code; code 0 (empty string) means the episode goes on.
``"non_finite"``: the state holds a NaN or an infinity (parameters that overflow, say); checked first."""


def action_to_omega(action, omega_max):
    """Affine action map (element-wise, no clipping): a in [-1, 1] -> omega in [0, omega_max] rad/s."""
    return 0.5 * (action + 1.0) * omega_max


def omega_to_action(omega, omega_max):
    """Inverse of :func:`action_to_omega`, clipped to the action box."""
    return np.clip(2.0 * np.asarray(omega, dtype=np.float64) / omega_max - 1.0, -1.0, 1.0)


def wrap_angle(angle):
    """Wrap to [-pi, pi)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi
