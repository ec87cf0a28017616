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
