r"""Rotor mixer: collective and differential rotor-speed commands -> four rotor speeds -> env action.

The controllers output rotor-speed changes in rad/s about the hover speed ``w_h``: a collective
``u_T`` (positive = more thrust) and differential roll, pitch and yaw commands (positive = positive
body torque tau_x, tau_y, tau_z). The allocation is derived from the vehicle's layout, not written
by hand: with A = :func:`quadhover_env.dynamics.mixer_matrix` ((T, tau_x, tau_y, tau_z) = A
(w1^2, ..., w4^2)), command j moves rotor i by ``u_j * P[i, j]``, where column j of P is row j of
A scaled to a largest entry of 1 (:func:`allocation`). Each rotor moves with the sign of its lever
on that axis, and only the rotors that have one move:

    layout "+" (rotor 1 left, 2 rear, 3 right, 4 front)    layout "x" (1 rear-left, 2 rear-right,
                                                            3 front-right, 4 front-left)
    w1 = w_h + u_T + u_roll           + u_yaw              w1 = w_h + u_T + u_roll - u_pitch + u_yaw
    w2 = w_h + u_T          - u_pitch - u_yaw              w2 = w_h + u_T - u_roll - u_pitch - u_yaw
    w3 = w_h + u_T - u_roll           + u_yaw              w3 = w_h + u_T - u_roll + u_pitch + u_yaw
    w4 = w_h + u_T          + u_pitch - u_yaw              w4 = w_h + u_T + u_roll + u_pitch - u_yaw

The rows of A are orthogonal in both layouts, so P is A's inverse up to a scale per column: a
command gives its own wrench component and, to first order about hover, no other. That first-order
gain (:func:`command_gains`, the diagonal of 2 w_h A P) is, with c = d / sqrt(2) the x layout's
lever per body axis,

    "+":  dT = 8 b w_h u_T,  tau_x = 4 d b w_h u_roll,  tau_y = 4 d b w_h u_pitch,  tau_z = 8 k w_h u_yaw
    "x":  dT = 8 b w_h u_T,  tau_x = 8 c b w_h u_roll,  tau_y = 8 c b w_h u_pitch,  tau_z = 8 k w_h u_yaw

(the + layout's torques are eqs (7)-(9) linearised; an x-layout roll or pitch command moves all four
rotors, so it gives sqrt(2) times the torque of a + vehicle with the same arm d). Controllers that
design in torques (PID, LQR) divide by these gains, so they allocate exactly on either layout; the
paper's fuzzy controllers keep their rotor-speed outputs, which the layout's P spreads over its rotors.

Because the commands add rotor *speeds* while A acts on squared speeds, a command alone also gives
second-order terms: on "+" a roll or pitch command a yaw torque ``+-2 k u^2`` and extra thrust
``2 b u^2``; on "x" a roll or pitch command extra thrust ``4 b u^2`` and no yaw torque. A collective
or yaw command alone gives no roll or pitch torque on either layout.
The speeds are converted to the env action with :func:`quadhover_env.spaces.omega_to_action`,
which clips to [-1, 1], i.e. to the motor limits [0, omega_max]. Everything broadcasts over any
batch shape.
"""

from __future__ import annotations

import functools

import numpy as np

from quadhover_env.dynamics import mixer_matrix
from quadhover_env.params import QuadParams
from quadhover_env.spaces import omega_to_action

__all__ = ["COMMANDS", "allocation", "inverse_allocation", "command_gains", "mix", "mix_to_action"]

COMMANDS = ("collective", "roll", "pitch", "yaw")
"""The mixer's command columns, in order (the rows of :func:`quadhover_env.dynamics.mixer_matrix`: T, tau_x,
tau_y, tau_z)."""


@functools.lru_cache(maxsize=64)
def allocation(params: QuadParams) -> np.ndarray:
    """P (4 x 4): the rotor-speed change of each rotor (rows 1-4) per unit command (columns :data:`COMMANDS`).

    Column j is row j of :func:`~quadhover_env.dynamics.mixer_matrix` divided by its largest
    magnitude: entries +1, -1 or 0 (``+`` layout: the paper's table; ``x``: every rotor +-1).
    Computed once per vehicle (read-only).
    """
    a = mixer_matrix(params)
    p = (a / np.abs(a).max(axis=1, keepdims=True)).T + 0.0  # + 0.0: zeros without a sign
    p.flags.writeable = False
    return p


@functools.lru_cache(maxsize=64)
def inverse_allocation(params: QuadParams) -> np.ndarray:
    """P^-1 (4 x 4): the commands (rows :data:`COMMANDS`) that rotor-speed deviations from hover carry (read-only)."""
    inverse = np.linalg.inv(allocation(params))
    inverse.flags.writeable = False
    return inverse


def command_gains(params: QuadParams) -> np.ndarray:
    """(dT, tau_x, tau_y, tau_z) per rad/s of collective, roll, pitch, yaw command, to first order about
    hover: the diagonal of 2 w_h A P (N or N.m per rad/s). A controller that wants a torque tau_x
    commands ``u_roll = tau_x / command_gains(params)[1]``."""
    a, p = mixer_matrix(params), allocation(params)
    return 2.0 * params.hover_omega * np.sum(a * p.T, axis=1)


def mix(collective, roll, pitch, yaw, params: QuadParams) -> np.ndarray:
    """Rotor speeds (rad/s, unclipped), shape ``broadcast(inputs).shape + (4,)``.

    Args:
        collective: collective rotor-speed change u_T, rad/s (positive = more thrust).
        roll, pitch, yaw: differential commands, rad/s (positive = positive body torque).
        params: vehicle constants (the hover speed, and the layout of :func:`allocation`).
    """
    inputs = (np.asarray(u, dtype=np.float64) for u in (collective, roll, pitch, yaw))
    commands = np.stack(np.broadcast_arrays(*inputs), axis=-1)
    return params.hover_omega + commands @ allocation(params).T


def mix_to_action(collective, roll, pitch, yaw, params: QuadParams) -> np.ndarray:
    """As :func:`mix`, then mapped to the env action in [-1, 1] (clipped = motor limits)."""
    return omega_to_action(mix(collective, roll, pitch, yaw, params), params.max_omega)
