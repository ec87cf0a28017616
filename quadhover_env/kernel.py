"""The compiled per-control-step kernel shared by the single and the batched environment.

It compiles (numba, cached on disk) the element-wise physics of :mod:`quadhover_env.dynamics`, the
action map of :mod:`quadhover_env.spaces` and the reward of :mod:`quadhover_env.reward`, and runs,
for each of N vehicles in one call, the stages of each control period of a step (written once, in
:func:`_vehicles`):

1. command: action -> rotor-speed command (clipped to the motor range), into the vehicle's delay
   line; the command of ``delay_steps`` steps ago comes out;
2. integrate: ``substeps`` RK4 sub-steps with the wind held over the period; the rotor speeds follow
   the command through the first-order motor lag (spin-up and spin-down constants), each RK4 stage
   seeing the exact mean speed and squared speed over its share of the sub-step
   (:mod:`quadhover_env.motor`); a vehicle with any effect beyond the paper's model (``x`` layout,
   ground effect, translational lift, rotor drag / flapping, frame drag, trim) takes the full
   derivative (:func:`_derivative_full`), re-evaluated at each stage, the paper's vehicle its own
   (:func:`_derivative`); ground contact after each sub-step;
3. observe, reward (from the true observation) and end code;
4. sensor: bias + counter-based Gaussian noise on the observation the policy sees, white or
   first-order Gauss-Markov per observation group;
5. non-finite: a vehicle whose state is no longer finite (parameters that overflow, say) ends its
   episode ("non_finite"): its observation's NaN entries read 0 (every entry stays inside the
   observation space) and its reward is 0. Its state is left as it is, for inspection.

Data: :class:`Fleet` holds the arrays of N vehicles (row i is vehicle i): each vehicle's numbers as
its description row (:meth:`~quadhover_env.vehicle.Vehicle.describe`, read at the columns
:class:`~quadhover_env.vehicle.P`), the constants derived from it once per episode (:func:`derive`,
columns :class:`D`: the motor lag's coefficients, the Gauss-Markov factors), its state, motor speeds,
delay line and sensor state.
:class:`StepIO` holds what a step reads besides the action (wind, reward weights, time step) and
what it writes (observation, reward, end code). Both are named tuples, built and read by field
name, so no call can pass one array in another's place; the loop over vehicles takes its arrays out
of them by name and hands each stage the arrays it uses.

A stage whose coefficients are zero for a vehicle is skipped for it, so the ideal vehicle runs
exactly the arithmetic of the paper's model (its recorded trajectories: tests/data). The loop over
vehicles is compiled, so N = 1 (the single env) and N = 4096 run the same instructions per vehicle
and give bit-identical results. Why numba: a numpy version of the same step needs dozens of array operations per RK4
stage, too slow at N = 1 and at N = 4096 (``benchmarks/bench_env.py --numpy``).

:func:`step` runs one env step: one control period (``frame_skip`` 1) or F periods under the held
action (``io.wind`` (F, N, 3)), each vehicle until its episode ends. numba compiles the loop once
per wind shape, so at frame skip 1 the period loop is a single pass known when compiled (a period
loop run a runtime number of times slowed the realistic vehicle at frame skip 1, docs/benchmarks.md).

Threads: with ``chunks`` > 1 the vehicles are split into that many contiguous blocks run on numba's
threads (each vehicle's arithmetic is unchanged, so the results are bit-identical). The simulator
does so from ``PARALLEL_MIN_ENVS`` vehicles on, where the step outweighs the start of a parallel
region; ``num_threads=1`` keeps every batch serial. Measured speeds are in docs/benchmarks.md.

Ground (z = 0, NED): after each sub-step a vehicle below the ground is put back on it with its
linear and angular velocity zeroed (it rests; it cannot sink). The downward speed it had on
contact is the impact speed; above ``IMPACT_SPEED_LIMIT`` the episode ends ("ground_impact").
A vehicle resting with thrust below weight therefore stays exactly where it is.

Calls: the public functions take the named tuples and hand the compiled ones their plain-tuple form
(``tuple(fleet)``), which each compiled entry point names again (``Fleet(*fleet)``): numba's
dispatcher types a plain tuple of arrays in C, but a named tuple through a slower path that costs a
sizeable share of a single-env step.

Cache: numba's on-disk cache keys each function on its own file's timestamp only, so on its own it
would keep serving a kernel that inlines an edited ``dynamics.py``, ``spaces.py`` or ``reward.py``.
:mod:`quadhover_env.jit_cache` keys it on every source instead: importing ``quadhover_env`` drops
cached kernels built from other sources (``tests/quadhover_env/test_jit_cache.py`` edits a reward weight and
checks the next process flies it).
"""

from __future__ import annotations

from enum import IntEnum
from typing import NamedTuple

import numba
import numpy as np
from numba.core import types
from numba.extending import overload

from . import aero, dynamics, motor, reward, spaces
from .counter_rng import NO_WRAPPERS, fill_ziggurat_normals
from .reward import RW
from .spaces import O
from .state import S
from .vehicle import P

__all__ = ["PARALLEL_MIN_ENVS", "D", "Fleet", "StepIO", "derive", "end_code", "integrate", "observe",
           "needs_derived", "observe_measured", "paper_only", "parallel_chunks", "step"]


class Fleet(NamedTuple):
    """The arrays of N vehicles, row i for vehicle i; the kernel reads them and writes the state ones in place."""

    vehicle: np.ndarray
    """(N, F) float64: each vehicle's description row (columns :class:`~quadhover_env.vehicle.P`)."""
    hover_action: np.ndarray
    """(N,) the action of each vehicle's hover speed (derived from its row: the effort's reference)."""
    sensing: np.ndarray
    """(N,) bool: the vehicle's sensor model is on (derived from its row: a noise or bias std > 0)."""
    target: np.ndarray
    """(N, 3) the hover target, m."""
    state: np.ndarray
    """(N, 12) the rigid-body state (:class:`~quadhover_env.state.S`); written."""
    motor: np.ndarray
    """(N, 4) the actual rotor speeds, rad/s; written."""
    line: np.ndarray
    """(N, L, 4) each vehicle's delay line of rotor-speed commands (a ring indexed by ``steps``); written."""
    command: np.ndarray
    """(N, 4) the commands that reached the motors in the last period; written."""
    steps: np.ndarray
    """(N,) int64: control periods since each episode start (+1 per period flown); written."""
    bias: np.ndarray
    """(N, 12) each episode's constant sensor bias."""
    keys: np.ndarray
    """(N,) uint64: each episode's sensor-noise key (the counter is the period number)."""
    drift: np.ndarray
    """(N, 12) the time-correlated (Gauss-Markov) part of each vehicle's sensor noise; written."""
    derived: np.ndarray
    """(N, len(D)) each vehicle's constants derived from its row for the sub-step and control period
    (:func:`derive`): the motor lag's coefficients and the sensor's Gauss-Markov factors."""
    last: np.ndarray
    """(N, 4) the previous clipped actions (kept only with an ``action_rate`` weight); written."""


class D(IntEnum):
    """Columns of ``Fleet.derived``: the motor lag's coefficients for spinning up (10 from ``LAG_UP``) and
    down (10 from ``LAG_DOWN``), :func:`~quadhover_env.motor.lag_coefficients` of the sub-step; per sensor
    group (:class:`~quadhover_env.vehicle.SN`) the Gauss-Markov factor a = exp(-dt / tau) (from
    ``MARKOV_A``) and the innovation's std sqrt(1 - a^2) std (from ``MARKOV_SPREAD``)."""

    LAG_UP = 0
    LAG_DOWN = 10
    MARKOV_A = 20
    MARKOV_SPREAD = 24
    END = 28


class StepIO(NamedTuple):
    """What a step reads besides the action, and what it writes."""

    wind: np.ndarray
    """(N, 3) the wind of the period, m/s; or (F, N, 3), one per period of a frame-skip step."""
    weights: np.ndarray
    """The reward weights (:meth:`~quadhover_env.reward.RewardWeights.as_array`)."""
    dt: float
    """The control period, s."""
    substeps: int
    """RK4 sub-steps per control period."""
    obs: np.ndarray
    """(N, 12) float32 output: the observation as measured."""
    reward: np.ndarray
    """(N,) output: the reward (from the true state; at frame skip F the mean over the periods flown)."""
    code: np.ndarray
    """(N,) int64 output: the episode-end code (0: flying on; at frame skip F of the last period flown)."""
    last_wind: np.ndarray
    """(N, 3) output at frame skip F: the wind of each vehicle's last period flown (unused at frame skip 1)."""


class _Work(NamedTuple):
    """The RK4 slopes and stage state of one vehicle (reused by the next)."""

    k1: np.ndarray
    k2: np.ndarray
    k3: np.ndarray
    k4: np.ndarray
    tmp: np.ndarray


# Stages and equations are compiled functions of their own, which LLVM inlines into the loop over vehicles
# (``forceinline``: LLVM's alwaysinline). numba-IR inlining (``inline="always"``) gave the same step but
# made the first, cold compile of the kernel ~3x as long (numba copies and re-processes each body at every
# call site); plain calls left to LLVM's heuristics compiled as fast but ran the serial step at 0.3-0.6x,
# the large stages not inlined (docs/benchmarks.md). Only compiled code calls them, so they are built
# without numba's Python and C entry wrappers (a third of a small function's compile); the entry points
# below keep theirs.
_jit = numba.njit(cache=True, error_model="numpy", forceinline=True, **NO_WRAPPERS)
_jit_called = numba.njit(cache=True, error_model="numpy", **NO_WRAPPERS)
_compiled = numba.njit(cache=True, error_model="numpy")
_compiled_parallel = numba.njit(cache=True, error_model="numpy", parallel=True)
_rotor_wrench = _jit(dynamics.rotor_wrench)
_rotor_wrench_squares = _jit(dynamics.rotor_wrench_squares)
_thrust_wrench = _jit(dynamics.thrust_wrench)
_rotor_arms = _jit(dynamics.rotor_arms)
_air_drag = _jit(dynamics.air_drag)
_attitude_trig = _jit(dynamics.attitude_trig)
_rotation_rows = _jit(dynamics.rotation_rows)
_body_airspeed = _jit(dynamics.body_airspeed)
_rotate = _jit(dynamics.rotate)
_rigid_body_rates = _jit(dynamics.rigid_body_rates_trig)
_rotor_aero_body = _jit(dynamics.rotor_aero_body)
_ground_effect_gains = _jit(aero.ground_effect_gains)
_translational_lift = _jit(aero.translational_lift)
_frame_drag = _jit(aero.frame_drag)
_lag_coefficients = _jit(motor.lag_coefficients)
_interval_means = _jit(motor.interval_means)
_action_to_omega = _jit(spaces.action_to_omega)
_hover_reward = _jit(reward.hover_reward)

_TILT, _GROUND, _OUT, _NON_FINITE = 1, 2, 3, 4  # spaces.TERMINATION_REASONS
_POS_LIM, _VEL_LIM, _RATE_LIM = spaces.POSITION_LIMIT, spaces.VELOCITY_LIMIT, spaces.RATE_LIMIT
_TILT_LIM, _IMPACT_LIM = spaces.TILT_LIMIT, spaces.IMPACT_SPEED_LIMIT


@_jit
def _work():
    return _Work(np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12))


# ---- what differs between one period (wind (N, 3)) and F periods (wind (F, N, 3)), chosen when compiled -----
def _periods(wind):
    """The control periods of the step: 1 for a wind (N, 3), F for a wind (F, N, 3)."""
    return 1 if wind.ndim == 2 else wind.shape[0]


def _period_wind(wind, f):
    """The wind (N, 3) of period f."""
    return wind if wind.ndim == 2 else wind[f]


def _keep_last_wind(wind, f, i, last_wind):
    """Row i of ``last_wind`` <- vehicle i's wind in period f (nothing to do for a wind (N, 3): it is the caller's)."""
    if wind.ndim == 3:
        for j in range(3):
            last_wind[i, j] = wind[f, i, j]


@overload(_periods, inline="always")
def _periods_compiled(wind):
    if wind.ndim == 2:
        return lambda wind: 1
    return lambda wind: wind.shape[0]


@overload(_period_wind, inline="always")
def _period_wind_compiled(wind, f):
    if wind.ndim == 2:
        return lambda wind, f: wind
    return lambda wind, f: wind[f]


@overload(_keep_last_wind, inline="always")
def _keep_last_wind_compiled(wind, f, i, last_wind):
    if wind.ndim == 2:
        return lambda wind, f, i, last_wind: None

    def keep(wind, f, i, last_wind):
        for j in range(3):
            last_wind[i, j] = wind[f, i, j]
    return keep


# ---- the stages ------------------------------------------------------------------------------------
# Below the loop over vehicles each stage takes the arrays it uses, not the named tuples: every array an
# inlined function receives is a reference count taken and dropped, so a whole Fleet per stage costs
# a dozen of them per vehicle and period (docs/benchmarks.md has the measured cost).
@_jit
def _derivative(x, wrench, wind, row, out):
    """The paper's vehicle: the 12 state derivatives under the rotor ``wrench`` (thrust, tx, ty, tz),
    linear drag and rigid body."""
    thrust, tx, ty, tz = wrench
    wx, wy, wz = wind
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(x[S.PHI], x[S.THETA], x[S.PSI])
    fx, fy, fz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, row[P.drag_xy], row[P.drag_xy], row[P.drag_z])
    d = _rigid_body_rates(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
        thrust, tx, ty, tz, fx, fy, fz, row[P.m], row[P.g], row[P.Ix], row[P.Iy], row[P.Iz],
    )
    for j in range(12):
        out[j] = d[j]


@_jit_called
def _derivative_full(x, squares, speeds, accels, wind, row, arms, effects, out):
    """The 12 state derivatives of a vehicle with the effects ``effects`` = (ground effect, translational
    lift, rotor drag / flapping, frame drag, trim, rotor inertia) switched on or off, at the (mean)
    squared rotor speeds ``squares``, rotor speeds ``speeds`` and accelerations ``accels``, rotors at
    ``arms`` (:func:`~quadhover_env.dynamics.rotor_arms`).

    Rotor thrusts f_i = b s_i (x the ground-effect gain of rotor i's height) (+ translational lift);
    torques from the rotor positions; body forces (rotor drag, frame drag, trim force) rotated to the
    world once; the rotors' angular momentum L = -J_r (w1 - w2 + w3 - w4) e3 (1 and 3 spin
    counter-clockwise seen from above, about -e3) adds -omega x L and -dL/dt to the torque; the
    paper's linear drag; the rigid body.
    """
    ground, lift, rotor_aero, frame, trim, inertia = effects
    s1, s2, s3, s4 = squares
    wx, wy, wz = wind
    p, q, r = x[S.P], x[S.Q], x[S.R]
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(x[S.PHI], x[S.THETA], x[S.PSI])
    rot = _rotation_rows(sphi, cphi, sth, cth, spsi, cpsi)
    ub, vb, wb = _body_airspeed(rot, x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz)
    rx1, rx2, rx3, rx4, ry1, ry2, ry3, ry4 = arms
    rz = -row[P.hub_height]
    b = row[P.b]
    f1, f2, f3, f4 = b * s1, b * s2, b * s3, b * s4
    if ground:  # rotor i's disc is -(z + R[2] . r_i) above the ground
        radius = row[P.rotor_radius]
        r20, r21, r22 = rot[6], rot[7], rot[8]
        centre = -(x[S.Z] + r22 * rz)
        g1, g2, g3, g4 = _ground_effect_gains(centre - (r20 * rx1 + r21 * ry1), centre - (r20 * rx2 + r21 * ry2),
                                              centre - (r20 * rx3 + r21 * ry3), centre - (r20 * rx4 + r21 * ry4),
                                              radius)
        f1, f2, f3, f4 = f1 * g1, f2 * g2, f3 * g3, f4 * g4
    if lift:  # hub i's in-plane airspeed: v_body + omega x r_i
        kh = row[P.k_h]
        ux, uy = ub + q * rz, vb - p * rz
        f1 += _translational_lift(kh, ux - r * ry1, uy + r * rx1)
        f2 += _translational_lift(kh, ux - r * ry2, uy + r * rx2)
        f3 += _translational_lift(kh, ux - r * ry3, uy + r * rx3)
        f4 += _translational_lift(kh, ux - r * ry4, uy + r * rx4)
    thrust, tx, ty, tz = _thrust_wrench(f1, f2, f3, f4, s1, s2, s3, s4, arms, row[P.k])
    bx, by, bz = 0.0, 0.0, 0.0
    if rotor_aero:
        w1, w2, w3, w4 = speeds
        ax, ay, az, mx, my, mz = _rotor_aero_body(ub, vb, wb, p, q, r, w1, w2, w3, w4, arms, row[P.hub_height],
                                                  row[P.k_d], row[P.k_z], row[P.k_flap])
        bx, by, bz, tx, ty, tz = bx + ax, by + ay, bz + az, tx + mx, ty + my, tz + mz
    if frame:
        dx, dy, dz = _frame_drag(ub, vb, wb, row[P.frame_drag_xy], row[P.frame_drag_z])
        bx, by, bz = bx + dx, by + dy, bz + dz
    if trim:
        bx, by, bz = bx + row[P.trim_force_x], by + row[P.trim_force_y], bz + row[P.trim_force_z]
        tx, ty, tz = tx + row[P.trim_torque_x], ty + row[P.trim_torque_y], tz + row[P.trim_torque_z]
    if inertia:  # -omega x L = J_r W (q, -p, 0) and -dL/dt = J_r W' e3, W = w1 - w2 + w3 - w4
        w1, w2, w3, w4 = speeds
        a1, a2, a3, a4 = accels
        spin = row[P.rotor_inertia] * (w1 - w2 + w3 - w4)
        tx, ty, tz = tx + spin * q, ty - spin * p, tz + row[P.rotor_inertia] * (a1 - a2 + a3 - a4)
    fx, fy, fz = _rotate(rot, bx, by, bz)
    lx, ly, lz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, row[P.drag_xy], row[P.drag_xy], row[P.drag_z])
    d = _rigid_body_rates(
        sphi, cphi, sth, cth, spsi, cpsi, x[S.VX], x[S.VY], x[S.VZ], p, q, r,
        thrust, tx, ty, tz, fx + lx, fy + ly, fz + lz, row[P.m], row[P.g], row[P.Ix], row[P.Iy], row[P.Iz],
    )
    for j in range(12):
        out[j] = d[j]


@_jit
def _slope(x, squares, speeds, accels, wrench, wind, row, geometry, out):
    """One RK4 stage's derivative: the full model, or the paper's under its rotor ``wrench``.

    ``geometry`` None (a fleet of paper vehicles: numba compiles this function without the full model)
    or (rotor arms, effects, full) (full: the vehicle uses the full model, which computes its own wrench)."""
    if geometry is not None and geometry[2]:
        _derivative_full(x, squares, speeds, accels, wind, row, geometry[0], geometry[1], out)
    else:
        _derivative(x, wrench, wind, row, out)


@_jit
def _paper_wrench(squares, row, geometry):
    """The paper's rotor wrench of the squared speeds, where :func:`_slope` uses it (zeros for the full model)."""
    if geometry is not None and geometry[2]:
        return 0.0, 0.0, 0.0, 0.0
    s1, s2, s3, s4 = squares
    return _rotor_wrench_squares(s1, s2, s3, s4, row[P.b], row[P.d], row[P.k])


@_jit
def _lagged(m, c, up, down):
    """:func:`~quadhover_env.motor.interval_means` of one rotor, spinning up (c > m) or down."""
    return _interval_means(m, c, up if c > m else down)


@_jit
def _rk4_vehicle(x, row, command, motor, lag, geometry, wind, h, substeps, work):
    """``substeps`` RK4 sub-steps of one vehicle (state ``x``) from the rotor speeds ``motor`` under the
    rotor-speed ``command``, both 4-tuples; ``lag``: (lagging, the motor lag's coefficients for spinning
    up and down (:func:`~quadhover_env.motor.lag_coefficients`)); ``geometry``: see :func:`_slope`.

    Each RK4 stage sees the rotors' exact mean speed and squared speed over its share of the
    sub-step (:mod:`quadhover_env.motor`); an instant motor is at its command. Everything per
    vehicle is a scalar or a tuple of scalars (rotor speeds, wrenches): LLVM keeps them in
    registers, where small arrays would be memory it must assume aliased.
    Returns the largest impact speed and the four rotor speeds at the end.
    """
    lagging, up, down = lag
    c1, c2, c3, c4 = command
    m1, m2, m3, m4 = motor
    k1, k2, k3, k4, tmp = work
    impact = 0.0
    if not lagging:  # instant motors: every stage at the command, one wrench for the whole period
        w0 = wm = wf = (c1, c2, c3, c4)
        s0 = sm = sf = (c1 * c1, c2 * c2, c3 * c3, c4 * c4)
        r0 = rm = rf = (0.0, 0.0, 0.0, 0.0)
        t0 = tm = tf = _paper_wrench(s0, row, geometry)
    for _ in range(substeps):
        if lagging:
            a1, b1, a2, b2, a3, b3, u1, v1, y1, m1 = _lagged(m1, c1, up, down)
            d1, e1, d2, e2, d3, e3, u2, v2, y2, m2 = _lagged(m2, c2, up, down)
            g1, j1, g2, j2, g3, j3, u3, v3, y3, m3 = _lagged(m3, c3, up, down)
            n1, o1, n2, o2, n3, o3, u4, v4, y4, m4 = _lagged(m4, c4, up, down)
            w0, wm, wf = (a1, d1, g1, n1), (a2, d2, g2, n2), (a3, d3, g3, n3)
            s0, sm, sf = (b1, e1, j1, o1), (b2, e2, j2, o2), (b3, e3, j3, o3)
            r0, rm, rf = (u1, u2, u3, u4), (v1, v2, v3, v4), (y1, y2, y3, y4)
            t0, tm, tf = _paper_wrench(s0, row, geometry), _paper_wrench(sm, row, geometry), _paper_wrench(sf, row,
                                                                                                           geometry)
        _slope(x, s0, w0, r0, t0, wind, row, geometry, k1)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k1[j]
        _slope(tmp, sm, wm, rm, tm, wind, row, geometry, k2)
        for j in range(12):
            tmp[j] = x[j] + 0.5 * h * k2[j]
        _slope(tmp, sm, wm, rm, tm, wind, row, geometry, k3)
        for j in range(12):
            tmp[j] = x[j] + h * k3[j]
        _slope(tmp, sf, wf, rf, tf, wind, row, geometry, k4)
        for j in range(12):
            x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        if x[S.Z] > 0.0:  # below the ground: put it back, at rest
            if x[S.VZ] > impact:
                impact = x[S.VZ]
            x[S.Z] = 0.0
            for j in range(S.VX, 12):
                x[j] = 0.0
    if not lagging:
        m1, m2, m3, m4 = c1, c2, c3, c4
    return impact, m1, m2, m3, m4


_NO_LAG = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@_jit
def _coefficients(c, first):
    """The 10 lag coefficients of row ``c`` of ``Fleet.derived`` from column ``first``, as a tuple."""
    return (c[first], c[first + 1], c[first + 2], c[first + 3], c[first + 4], c[first + 5], c[first + 6],
            c[first + 7], c[first + 8], c[first + 9])


@_jit
def _integrate_row(i, state, command, motor, wind, vehicle, derived, h, substeps, work, model):
    """Vehicle i over one control period under ``wind`` (N, 3) (its rotor speeds ``motor[i]`` updated);
    returns its impact speed. The stages its description switches off are skipped; ``model`` None: a
    fleet of paper vehicles (the full model is not compiled in)."""
    row = vehicle[i]
    if model is None:  # the paper's instant motors (numba compiles this variant without the lag)
        lag = (False, _NO_LAG, _NO_LAG)
    elif row[P.motor_tau] > 0.0 or row[P.motor_tau_down] > 0.0 or row[P.rotor_inertia] > 0.0:
        lag = (True, _coefficients(derived[i], D.LAG_UP), _coefficients(derived[i], D.LAG_DOWN))
    else:  # not read
        lag = (False, _NO_LAG, _NO_LAG)
    c = (command[i, 0], command[i, 1], command[i, 2], command[i, 3])
    m = (motor[i, 0], motor[i, 1], motor[i, 2], motor[i, 3]) if lag[0] else c
    w = (wind[i, 0], wind[i, 1], wind[i, 2])
    impact, m1, m2, m3, m4 = _rk4_vehicle(state[i], row, c, m, lag, _model_geometry(model, row), w, h, substeps, work)
    motor[i, 0], motor[i, 1], motor[i, 2], motor[i, 3] = m1, m2, m3, m4
    return impact


@_jit
def _geometry(row):
    """(rotor arms, effects, full) of a description row: see :func:`_slope`."""
    layout_x = row[P.layout] != 0.0
    effects = (
        row[P.ground_effect] != 0.0,
        row[P.k_h] != 0.0,
        row[P.k_d] != 0.0 or row[P.k_z] != 0.0 or row[P.k_flap] != 0.0,
        row[P.frame_drag_xy] != 0.0 or row[P.frame_drag_z] != 0.0,
        (row[P.trim_force_x] != 0.0 or row[P.trim_force_y] != 0.0 or row[P.trim_force_z] != 0.0
         or row[P.trim_torque_x] != 0.0 or row[P.trim_torque_y] != 0.0 or row[P.trim_torque_z] != 0.0),
        row[P.rotor_inertia] != 0.0,
    )
    full = layout_x or effects[0] or effects[1] or effects[2] or effects[3] or effects[4] or effects[5]
    return _rotor_arms(row[P.d], layout_x), effects, full


def _model_geometry(model, row):
    """None for a fleet of paper vehicles (``model`` None), else :func:`_geometry` of the row: chosen when
    compiled, so the full model's kernel compiles one RK4 (a branch on ``model`` at run time had numba type
    and compile the paper fleet's RK4 in it too, its dead branch: half a second of a cold compile)."""
    return None if model is None else _geometry(row)


@overload(_model_geometry, inline="always")
def _model_geometry_compiled(model, row):
    if isinstance(model, types.NoneType):
        return lambda model, row: None
    return lambda model, row: _geometry(row)


@_jit
def _command_row(i, action, vehicle, hover_action, steps, line, command, last, track):
    """Clip vehicle i's action, map it to rotor speeds, pass them through its delay line; returns
    the effort sum_j (a_j - a_hover)^2 and, if ``track``, the change sum_j (a_j - last_j)^2
    (``last`` <- a; untouched and 0 otherwise)."""
    row = vehicle[i]
    length = line.shape[1]
    k = steps[i]
    delay = int(row[P.delay_steps])
    e = 0.0
    change = 0.0
    for j in range(4):
        a = min(max(action[i, j], -1.0), 1.0)
        c = _action_to_omega(a, row[P.omega_max])
        e += (a - hover_action[i]) ** 2
        if track:
            change += (a - last[i, j]) ** 2
            last[i, j] = a
        if length > 1:  # ring buffer: slot k % L takes this command, the one of step k - delay comes out
            line[i, k % length, j] = c
            c = line[i, (k - delay + length) % length, j]
        command[i, j] = c
    return e, change


@_jit
def _observe_row(i, state, target, obs):
    """Row i of ``obs``: vehicle i's true observation, clipped to the observation space."""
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
def _reward_row(o, effort, change, w):
    """The reward of the true observation ``o`` (12,) with the action's effort and change, weights ``w``."""
    return _hover_reward(
        o[O.EX], o[O.EY], o[O.EZ], o[O.PHI], o[O.THETA], o[O.PSI], o[O.VX], o[O.VY], o[O.VZ], o[O.P], o[O.Q], o[O.R],
        effort, change, w[RW.ACTION_RATE], w[RW.EFFORT], w[RW.POSITION_L1], w[RW.POSITION], w[RW.TILT], w[RW.YAW],
        w[RW.VELOCITY], w[RW.RATE],
    )


@_compiled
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
def _measure_row(i, obs, vehicle, derived, bias, drift, key, counter, noise):
    """The sensor model on row i of ``obs``: + bias + noise, re-clipped. A group with correlation time
    tau > 0 adds its Gauss-Markov state ``drift[i]`` (counter 0, an episode start: std x normal, its
    stationary law; after: a drift + sqrt(1 - a^2) std x normal, a = exp(-dt / tau), from ``derived``);
    tau = 0 adds std x normal (white). The normals are the counter-based ones of (key, counter)."""
    row = vehicle[i]
    fill_ziggurat_normals(key, counter, noise)
    for g in range(4):  # O groups of 3 (position, angle, velocity, rate) are the sensor's noise columns
        std = row[P.noise_position + g]
        correlated = row[P.noise_tau_position + g] > 0.0
        a, spread = derived[i, D.MARKOV_A + g], derived[i, D.MARKOV_SPREAD + g]
        limit = _POS_LIM if g == 0 else (np.pi if g == 1 else (_VEL_LIM if g == 2 else _RATE_LIM))
        for j in range(3 * g, 3 * g + 3):
            if correlated:
                drift[i, j] = std * noise[j] if counter == 0 else a * drift[i, j] + spread * noise[j]
                v = obs[i, j] + bias[i, j] + drift[i, j]
            else:
                v = obs[i, j] + bias[i, j] + std * noise[j]
            if j == O.PSI:  # re-wrapped into [-pi, pi): the true yaw is, and the error is far below a turn
                v = (v + np.pi) % (2.0 * np.pi) - np.pi if abs(v) > 3.0 else v
            else:
                v = min(max(v, -limit), limit)
            obs[i, j] = v


@_jit
def _finite_row(i, obs):
    """Row i of ``obs`` with its NaN entries set to 0 (the clipping has already mapped +-inf to the bounds)."""
    for j in range(12):
        if obs[i, j] != obs[i, j]:
            obs[i, j] = 0.0


# ---- the loop over vehicles: the stages, written once ---------------------------------------------------
# A compiled function of its own, called (not inlined) by the entry points: inlined into a prange loop,
# its writes through the arrays of a named tuple were dropped by numba's parfor pass (numba 0.68;
# tests/test_vehicle.py compares threaded and serial batches).
@_jit_called
def _vehicles(lo, hi, fleet, io, action, model):
    """Vehicles lo..hi-1, one after the other (its data stays in L1, where a pass per stage over every
    vehicle would re-read all of them each time), each through the control periods of the step in
    turn until its episode ends; each period runs the stages of the module docstring, in order. The
    reward is the mean over the periods flown, the code and ``last_wind`` those of the last one.

    One period (``io.wind`` (N, 3)) and F periods are two compiled versions of this function: for
    the first the period loop runs once by construction (a loop run a runtime number of times, even
    once, slowed the realistic vehicle at frame skip 1)."""
    vehicle, hover_action, sensing, target = fleet.vehicle, fleet.hover_action, fleet.sensing, fleet.target
    state, motor, line, command, steps = fleet.state, fleet.motor, fleet.line, fleet.command, fleet.steps
    bias, keys, last, drift, derived = fleet.bias, fleet.keys, fleet.last, fleet.drift, fleet.derived
    wind, weights, obs, reward, code, last_wind = io.wind, io.weights, io.obs, io.reward, io.code, io.last_wind
    substeps = io.substeps
    h = io.dt / substeps
    work = _work()
    noise = np.empty(12)
    track = weights[RW.ACTION_RATE] != 0.0
    periods = _periods(wind)
    for i in range(lo, hi):
        total = 0.0
        flown = 0
        for f in range(periods):
            effort, change = _command_row(i, action, vehicle, hover_action, steps, line, command, last, track)
            impact = _integrate_row(i, state, command, motor, _period_wind(wind, f), vehicle, derived, h, substeps,
                                    work, model)
            _observe_row(i, state, target, obs)
            r = _reward_row(obs[i], effort, change, weights)
            code[i] = end_code(state[i], target[i], impact)
            if model is not None and sensing[i]:
                _measure_row(i, obs, vehicle, derived, bias, drift, keys[i], np.uint64(steps[i] + 1), noise)
            if code[i] == _NON_FINITE:
                _finite_row(i, obs)
                r = 0.0
            total += r
            flown += 1
            steps[i] += 1
            if code[i] != 0:  # the episode ended in this period: the vehicle is not flown on
                break
        reward[i] = total / flown
        _keep_last_wind(wind, flown - 1, i, last_wind)


@_compiled
def _run(fleet, io, action, model):
    named, out = Fleet(*fleet), StepIO(*io)
    _vehicles(0, named.state.shape[0], named, out, action, model)


@_compiled_parallel
def _run_threads(chunks, fleet, io, action, model):
    named, out = Fleet(*fleet), StepIO(*io)
    n = named.state.shape[0]
    for c in numba.prange(chunks):
        _vehicles(c * n // chunks, (c + 1) * n // chunks, named, out, action, model)


def step(fleet: Fleet, io: StepIO, action: np.ndarray, chunks: int = 1, paper_only: bool = False) -> None:
    """One env step of N vehicles under ``action`` (N, 4) float64, finite (checked by the caller), in place.

    ``io.wind`` (N, 3): one control period (``frame_skip`` 1). ``io.wind`` (F, N, 3): F periods under
    the held action, each vehicle until its episode ends. ``fleet.steps`` advances by the periods
    flown. ``chunks`` > 1: the vehicles in that many blocks on numba's threads (the same results).
    ``paper_only``: every vehicle is the paper's model (:func:`paper_only`): numba compiles a kernel
    without the full model, the motor lag and the sensor stage, a third of the whole to compile on a
    cold cache.
    """
    model = None if paper_only else 0
    if chunks > 1:
        _run_threads(chunks, tuple(fleet), tuple(io), action, model)
    else:
        _run(tuple(fleet), tuple(io), action, model)


def paper_only(descriptions: np.ndarray) -> bool:
    """Whether every description row (N, F) is the paper's model: ``+`` layout, instant motors, no ground
    effect, rotor inertia, rotor or frame aerodynamics, trim or sensor model (a delay is in the paper
    kernel too). Its kernel leaves the rest out: the ideal vehicle's step as fast as before they existed
    (the motor lag's code alone, never run, slowed it by ~10 %, docs/benchmarks.md)."""
    d = np.asarray(descriptions)
    off = [P.motor_tau, P.motor_tau_down, P.layout, P.ground_effect, P.rotor_inertia, P.k_h, P.k_d, P.k_z,
           P.k_flap, P.frame_drag_xy, P.frame_drag_z, *range(P.trim_force_x, P.trim_torque_z + 1),
           *range(P.noise_position, P.noise_bias_rate + 1)]
    return bool(np.all(d[:, off] == 0.0))


PARALLEL_MIN_ENVS = 1024
"""Batches at least this large are stepped on numba's threads (unless ``num_threads=1``)."""


def parallel_chunks(num_envs: int, num_threads: int | None) -> int:
    """Blocks to split a batch into: 1 (serial) below PARALLEL_MIN_ENVS or with one thread.

    A small batch does not ask numba for its thread count: that starts numba's threading layer
    (OpenMP here), which raises OpenMP's thread count to the core count, and torch, unless told
    otherwise, follows it, so a client relying on ``OMP_NUM_THREADS=1`` got 2 torch threads (much
    slower SAC gradient steps with the other core busy, docs/ecosystem.md)."""
    if num_envs < PARALLEL_MIN_ENVS:
        return 1
    threads = numba.get_num_threads() if num_threads is None else int(num_threads)
    return max(1, min(threads, numba.config.NUMBA_NUM_THREADS))  # type: ignore[attr-defined]  # numba sets it at import


# ---- observation and integration alone -----------------------------------------------------------------
def observe(fleet: Fleet, obs: np.ndarray) -> None:
    """Fill ``obs`` (N, 12) float32 with the true observation of every vehicle, clipped (the compiled
    entry of :func:`observe_measured` without the sensor stage: the paper fleet's, compiled once)."""
    _observe_measured(np.arange(len(fleet.state)), tuple(fleet), obs, None)


@_compiled
def _observe_measured(index, fleet, obs, model):
    named = Fleet(*fleet)
    noise = np.empty(12)
    for i in index:
        _observe_row(i, named.state, named.target, obs)
        if model is not None and named.sensing[i]:
            _measure_row(i, obs, named.vehicle, named.derived, named.bias, named.drift, named.keys[i], np.uint64(0),
                         noise)


def observe_measured(index: np.ndarray, fleet: Fleet, obs: np.ndarray, paper_only: bool = False) -> None:
    """Rows ``index`` of ``obs``: the observation at an episode start (noise counter 0), as measured
    (``paper_only``: no vehicle has a sensor model, see :func:`step`)."""
    _observe_measured(index, tuple(fleet), obs, None if paper_only else 0)


@_compiled
def _integrate(fleet, wind, dt, substeps):
    named = Fleet(*fleet)
    impact = np.zeros(named.state.shape[0])
    h = dt / substeps
    work = _work()
    for i in range(named.state.shape[0]):
        impact[i] = _integrate_row(i, named.state, named.command, named.motor, wind, named.vehicle, named.derived, h,
                                   substeps, work, 0)
    return impact


def integrate(fleet: Fleet, wind: np.ndarray, dt: float, substeps: int) -> np.ndarray:
    """Advance ``fleet.state`` and the rotor speeds ``fleet.motor`` in place by ``dt`` under the held
    ``fleet.command`` and ``wind`` (N, 3) (the integrate stage alone; with ``motor_tau`` = 0 the
    rotors run at the command). ``fleet.derived`` is refilled for this ``dt`` first. Returns each
    vehicle's largest ground-impact speed, m/s (0 if none)."""
    derive(fleet, np.arange(len(fleet.state)), dt, substeps)
    return _integrate(tuple(fleet), wind, dt, substeps)


@_compiled
def _derive(vehicle, rows, h, dt, derived):
    for i in rows:
        row = vehicle[i]
        up, down = _lag_coefficients(row[P.motor_tau], h), _lag_coefficients(row[P.motor_tau_down], h)
        for j in range(10):
            derived[i, D.LAG_UP + j] = up[j]
            derived[i, D.LAG_DOWN + j] = down[j]
        for g in range(4):
            tau, std = row[P.noise_tau_position + g], row[P.noise_position + g]
            a, spread = 0.0, std
            if tau > 0.0:
                a = np.exp(-dt / tau)
                spread = np.sqrt(-np.expm1(-2.0 * dt / tau)) * std
            derived[i, D.MARKOV_A + g] = a
            derived[i, D.MARKOV_SPREAD + g] = spread


def needs_derived(descriptions: np.ndarray) -> bool:
    """Whether any description row (N, F) has a motor lag, a rotor inertia or a correlated sensor group
    (else ``Fleet.derived`` is never read and need not be filled)."""
    d = np.asarray(descriptions)
    cols = [P.motor_tau, P.motor_tau_down, P.rotor_inertia, *range(P.noise_tau_position, P.noise_tau_rate + 1)]
    return bool(np.any(d[:, cols] != 0.0))


def derive(fleet: Fleet, rows: np.ndarray, dt: float, substeps: int) -> None:
    """Fill rows ``rows`` of ``fleet.derived`` from their vehicles' descriptions for the control period
    ``dt`` and ``substeps`` sub-steps (what a reset or a new vehicle needs before the next step)."""
    _derive(fleet.vehicle, np.asarray(rows, dtype=np.int64), dt / substeps, dt, fleet.derived)
