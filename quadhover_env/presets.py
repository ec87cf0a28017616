"""The named vehicles: ``ideal`` (the paper's model), ``realistic`` (the paper's 4.34 kg airframe with
the imperfections of a real one) and ``crazyflie`` (the Crazyflie 2.x, drone-models' identified ``cf2x_L250``).

Every number's source is beside it here and in docs/physics.md ("The `realistic` preset", "Agreement with
drone-models (the Crazyflie)").
"""

from __future__ import annotations

import dataclasses
import math

from .params import QuadParams
from .vehicle import RotorAero, SensorNoise, Vehicle

__all__ = ["REALISTIC", "CRAZYFLIE", "VEHICLES", "get_vehicle"]

# ---- the realistic vehicle ---------------------------------------------------------------------------
_PAPER = QuadParams()
_THRUST_TO_WEIGHT = 2.0
_FLAP_PER_AIRSPEED = 2.723e-3  # rad of disc tilt per m/s of edgewise airspeed at hover (Pounds/Corke)
_K_D = _PAPER.b * _PAPER.hover_omega * _FLAP_PER_AIRSPEED  # the tilted thrust b w_h^2 a1s as k_d w_h v
_HOVER_THRUST = _PAPER.weight

REALISTIC = Vehicle(
    params=dataclasses.replace(
        _PAPER,
        omega_max=_PAPER.hover_omega * math.sqrt(_THRUST_TO_WEIGHT),
        motor_tau=0.05, motor_tau_down=0.075,
        drag_xy=_PAPER.drag_xy - 4.0 * _PAPER.hover_omega * _K_D,
    ),
    delay_steps=2,
    sensor=SensorNoise(position=0.01, angle=math.radians(0.2), velocity=0.03, rate=3.4e-3,
                       bias_angle=math.radians(0.5), bias_rate=math.radians(0.5),
                       tau_position=0.5, tau_angle=0.5, tau_velocity=0.2, tau_rate=0.0),
    aero=RotorAero(k_d=_K_D, k_z=0.0, k_flap=0.0, hub_height=0.007,
                   frame_drag_xy=0.005 * (_PAPER.m / 0.5) ** (2 / 3), frame_drag_z=0.01 * (_PAPER.m / 0.5) ** (2 / 3),
                   k_h=3.39e-3 * (_PAPER.rotor_radius / 0.10) ** 2),
    ground_effect=True,
    trim_torque=(0.0015 * _HOVER_THRUST, -0.003 * _HOVER_THRUST, 0.0),
)
"""The paper's 4.34 kg vehicle with the imperfections of a real one. Every number and its source
(docs/physics.md, "The realistic vehicle", has the table):

* thrust-to-weight 2.0 (``omega_max`` = sqrt(2) x the hover speed, 1281.97 rad/s): a heavy
  quadrotor's range is 1.8-2.5 (the simulators RotorPy, crazyflow, gym-pybullet-drones and
  Learning-to-Fly sit at 1.35-3.3); the paper's 4.4 is racing-quad headroom.
* motors: spin-up ``motor_tau`` 50 ms (PX4's SIH default ``SIH_T_TAU``); spin-down ``motor_tau_down``
  75 ms: slower, as a rotor without active braking slows on drag alone (Learning-to-Fly identifies
  4.5x on the Crazyflie's brushed motors; braking ESCs come close to 1x; 1.5x is an estimate between).
* ``delay_steps`` 2 (20 ms): estimator + bus latency of a typical flight stack.
* sensors: a fused position estimate 1 cm, attitude 0.2 deg, velocity 3 cm/s, their errors
  correlated over 0.5 s / 0.5 s / 0.2 s (first-order Gauss-Markov; the time scale of the
  estimator's filter -- an estimate, no published figure); a MEMS gyro's white noise 3.4e-3 rad/s
  (BMI088, 0.014 deg/s/sqrt(Hz) over ~50 Hz) and a 0.5 deg/s bias per episode (its zero-rate offset,
  +-1 deg/s in the datasheet); a 0.5 deg attitude bias per episode (IMU mounting).
* rotor drag and flapping from one model, the blade flapping of Pounds et al. / Corke's ``uav.py``:
  the disc tilts a1s = 2.723e-3 rad per m/s of edgewise airspeed at hover, so each rotor's thrust
  b w_h^2 gains a horizontal part b w_h^2 a1s per m/s, written as RotorPy's H force k_d w v with
  k_d = b w_h a1s = 3.197e-5, acting at the hub 7 mm above the centre of mass (Corke's ``h``);
  k_flap = 0 (no second, separate flapping moment: its moment is that of the H force at the hub).
  ``drag_xy`` is lowered by the rotors' share at hover (4 w_h k_d = 0.116 N/(m/s)), so the total
  linear horizontal drag at hover stays the paper's 1 N/(m/s).
* frame drag: RotorPy's Hummingbird (0.5 kg: 0.005 / 0.01 N/(m/s)^2) scaled by (mass ratio)^(2/3),
  a geometrically similar frame's area: 0.021 / 0.042 N/(m/s)^2.
* translational lift: the Hummingbird's k_h = 3.39e-3 N/(m/s)^2 per rotor scaled by disc area
  (rotor radius 0.165 m vs 0.10 m): 9.2e-3 N/(m/s)^2 (0.8 % more thrust at 3 m/s).
* ground effect on (Cheeseman-Bennett, rotor radius 0.165 m: +6.7 % thrust with the discs one radius up).
* trim torque: a centre-of-mass offset of 3 mm forward and 1.5 mm right at hover thrust
  (tau = (c_y T, -c_x T, 0) = (0.064, -0.128, 0) N.m; an estimate of a carefully balanced airframe).
"""

VEHICLES: dict[str, Vehicle] = {"ideal": Vehicle(), "realistic": REALISTIC}
"""Named vehicles: ``ideal`` (default; the paper's model), ``realistic`` and ``crazyflie`` (added below)."""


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
_CF_ROTOR_DYN = (7.355623702172756, 0.0, 0.0, 0.00024443862952110715)  # n' = c0 (u-n) + c1 (u^2-n^2) up; c2, c3 down
_CF_DRAG = (0.01471782, 0.01277641)  # N per m/s, body x/y and body z (fitted there for its so_rpy_rotor_drag model)
_CF_THRUST_MAX = 0.12  # N per rotor
_CF_PROP_RADIUS = 23.55e-3  # m (marked "TODO check" there)
_CF_PROP_INERTIA = 34.52e-9  # kg.m^2, each rotor about its axis (marked "TODO seems off" there)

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
        rotor_radius=_CF_PROP_RADIUS, rotor_inertia=_CF_PROP_INERTIA, layout="x",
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
  Foerster's torque-to-thrust ratio 0.005964552 m, Bitcraze's firmware's ``THRUST2TORQUE``, is for the same
  stock propellers).
* ``drag_xy`` 0.01471782, ``drag_z`` 0.01277641 N per m/s (``drag_matrix``): drone-models applies them in
  body axes, QuadHover in world axes (the same when level; docs/physics.md has the difference).
* ``omega_max`` 2460.0 rad/s: the speed at which b w^2 reaches drone-models' ``thrust_max`` 0.12 N per rotor
  (thrust-to-weight 1.53); drone-models' own curve reaches 0.12 N at 2431 rad/s (at 2431 rad/s b w^2 would
  give thrust-to-weight 1.50). The firmware's full-throttle thrust ``THRUST_MAX`` is 0.1125 N.
* ``motor_tau`` 0.13595 s (spin-up): drone-models' rotor model n' = c0 (u - n) + c1 (u^2 - n^2) while
  spinning up has c0 = 7.3556 1/s, c1 = 0: a first-order lag, tau = 1 / c0, exactly QuadHover's.
* ``motor_tau_down`` 0.10784 s (spin-down): there n' = c3 (u^2 - n^2) = c3 (u + n) (u - n), c3 =
  2.4444e-4 1/(RPM s), c2 = 0: a lag whose time constant 1 / (c3 (u + n)) shrinks with speed;
  QuadHover's is its value at hover, 1 / (2 c3 n_h). A spin-down from hover to a command a fraction e
  below it runs there with a time constant e / 2 (at the start) to e (at the end) longer.
* ``rotor_radius`` 0.02355 m (``prop_radius``, marked "TODO check" there): the length scale of QuadHover's
  ground effect, which drone-models does not model.
* ``rotor_inertia`` 34.52e-9 kg.m^2 (``prop_inertia``, marked "TODO seems off" there; a 45 mm propeller of
  0.5 g as a rod gives 8e-8, the motor's rotor adds to it): in a yaw step under the motor lag the rotors'
  spin-up adds about half again to the drag torque at first (docs/physics.md).
* ``layout`` x: drone-models' motors M1 (front right), M2 (rear right), M3 (rear left), M4 (front left) are
  QuadHover's rotors 3, 2, 1, 4; its mixing matrix spins M1 and M3 counter-clockwise seen from above, as
  QuadHover's rotors 1 and 3 (and as Bitcraze's firmware mixes yaw).
"""

VEHICLES["crazyflie"] = CRAZYFLIE
