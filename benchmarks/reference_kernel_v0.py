"""REFERENCE ONLY: the ideal-vehicle kernel as it was at commit f68c01d, before the realism work.

benchmarks/bench_env.py times it in the same process as today's kernel, so "the ideal preset is no
slower than before" is a measured ratio, not a memory. Not used by the package.

Original docstring:

The compiled per-control-step kernel shared by the single and the batched environment.

It compiles (numba, cached on disk) the element-wise physics of :mod:`quadhover_env.dynamics`, the
action map of :mod:`quadhover_env.spaces` and the reward of :mod:`quadhover_env.reward`, and runs,
for each of N vehicles in one call: action -> rotor speeds, ``substeps`` RK4 sub-steps with the wind
held over the control step, ground contact after each sub-step, then observation, reward and
episode-end code. The loop over vehicles is compiled, so N = 1 (the single env) and N = 4096 run
the same instructions per vehicle and give bit-identical results.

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

import reference_dynamics_v1 as frozen
from quadhover_env import dynamics, reward, spaces
from quadhover_env.spaces import O
from quadhover_env.state import S
from reference_kernel_v1 import P  # the parameter slots of kernels v0 and v1 (v0 reads the first 12)

# dynamics.rigid_body_rates as it was at f68c01d (it now shares its trigonometry with the aerodynamics)
def rigid_body_rates(phi, theta, psi, vx, vy, vz, p, q, r, thrust, tau_x, tau_y, tau_z, fx, fy, fz, m, g, ix, iy, iz):
    """Newton-Euler with ZYX Euler angles; returns the 12 state derivatives in :class:`S` order."""
    sphi, cphi = np.sin(phi), np.cos(phi)
    sth, cth = np.sin(theta), np.cos(theta)
    spsi, cpsi = np.sin(psi), np.cos(psi)
    # third column of R: the body z axis in world coordinates; thrust acts along -z_b
    a_over_m = thrust / m
    ax = -(cphi * sth * cpsi + sphi * spsi) * a_over_m + fx / m
    ay = -(cphi * sth * spsi - sphi * cpsi) * a_over_m + fy / m
    az = g - cphi * cth * a_over_m + fz / m
    # Euler-angle rates (ZYX)
    tth = sth / cth
    phi_dot = p + (sphi * q + cphi * r) * tth
    theta_dot = cphi * q - sphi * r
    psi_dot = (sphi * q + cphi * r) / cth
    # Euler's rotation equations, J diagonal: J w' = tau - w x J w
    p_dot = (tau_x - (iz - iy) * q * r) / ix
    q_dot = (tau_y - (ix - iz) * p * r) / iy
    r_dot = (tau_z - (iy - ix) * p * q) / iz
    return vx, vy, vz, phi_dot, theta_dot, psi_dot, ax, ay, az, p_dot, q_dot, r_dot


_jit = numba.njit(error_model="numpy", inline="always")
_rotor_wrench = _jit(frozen.rotor_wrench)
_air_drag = _jit(dynamics.air_drag)
_rigid_body_rates = _jit(rigid_body_rates)
_action_to_omega = _jit(spaces.action_to_omega)
_hover_reward = _jit(reward.hover_reward)

_TILT, _GROUND, _OUT = 1, 2, 3
_POS_LIM, _VEL_LIM, _RATE_LIM = spaces.POSITION_LIMIT, spaces.VELOCITY_LIMIT, spaces.RATE_LIMIT
_TILT_LIM, _IMPACT_LIM = spaces.TILT_LIMIT, spaces.IMPACT_SPEED_LIMIT


@_jit
def _derivative(x, thrust, tx, ty, tz, wx, wy, wz, prm, out):
    fx, fy, fz = _air_drag(x[S.VX], x[S.VY], x[S.VZ], wx, wy, wz, prm[P.DRAG_X], prm[P.DRAG_Y], prm[P.DRAG_Z])
    d = _rigid_body_rates(
        x[S.PHI], x[S.THETA], x[S.PSI], x[S.VX], x[S.VY], x[S.VZ], x[S.P], x[S.Q], x[S.R],
        thrust, tx, ty, tz, fx, fy, fz, prm[P.MASS], prm[P.GRAVITY], prm[P.IX], prm[P.IY], prm[P.IZ],
    )
    for j in range(12):
        out[j] = d[j]


@_jit
def _integrate_range(lo, hi, state, omega, wind, prm, dt, substeps, impact):
    h = dt / substeps
    k1, k2, k3, k4, tmp = np.empty(12), np.empty(12), np.empty(12), np.empty(12), np.empty(12)
    for i in range(lo, hi):
        x = state[i]
        thrust, tx, ty, tz = _rotor_wrench(
            omega[i, 0], omega[i, 1], omega[i, 2], omega[i, 3], prm[P.THRUST_COEF], prm[P.ARM], prm[P.TORQUE_COEF]
        )
        wx, wy, wz = wind[i, 0], wind[i, 1], wind[i, 2]
        impact[i] = 0.0
        for _ in range(substeps):
            _derivative(x, thrust, tx, ty, tz, wx, wy, wz, prm, k1)
            for j in range(12):
                tmp[j] = x[j] + 0.5 * h * k1[j]
            _derivative(tmp, thrust, tx, ty, tz, wx, wy, wz, prm, k2)
            for j in range(12):
                tmp[j] = x[j] + 0.5 * h * k2[j]
            _derivative(tmp, thrust, tx, ty, tz, wx, wy, wz, prm, k3)
            for j in range(12):
                tmp[j] = x[j] + h * k3[j]
            _derivative(tmp, thrust, tx, ty, tz, wx, wy, wz, prm, k4)
            for j in range(12):
                x[j] = x[j] + (h / 6.0) * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
            if x[S.Z] > 0.0:  # below the ground: put it back, at rest
                if x[S.VZ] > impact[i]:
                    impact[i] = x[S.VZ]
                x[S.Z] = 0.0
                for j in range(S.VX, 12):
                    x[j] = 0.0


@numba.njit(error_model="numpy")
def integrate(state, omega, wind, prm, dt, substeps):
    """Advance ``state`` (N, 12) in place by ``dt`` with rotor speeds (N, 4) and wind (N, 3) held.

    Returns the largest ground-impact speed (m/s) of each vehicle during the step (0 if none).
    """
    impact = np.zeros(state.shape[0])
    _integrate_range(0, state.shape[0], state, omega, wind, prm, dt, substeps, impact)
    return impact


@_jit
def _step_range(lo, hi, state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, omega, impact):
    for i in range(lo, hi):
        effort = 0.0
        for j in range(4):
            a = min(max(action[i, j], -1.0), 1.0)
            omega[i, j] = _action_to_omega(a, prm[P.OMEGA_MAX])
            effort += (a - hover_action) ** 2
        rew[i] = effort  # kept here until the observation exists
    _integrate_range(lo, hi, state, omega, wind, prm, dt, substeps, impact)
    _observe_range(lo, hi, state, target, obs)
    for i in range(lo, hi):
        o = obs[i]
        rew[i] = _hover_reward(
            o[O.EX], o[O.EY], o[O.EZ], o[O.PHI], o[O.THETA], o[O.PSI],
            o[O.VX], o[O.VY], o[O.VZ], o[O.P], o[O.Q], o[O.R], rew[i],
        )
        code[i] = end_code(state[i], target[i], impact[i])


@numba.njit(error_model="numpy")
def step(state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code, omega):
    """One control step for N vehicles: clip action, integrate, then fill obs, reward and end code.

    ``action`` (N, 4) must be finite (checked by the caller). Outputs, written in place: ``obs``
    (N, 12) float32, ``rew`` (N,), ``code`` (N,) int and the applied rotor speeds ``omega`` (N, 4).
    """
    impact = np.empty(state.shape[0])
    _step_range(0, state.shape[0], state, action, wind, target, prm, dt, substeps, hover_action, obs, rew, code,
                omega, impact)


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
def _observe_range(lo, hi, state, target, obs):
    two_pi = 2.0 * np.pi
    for i in range(lo, hi):
        x = state[i]
        for j in range(3):
            obs[i, O.EX + j] = min(max(x[S.X + j] - target[i, j], -_POS_LIM), _POS_LIM)
            obs[i, O.VX + j] = min(max(x[S.VX + j], -_VEL_LIM), _VEL_LIM)
            obs[i, O.P + j] = min(max(x[S.P + j], -_RATE_LIM), _RATE_LIM)
        obs[i, O.PHI] = min(max(x[S.PHI], -np.pi), np.pi)
        obs[i, O.THETA] = min(max(x[S.THETA], -np.pi), np.pi)
        psi = (x[S.PSI] + np.pi) % two_pi - np.pi
        obs[i, O.PSI] = min(max(psi, -np.pi), np.pi)


@numba.njit(error_model="numpy")
def observe(state, target, obs):
    """Fill ``obs`` (N, 12) float32 from ``state`` (N, 12) and ``target`` (N, 3), clipped to the space."""
    _observe_range(0, state.shape[0], state, target, obs)
