r"""The vehicle's motor lag seen from a controller: an estimate of the rotors' differential speeds (the
roll, pitch and yaw commands they actually carry), and the command that makes them follow faster.

The env's motors follow their command c through tau w' = c - w (``motor_tau`` spinning up,
``spin_down_tau`` spinning down; :mod:`quadhover_env.motor`). Under a command held over a control
period DT, w(k+1) = c + (w(k) - c) alpha with alpha = exp(-DT / tau). The mixer
(:mod:`baselines.mixer`) writes the rotor speeds as w = w_h + P v, v = (collective, roll, pitch, yaw);
P is invertible, so with one tau the lag acts on each component of v alone:

    m(k+1) = v + (m(k) - v) alpha,      m = P^-1 (w - w_h), the commands the rotors carry.

A controller knows what it sent (the applied, clipped rotor speeds), so it can run this recursion as
an estimate of m. Only the differential part (roll, pitch, yaw) is estimated: it is 0 at the start of
every episode, whether the motors start at rest (on the ground) or at hover (airborne), so the estimate
is right from the first step; the collective's start is unknown to the controller (rest or hover), and
a wrong guess there would starve or flood the take-off. The estimate's error decays as the motors do.
With different spin-up and spin-down constants the components do not separate exactly; the estimate
uses their mean (:func:`design_tau`). It knows nothing of an actuation delay (``Vehicle.delay_steps``
is not part of :class:`QuadParams`): with one it runs that many periods ahead of the motors.

Lag compensation (:func:`lead`): to make the differential speeds follow a wanted v_d as a lag of time
constant ``target`` (alpha_t = exp(-DT / target)), the command is

    v = m + (1 - alpha_t) / (1 - alpha) (v_d - m),

so that m(k+1) = v_d + (m(k) - v_d) alpha_t; the rotor speeds it gives are clipped to the motor range
like any command, and the estimate advances with what was applied (:func:`advance`), so it stays right
while the motors saturate. Motors already as fast as ``target`` get v_d unchanged.
"""

from __future__ import annotations

import math

import numpy as np

from quadhover_env.params import QuadParams
from quadhover_env.scenarios import DT

from .mixer import inverse_allocation

__all__ = ["has_lag", "design_tau", "decay", "carried_commands", "advance", "lead", "start_or_resume",
           "N_DIFFERENTIAL"]

N_DIFFERENTIAL = 3
"""Estimated components: roll, pitch, yaw (columns 1-3 of the mixer's commands)."""


def has_lag(params: QuadParams) -> bool:
    """Whether the vehicle's motors lag their command (``motor_tau`` or the spin-down constant > 0)."""
    return params.motor_tau > 0.0 or params.spin_down_tau > 0.0


def design_tau(params: QuadParams) -> float:
    """The one time constant of the linear motor model, s: the mean of the spin-up and spin-down constants."""
    return 0.5 * (params.motor_tau + params.spin_down_tau)


def decay(params: QuadParams, dt: float = DT) -> float:
    """exp(-dt / tau) of :func:`design_tau`: the share of a command step not yet reached after one period."""
    tau = design_tau(params)
    return math.exp(-dt / tau) if tau > 0.0 else 0.0


def carried_commands(speeds: np.ndarray, params: QuadParams) -> np.ndarray:
    """The roll, pitch and yaw commands (n, 3) that rotor speeds (n, 4) carry: rows 1-3 of P^-1 (w - w_h)."""
    return (np.asarray(speeds, dtype=np.float64) - params.hover_omega) @ inverse_allocation(params)[1:].T


def advance(estimate: np.ndarray, applied: np.ndarray, params: QuadParams, dt: float = DT) -> np.ndarray:
    """The differential commands (n, 3) the rotors carry one period after ``estimate``, under the applied
    (clipped) rotor speeds ``applied`` (n, 4), rad/s."""
    v = carried_commands(applied, params)
    return v + (estimate - v) * decay(params, dt)


def lead(wanted: np.ndarray, estimate: np.ndarray, params: QuadParams, target: float, dt: float = DT) -> np.ndarray:
    """The differential commands (n, 3) that take the rotors from ``estimate`` towards ``wanted`` as a lag of
    time constant ``target`` s; ``wanted`` itself if the motors are no slower than that."""
    alpha, alpha_t = decay(params, dt), math.exp(-dt / target)
    if alpha <= alpha_t:
        return np.asarray(wanted, dtype=np.float64)
    return estimate + (1.0 - alpha_t) / (1.0 - alpha) * (wanted - estimate)


def start_or_resume(state, episode_start, n: int) -> np.ndarray:
    """The (n, 3) estimate carried in ``state``, or 0 (equal rotors) where ``state`` is None or
    ``episode_start`` is set."""
    if state is None:
        return np.zeros((n, N_DIFFERENTIAL))
    estimate = np.array(state, dtype=np.float64).reshape(n, N_DIFFERENTIAL)
    if episode_start is not None:
        start = np.asarray(episode_start, dtype=bool).reshape(n)
        estimate = np.where(start[:, None], 0.0, estimate)
    return estimate
