"""The named vehicles: ``ideal`` (the paper's model), ``realistic`` (the paper's 4.34 kg airframe with
the imperfections of a real one) and ``crazyflie`` (the Crazyflie 2.x, from published identification).

Every number's source is beside it here and in docs/physics.md ("The realistic vehicle", "The Crazyflie").
"""

from __future__ import annotations

import dataclasses
import math

from .params import QuadParams
from .vehicle import RotorAero, SensorNoise, Vehicle

__all__ = ["REALISTIC", "CRAZYFLIE", "VEHICLES", "get_vehicle"]

# ---- presets -----------------------------------------------------------------------------------
_PAPER = QuadParams()
_REALISTIC_MOTOR_TAU = 0.05
_REALISTIC_K_D = 1.6e-4
_REALISTIC_ROTOR_SHARE = 4.0 * _PAPER.hover_omega * _REALISTIC_K_D  # N per m/s carried by rotor drag at hover

REALISTIC = Vehicle(
    params=dataclasses.replace(_PAPER, motor_tau=_REALISTIC_MOTOR_TAU,
                               drag_xy=_PAPER.drag_xy - _REALISTIC_ROTOR_SHARE),
    delay_steps=2,
    sensor=SensorNoise(position=0.01, angle=math.radians(0.5), velocity=0.05, rate=0.05,
                       bias_angle=math.radians(0.5)),
    aero=RotorAero(k_d=_REALISTIC_K_D, k_z=0.0, k_flap=6e-6, hub_height=0.05),
)
"""The paper's 4.34 kg vehicle with the imperfections of a real one (docs/physics.md, "The realistic vehicle").

* ``motor_tau`` 50 ms: PX4's SIH simulator default ``SIH_T_TAU`` = 0.05 s (RotorPy's
  ``px4_sihsim_quadx_params``); RotorPy's Crazyflie uses 72 ms; real motors span 20-150 ms.
* ``delay_steps`` 2 (20 ms): estimator + radio/bus latency of a typical flight stack.
* sensor noise 1 cm, 0.5 deg, 5 cm/s, 0.05 rad/s (a motion-capture or VIO estimate and a MEMS gyro)
  and a 0.5 deg attitude bias per episode (IMU mounting misalignment).
* rotor drag k_d = 1.6e-4 N/(rad/s m/s) per rotor, between RotorPy's Crazyflie and Hummingbird per
  kg of vehicle; at hover it carries 0.58 N/(m/s) of the paper's 1.0 N/(m/s) linear drag, so
  ``drag_xy`` is lowered by that much and the total horizontal drag at hover is unchanged.
* blade flapping k_flap = 6e-6 N.m/(rad/s m/s) and hub 5 cm above the centre of mass: our estimate
  (a disc tilt of ~0.01 rad per m/s of airspeed, Mahony, Kumar and Corke, IEEE RAM 2012, times
  thrust x hub height); with rotor drag at the hub it gives a 0.05 N.m pitching moment per m/s of
  horizontal wind, which in moderate Dryden turbulence (sigma ~ 1.3 m/s) tilts the airframe.
"""

VEHICLES: dict[str, Vehicle] = {"ideal": Vehicle(), "realistic": REALISTIC}
"""Named vehicles: ``ideal`` (default; the paper's model) and ``realistic``."""


def get_vehicle(vehicle: str | Vehicle | None) -> Vehicle:
    """Look a vehicle up by name (``None`` is ``"ideal"``), or pass a :class:`Vehicle` through."""
    if vehicle is None:
        return VEHICLES["ideal"]
    if isinstance(vehicle, Vehicle):
        return vehicle
    if isinstance(vehicle, str) and vehicle in VEHICLES:
        return VEHICLES[vehicle]
    raise ValueError(f"unknown vehicle {vehicle!r}; valid names: {', '.join(VEHICLES)} (or a Vehicle)")


# ---- the Crazyflie 2.x ------------------------------------------------------------------------------
# drone-models 0.1.0 (utiasDSL, the physics of crazyflow; PyPI drone-models), drone_models/data/params.toml,
# section [cf2x_L250]: the Crazyflie 2.x with its stock ("legacy") propellers, rotor speeds in RPM.
_CF_MASS = 0.0319  # kg, mass
_CF_L = 0.03253  # m, each rotor's offset along body x and along body y (its mixing matrix's lever arm)
_CF_J = (16.8e-6, 16.8e-6, 29.8e-6)  # kg.m^2, diagonal inertia (marked TODO there)
_CF_RPM2THRUST = (0.0, -5.382196214637237e-7, 2.4582929831265485e-10)  # N, N/RPM, N/RPM^2: f = a0 + a1 n + a2 n^2
_CF_RPM2TORQUE = (0.0, 1.410454111996297e-9, 1.4592584373980652e-12)  # N.m, ...: reaction torque of one rotor
_CF_ROTOR_DYN = (7.355623702172756, 0.0, 0.0, 0.00024443862952110715)  # n' = c0 (u - n) + c1 (u^2 - n^2) up, c2, c3 down
_CF_DRAG = (0.01471782, 0.01277641)  # N per m/s, body x/y and body z (fitted there for its so_rpy_rotor_drag model)
_CF_THRUST_MAX = 0.12  # N per rotor
_CF_PROP_RADIUS = 23.55e-3  # m (marked "TODO check" there)

_RPM = 60.0 / (2.0 * math.pi)  # RPM per rad/s
_CF_A1, _CF_A2 = _CF_RPM2THRUST[1] * _RPM, _CF_RPM2THRUST[2] * _RPM**2  # thrust curve in rad/s: f = A1 w + A2 w^2
_CF_T1, _CF_T2 = _CF_RPM2TORQUE[1] * _RPM, _CF_RPM2TORQUE[2] * _RPM**2  # torque curve in rad/s
_CF_HOVER_THRUST = _CF_MASS * _PAPER.g / 4.0  # N per rotor (drone-models' g is 9.81 m/s^2 too)
_CF_HOVER_OMEGA = (-_CF_A1 + math.sqrt(_CF_A1**2 + 4.0 * _CF_A2 * _CF_HOVER_THRUST)) / (2.0 * _CF_A2)  # 1986.30 rad/s
_CF_B = _CF_HOVER_THRUST / _CF_HOVER_OMEGA**2  # the quadratic through drone-models' thrust at hover
_CF_K = _CF_T2 + _CF_T1 / (2.0 * _CF_HOVER_OMEGA)  # 2 k w = d(torque)/dw at hover

CRAZYFLIE = Vehicle(
    params=QuadParams(
        m=_CF_MASS, d=_CF_L * math.sqrt(2.0), b=_CF_B, k=_CF_K, Ix=_CF_J[0], Iy=_CF_J[1], Iz=_CF_J[2],
        drag_xy=_CF_DRAG[0], drag_z=_CF_DRAG[1], omega_max=math.sqrt(_CF_THRUST_MAX / _CF_B),
        motor_tau=1.0 / _CF_ROTOR_DYN[0], motor_tau_down=1.0 / (2.0 * _CF_ROTOR_DYN[3] * _CF_HOVER_OMEGA * _RPM),
        rotor_radius=_CF_PROP_RADIUS, layout="x",
    ),
    ground_effect=True,
)
"""The Crazyflie 2.x with its stock propellers: drone-models' ``cf2x_L250`` (drone_models/data/params.toml of
drone-models 0.1.0, the physics package of utiasDSL's crazyflow) in QuadHover's model. Each number, from that
file unless said otherwise (tests/quadhover_env/test_agreement_drone_models.py flies the two against each other;
docs/physics.md, "Agreement with drone-models (the Crazyflie)", has the remaining differences):

* ``m`` 0.0319 kg (``mass``; Bitcraze's firmware, platform_defaults_cf2.h, has ``CF_MASS`` 0.029 kg).
* ``d`` 0.046004 m = sqrt(2) x ``L`` 0.03253 m: drone-models' lever arm is each rotor's offset along a body
  axis, QuadHover's ``d`` the centre-to-rotor distance; Bitcraze's firmware has ``ARM_LENGTH`` 0.046 m.
* ``Ix``, ``Iy``, ``Iz`` 16.8e-6, 16.8e-6, 29.8e-6 kg.m^2 (``J``, marked TODO there). Foerster's
  identification of the 27 g Crazyflie 2.0 (J. Foerster, "System Identification of the Crazyflie 2.0 Nano
  Quadrocopter", BSc thesis, ETH Zurich 2015) gives 16.57e-6, 16.66e-6, 29.26e-6.
* ``b`` 1.98294e-8 N/(rad/s)^2: drone-models' thrust is f = a1 n + a2 n^2 (n in RPM; a1 = -5.3822e-7 N/RPM,
  a2 = 2.4583e-10 N/RPM^2); QuadHover's is b w^2 only. b is the quadratic through drone-models' thrust at
  hover (w_h = 1986.30 rad/s, 18968 RPM, f = m g / 4), so both hover at the same rotor speed; its slope
  2 b w_h is then 6.1 % below drone-models' (the linear term is negative), the one difference a single b
  cannot remove: a step of rotor speed about hover moves QuadHover's thrust and its roll and pitch torque 6.1 %
  less (docs/physics.md).
* ``k`` 1.36459e-10 N.m/(rad/s)^2: drone-models' reaction torque t1 n + t2 n^2 (t1 = 1.4105e-9 N.m/RPM,
  t2 = 1.4593e-12 N.m/RPM^2) has its yaw torque cancel at hover, so only its slope there matters: 2 k w_h =
  dt/dw at hover, which makes a yaw step of +-dw on the two rotor pairs exact for any dw (k / b = 0.00688 m;
  Foerster's torque-to-thrust ratio 0.005964552 m, the firmware's ``THRUST2TORQUE``, is for the same legacy
  propellers measured on a test stand).
* ``drag_xy`` 0.01471782, ``drag_z`` 0.01277641 N per m/s (``drag_matrix``): drone-models applies them in
  body axes, QuadHover in world axes (the same when level; docs/physics.md has the difference).
* ``omega_max`` 2460.0 rad/s: the speed at which b w^2 reaches drone-models' ``thrust_max`` 0.12 N per rotor
  (thrust-to-weight 1.53); drone-models' own curve reaches 0.12 N at 2431 rad/s. The firmware caps a rotor
  at ``THRUST_MAX`` 0.1125 N.
* ``motor_tau`` 0.13595 s (spin-up): drone-models' rotor model n' = c0 (u - n) + c1 (u^2 - n^2) while
  spinning up has c0 = 7.3556 1/s, c1 = 0: a first-order lag, tau = 1 / c0, exactly QuadHover's.
* ``motor_tau_down`` 0.10784 s (spin-down): there n' = c3 (u^2 - n^2) = c3 (u + n) (u - n), c3 =
  2.4444e-4 1/(RPM s), c2 = 0: a lag whose time constant 1 / (c3 (u + n)) shrinks with speed;
  QuadHover's is its value at hover, 1 / (2 c3 n_h). A spin-down from hover to a command a fraction e
  below it runs there with a time constant e / 2 (at the start) to e (at the end) longer.
* ``rotor_radius`` 0.02355 m (``prop_radius``, marked "TODO check" there): the length scale of QuadHover's
  ground effect, which drone-models does not model.
* ``layout`` x: drone-models' motors M1 (front right), M2 (rear right), M3 (rear left), M4 (front left) are
  QuadHover's rotors 3, 2, 1, 4; its mixing matrix spins M1 and M3 counter-clockwise seen from above, as
  QuadHover's rotors 1 and 3 (and as Bitcraze's firmware mixes yaw).
"""

VEHICLES["crazyflie"] = CRAZYFLIE
