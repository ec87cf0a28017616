"""Physical parameters of the quadrotor, as one frozen dataclass.

Defaults are Table 1 of Setiawan et al. (the paper in ``shared/paper``); ``QuadParams.corke()`` is
the default model of Corke's Robotics Toolbox quadrotor (``mdl_quadrotor``), which the paper's
simulations actually ran on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .validation import is_real

LAYOUTS = ("+", "x")
"""The rotor layouts (:attr:`QuadParams.layout`); a description row holds the index (0: ``+``, 1: ``x``)."""

PAPER_OMEGA_MAX = math.sqrt(4.34 * 9.81 / (4.0 * 1.2953e-5)) + 1000.0
"""The paper vehicle's motor speed limit, rad/s: its hover speed (906.49 rad/s) + 1000 rad/s, the
range of the paper's fuzzy outputs. The default ``QuadParams.omega_max``; a property of the motor, so
it does not move when ``m`` or ``b`` change."""


@dataclass(frozen=True)
class QuadParams:
    """Rigid-body, rotor and aerodynamic constants of the vehicle."""

    g: float = 9.81
    """Gravitational acceleration, m/s^2 (points along +z, NED down)."""
    m: float = 4.34
    """Vehicle mass, kg."""
    d: float = 0.165
    """Distance from the centre of gravity to each rotor axis (arm length), m."""
    b: float = 1.2953e-5
    """Thrust coefficient: rotor thrust = b * omega^2, N/(rad/s)^2 (the paper writes 'kg.m')."""
    k: float = 1.0368e-7
    """Rotor drag-torque coefficient: reaction torque = k * omega^2, N.m/(rad/s)^2."""
    Ix: float = 0.082
    """Moment of inertia about body x (forward), kg.m^2."""
    Iy: float = 0.0845
    """Moment of inertia about body y (right), kg.m^2."""
    Iz: float = 0.1377
    """Moment of inertia about body z (down), kg.m^2."""
    drag_xy: float = 1.0
    """Linear aerodynamic drag along world x and y, N per m/s of air-relative velocity."""
    drag_z: float = 2.0
    """Linear aerodynamic drag along world z, N per m/s of air-relative velocity (rotor inflow)."""
    omega_max: float | None = PAPER_OMEGA_MAX
    """Motor speed limit, rad/s: a property of the motor, so overriding ``m`` or ``b`` keeps it
    (default: the paper vehicle's hover speed + 1000 rad/s = 1906.49 rad/s). ``None`` asks for this
    vehicle's own hover speed + 1000 rad/s, recomputed from ``m``, ``g`` and ``b``."""
    motor_tau: float = 0.0
    """Motor time constant, s: each rotor speed follows its command through the first-order lag
    tau omega' = omega_cmd - omega. 0 means instant motors (the paper's model). With
    ``motor_tau_down`` set, this is the spin-up constant (a command above the rotor's speed)."""
    motor_tau_down: float | None = None
    """Spin-down time constant, s (a command below the rotor's speed): real rotors brake on drag
    alone and slow down more slowly than they speed up. ``None``: the same as ``motor_tau``."""
    rotor_radius: float = 0.165
    """Rotor (propeller) radius, m: the length scale of the ground effect. Default: the 0.165 m of
    Corke's ``mdl_quadrotor``, the vehicle class the paper flew."""
    rotor_inertia: float = 0.0
    """Moment of inertia of each rotor (propeller and motor bell) about its axis, kg.m^2: its spin-up
    reacts on the body in yaw and its angular momentum adds gyroscopic roll and pitch torques
    (:mod:`quadhover_env.kernel`, docs/physics.md). 0: not modelled (the paper's model)."""
    layout: str = "+"
    """Rotor layout: ``"+"`` (the paper's: rotors on the body axes, 1 left, 2 rear, 3 right, 4 front)
    or ``"x"`` (the Crazyflie's: the same rotors turned 45 degrees nose-left, 1 rear-left, 2
    rear-right, 3 front-right, 4 front-left; each at ``d`` from the centre, d / sqrt(2) along each
    body axis). See :mod:`quadhover_env.dynamics`."""

    def __post_init__(self) -> None:
        if self.layout not in LAYOUTS:
            raise ValueError(f"QuadParams.layout must be one of {', '.join(map(repr, LAYOUTS))}, got {self.layout!r}")
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "layout" or (f.name in ("omega_max", "motor_tau_down") and value is None):
                continue
            if f.name in ("drag_xy", "drag_z", "motor_tau", "motor_tau_down", "rotor_inertia"):
                if not (is_real(value) and math.isfinite(value) and value >= 0):
                    raise ValueError(f"QuadParams.{f.name} must be a finite number >= 0, got {value!r}")
                continue
            if not (is_real(value) and math.isfinite(value) and value > 0):
                raise ValueError(f"QuadParams.{f.name} must be a finite number > 0, got {value!r}")
        if self.omega_max is not None and self.omega_max <= self.hover_omega:
            raise ValueError(
                f"QuadParams: this vehicle cannot hover within its motor limit: hover needs "
                f"{self.hover_omega:.2f} rad/s (m={self.m!r}, b={self.b!r}) but omega_max={self.omega_max!r} rad/s; "
                "raise omega_max, lower m or raise b (omega_max=None gives hover speed + 1000 rad/s)"
            )

    # ---- presets -------------------------------------------------------------------------------
    @classmethod
    def paper(cls) -> QuadParams:
        """Table 1 of the paper (the default)."""
        return cls()

    @classmethod
    def corke(cls) -> QuadParams:
        """Corke's Robotics Toolbox ``mdl_quadrotor``: m = 4 kg, J = diag(0.082, 0.082, 0.149), d = 0.315 m.

        Checked against the toolbox source: b = Ct rho A r^2 and k = Cq rho A r^3 with Ct = 0.0048,
        Cq = Ct sqrt(Ct / 2), rho = 1.184 kg/m^3, rotor radius r = 0.165 m (the paper's "d") and
        A = pi r^2, which give b = 1.32336e-5 and k = 1.06972e-7 (tests/quadhover_env/test_dynamics.py).
        """
        return cls(g=9.81, m=4.0, d=0.315, b=1.32336e-5, k=1.06972e-7, Ix=0.082, Iy=0.082, Iz=0.149,
                   omega_max=None)  # its own hover speed + 1000 rad/s

    # ---- derived quantities --------------------------------------------------------------------
    @property
    def weight(self) -> float:
        """m * g, N."""
        return self.m * self.g

    @property
    def hover_omega(self) -> float:
        """Rotor speed at which four equal rotors carry the weight: sqrt(m g / 4 b), rad/s."""
        return math.sqrt(self.m * self.g / (4.0 * self.b))

    @property
    def max_omega(self) -> float:
        """Effective motor speed limit, rad/s."""
        return self.hover_omega + 1000.0 if self.omega_max is None else float(self.omega_max)

    @property
    def inertia(self) -> np.ndarray:
        """Diagonal inertia matrix J, kg.m^2."""
        return np.diag([self.Ix, self.Iy, self.Iz])

    @property
    def spin_down_tau(self) -> float:
        """The spin-down time constant in effect, s (``motor_tau_down``, else ``motor_tau``)."""
        return self.motor_tau if self.motor_tau_down is None else float(self.motor_tau_down)

    @property
    def thrust_to_weight(self) -> float:
        """Maximum total thrust over weight."""
        return 4.0 * self.b * self.max_omega**2 / self.weight
