"""The compiled per-control-step kernel shared by the single and the batched environment.

It compiles (numba, cached on disk) the element-wise physics of :mod:`quadhover_env.dynamics`, the
action map of :mod:`quadhover_env.spaces` and the reward of :mod:`quadhover_env.reward`, and runs,
for each of N vehicles in one call, the stages of one control step:

1. action -> rotor-speed command (clipped to the motor range), into the vehicle's delay line;
   the command of ``delay_steps`` steps ago comes out;
2. ``substeps`` RK4 sub-steps with the wind held over the control step; the rotor speeds follow
   the command through the exact solution of the first-order motor lag (evaluated at each RK4
   stage time), and the rotor drag / flapping wrench is re-evaluated at each stage; ground contact
   after each sub-step;
3. the true observation, the reward (from the true observation) and the episode-end code;
4. the sensor model: bias + counter-based Gaussian noise on the observation the policy sees.

Every vehicle has its own parameter row (``prm`` (N, N_PARAMS)), motor state, delay line and
sensor model. A stage whose coefficients are zero for a vehicle is skipped for it, so the ideal
vehicle runs exactly the arithmetic of the earlier, ideal-only kernel. The loop over vehicles is
compiled, so N = 1 (the single env) and N = 4096 run the same instructions per vehicle and give
bit-identical results.

Why numba: a numpy version of the same step costs ~60 array operations per RK4 stage, which is
~0.3 ms at N = 1 (slower than the CartPole floor) and ~1.5 ms at N = 4096 (below 3 M steps/s);
``benchmarks/bench_env.py --numpy`` measures it. The loop is serial on purpose: a numba
``parallel=True`` version was 2x faster on an idle 2-core machine but 10x slower while another
process (PPO's torch update, a second job) held a core, which is how the env is used.

Ground (z = 0, NED): after each sub-step a vehicle below the ground is put back on it with its
linear and angular velocity zeroed (it rests; it cannot sink). The downward speed it had on
contact is the impact speed; above ``IMPACT_SPEED_LIMIT`` the episode ends ("ground_impact").
A vehicle resting with thrust below weight therefore stays exactly where it is.

Cache: numba's on-disk cache keys each function on its own file's timestamp only. After editing
``dynamics.py``, ``spaces.py`` or ``reward.py``, touch this file (or delete ``__pycache__/*.nb[ic]``)
so the kernels that inline them are recompiled. A fresh install has no cache.
"""

from __future__ import annotations

import numba
import numpy as np

from . import dynamics, reward, spaces
from .counter_rng import fill_normals
from .params import P
from .spaces import O
from .state import S

_jit = numba.njit(cache=True, error_model="numpy", inline="always")
_rotor_wrench = _jit(dynamics.rotor_wrench)
_air_drag = _jit(dynamics.air_drag)
_attitude_trig = _jit(dynamics.attitude_trig)
_rigid_body_rates = _jit(dynamics.rigid_body_rates_trig)
_motor_response = _jit(dynamics.motor_response)
_rotor_aero_wrench = _jit(dynamics.rotor_aero_wrench_trig)
_action_to_omega = _jit(spaces.action_to_omega)
_hover_reward = _jit(reward.hover_reward)

_TILT, _GROUND, _OUT = 1, 2, 3
_POS_LIM, _VEL_LIM, _RATE_LIM = spaces.POSITION_LIMIT, spaces.VELOCITY_LIMIT, spaces.RATE_LIMIT
_TILT_LIM, _IMPACT_LIM = spaces.TILT_LIMIT, spaces.IMPACT_SPEED_LIMIT


@_jit
def _derivative(x, wrench, wx, wy, wz, prm, speeds, out):
    """The 12 state derivatives: rotors, linear drag and rigid body (the paper's vehicle)."""
    thrust, tx, ty, tz = wrench
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(x[S.PHI], x[S.THETA], x[S.PSI])
    fx, fy, fz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, prm[P.DRAG_X], prm[P.DRAG_Y], prm[P.DRAG_Z])
    d = _rigid_body_rates(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
        thrust, tx, ty, tz, fx, fy, fz, prm[P.MASS], prm[P.GRAVITY], prm[P.IX], prm[P.IY], prm[P.IZ],
    )
    for j in range(12):
        out[j] = d[j]


@_jit
def _derivative_aero(x, wrench, wx, wy, wz, prm, speeds, out):
    """:func:`_derivative` plus the rotor drag force and the rotor drag / flapping moments."""
    thrust, tx, ty, tz = wrench
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(x[S.PHI], x[S.THETA], x[S.PSI])
    fx, fy, fz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, prm[P.DRAG_X], prm[P.DRAG_Y], prm[P.DRAG_Z])
    ax, ay, az, mx, my, mz = _rotor_aero_wrench(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R], wx, wy, wz,
        speeds[0], speeds[1], speeds[2], speeds[3],
        prm[P.ARM], prm[P.HUB_HEIGHT], prm[P.ROTOR_DRAG], prm[P.ROTOR_DRAG_Z], prm[P.FLAP],
    )
    d = _rigid_body_rates(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
        thrust, tx + mx, ty + my, tz + mz, fx + ax, fy + ay, fz + az,
        prm[P.MASS], prm[P.GRAVITY], prm[P.IX], prm[P.IY], prm[P.IZ],
    )
    for j in range(12):
        out[j] = d[j]


@_jit
def _wrench(speeds, prm):
    return _rotor_wrench(speeds[0], speeds[1], speeds[2], speeds[3], prm[P.THRUST_COEF], prm[P.ARM], prm[P.TORQUE_COEF])


@_jit
def _rk4_vehicle(derivative, x, pr, cmd, s0, lag, a_half, a_full, wx, wy, wz, h, substeps, k1, k2, k3, k4, tmp,
                 sh, sf):
    """``substeps`` RK4 sub-steps of one vehicle; ``derivative`` is one of the _derivative functions (a
    compile-time choice, so the ideal vehicle's code has no aerodynamics in it). Returns the impact speed."""
    impact = 0.0
    for _ in range(substeps):
        w0 = _wrench(s0, pr)
        if lag:  # exact motor speeds at the stage times t, t + h/2, t + h
            for j in range(4):
                sh[j] = _motor_response(s0[j], cmd[j], a_half)
                sf[j] = _motor_response(s0[j], cmd[j], a_full)
            wh, wf = _wrench(sh, pr), _wrench(sf, pr)
        else:
            for j in range(4):
                sh[j] = s0[j]
                sf[j] = s0[j]
            wh, wf = w0, w0
        derivative(x, w0, wx, wy, wz, pr, s0, k1)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k1[j]
        derivative(tmp, wh, wx, wy, wz, pr, sh, k2)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k2[j]
        derivative(tmp, wh, wx, wy, wz, pr, sh, k3)
        for j in range(12):
            tmp[j] = x[j] + h * k3[j]
        derivative(tmp, wf, wx, wy, wz, pr, sf, k4)
        for j in range(12):
            x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if x[S.Z] > 0.0:  # below the ground: put it back, at rest
            if x[S.VZ] > impact:
                impact = x[S.VZ]
            x[S.Z] = 0.0
            for j in range(S.VX, 12):
                x[j] = 0.0
        for j in range(4):
            s0[j] = sf[j]
    return impact


@_jit
def _integrate_range(lo, hi, state, command, motor, wind, prm, dt, substeps, impact):
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    s0, sh, sf = np.empty(4), np.empty(4), np.empty(4)  # rotor speeds at a sub-step's start, middle, end
    for i in range(lo, hi):
        x, pr, cmd = state[i], prm[i], command[i]
        tau = pr[P.MOTOR_TAU]
        lag = tau > 0.0
        a_half = np.exp(-0.5 * h / tau) if lag else 0.0
        a_full = np.exp(-h / tau) if lag else 0.0
        for j in range(4):
            s0[j] = motor[i, j] if lag else cmd[j]
        wx, wy, wz = wind[i, 0], wind[i, 1], wind[i, 2]
        if pr[P.ROTOR_DRAG] != 0.0 or pr[P.ROTOR_DRAG_Z] != 0.0 or pr[P.FLAP] != 0.0:
            impact[i] = _rk4_vehicle(_derivative_aero, x, pr, cmd, s0, lag, a_half, a_full, wx, wy, wz, h, substeps,
                                     k1, k2, k3, k4, tmp, sh, sf)
        else:
            impact[i] = _rk4_vehicle(_derivative, x, pr, cmd, s0, lag, a_half, a_full, wx, wy, wz, h, substeps,
                                     k1, k2, k3, k4, tmp, sh, sf)
        for j in range(4):
            motor[i, j] = s0[j]


@numba.njit(cache=True, error_model="numpy")
def integrate(state, command, motor, wind, prm, dt, substeps):
    """Advance ``state`` (N, 12) and the rotor speeds ``motor`` (N, 4) in place by ``dt``.

    ``command`` (N, 4): the rotor-speed commands held over the step; ``prm`` (N, N_PARAMS). With
    ``motor_tau`` = 0 the rotors run at the command. Returns the largest ground-impact speed (m/s)
    of each vehicle during the step (0 if none).
    """
    impact = np.zeros(state.shape[0])
    _integrate_range(0, state.shape[0], state, command, motor, wind, prm, dt, substeps, impact)
    return impact


@_jit
def _command_range(lo, hi, action, prm, hover_action, steps, delay, line, command, effort):
    """Clip the actions, map them to rotor speeds, pass them through each vehicle's delay line."""
    length = line.shape[1]
    for i in range(lo, hi):
        e = 0.0
        k = steps[i]
        for j in range(4):
            a = min(max(action[i, j], -1.0), 1.0)
            c = _action_to_omega(a, prm[i, P.OMEGA_MAX])
            e += (a - hover_action[i]) ** 2
            if length > 1:  # ring buffer: slot k % L takes this command, the one of step k - delay comes out
                line[i, k % length, j] = c
                c = line[i, (k - delay[i] + length) % length, j]
            command[i, j] = c
        effort[i] = e


@_jit
def _measure_row(i, obs, sensor, bias, key, counter, noise):
    """The sensor model on row i of ``obs``: + bias + noise std x counter normal (key, counter), re-clipped."""
    fill_normals(key, counter, noise)
    for j in range(12):
        v = obs[i, j] + bias[i, j] + sensor[i, j // 3] * noise[j]  # O groups of 3: position, angle, velocity, rate
        if j == O.PSI:
            v = (v + np.pi) % (2.0 * np.pi) - np.pi
        elif j < O.PHI:
            v = min(max(v, -_POS_LIM), _POS_LIM)
        elif j < O.VX:
            v = min(max(v, -np.pi), np.pi)
        elif j < O.P:
            v = min(max(v, -_VEL_LIM), _VEL_LIM)
        else:
            v = min(max(v, -_RATE_LIM), _RATE_LIM)
        obs[i, j] = v


@_jit
def _step_range(lo, hi, state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
                steps, delay, line, command, sensing, sensor, bias, keys, impact):
    _command_range(lo, hi, action, prm, hover_action, steps, delay, line, command, rew)  # rew holds the effort
    _integrate_range(lo, hi, state, command, motor, wind, prm, dt, substeps, impact)
    _observe_range(lo, hi, state, target, obs)
    noise = np.empty(12)
    for i in range(lo, hi):
        o = obs[i]
        rew[i] = _hover_reward(
            o[O.EX], o[O.EY], o[O.EZ], o[O.PHI], o[O.THETA], o[O.PSI],
            o[O.VX], o[O.VY], o[O.VZ], o[O.P], o[O.Q], o[O.R], rew[i],
        )
        code[i] = end_code(state[i], target[i], impact[i])
        if sensing[i]:
            _measure_row(i, obs, sensor, bias, keys[i], np.uint64(steps[i] + 1), noise)


@numba.njit(cache=True, error_model="numpy")
def step(state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
         steps, delay, line, command, sensing, sensor, bias, keys):
    """One control step for N vehicles (the stages of the module docstring), in place.

    Inputs: ``action`` (N, 4) finite (checked by the caller), ``wind`` (N, 3), ``target`` (N, 3),
    ``prm`` (N, N_PARAMS), ``hover_action`` (N,), ``steps`` (N,) steps since each episode start,
    ``delay`` (N,) int, ``sensing`` (N,) bool (sensor model on), ``sensor`` (N, 4) noise stds by
    :class:`~quadhover_env.vehicle.SN`, ``bias`` (N, 12), ``keys`` (N,) uint64 noise keys.
    State, written in place: ``state`` (N, 12), ``motor`` (N, 4) actual rotor speeds, ``line``
    (N, L, 4) delay lines. Outputs: ``obs`` (N, 12) float32 (measured), ``rew`` (N,) (from the true
    state), ``code`` (N,) int, ``command`` (N, 4) the commands that reached the motors.
    """
    impact = np.empty(state.shape[0])
    _step_range(0, state.shape[0], state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code,
                motor, steps, delay, line, command, sensing, sensor, bias, keys, impact)


@_jit
def end_code(x, target, impact):
    """0 while flying; else the index of the reason in ``spaces.TERMINATION_REASONS``."""
    if impact > _IMPACT_LIM:
        return _GROUND
    if abs(x[S.PHI]) > _TILT_LIM or abs(x[S.THETA]) > _TILT_LIM:
        return _TILT
    for j in range(3):
        if abs(x[S.X + j] - target[j]) > _POS_LIM or abs(x[S.VX + j]) > _VEL_LIM or abs(x[S.P + j]) > _RATE_LIM:
            return _OUT
    return 0


@_jit
def _observe_row(i, state, target, obs):
    x = state[i]
    for j in range(3):
        obs[i, O.EX + j] = min(max(x[S.X + j] - target[i, j], -_POS_LIM), _POS_LIM)
        obs[i, O.VX + j] = min(max(x[S.VX + j], -_VEL_LIM), _VEL_LIM)
        obs[i, O.P + j] = min(max(x[S.P + j], -_RATE_LIM), _RATE_LIM)
    obs[i, O.PHI] = min(max(x[S.PHI], -np.pi), np.pi)
    obs[i, O.THETA] = min(max(x[S.THETA], -np.pi), np.pi)
    psi = (x[S.PSI] + np.pi) % (2.0 * np.pi) - np.pi
    obs[i, O.PSI] = min(max(psi, -np.pi), np.pi)


@_jit
def _observe_range(lo, hi, state, target, obs):
    for i in range(lo, hi):
        _observe_row(i, state, target, obs)


@numba.njit(cache=True, error_model="numpy")
def observe(state, target, obs):
    """Fill ``obs`` (N, 12) float32 with the true observation of ``state`` (N, 12), ``target`` (N, 3), clipped."""
    _observe_range(0, state.shape[0], state, target, obs)


@numba.njit(cache=True, error_model="numpy")
def observe_measured(index, state, target, obs, sensing, sensor, bias, keys):
    """Rows ``index`` of ``obs``: the observation at an episode start (noise counter 0), as measured."""
    noise = np.empty(12)
    for i in index:
        _observe_row(i, state, target, obs)
        if sensing[i]:
            _measure_row(i, obs, sensor, bias, keys[i], np.uint64(0), noise)
