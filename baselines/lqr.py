"""LQR hover baseline: the full 12-state model linearised at hover, discrete-time Riccati gain.

Linearisation: central differences of the state derivative (:func:`layout_state_derivative`: the
rigid body of :mod:`quadhover_env.dynamics` with the rotor wrench of the vehicle's layout, and the
linear air drag at zero wind) about hover at the target, inputs = the four rotor-speed deviations
from hover (rad/s). The pair is discretised with a zero-order hold at the 100 Hz control period
(scipy.signal.cont2discrete) and the gain solves the discrete algebraic Riccati equation
(scipy.linalg.solve_discrete_are); python-control's ``dlqr`` gives the same K (tested).

Weights by Bryson's rule, Q = diag(1 / x_max^2), R = diag(1 / u_max^2), with the largest acceptable
excursions in :data:`BRYSON_MAX`. The state limits belong to the task (the same 1 m climb, box and
tilt limit for every vehicle); the rotor limit u_max is a share of the vehicle's own headroom
omega_max - omega_hover (400 rad/s on the paper's vehicle, 190 rad/s on the Crazyflie). The
observation is exactly the state error (position minus target, wrapped yaw), so the law is
``omega = omega_hover - K obs``, clipped by the motor limits.

Motor lag. A vehicle whose motors lag (``motor_tau`` > 0) gets a gain designed on the model with the
lag in it: three more states, the roll, pitch and yaw commands the rotors carry
(:mod:`baselines.motor_lag`: m' = (v - m) / tau in the mixer's command coordinates v, tau the mean of
the spin-up and spin-down constants), weighted 0 in Q, and the body's reaction to the rotors' spin-up
(``rotor_inertia``: tau_z = J_r sum s_i w_i', which only a yaw command changes). The controller runs the same
model on the
speeds it commanded as its estimate of m, and the law is ``omega = omega_hover - K [obs, m]`` (K
4 x 15). The collective is designed as an instant input: whether its motors start at rest or at hover
is unknown to the controller (:mod:`baselines.motor_lag`). Without this, the gain of the 12-state model
is unstable on the Crazyflie (its 136 ms motors against roll and pitch poles near -60 rad/s; tested).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solve_discrete_are
from scipy.signal import cont2discrete

from quadhover_env.dynamics import (air_drag, mixer_matrix, rigid_body_rates, rotor_arms, state_derivative,
                                    thrust_wrench)
from quadhover_env.params import QuadParams
from quadhover_env.scenarios import DT
from quadhover_env.spaces import action_to_omega, omega_to_action
from quadhover_env.state import N_ROTORS, N_STATE, S

from . import motor_lag
from .mixer import allocation
from .policy import check_observation

BRYSON_MAX = {
    "position": 0.5,  # m, x and y
    "altitude": 0.25,  # m
    "tilt": 0.3,  # rad, roll and pitch
    "yaw": 0.5,  # rad
    "velocity": 1.0,  # m/s, horizontal
    "climb": 0.5,  # m/s, vertical
    "rate": 2.0,  # rad/s, body rates
    "rotor_headroom": 0.4,  # rotor-speed deviation from hover, as a share of omega_max - omega_hover
}
"""Largest acceptable excursion of each state group and of the rotor speeds (Bryson's rule)."""


def layout_state_derivative(x: np.ndarray, w: np.ndarray, params: QuadParams, force: np.ndarray) -> np.ndarray:
    """The state derivative (12,) at one state ``x`` under rotor speeds ``w`` (4,) and the world force
    ``force`` (3,), with the rotor wrench of the vehicle's layout: the ``+`` layout through
    :func:`~quadhover_env.dynamics.state_derivative` (eqs (6)-(9), as the env flies the paper's vehicle), the
    ``x`` layout through :func:`~quadhover_env.dynamics.thrust_wrench` at :func:`~quadhover_env.dynamics.rotor_arms`
    (``state_derivative`` itself applies eqs (6)-(9) whatever the layout)."""
    if params.layout == "+":
        return state_derivative(x, w, params, force)
    s1, s2, s3, s4 = w * w
    b = params.b
    thrust, tau_x, tau_y, tau_z = thrust_wrench(b * s1, b * s2, b * s3, b * s4, s1, s2, s3, s4,
                                                rotor_arms(params.d, True), params.k)
    rates = rigid_body_rates(x[S.PHI], x[S.THETA], x[S.PSI], x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
                             thrust, tau_x, tau_y, tau_z, force[0], force[1], force[2],
                             params.m, params.g, params.Ix, params.Iy, params.Iz)
    return np.array(rates, dtype=np.float64)


def linearize(params: QuadParams, eps: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
    """Continuous-time (A, B) of the state error and rotor-speed deviations about hover."""

    def f(x, w):
        drag = np.array(air_drag(x[S.VX], x[S.VY], x[S.VZ], 0.0, 0.0, 0.0,
                                 params.drag_xy, params.drag_xy, params.drag_z))
        return layout_state_derivative(x, w, params, drag)

    x0 = np.zeros(N_STATE)
    w0 = np.full(N_ROTORS, params.hover_omega)
    a = np.empty((N_STATE, N_STATE))
    b = np.empty((N_STATE, N_ROTORS))
    for j in range(N_STATE):
        dx = np.zeros(N_STATE)
        dx[j] = eps
        a[:, j] = (f(x0 + dx, w0) - f(x0 - dx, w0)) / (2 * eps)
    for j in range(N_ROTORS):
        dw = np.zeros(N_ROTORS)
        dw[j] = eps * params.hover_omega
        b[:, j] = (f(x0, w0 + dw) - f(x0, w0 - dw)) / (2 * eps * params.hover_omega)
    return a, b


def bryson_weights(params: QuadParams, limits: dict[str, float] = BRYSON_MAX) -> tuple[np.ndarray, np.ndarray]:
    """(Q (12 x 12), R (4 x 4), rotor-speed inputs) from the acceptable excursions; the rotor limit is
    ``limits["rotor_headroom"]`` x (omega_max - omega_hover) of ``params``."""
    missing = [key for key in BRYSON_MAX if key not in limits]
    if missing:
        raise ValueError(f"limits lacks {', '.join(missing)}; give every key of baselines.lqr.BRYSON_MAX "
                         f"({', '.join(BRYSON_MAX)})")
    x_max = np.empty(N_STATE)
    x_max[[S.X, S.Y]] = limits["position"]
    x_max[S.Z] = limits["altitude"]
    x_max[[S.PHI, S.THETA]] = limits["tilt"]
    x_max[S.PSI] = limits["yaw"]
    x_max[[S.VX, S.VY]] = limits["velocity"]
    x_max[S.VZ] = limits["climb"]
    x_max[[S.P, S.Q, S.R]] = limits["rate"]
    rotor = limits["rotor_headroom"] * (params.max_omega - params.hover_omega)
    return np.diag(1.0 / x_max**2), np.eye(N_ROTORS) / rotor**2


def with_motor_lag(a: np.ndarray, b: np.ndarray, params: QuadParams) -> tuple[np.ndarray, np.ndarray]:
    """The continuous (A, B) of the model with the motor lag: states (12 + 3) the state error and the roll,
    pitch, yaw commands the rotors carry (:mod:`baselines.motor_lag`), inputs the mixer's four commands v
    (rotor-speed deviations P v, P = :func:`baselines.mixer.allocation`)."""
    n, k = N_STATE, motor_lag.N_DIFFERENTIAL
    bv = b @ allocation(params)
    rate = 1.0 / motor_lag.design_tau(params)
    a_lag = np.zeros((n + k, n + k))
    a_lag[:n, :n] = a
    a_lag[:n, n:] = bv[:, 1:]
    a_lag[n:, n:] = -rate * np.eye(k)
    b_lag = np.zeros((n + k, N_ROTORS))
    b_lag[:n, 0] = bv[:, 0]
    b_lag[n:, 1:] = rate * np.eye(k)
    # rotor inertia: the body reacts to the rotors' spin-up, tau_z = J_r sum_i s_i w_i' (s_i the yaw row's signs);
    # of the differential commands only yaw changes the net spin (s . P = (0, 0, 4) on either layout)
    spin = np.sign(mixer_matrix(params)[3]) @ allocation(params)[:, 1:]
    reaction = params.rotor_inertia * rate * spin / params.Iz
    a_lag[S.R, n:] -= reaction
    b_lag[S.R, 1:] += reaction
    return a_lag, b_lag


def dlqr(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, dt: float = DT) -> np.ndarray:
    """The discrete LQR gain of the continuous pair (a, b) held over ``dt`` (zero-order hold)."""
    n, m = b.shape
    ad, bd, *_ = cont2discrete((a, b, np.eye(n), np.zeros((n, m))), dt, method="zoh")
    p = solve_discrete_are(ad, bd, q, r)
    return np.linalg.solve(r + bd.T @ p @ bd, bd.T @ p @ ad)


def lqr_gain(params: QuadParams, limits: dict[str, float] = BRYSON_MAX, dt: float = DT) -> np.ndarray:
    """Discrete-time LQR gain K for the ZOH-discretised linearisation, in rotor-speed deviations: 4 x 12, or
    4 x 15 (the carried roll, pitch, yaw commands last) for a vehicle whose motors lag."""
    a, b = linearize(params)
    q, r = bryson_weights(params, limits)
    if not motor_lag.has_lag(params):
        return dlqr(a, b, q, r, dt)
    mix = allocation(params)
    k = motor_lag.N_DIFFERENTIAL
    q_lag = np.zeros((N_STATE + k, N_STATE + k))
    q_lag[:N_STATE, :N_STATE] = q
    return mix @ dlqr(*with_motor_lag(a, b, params), q_lag, mix.T @ r @ mix, dt)


class LQRHoverPolicy:
    """``omega = omega_hover - K obs`` with the SB3 ``predict`` interface (``K [obs, m]`` with the motor
    estimate m of a lagging vehicle, carried as the recurrent state (N, 3); else the state is None)."""

    def __init__(self, params: QuadParams = QuadParams(), limits: dict[str, float] = BRYSON_MAX):
        if not isinstance(params, QuadParams):
            raise ValueError(f"params must be a QuadParams, got {type(params).__name__}")
        self.params = params
        self.gain = lqr_gain(params, limits)
        self._lag = motor_lag.has_lag(params)
        self.env_kwargs: dict = {}
        """``gym.make`` keywords it must be flown with (none: the plain 12-number observation)."""

    def __repr__(self) -> str:
        return "LQRHoverPolicy()"

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style: ``(actions, state)``; actions (4,) or (N, 4) float32 in [-1, 1]."""
        obs = check_observation(observation)
        prm = self.params
        if not self._lag:
            omega = prm.hover_omega - obs @ self.gain.T
            return omega_to_action(omega, prm.max_omega).astype(np.float32), None
        batch = obs.reshape(-1, obs.shape[-1])
        estimate = motor_lag.start_or_resume(state, episode_start, len(batch))
        omega = prm.hover_omega - np.concatenate([batch, estimate], axis=1) @ self.gain.T
        action = omega_to_action(omega, prm.max_omega).astype(np.float32)
        estimate = motor_lag.advance(estimate, action_to_omega(action.astype(np.float64), prm.max_omega), prm)
        return action.reshape(obs.shape[:-1] + (N_ROTORS,)), estimate
