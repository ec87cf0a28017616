"""QuadHover against an independent simulator: drone-models' first-principles quadrotor (PyPI ``drone-models``
0.1.0, the physics of utiasDSL's crazyflow), both flown through identical open-loop rotor commands.

Both start in the air, 2 m up, at rest and at hover, without wind, and get the same rotor-speed commands, held
over each 10 ms control period, 0.8 s each (:func:`sequences`): hover trim; a collective step (+5 % of the hover
speed for 0.4 s); roll and pitch doublets (one side against the other, 0.2 s each way); a yaw step (the
counter-clockwise pair against the clockwise pair, 0.4 s); each after 0.1 s of hover. QuadHover flies them in
the env's simulator (:class:`~quadhover_env.simulator.HoverSimulator`, the commands as actions, one RK4 step a
period: the env's default); drone-models' derivative is integrated here by RK4 at 2.5 ms (its own error: < 1e-9
in every quantity, against 0.5 ms). Compared at every period boundary: position (m), attitude (the angle of
the rotation from one attitude to the other, rad), world velocity (m/s), body rates (rad/s), each the largest
difference over the flight. Every comparison runs with the motor lag off (rotors at the command; drone-models
without its rotor state) and on.

Frames: drone-models' world is z-up, its body FLU; QuadHover's NED and FRD. Each is the other turned half a turn
about x, F = diag(1, -1, -1): p = F p_dm, v = F v_dm, omega = F omega_dm, R = F R_dm F (roll the same, pitch and
yaw change sign). drone-models' attitude is integrated here from its body rates (q' = q (x) (omega, 0) / 2, xyzw,
renormalised every step): its ``quat_dot`` (``utils.rotation.ang_vel2quat_dot``) applies the matrix of the
scalar-first form to its scalar-last quaternion, and its docstring warns against integrating it.

1. The paper's ``+`` vehicle written in drone-models' parameters (:func:`paper_in_drone_models`): the same
   equations in both, so they agree to the integrators' error. Measured: 4e-9 (m, m/s; angles and rates
   ~1e-13) lag off, 5e-9 lag on (QuadHover's motor stage keeps RK4's fourth order for a lag this slow,
   quadhover_env/motor.py). Tolerances: 1e-7 lag off, 3e-5 lag on.
2. The Crazyflie in the same equations (:func:`same_equations`): drone-models' ``cf2x_L250`` (mass, inertia,
   lever arm, mixing matrix) with QuadHover's thrust, torque, lag and isotropic drag, against
   ``VEHICLES["crazyflie"]`` with drag_z = drag_xy and no ground effect. It checks the x layout, the motor map
   M1..M4 -> rotors 3, 2, 1, 4, and the spin directions (the yaw step turns the nose right in drone-models and
   in QuadHover by the same angle). Measured 8e-9 lag off, 1e-8 lag on; tolerances as in 1.
3. The Crazyflie as drone-models has it (``cf2x_L250``, its propeller inertia included) against
   ``VEHICLES["crazyflie"]`` (ground effect on; the same rotor inertia; both without it with instant motors).
   Each error is at most 7 % of the motion it measures
   (:data:`RELATIVE`; the motion: the largest departure of drone-models' flight from its start) plus a floor
   (:data:`FLOOR`). The 7 %: QuadHover's thrust b w^2 is the quadratic through drone-models' a1 n + a2 n^2 at
   hover, so both hover at the same speed, but its slope there is 6.1 % lower (a1 < 0): a step of rotor speed
   about hover moves QuadHover's thrust and roll and pitch torque 6.1 % less, and its collective, roll and pitch
   responses are 6.0-6.3 % smaller (measured). The rest is smaller: body- against world-axes drag 0.34 % of the
   velocity (roll, pitch); drone-models' spin-down lag 1 / (c3 (u + n)), QuadHover's at hover, 0.3 % of the yaw
   step (lag on; the yaw step is exact lag off: k matches the torque curve's slope at hover, where the torques
   cancel). The floor, about twice what it covers: the ground effect (QuadHover's only; 9e-6 of the thrust at
   2 m: 2.5e-5 m and 6e-5 m/s over the hover flight) and the yaw step's second-order thrust (a2 against b: 1.2e-4
   m, 2.6e-4 m/s); 1e-5 rad and rad/s where the hover flight's errors are 0. Every difference's size alone is in
   docs/physics.md ("Agreement with drone-models (the Crazyflie)"); ``python
   tests/quadhover_env/test_agreement_drone_models.py`` prints the tables.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import sys
from collections.abc import Callable

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from quadhover_env import VEHICLES, EnvOptions, Vehicle
from quadhover_env.params import QuadParams
from quadhover_env.scenarios import DT
from quadhover_env.simulator import HoverSimulator
from quadhover_env.spaces import omega_to_action
from quadhover_env.state import S
from quadhover_env.vehicle import P

pytestmark = pytest.mark.skipif(sys.version_info < (3, 11), reason="drone-models needs Python >= 3.11 (tomllib)")

RPM = 60.0 / (2.0 * math.pi)
"""RPM per rad/s (drone-models' rotor speeds are RPM)."""
FLIP = np.diag([1.0, -1.0, -1.0])
"""NED <-> drone-models' z-up world and FRD <-> FLU body: half a turn about x (its own inverse)."""
H_DM = 0.0025
"""drone-models' RK4 step, s."""
ALTITUDE = 2.0
"""Start altitude, m."""
PERIODS = 80
"""Control periods per sequence (0.8 s)."""
SEQUENCES = ("hover", "collective", "roll", "pitch", "yaw")
QUANTITIES = ("position", "attitude", "velocity", "rates")
SAME = {False: 1e-7, True: 3e-5}
"""Tolerances of the same equations in both (m, rad, m/s, rad/s), motor lag off and on."""
RELATIVE = 0.07
"""The Crazyflie as drone-models has it: each error at most this share of the motion it measures ..."""
FLOOR = {"position": 3e-4, "attitude": 1e-5, "velocity": 6e-4, "rates": 1e-5}
"""... plus this (m, rad, m/s, rad/s)."""


def _drone_models():
    """drone-models' first-principles ``dynamics`` and ``load_params``.

    drone-models refuses to import once scipy is imported unless SCIPY_ARRAY_API=1 (it wants scipy's array API
    mode for array libraries other than numpy). The suite imports scipy without it (this module too), and
    drone-models' numpy path gives bit-identical derivatives in either mode (checked when this test was
    written), so the flag is set for the import only and put back: scipy and every subprocess a later test
    starts see the environment unchanged.
    """
    saved = os.environ.get("SCIPY_ARRAY_API")
    os.environ["SCIPY_ARRAY_API"] = "1"
    try:
        from drone_models.core import load_params
        from drone_models.first_principles import dynamics
    finally:
        if saved is None:
            del os.environ["SCIPY_ARRAY_API"]
        else:
            os.environ["SCIPY_ARRAY_API"] = saved
    return dynamics, load_params


@pytest.fixture(scope="module")
def dm():
    return _drone_models()


# ---- the two simulators -------------------------------------------------------------------------------------
def _quat_dot(q, w):
    """q' = q (x) (w, 0) / 2 for xyzw quaternions q (B, 4) and body rates w (B, 3)."""
    v, s = q[:, :3], q[:, 3:]
    return 0.5 * np.concatenate([s * w + np.cross(v, w), -np.sum(v * w, axis=1, keepdims=True)], axis=1)


def fly_drone_models(model: Callable, x0: np.ndarray, commands: np.ndarray, lag: np.ndarray):
    """drone-models' ``model`` (``dynamics`` with its parameters bound) from the QuadHover states ``x0`` (B, 12)
    under ``commands`` (P, B, 4), rad/s in drone-models' motor order, one row per control period.

    Where ``lag`` (B,) is True the rotor speeds are state (from the first command) and follow drone-models'
    rotor model; elsewhere they are the command. Returns the QuadHover states (P + 1, B, 12) at the period
    boundaries and their rotation matrices (P + 1, B, 3, 3)."""
    lag = np.asarray(lag)[:, None]
    y = np.concatenate([x0[:, S.X:S.Z + 1] @ FLIP, _to_quat(x0), x0[:, S.VX:S.VZ + 1] @ FLIP,
                        x0[:, S.P:S.R + 1] @ FLIP, commands[0] * RPM], axis=1)

    def f(y, cmd):
        q = y[:, 3:7]
        pos_dot, _, vel_dot, ang_vel_dot, rotor_dot = model(y[:, :3], q, y[:, 7:10], y[:, 10:13], cmd, y[:, 13:])
        return np.concatenate([pos_dot, _quat_dot(q, y[:, 10:13]), vel_dot, ang_vel_dot, rotor_dot * lag], axis=1)

    h = H_DM
    out = [y.copy()]
    for command in commands:
        cmd = command * RPM
        y[:, 13:] = np.where(lag, y[:, 13:], cmd)
        for _ in range(round(DT / h)):
            k1 = f(y, cmd)
            k2 = f(y + 0.5 * h * k1, cmd)
            k3 = f(y + 0.5 * h * k2, cmd)
            k4 = f(y + h * k3, cmd)
            y = y + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            y[:, 3:7] /= np.linalg.norm(y[:, 3:7], axis=1, keepdims=True)
        out.append(y.copy())
    return _to_quadhover(np.array(out))


def _to_quat(x: np.ndarray) -> np.ndarray:
    """drone-models' xyzw quaternions of the QuadHover attitudes in ``x`` (B, 12): R_dm = F R F."""
    r = Rotation.from_euler("ZYX", x[:, [S.PSI, S.THETA, S.PHI]]).as_matrix()
    return Rotation.from_matrix(FLIP @ r @ FLIP).as_quat()


def _to_quadhover(y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """QuadHover states (..., 12) and rotation matrices (..., 3, 3) of drone-models states (..., 17)."""
    lead = y.shape[:-1]
    r = FLIP @ Rotation.from_quat(y[..., 3:7].reshape(-1, 4)).as_matrix() @ FLIP
    x = np.empty(lead + (12,))
    x[..., S.X:S.Z + 1] = y[..., :3] @ FLIP
    x[..., S.PHI:S.PSI + 1] = Rotation.from_matrix(r).as_euler("ZYX")[:, ::-1].reshape(lead + (3,))
    x[..., S.VX:S.VZ + 1] = y[..., 7:10] @ FLIP
    x[..., S.P:S.R + 1] = y[..., 10:13] @ FLIP
    return x, r.reshape(lead + (3, 3))


def fly_quadhover(vehicles: list[Vehicle], x0: np.ndarray, commands: np.ndarray):
    """QuadHover's simulator (the env's: :class:`~quadhover_env.simulator.HoverSimulator`, one RK4 step a
    period), copy i flying ``vehicles[i]`` from ``x0[i]`` (B, 12) under ``commands`` (P, B, 4), rad/s in
    QuadHover's rotor order, given as the env's actions (a = 2 w / omega_max - 1); motors from the first command.
    Returns the states (P + 1, B, 12) and rotation matrices (P + 1, B, 3, 3) at the period boundaries."""
    n = len(x0)
    sim = HoverSimulator(n, EnvOptions(scenario="hover", vehicle=list(vehicles)))
    sim.reset(np.arange(n), [np.random.default_rng(0) for _ in range(n)])
    sim.state[:] = x0
    sim.rotor_speeds[:] = sim.command[:] = commands[0]
    sim.line[:] = commands[0][:, None, :]
    omega_max = sim.description[:, P.omega_max, None]
    out = [sim.state.copy()]
    for c in commands:
        sim.step(omega_to_action(c, omega_max))
        assert not sim.code.any(), sim.code  # no episode ends (tilt, bounds) in these flights
        out.append(sim.state.copy())
    x = np.array(out)
    r = Rotation.from_euler("ZYX", x[..., [S.PSI, S.THETA, S.PHI]].reshape(-1, 3)).as_matrix()
    return x, r.reshape(x.shape[:-1] + (3, 3))


def instant(vehicle: Vehicle) -> Vehicle:
    """``vehicle`` with instant motors, as drone-models without its rotor state: and so without rotor inertia
    (drone-models' rotors then have no acceleration to react to; QuadHover's instant motor with a rotor inertia
    gives the step's whole angular impulse J_r dw, which drone-models leaves out)."""
    return dataclasses.replace(vehicle, params=dataclasses.replace(vehicle.params, motor_tau=0.0, motor_tau_down=None,
                                                                   rotor_inertia=0.0))


def fly(vehicle: Vehicle, model: Callable, commands: np.ndarray, rotor_motor=(0, 1, 2, 3)) -> dict:
    """Both simulators under ``commands`` (P, B, 4) in drone-models' motor order (QuadHover rotor j gets motor
    ``rotor_motor[j]``), motor lag off (``instant(vehicle)``, drone-models without rotor state) and on, in one
    batch each: {lag: (QuadHover flight, drone-models flight)}."""
    b = commands.shape[1]
    both = np.concatenate([commands, commands], axis=1)
    x0 = np.zeros((2 * b, 12))
    x0[:, S.Z] = -ALTITUDE
    ours = fly_quadhover([instant(vehicle)] * b + [vehicle] * b, x0, both[..., list(rotor_motor)])
    theirs = fly_drone_models(model, x0, both, lag=np.repeat([False, True], b))
    half = {False: slice(0, b), True: slice(b, 2 * b)}
    return {lag: tuple((x[:, rows], r[:, rows]) for x, r in (ours, theirs)) for lag, rows in half.items()}


# ---- commands and errors ---------------------------------------------------------------------------------------
def sequences(hover: float, roll, pitch, yaw, differential: float, spin: float) -> np.ndarray:
    """The commands (P, 5, 4) of :data:`SEQUENCES`, rad/s, in the motor order of the +-1 patterns ``roll``
    (right wing down), ``pitch`` (nose up), ``yaw`` (nose right), each after 0.1 s of hover: hover; collective
    +5 % of ``hover`` for 0.4 s; roll and pitch doublets, +``differential`` x ``hover`` x pattern for 0.2 s, then
    minus that for 0.2 s; yaw +``spin`` x ``hover`` x pattern for 0.4 s."""
    c = np.full((PERIODS, len(SEQUENCES), 4), hover)
    step, first, second = slice(10, 50), slice(10, 30), slice(30, 50)
    c[step, 1] += 0.05 * hover
    for j, pattern in ((2, roll), (3, pitch)):
        c[first, j] += differential * hover * np.asarray(pattern)
        c[second, j] -= differential * hover * np.asarray(pattern)
    c[step, 4] += spin * hover * np.asarray(yaw)
    return c


def errors(a, b) -> dict[str, np.ndarray]:
    """The largest differences over time between flights ``a`` and ``b`` (states, rotation matrices), per
    sequence (B,): position (m), attitude (rad, the angle of R_a^T R_b), world velocity (m/s), body rates (rad/s)."""
    (xa, ra), (xb, rb) = a, b
    rel = np.einsum("...ji,...jk->...ik", ra, rb)
    cos = np.clip((np.trace(rel, axis1=-2, axis2=-1) - 1.0) / 2.0, -1.0, 1.0)
    skew = np.stack([rel[..., 2, 1] - rel[..., 1, 2], rel[..., 0, 2] - rel[..., 2, 0], rel[..., 1, 0] - rel[..., 0, 1]],
                    axis=-1)
    angle = np.arctan2(np.linalg.norm(skew, axis=-1) / 2.0, cos)  # accurate near 0, where arccos is not
    return {
        "position": np.linalg.norm(xa[..., S.X:S.Z + 1] - xb[..., S.X:S.Z + 1], axis=-1).max(axis=0),
        "attitude": angle.max(axis=0),
        "velocity": np.linalg.norm(xa[..., S.VX:S.VZ + 1] - xb[..., S.VX:S.VZ + 1], axis=-1).max(axis=0),
        "rates": np.linalg.norm(xa[..., S.P:S.R + 1] - xb[..., S.P:S.R + 1], axis=-1).max(axis=0),
    }


def responses(flight) -> dict[str, np.ndarray]:
    """The size of each sequence's motion (B,): its largest departure from the start, per quantity of :func:`errors`."""
    x, r = flight
    return errors(flight, (np.broadcast_to(x[:1], x.shape), np.broadcast_to(r[:1], r.shape)))


def _table(err: dict[str, np.ndarray]) -> dict[str, dict[str, float]]:
    return {name: {q: float(err[q][j]) for q in QUANTITIES} for j, name in enumerate(SEQUENCES)}


# ---- 1. the paper's + vehicle, the same equations in both -------------------------------------------------------
PAPER = dataclasses.replace(QuadParams(), drag_z=QuadParams().drag_xy, motor_tau=0.05)
"""The paper's vehicle with drag_z = drag_xy (isotropic drag is the same in body and world axes) and, for the
lag-on flights, a 50 ms motor."""


def paper_in_drone_models(dynamics: Callable, params: QuadParams) -> Callable:
    """drone-models' ``dynamics`` with the paper's vehicle: its motors 1..4 are QuadHover's rotors 1..4 (``+``:
    left, rear, right, front; FLU positions (0, d), (-d, 0), (0, -d), (d, 0)); torque about x = sum y_i f_i,
    about y = -sum x_i f_i, about z = -k w_i^2 for rotors 1 and 3 (counter-clockwise seen from above) and +k w_i^2
    for 2 and 4; thrust b w^2; the first-order lag of ``params.motor_tau``."""
    c = (2.0 * math.pi / 60.0) ** 2  # (rad/s)^2 per RPM^2
    inertia = np.diag([params.Ix, params.Iy, params.Iz])
    return functools.partial(
        dynamics, mass=params.m, L=params.d, prop_inertia=0.0, gravity_vec=np.array([0.0, 0.0, -params.g]),
        J=inertia, J_inv=np.linalg.inv(inertia), rpm2thrust=np.array([0.0, 0.0, params.b * c]),
        rpm2torque=np.array([0.0, 0.0, params.k * c]),
        mixing_matrix=np.array([[1.0, 0.0, -1.0, 0.0], [0.0, 1.0, 0.0, -1.0], [-1.0, 1.0, -1.0, 1.0]]),
        drag_matrix=-np.diag([params.drag_xy, params.drag_xy, params.drag_z]),
        rotor_dyn_coef=np.array([1.0 / params.motor_tau, 0.0, 1.0 / params.motor_tau, 0.0]))


def test_the_paper_vehicle_written_in_drone_models_flies_as_in_quadhover(dm):
    dynamics, _ = dm
    commands = sequences(PAPER.hover_omega, roll=(1, 0, -1, 0), pitch=(0, -1, 0, 1), yaw=(1, -1, 1, -1),
                         differential=0.05, spin=0.1)
    for lag, (ours, theirs) in fly(Vehicle(params=PAPER), paper_in_drone_models(dynamics, PAPER), commands).items():
        moved = responses(theirs)
        assert moved["attitude"][2:].min() > 0.05 and moved["position"][1] > 0.1  # the commands move it
        for quantity, err in errors(ours, theirs).items():
            assert err.max() < SAME[lag], (lag, quantity, _table(errors(ours, theirs)))


# ---- 2., 3. the Crazyflie: drone-models' cf2x_L250 and VEHICLES["crazyflie"] -------------------------------------
ROTOR_MOTOR = (2, 1, 0, 3)
"""QuadHover rotor j (0-based) is the Crazyflie motor ROTOR_MOTOR[j]: rotors 1..4 (rear left, rear right, front
right, front left) are M3, M2, M1, M4."""
CF_ROLL, CF_PITCH, CF_YAW = (-1, -1, 1, 1), (1, -1, -1, 1), (1, -1, 1, -1)
"""Patterns over M1..M4 (front right, rear right, rear left, front left): left side up (right wing down), front
up (nose up), M1 and M3 up (nose right, for they spin counter-clockwise seen from above)."""


def crazyflie_commands() -> np.ndarray:
    """:func:`sequences` for the Crazyflie, M1..M4: doublets +-0.5 % (peak roll and pitch 0.24 rad), yaw +-2.5 %."""
    return sequences(VEHICLES["crazyflie"].params.hover_omega, CF_ROLL, CF_PITCH, CF_YAW, differential=0.005,
                     spin=0.025)


def crazyflie_in_drone_models(dynamics: Callable, load_params: Callable, **changes) -> Callable:
    """drone-models' ``dynamics`` with ``cf2x_L250``'s parameters (its propeller inertia included) and ``changes``."""
    params = load_params("first_principles", "cf2x_L250")
    names = ("mass", "L", "gravity_vec", "J", "J_inv", "rpm2thrust", "rpm2torque", "mixing_matrix", "drag_matrix",
             "rotor_dyn_coef", "prop_inertia")
    return functools.partial(dynamics, **{**{n: params[n] for n in names}, **changes})


def as_quadhover_model(vehicle: Vehicle) -> dict:
    """drone-models' parameters that make its model QuadHover's for ``vehicle``: thrust b w^2, torque k w^2, the
    first-order lag with QuadHover's spin-up and spin-down constants, drag drag_xy on every axis."""
    p, c = vehicle.params, (2.0 * math.pi / 60.0) ** 2
    return {"rpm2thrust": np.array([0.0, 0.0, p.b * c]), "rpm2torque": np.array([0.0, 0.0, p.k * c]),
            "rotor_dyn_coef": np.array([1.0 / p.motor_tau, 0.0, 1.0 / p.spin_down_tau, 0.0]),
            "drag_matrix": -p.drag_xy * np.eye(3), "prop_inertia": p.rotor_inertia}


def same_equations(vehicle: Vehicle) -> Vehicle:
    """``vehicle`` without the two effects :func:`as_quadhover_model` cannot give drone-models: drag_z = drag_xy
    (isotropic drag is the same in body and world axes) and no ground effect."""
    return dataclasses.replace(vehicle, params=dataclasses.replace(vehicle.params, drag_z=vehicle.params.drag_xy),
                               ground_effect=False)


def test_the_crazyflie_in_the_same_equations_flies_as_in_quadhover(dm):
    cf = VEHICLES["crazyflie"]
    model = crazyflie_in_drone_models(*dm, **as_quadhover_model(cf))
    for lag, (ours, theirs) in fly(same_equations(cf), model, crazyflie_commands(), ROTOR_MOTOR).items():
        x = theirs[0]
        # drone-models' own signs: right wing down, nose up, nose right (M1 and M3 counter-clockwise from above)
        assert x[:, 2, S.PHI].max() > 0.2 and x[:, 3, S.THETA].max() > 0.2 and x[-1, 4, S.PSI] > 0.5
        for quantity, err in errors(ours, theirs).items():
            assert err.max() < SAME[lag], (lag, quantity, _table(errors(ours, theirs)))


def test_the_crazyflie_agrees_with_drone_models_cf2x_L250(dm):
    for lag, (ours, theirs) in fly(VEHICLES["crazyflie"], crazyflie_in_drone_models(*dm), crazyflie_commands(),
                                   ROTOR_MOTOR).items():
        err, moved = errors(ours, theirs), responses(theirs)
        for quantity in QUANTITIES:
            allowed = RELATIVE * moved[quantity] + FLOOR[quantity]
            assert (err[quantity] <= allowed).all(), (lag, quantity, _table(err), _table(moved))


# ---- the error budget (docs/physics.md) ----------------------------------------------------------------------------
def error_budget(dynamics: Callable, load_params: Callable) -> dict[str, dict[bool, dict[str, np.ndarray]]]:
    """The errors of :func:`errors` (per sequence) with one of the models' differences at a time, lag off (False)
    and on (True): {difference: {lag: {quantity: (B,)}}}; "all" is test 3's comparison."""
    cf = VEHICLES["crazyflie"]
    base = as_quadhover_model(cf)
    real = load_params("first_principles", "cf2x_L250")
    cases = {
        "none (integration)": (same_equations(cf), base),
        "thrust curve": (same_equations(cf), {**base, "rpm2thrust": real["rpm2thrust"]}),
        "torque curve": (same_equations(cf), {**base, "rpm2torque": real["rpm2torque"]}),
        "drag axes": (dataclasses.replace(cf, ground_effect=False), {**base, "drag_matrix": real["drag_matrix"]}),
        "motor model": (same_equations(cf), {**base, "rotor_dyn_coef": real["rotor_dyn_coef"]}),
        "ground effect": (dataclasses.replace(same_equations(cf), ground_effect=True), base),
        "propeller inertia": (same_equations(dataclasses.replace(cf, params=dataclasses.replace(cf.params,
                                                                                                rotor_inertia=0.0))),
                              base),
        "all": (cf, {}),
    }
    out = {}
    for difference, (vehicle, changes) in cases.items():
        flights = fly(vehicle, crazyflie_in_drone_models(dynamics, load_params, **changes), crazyflie_commands(),
                      ROTOR_MOTOR)
        out[difference] = {lag: errors(*pair) for lag, pair in flights.items()}
    return out


def _report() -> None:
    """Print docs/physics.md's tables: the error budget, and test 3's errors per command."""
    dynamics, load_params = _drone_models()
    print("| difference | " + " | ".join(f"{q}, lag off / on" for q in QUANTITIES) + " |")
    print("|---|" + "---|" * len(QUANTITIES))
    for difference, by_lag in error_budget(dynamics, load_params).items():
        print(f"| {difference} | " + " | ".join(f"{by_lag[False][q].max():.2g} / {by_lag[True][q].max():.2g}"
                                               for q in QUANTITIES) + " |")
    flights = fly(VEHICLES["crazyflie"], crazyflie_in_drone_models(dynamics, load_params), crazyflie_commands(),
                  ROTOR_MOTOR)
    for lag, (ours, theirs) in flights.items():
        err, moved = errors(ours, theirs), responses(theirs)
        print(f"\nmotor lag {'on' if lag else 'off'}: largest error (its share of drone-models' motion)")
        print("| command | " + " | ".join(QUANTITIES) + " |")
        print("|---|" + "---|" * len(QUANTITIES))
        for j, name in enumerate(SEQUENCES):
            cells = [f"{err[q][j]:.2g}" + (f" ({err[q][j] / moved[q][j]:.1%})" if moved[q][j] > 1e-6 else "")
                     for q in QUANTITIES]
            print(f"| {name} | " + " | ".join(cells) + " |")
        print("motion: " + "; ".join(f"{name} " + ", ".join(f"{moved[q][j]:.2g}" for q in QUANTITIES)
                                     for j, name in enumerate(SEQUENCES)))


if __name__ == "__main__":
    _report()
