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
CRAZYFLIE = Vehicle(
    params=QuadParams(
        m=0.0319, d=0.046, b=1.9829e-8, k=1.9829e-8 * 0.005964552, Ix=16.8e-6, Iy=16.8e-6, Iz=29.8e-6,
        drag_xy=0.0147, drag_z=0.0128, omega_max=2460.0, motor_tau=0.136, motor_tau_down=0.108,
        rotor_radius=0.02355, layout="x",
    ),
    ground_effect=True,
)
"""The Crazyflie 2.x (provisional numbers, to be checked against drone-models' ``cf2x_L250``)."""

VEHICLES["crazyflie"] = CRAZYFLIE
