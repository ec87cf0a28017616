"""PID hover baseline: altitude PID with gravity feed-forward, position and attitude PD, through the same mixer.

Altitude: a two-degree-of-freedom PID. With the thrust feed-forward
``T = m (g + a_cmd) / (cos phi cos theta)`` the vertical dynamics become h'' = a_cmd. The set point
is not stepped: the controller tracks a reference r(t) that starts at the initial altitude and
reaches the target along a critically damped second-order curve of bandwidth w (it never
overshoots), held as an offset d = h_target - r with d(0) = e(0), d'' = -w^2 d - 2 w d'. With the
tracking error e_r = e - d (e = h_target - h),

    a_cmd = Kp e_r + Ki integral(e_r) + Kd e_r' + r''      (r'' = -d'': reference feed-forward)

Tuning method: pole placement plus a one-parameter search. The PD part places a critically damped
double pole at -w (Kp = w^2, Kd = 2 w). The integral removes the steady offset of a mass or thrust
error (Ki = ``INTEGRAL_RATIO`` w^3: a slow third pole near -0.1 w); it runs all the time, because
the shaped reference keeps e_r near zero during a take-off, so there is nothing to wind up. (A
stepped set point with a full PID puts a zero at -w/3 and overshoots; integrating only near the set
point instead never engages under a mass error, which then leaves a steady offset.)
Anti-windup by clamping: while the thrust command is saturated (at 0 or at the motors' limit) in the
direction it would push, the integral stops and the reference is pinned to the vehicle (d = e,
d' = e'), so it never runs ahead of what the motors can deliver and resumes from where the vehicle
is; the integral's term is held within +-``INTEGRAL_ACCEL_LIMIT``. (The paper's vehicle, thrust-to-
weight 4.4, never saturates in the scenarios; the Crazyflie, 1.53 and motors that start at rest
and take 0.2 s to reach hover speed, does on every take-off, and without the pinning overshoots
5.5 % and settles in 5 s instead of 0.1 % and 2.1 s.) That leaves one number, the bandwidth w, chosen
by :func:`tune` as the fastest w on a grid up to half the attitude bandwidth (the usual time-scale
separation of a cascade) whose ``hover`` episode overshoots at most 1 % (``python -m baselines.pid
[VEHICLE]`` reruns the search and prints the grid; it picks 4 rad/s on the ideal and the crazyflie
vehicles).

Position. A critically damped PD (bandwidth ``POSITION_BANDWIDTH``) asks for the horizontal
acceleration a = -w_p^2 e - 2 w_p v, which the small-angle thrust tilt delivers with
theta_cmd = -(a_x cos psi + a_y sin psi) / g and phi_cmd = (-a_x sin psi + a_y cos psi) / g, clipped
to +-``MAX_TILT_COMMAND``. (Without it, a controller drifts with the air mass and turbulence blows it
out of the 5 m box; the paper's fuzzy controller has no such loop, and the scorecard shows it.)

Attitude. Roll and pitch track those commands and yaw is held at 0 by critically damped PDs on the
body torque, ``tau = J (w_a^2 (angle_cmd - angle) - 2 w_a rate)`` with w_a = 8 rad/s (3 rad/s for
yaw), well above the altitude and position bandwidths. Torques become differential rotor speeds
through the hover-linearised allocation of the vehicle's layout (:func:`baselines.mixer.command_gains`):
u_roll = tau_x / G_x etc., with G_x = 4 d b w_h on the + layout (eqs (7)-(9)) and 8 (d / sqrt 2) b w_h on the x.

Motor lag. A first-order motor lag T in the attitude loop turns the PD's double pole into the roots of
T s^3 + s^2 + 2 w_a s + w_a^2: on the Crazyflie (spin-down 0.108 s, spin-up 0.136 s) damping 0.20-0.14 at
w_a = 8 rad/s, a ringing attitude (7 roll reversals after a 0.3 rad start instead of 2), and a PD alone
cannot do better than a triple pole at -1 / (3 T), 2.5-3.1 rad/s. So
for a vehicle whose motors lag, the roll, pitch and yaw commands go through the lag compensation of
:mod:`baselines.motor_lag`, which makes the rotors' differential speeds follow as a lag of
``LAG_TARGET`` (two control periods), and the PD keeps its design; the collective is not compensated
(its motors' start, at rest or at hover, is unknown). The recurrent state then carries the estimate.

Vehicle scaling. Every gain is a time-domain choice (rad/s) multiplied by the vehicle's own m, J, b, d, k
and layout, so the loops are the same on any vehicle whose motors are fast enough and strong enough: the
Crazyflie is 136 times lighter than the paper's vehicle and has 4 900 times less inertia, but per rad/s
of differential speed it gets 4.6 (+) to 6.5 (x) times more angular acceleration; a 0.3 rad attitude error
asks 31 rad/s of its 474 rad/s headroom. Its binding limits are the motor lag (above) and its
thrust-to-weight (the take-off saturates). The position and tilt numbers belong to the task (the 5 m box,
the tilt limit), not to the vehicle; ``INTEGRAL_ACCEL_LIMIT`` is g, a relative mass error of up to +100 %
on any vehicle.
"""

from __future__ import annotations

import numpy as np

from quadhover_env.params import QuadParams
from quadhover_env.presets import get_vehicle
from quadhover_env.scenarios import DT
from quadhover_env.spaces import O, action_to_omega
from quadhover_env.vehicle import Vehicle

from . import motor_lag, reference
from .mixer import command_gains, mix_to_action
from .policy import check_observation

ATTITUDE_BANDWIDTH = 8.0
"""Roll and pitch PD natural frequency, rad/s (critically damped)."""
YAW_BANDWIDTH = 3.0
"""Yaw PD natural frequency, rad/s."""
POSITION_BANDWIDTH = 1.0
"""Horizontal position PD natural frequency, rad/s (critically damped)."""
MAX_TILT_COMMAND = 0.3
"""Largest roll or pitch the position loop asks for, rad."""
INTEGRAL_ACCEL_LIMIT = 9.81
"""Clamp on the integral's term Ki * integral, m/s^2: g, so it can cancel up to a doubled mass on any vehicle."""
INTEGRAL_RATIO = 0.1
"""Ki = INTEGRAL_RATIO * w^3."""
LAG_TARGET = 0.02
"""The motor time constant the lag compensation of the attitude commands aims for, s (two control periods:
a sixth of the attitude loop's 1 / w_a; the compensation's gain on the Crazyflie is then 5)."""
TUNED_BANDWIDTH = 4.0
"""Altitude bandwidth w chosen by :func:`tune` for the ideal (the default parameters) and the crazyflie vehicles,
rad/s."""


class PIDHoverPolicy:
    """Altitude PID + attitude PD with the SB3 ``predict`` interface.

    The recurrent state (N, 3) is (altitude integral, reference offset d, its rate d'), and (N, 6) with the
    motor estimate (roll, pitch, yaw commands carried, :mod:`baselines.motor_lag`) appended for a vehicle
    whose motors lag: ``predict`` returns it and takes it back (``state``); ``episode_start`` (or
    ``state=None``) starts a new reference at the current altitude, as SB3's ``evaluate_policy`` expects.
    """

    def __init__(self, params: QuadParams = QuadParams(), bandwidth: float = TUNED_BANDWIDTH):
        if not isinstance(params, QuadParams):
            raise ValueError(f"params must be a QuadParams, got {type(params).__name__}")
        if not (np.isfinite(bandwidth) and bandwidth > 0):
            raise ValueError(f"bandwidth must be a finite number > 0 rad/s, got {bandwidth!r}")
        self.params = params
        self.bandwidth = float(bandwidth)
        w = self.bandwidth
        self.kp, self.ki, self.kd = w**2, INTEGRAL_RATIO * w**3, 2 * w
        self._gains = command_gains(params)  # torque per rad/s of roll, pitch, yaw command (the layout's)
        self._lag = motor_lag.has_lag(params)  # attitude commands through the lag compensation
        self.env_kwargs: dict = {}
        """``gym.make`` keywords it must be flown with (none: it reads the plain 12-number observation)."""

    def __repr__(self) -> str:
        return f"PIDHoverPolicy(bandwidth={self.bandwidth})"

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style: ``(actions, state)``; actions (4,) or (N, 4) float32 in [-1, 1], the state (N, 3) or (N, 6)."""
        obs = check_observation(observation)
        batch = obs.reshape(-1, obs.shape[-1])
        prm = self.params
        error = batch[:, O.EZ]  # = h_target - h (NED z error)
        climb = -batch[:, O.VZ]
        memory = None if state is None else np.asarray(state, dtype=np.float64).reshape(len(batch), -1)
        integral, d, d_rate = reference.start_or_resume(None if memory is None else memory[:, :3], episode_start,
                                                        error)
        d, d_rate, d_acc = reference.advance(d, d_rate, self.bandwidth, DT)
        track = error - d
        track_rate = -climb - d_rate
        a_cmd = self.kp * track + self.ki * integral + self.kd * track_rate - d_acc
        tilt = np.clip(np.cos(batch[:, O.PHI]) * np.cos(batch[:, O.THETA]), 0.5, 1.0)
        demand = prm.m * (prm.g + a_cmd) / tilt
        limit = 4.0 * prm.b * prm.max_omega**2
        saturated = ((demand >= limit) & (track > 0)) | ((demand <= 0.0) & (track < 0))
        bound = INTEGRAL_ACCEL_LIMIT / self.ki
        integral = np.where(saturated, integral, np.clip(integral + track * DT, -bound, bound))
        d, d_rate = np.where(saturated, error, d), np.where(saturated, -climb, d_rate)  # pinned to the vehicle
        thrust = np.clip(demand, 0.0, limit)
        collective = np.sqrt(thrust / (4 * prm.b)) - prm.hover_omega
        wp = POSITION_BANDWIDTH
        ax = -wp**2 * batch[:, O.EX] - 2 * wp * batch[:, O.VX]
        ay = -wp**2 * batch[:, O.EY] - 2 * wp * batch[:, O.VY]
        c, s = np.cos(batch[:, O.PSI]), np.sin(batch[:, O.PSI])
        theta_cmd = np.clip(-(ax * c + ay * s) / prm.g, -MAX_TILT_COMMAND, MAX_TILT_COMMAND)
        phi_cmd = np.clip((-ax * s + ay * c) / prm.g, -MAX_TILT_COMMAND, MAX_TILT_COMMAND)
        wa, wy = ATTITUDE_BANDWIDTH, YAW_BANDWIDTH
        tau_x = prm.Ix * (wa**2 * (phi_cmd - batch[:, O.PHI]) - 2 * wa * batch[:, O.P])
        tau_y = prm.Iy * (wa**2 * (theta_cmd - batch[:, O.THETA]) - 2 * wa * batch[:, O.Q])
        tau_z = prm.Iz * (-wy**2 * batch[:, O.PSI] - 2 * wy * batch[:, O.R])
        gain = self._gains
        carried = [integral, d, d_rate]
        roll, pitch, yaw = tau_x / gain[1], tau_y / gain[2], tau_z / gain[3]
        if self._lag:  # the attitude commands through the lag compensation (baselines.motor_lag)
            estimate = motor_lag.start_or_resume(None if memory is None else memory[:, 3:], episode_start,
                                                 len(batch))
            wanted = np.stack([roll, pitch, yaw], axis=1)
            roll, pitch, yaw = motor_lag.lead(wanted, estimate, prm, LAG_TARGET).T
            action = mix_to_action(collective, roll, pitch, yaw, prm).astype(np.float32)
            estimate = motor_lag.advance(estimate, action_to_omega(action.astype(np.float64), prm.max_omega), prm)
            carried += list(estimate.T)
        else:
            action = mix_to_action(collective, roll, pitch, yaw, prm).astype(np.float32)
        return action.reshape(obs.shape[:-1] + (4,)), np.stack(carried, axis=1)


BANDWIDTH_GRID = tuple(float(w) for w in np.round(np.arange(1.0, ATTITUDE_BANDWIDTH / 2 + 1e-9, 0.25), 2))
"""The altitude bandwidths :func:`tune` tries, rad/s: up to half the attitude bandwidth (a cascade's time-scale
separation)."""


def tune(bandwidths=BANDWIDTH_GRID, params: QuadParams | None = None, max_overshoot=1.0,
         vehicle: str | Vehicle = "ideal"):
    """The fastest altitude bandwidth whose ``hover`` episode (seed 0) on ``vehicle`` overshoots at most
    ``max_overshoot`` %; the PID is built from ``params`` (default: the vehicle's). Returns (best row or None,
    rows), a row (w, rise time, overshoot %, settling time, crashed)."""
    from quadhover_env.rollout import rollout
    from quadhover_env.scoring import score

    vehicle = get_vehicle(vehicle)
    params = vehicle.params if params is None else params
    rows = []
    for w in bandwidths:
        s = score(rollout(PIDHoverPolicy(params, w), "hover", [0], params, vehicle=vehicle))
        rows.append((float(w), float(s["rise_time"][0]), float(s["overshoot"][0]), float(s["settling_time"][0]),
                     float(s["crashed"][0])))
    ok = [r for r in rows if r[2] <= max_overshoot and r[4] == 0 and np.isfinite(r[1])]
    best = min(ok, key=lambda r: r[1]) if ok else None
    return best, rows


if __name__ == "__main__":
    import sys

    name = sys.argv[1] if len(sys.argv) > 1 else "ideal"
    best, table = tune(vehicle=name)
    print(f"PID altitude bandwidth on the {name} vehicle (hover, seed 0)")
    print("| w, rad/s | rise, s | overshoot, % | settling, s | crashed |")
    print("|---:|---:|---:|---:|---:|")
    for row in table:
        print("| {:.2f} | {:.3f} | {:.2f} | {:.3f} | {:.0f} |".format(*row))
    print(f"chosen: {best}")
