"""REFERENCE ONLY: the kernel as it was at commit 9ab6976 (22 positional arrays per entry point,
the parameter row in its own slot layout), before it took named tuples and read description rows.

benchmarks/bench_env.py --vehicles times it in the same process as today's kernel, windows
alternating, so "no slower" is a measured ratio. Not used by the package. Only the imports, the
frozen slot layout :class:`P` with its packer, and :class:`V1Stepper` (the simulator's step of
that commit) are new; the kernel functions are unchanged.

Original docstring:

The compiled per-control-step kernel shared by the single and the batched environment.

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
4. the sensor model: bias + counter-based Gaussian noise on the observation the policy sees;
5. a vehicle whose state is no longer finite (parameters that overflow, say) ends its episode
   ("non_finite"): its observation's NaN entries read 0 (every entry stays inside the observation
   space) and its reward is 0. Its state is left as it is, for inspection.

Every vehicle has its own parameter row (``prm`` (N, N_PARAMS)), motor state, delay line and
sensor model. A stage whose coefficients are zero for a vehicle is skipped for it, so the ideal
vehicle runs exactly the arithmetic of the earlier, ideal-only kernel. The loop over vehicles is
compiled, so N = 1 (the single env) and N = 4096 run the same instructions per vehicle and give
bit-identical results.

Why numba: a numpy version of the same step costs ~60 array operations per RK4 stage, which is
~0.3 ms at N = 1 (slower than the CartPole floor) and ~1.5 ms at N = 4096 (below 3 M steps/s);
``benchmarks/bench_env.py --numpy`` measures it.

Threads: :func:`step` is serial. :func:`step_parallel` splits the vehicles into ``chunks``
contiguous blocks run on numba's threads (each vehicle's arithmetic is unchanged, so the results
are bit-identical). The simulator uses it from ``PARALLEL_MIN_ENVS`` vehicles on (a parallel region
costs ~10 us to start, more than a small batch's step); ``num_threads=1`` keeps every batch serial.
Measured at N = 4096, realistic vehicle, turbulence: 1.4-2x faster on an idle 2-core machine and
about as fast as serial while another process keeps a core busy (numba 0.68's workqueue).

Ground (z = 0, NED): after each sub-step a vehicle below the ground is put back on it with its
linear and angular velocity zeroed (it rests; it cannot sink). The downward speed it had on
contact is the impact speed; above ``IMPACT_SPEED_LIMIT`` the episode ends ("ground_impact").
A vehicle resting with thrust below weight therefore stays exactly where it is.

Cache: numba's on-disk cache keys each function on its own file's timestamp only, so on its own it
would keep serving a kernel that inlines an edited ``dynamics.py``, ``spaces.py`` or ``reward.py``.
:mod:`quadhover_env.jit_cache` keys it on every source instead: importing ``quadhover_env`` drops
cached kernels built from other sources (``tests/test_jit_cache.py`` edits a reward weight and
checks the next process flies it).
"""

from __future__ import annotations

from enum import IntEnum

import numba
import numpy as np

import reference_dynamics_v1 as frozen
from quadhover_env import dynamics, reward, spaces
from reference_rng_v1 import fill_ziggurat_normals  # the helpers numba-IR inlined, as v1 compiled them
from quadhover_env.reward import RW
from quadhover_env.spaces import O
from quadhover_env.state import S
from quadhover_env.vehicle import DESCRIPTION_KEYS


class P(IntEnum):
    """Slots of the v0 / v1 kernels' parameter row (``quadhover_env.params.P`` at commit 9ab6976)."""

    MASS = 0
    GRAVITY = 1
    ARM = 2
    THRUST_COEF = 3
    TORQUE_COEF = 4
    IX = 5
    IY = 6
    IZ = 7
    DRAG_X = 8
    DRAG_Y = 9
    DRAG_Z = 10
    OMEGA_MAX = 11
    MOTOR_TAU = 12
    ROTOR_DRAG = 13
    ROTOR_DRAG_Z = 14
    FLAP = 15
    HUB_HEIGHT = 16


_SOURCE = {  # slot -> description key (quadhover_env.vehicle._PRM_SOURCE at commit 9ab6976)
    P.MASS: "m", P.GRAVITY: "g", P.ARM: "d", P.THRUST_COEF: "b", P.TORQUE_COEF: "k", P.IX: "Ix", P.IY: "Iy",
    P.IZ: "Iz", P.DRAG_X: "drag_xy", P.DRAG_Y: "drag_xy", P.DRAG_Z: "drag_z", P.OMEGA_MAX: "omega_max",
    P.MOTOR_TAU: "motor_tau", P.ROTOR_DRAG: "k_d", P.ROTOR_DRAG_Z: "k_z", P.FLAP: "k_flap", P.HUB_HEIGHT: "hub_height",
}


def pack(description: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Description rows (R, F) -> this kernel's ``prm`` (R, 17), ``delay`` (R,) int and noise stds (R, 4)
    (``vehicle.pack_descriptions`` at commit 9ab6976, without the bias stds the kernel does not read)."""
    col = {k: j for j, k in enumerate(DESCRIPTION_KEYS)}
    prm = description[:, [col[_SOURCE[slot]] for slot in P]]
    noise = description[:, [col[f"noise_{k}"] for k in ("position", "angle", "velocity", "rate")]]
    return prm, description[:, col["delay_steps"]].astype(np.int64), noise


_jit = numba.njit(cache=True, error_model="numpy", inline="always")
_rotor_wrench = _jit(frozen.rotor_wrench)
_air_drag = _jit(dynamics.air_drag)
_attitude_trig = _jit(dynamics.attitude_trig)
_rigid_body_rates = _jit(dynamics.rigid_body_rates_trig)
_motor_response = _jit(frozen.motor_response)
_rotor_aero_wrench = _jit(frozen.rotor_aero_wrench_trig)
_action_to_omega = _jit(spaces.action_to_omega)
_hover_reward = _jit(reward.hover_reward)

_TILT, _GROUND, _OUT, _NON_FINITE = 1, 2, 3, 4  # spaces.TERMINATION_REASONS
_POS_LIM, _VEL_LIM, _RATE_LIM = spaces.POSITION_LIMIT, spaces.VELOCITY_LIMIT, spaces.RATE_LIMIT
_TILT_LIM, _IMPACT_LIM = spaces.TILT_LIMIT, spaces.IMPACT_SPEED_LIMIT


@_jit
def _derivative(x, thrust, tx, ty, tz, w1, w2, w3, w4, wx, wy, wz, prm, aero, out):
    """The 12 state derivatives: rotors, linear drag and rigid body (the paper's vehicle), plus, if
    ``aero``, the rotor drag force and the rotor drag / flapping moments at rotor speeds w1..w4."""
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(x[S.PHI], x[S.THETA], x[S.PSI])
    fx, fy, fz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, prm[P.DRAG_X], prm[P.DRAG_Y], prm[P.DRAG_Z])
    if aero:
        ax, ay, az, mx, my, mz = _rotor_aero_wrench(
            sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R], wx, wy, wz,
            w1, w2, w3, w4, prm[P.ARM], prm[P.HUB_HEIGHT], prm[P.ROTOR_DRAG], prm[P.ROTOR_DRAG_Z], prm[P.FLAP],
        )
        fx, fy, fz, tx, ty, tz = fx + ax, fy + ay, fz + az, tx + mx, ty + my, tz + mz
    d = _rigid_body_rates(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
        thrust, tx, ty, tz, fx, fy, fz, prm[P.MASS], prm[P.GRAVITY], prm[P.IX], prm[P.IY], prm[P.IZ],
    )
    for j in range(12):
        out[j] = d[j]


@_jit
def _rk4_vehicle(x, prm, c1, c2, c3, c4, m1, m2, m3, m4, lag, a_half, a_full, aero, wx, wy, wz, h, substeps,
                 k1, k2, k3, k4, tmp):
    """``substeps`` RK4 sub-steps of one vehicle from rotor speeds m1..m4 under commands c1..c4.

    Everything per vehicle is a scalar (rotor speeds, wrenches): small arrays here cost the ideal
    vehicle ~1.8x (LLVM keeps scalars in registers, not array slots it must assume aliased), and a
    runtime ``aero`` test costs less than two specialised copies of the loop (measured).
    Returns (largest impact speed, rotor speeds at the end).
    """
    b, d, k = prm[P.THRUST_COEF], prm[P.ARM], prm[P.TORQUE_COEF]
    impact = 0.0
    for _ in range(substeps):
        t0, x0, y0, z0 = _rotor_wrench(m1, m2, m3, m4, b, d, k)
        if lag:  # exact motor speeds at the stage times t + h/2 and t + h
            h1, h2 = _motor_response(m1, c1, a_half), _motor_response(m2, c2, a_half)
            h3, h4 = _motor_response(m3, c3, a_half), _motor_response(m4, c4, a_half)
            f1, f2 = _motor_response(m1, c1, a_full), _motor_response(m2, c2, a_full)
            f3, f4 = _motor_response(m3, c3, a_full), _motor_response(m4, c4, a_full)
            th, xh, yh, zh = _rotor_wrench(h1, h2, h3, h4, b, d, k)
            tf, xf, yf, zf = _rotor_wrench(f1, f2, f3, f4, b, d, k)
        else:
            h1, h2, h3, h4 = m1, m2, m3, m4
            f1, f2, f3, f4 = m1, m2, m3, m4
            th, xh, yh, zh = t0, x0, y0, z0
            tf, xf, yf, zf = t0, x0, y0, z0
        _derivative(x, t0, x0, y0, z0, m1, m2, m3, m4, wx, wy, wz, prm, aero, k1)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k1[j]
        _derivative(tmp, th, xh, yh, zh, h1, h2, h3, h4, wx, wy, wz, prm, aero, k2)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k2[j]
        _derivative(tmp, th, xh, yh, zh, h1, h2, h3, h4, wx, wy, wz, prm, aero, k3)
        for j in range(12):
            tmp[j] = x[j] + h * k3[j]
        _derivative(tmp, tf, xf, yf, zf, f1, f2, f3, f4, wx, wy, wz, prm, aero, k4)
        for j in range(12):
            x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if x[S.Z] > 0.0:  # below the ground: put it back, at rest
            if x[S.VZ] > impact:
                impact = x[S.VZ]
            x[S.Z] = 0.0
            for j in range(S.VX, 12):
                x[j] = 0.0
        m1, m2, m3, m4 = f1, f2, f3, f4
    return impact, m1, m2, m3, m4


@_jit
def _integrate_row(i, state, command, motor, wind, prm, h, substeps, k1, k2, k3, k4, tmp):
    """Vehicle i over one control step (rotor speeds ``motor[i]`` updated); returns its impact speed."""
    pr = prm[i]
    tau = pr[P.MOTOR_TAU]
    lag = tau > 0.0
    a_half = np.exp(-0.5 * h / tau) if lag else 0.0
    a_full = np.exp(-h / tau) if lag else 0.0
    c1, c2, c3, c4 = command[i, 0], command[i, 1], command[i, 2], command[i, 3]
    if lag:
        m1, m2, m3, m4 = motor[i, 0], motor[i, 1], motor[i, 2], motor[i, 3]
    else:
        m1, m2, m3, m4 = c1, c2, c3, c4
    aero = pr[P.ROTOR_DRAG] != 0.0 or pr[P.ROTOR_DRAG_Z] != 0.0 or pr[P.FLAP] != 0.0
    impact, m1, m2, m3, m4 = _rk4_vehicle(
        state[i], pr, c1, c2, c3, c4, m1, m2, m3, m4, lag, a_half, a_full, aero,
        wind[i, 0], wind[i, 1], wind[i, 2], h, substeps, k1, k2, k3, k4, tmp,
    )
    motor[i, 0], motor[i, 1], motor[i, 2], motor[i, 3] = m1, m2, m3, m4
    return impact


@numba.njit(cache=True, error_model="numpy")
def integrate(state, command, motor, wind, prm, dt, substeps):
    """Advance ``state`` (N, 12) and the rotor speeds ``motor`` (N, 4) in place by ``dt``.

    ``command`` (N, 4): the rotor-speed commands held over the step; ``prm`` (N, N_PARAMS). With
    ``motor_tau`` = 0 the rotors run at the command. Returns the largest ground-impact speed (m/s)
    of each vehicle during the step (0 if none).
    """
    impact = np.zeros(state.shape[0])
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    for i in range(state.shape[0]):
        impact[i] = _integrate_row(i, state, command, motor, wind, prm, h, substeps, k1, k2, k3, k4, tmp)
    return impact


@_jit
def _command_row(i, action, prm, hover_action, steps, delay, line, command, last, track):
    """Clip vehicle i's action, map it to rotor speeds, pass them through its delay line; returns
    the effort sum_j (a_j - a_hover)^2 and, if ``track``, the change sum_j (a_j - last_j)^2
    (``last`` <- a; untouched and 0 otherwise)."""
    length = line.shape[1]
    e = 0.0
    change = 0.0
    k = steps[i]
    for j in range(4):
        a = min(max(action[i, j], -1.0), 1.0)
        c = _action_to_omega(a, prm[i, P.OMEGA_MAX])
        e += (a - hover_action[i]) ** 2
        if track:
            change += (a - last[i, j]) ** 2
            last[i, j] = a
        if length > 1:  # ring buffer: slot k % L takes this command, the one of step k - delay comes out
            line[i, k % length, j] = c
            c = line[i, (k - delay[i] + length) % length, j]
        command[i, j] = c
    return e, change


@_jit
def _measure_row(i, obs, sensor, bias, key, counter, noise):
    """The sensor model on row i of ``obs``: + bias + noise std x counter normal (key, counter), re-clipped."""
    fill_ziggurat_normals(key, counter, noise)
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
                steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """Every stage for one vehicle before the next (its data stays in L1; a pass per stage over
    4096 vehicles re-reads ~2 MB each time). One control period: ``frame_skip`` 1.

    :func:`_frames_range` is the same stages for F periods in a row; it is a separate function
    because folding the period loop into this one slowed the realistic vehicle ~35 % at frame skip 1
    (benchmarks/bench_env.py --vehicles, A/B against the single-period kernel)."""
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    noise = np.empty(12)
    w_change = weights[RW.ACTION_RATE]
    for i in range(lo, hi):
        effort, change = _command_row(i, action, prm, hover_action, steps, delay, line, command, last,
                                      w_change != 0.0)
        impact = _integrate_row(i, state, command, motor, wind, prm, h, substeps, k1, k2, k3, k4, tmp)
        _observe_row(i, state, target, obs)
        o = obs[i]
        rew[i] = _hover_reward(
            o[O.EX], o[O.EY], o[O.EZ], o[O.PHI], o[O.THETA], o[O.PSI],
            o[O.VX], o[O.VY], o[O.VZ], o[O.P], o[O.Q], o[O.R], effort, change, w_change, weights[RW.EFFORT],
            weights[RW.POSITION_L1], weights[RW.POSITION], weights[RW.TILT], weights[RW.YAW], weights[RW.VELOCITY],
            weights[RW.RATE],
        )
        code[i] = end_code(state[i], target[i], impact)
        if sensing[i]:
            _measure_row(i, obs, sensor, bias, keys[i], np.uint64(steps[i] + 1), noise)
        if code[i] == _NON_FINITE:
            _finite_row(i, obs)
            rew[i] = 0.0


@numba.njit(cache=True, error_model="numpy")
def step(state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
         steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """One control step for N vehicles (the stages of the module docstring), in place.

    Inputs: ``action`` (N, 4) finite (checked by the caller), ``wind`` (N, 3), ``target`` (N, 3),
    ``prm`` (N, N_PARAMS), ``hover_action`` (N,), ``steps`` (N,) steps since each episode start,
    ``delay`` (N,) int, ``sensing`` (N,) bool (sensor model on), ``sensor`` (N, 4) noise stds by
    :class:`~quadhover_env.vehicle.SN`, ``bias`` (N, 12), ``keys`` (N,) uint64 noise keys,
    ``last`` (N, 4) the previous clipped actions (updated in place; only if the ``action_rate``
    weight is not 0), ``weights`` the reward weights (:meth:`~quadhover_env.reward.RewardWeights.as_array`).
    State, written in place: ``state`` (N, 12), ``motor`` (N, 4) actual rotor speeds, ``line``
    (N, L, 4) delay lines. Outputs: ``obs`` (N, 12) float32 (measured), ``rew`` (N,) (from the true
    state), ``code`` (N,) int, ``command`` (N, 4) the commands that reached the motors.
    """
    _step_range(0, state.shape[0], state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code,
                motor, steps, delay, line, command, sensing, sensor, bias, keys, last, weights)


PARALLEL_MIN_ENVS = 1024
"""Batches at least this large use :func:`step_parallel` (unless ``num_threads=1``)."""


@numba.njit(cache=True, error_model="numpy", parallel=True)
def step_parallel(chunks, state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
                  steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """:func:`step` with the vehicles split into ``chunks`` blocks on numba's threads (same results)."""
    n = state.shape[0]
    for c in numba.prange(chunks):
        _step_range(c * n // chunks, (c + 1) * n // chunks, state, action, wind, target, prm, dt, substeps,
                    hover_action, obs, rew, code, motor, steps, delay, line, command, sensing, sensor, bias, keys,
                    last, weights)


@_jit
def _frames_range(lo, hi, state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
                steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """Every stage for one vehicle before the next (its data stays in L1; a pass per stage over
    4096 vehicles re-reads ~2 MB each time), for each of the ``wind.shape[0]`` control periods of
    the step in turn, until the vehicle's episode ends; its reward is the mean over the periods flown."""
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    noise = np.empty(12)
    w_change = weights[RW.ACTION_RATE]
    frames = wind.shape[0]
    for i in range(lo, hi):
        total = 0.0
        flown = 0
        for f in range(frames):
            effort, change = _command_row(i, action, prm, hover_action, steps, delay, line, command, last,
                                          w_change != 0.0)
            impact = _integrate_row(i, state, command, motor, wind[f], prm, h, substeps, k1, k2, k3, k4, tmp)
            _observe_row(i, state, target, obs)
            o = obs[i]
            r = _hover_reward(
                o[O.EX], o[O.EY], o[O.EZ], o[O.PHI], o[O.THETA], o[O.PSI],
                o[O.VX], o[O.VY], o[O.VZ], o[O.P], o[O.Q], o[O.R], effort, change, w_change, weights[RW.EFFORT],
                weights[RW.POSITION_L1], weights[RW.POSITION], weights[RW.TILT], weights[RW.YAW], weights[RW.VELOCITY],
                weights[RW.RATE],
            )
            code[i] = end_code(state[i], target[i], impact)
            if sensing[i]:
                _measure_row(i, obs, sensor, bias, keys[i], np.uint64(steps[i] + 1), noise)
            if code[i] == _NON_FINITE:
                _finite_row(i, obs)
                r = 0.0
            total += r
            flown += 1
            steps[i] += 1
            if code[i] != 0:  # the episode ended in this period: the vehicle is not flown on
                break
        rew[i] = total / flown


@numba.njit(cache=True, error_model="numpy")
def step_frames(state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
         steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """One step of N vehicles at ``frame_skip`` F > 1 (:func:`step` is F = 1): F control periods (``wind`` (F, N, 3), F = the env's ``frame_skip``) under
    the held ``action``, each period the stages of the module docstring, in place.

    Inputs: ``action`` (N, 4) finite (checked by the caller), ``wind`` (F, N, 3) the wind of each
    period, ``target`` (N, 3), ``prm`` (N, N_PARAMS), ``hover_action`` (N,), ``delay`` (N,) int,
    ``sensing`` (N,) bool (sensor model on), ``sensor`` (N, 4) noise stds by
    :class:`~quadhover_env.vehicle.SN`, ``bias`` (N, 12), ``keys`` (N,) uint64 noise keys,
    ``last`` (N, 4) the previous clipped actions (updated in place; only if the ``action_rate``
    weight is not 0), ``weights`` the reward weights (:meth:`~quadhover_env.reward.RewardWeights.as_array`).
    State, written in place: ``state`` (N, 12), ``motor`` (N, 4) actual rotor speeds, ``line``
    (N, L, 4) delay lines, ``steps`` (N,) periods since each episode start (+1 per period flown).
    Outputs: ``obs`` (N, 12) float32 (measured), ``rew`` (N,) (from the true state: the mean over the
    periods flown), ``code`` (N,) int (of the last period flown: a vehicle stops at the period whose
    code is not 0), ``command`` (N, 4) the commands that reached the motors.
    """
    _frames_range(0, state.shape[0], state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code,
                motor, steps, delay, line, command, sensing, sensor, bias, keys, last, weights)


@numba.njit(cache=True, error_model="numpy", parallel=True)
def step_frames_parallel(chunks, state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, motor,
                  steps, delay, line, command, sensing, sensor, bias, keys, last, weights):
    """:func:`step_frames` with the vehicles split into ``chunks`` blocks on numba's threads (same results)."""
    n = state.shape[0]
    for c in numba.prange(chunks):
        _frames_range(c * n // chunks, (c + 1) * n // chunks, state, action, wind, target, prm, dt, substeps,
                    hover_action, obs, rew, code, motor, steps, delay, line, command, sensing, sensor, bias, keys,
                    last, weights)


def parallel_chunks(num_envs: int, num_threads: int | None) -> int:
    """Blocks to split a batch into: 1 (serial) below PARALLEL_MIN_ENVS or with one thread.

    A small batch does not ask numba for its thread count: that starts numba's threading layer
    (OpenMP here), which raises OpenMP's thread count to the core count, and torch, unless told
    otherwise, follows it, so a client relying on ``OMP_NUM_THREADS=1`` got 2 torch threads (25-70x
    slower SAC gradient steps with the other core busy, measured)."""
    if num_envs < PARALLEL_MIN_ENVS:
        return 1
    threads = numba.get_num_threads() if num_threads is None else int(num_threads)
    return max(1, min(threads, numba.config.NUMBA_NUM_THREADS))


@_jit
def end_code(x, target, impact):
    """0 while flying; else the index of the reason in ``spaces.TERMINATION_REASONS``.

    A non-finite state comes first: NaN compares False with every limit, so it would fly on.
    """
    nan_if_not_finite = 0.0
    for j in range(12):
        nan_if_not_finite += x[j] * 0.0  # 0 for a finite entry, NaN for NaN or +-inf
    if nan_if_not_finite != 0.0:
        return _NON_FINITE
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
def _finite_row(i, obs):
    """Row i of ``obs`` with its NaN entries set to 0 (the clipping has already mapped +-inf to the bounds)."""
    for j in range(12):
        if obs[i, j] != obs[i, j]:
            obs[i, j] = 0.0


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


class V1Stepper:
    """Steps a :class:`~quadhover_env.simulator.HoverSimulator` with this kernel: the simulator's ``step``
    as it was at commit 9ab6976 (wind, kernel call, action history), on the simulator's own arrays plus
    this kernel's parameter rows, which are repacked from the descriptions after every reset.

    ``V1Stepper(sim).install()`` replaces ``sim.step`` and wraps ``sim.reset``; the simulator then flies
    exactly as it did at that commit (benchmarks/bench_env.py checks the two agree bit for bit).
    """

    def __init__(self, sim):
        self.sim = sim
        self.prm, self.delay, self.sensor = pack(sim.description)

    def install(self):
        sim, reset = self.sim, self.sim.reset

        def reset_and_repack(index, rngs):
            reset(index, rngs)
            index = np.asarray(index, dtype=np.int64)
            self.prm[index], self.delay[index], self.sensor[index] = pack(sim.description[index])

        sim.reset, sim.step = reset_and_repack, self.step
        return self

    def _args(self, action, wind):
        s = self.sim
        return (s.state, action, wind, s.target, self.prm, s.dt, s.substeps, s.hover_action, s.obs, s.reward, s.code,
                s.rotor_speeds, s.steps, self.delay, s.line, s.command, s.sensing, self.sensor, s.bias, s.keys,
                s._last_action, s._weights)

    def step(self, action):
        s = self.sim
        if s.frame_skip == 1:
            if not s.mixed:
                s.wind[:] = s._wind_process.velocity(s.steps * s.dt)
            else:
                for rows, process in s._blowing:
                    s.wind[rows] = process.velocity(s.steps[rows] * s.dt)
            args = self._args(action, s.wind)
            if s.chunks > 1:
                step_parallel(s.chunks, *args)
            else:
                step(*args)
            s.steps += 1
        else:
            winds = s._frame_winds
            for j in range(s.frame_skip):
                t = (s.steps + j) * s.dt if j else s.steps * s.dt
                if not s.mixed:
                    winds[j] = s._wind_process.velocity(t)
                else:
                    for rows, process in s._blowing:
                        winds[j, rows] = process.velocity(t[rows])
            before = s.steps.copy()
            args = self._args(action, winds)
            if s.chunks > 1:
                step_frames_parallel(s.chunks, *args)
            else:
                step_frames(*args)
            s.wind[:] = winds[s.steps - before - 1, np.arange(s.num_envs)]
        if s.action_history:
            s.history[:, 1:] = s.history[:, :-1]
            s.history[:, 0] = np.clip(action, -1.0, 1.0)
