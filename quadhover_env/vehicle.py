"""A vehicle as data: physical parameters, actuation delay, sensor model and rotor aerodynamics.

Each imperfection is one stage of the control step (see :mod:`quadhover_env.kernel`) and is off in
the paper's ideal vehicle, so ``VEHICLES["ideal"]`` flies exactly the paper's model (its recorded
trajectories are in tests/data)::

    command --delay_steps--> motor lag (QuadParams.motor_tau) --> rigid body + wind force
            + rotor drag and flapping moment (RotorAero) --> true state --> SensorNoise --> observation

Perturb a vehicle with ``dataclasses.replace``::

    from dataclasses import replace
    from quadhover_env import VEHICLES
    slow = replace(VEHICLES["realistic"], delay_steps=5)
    heavy = replace(VEHICLES["ideal"], params=replace(VEHICLES["ideal"].params, m=5.2))

The named vehicles (``VEHICLES``: ``ideal``, ``realistic``, ``crazyflie``) and the sources of their
numbers are in :mod:`quadhover_env.presets` (and docs/physics.md).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from .params import LAYOUTS, QuadParams

__all__ = ["SensorNoise", "RotorAero", "Vehicle", "MIN_THRUST_TO_WEIGHT", "N_SENSOR", "SN", "DESCRIPTION_KEYS", "P"]


def _check_nonneg(owner: str, obj) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)
        if not (ok and value >= 0):
            raise ValueError(f"{owner}.{f.name} must be a finite number >= 0, got {value!r}")


class SN(IntEnum):
    """The sensor model's observation groups (3 entries each), in the order of its noise, bias and
    correlation-time columns (``P.noise_position + SN.ANGLE`` is the angle noise column of a description row)."""

    POSITION = 0
    ANGLE = 1
    VELOCITY = 2
    RATE = 3


@dataclass(frozen=True)
class SensorNoise:
    """What the policy measures: the true observation + a constant bias per episode + Gaussian noise.

    Standard deviations per observation group, applied to each component of the group. The noise of
    a group with correlation time ``tau_*`` > 0 is first-order Gauss-Markov (a state estimate's
    errors wander rather than jump): n_k = a n_(k-1) + sqrt(1 - a^2) std w_k, a = exp(-dt / tau),
    n_0 = std w_0 (stationary from the start, so its std is ``std`` at every step); ``tau`` 0 is
    white noise, n_k = std w_k. The w_k and each episode's bias come from the episode's seed
    stream; the scorecard, the reward and ``info`` use the true state.
    """

    position: float = 0.0
    """Position error noise, m (std of each of x, y, z)."""
    angle: float = 0.0
    """Roll, pitch and yaw noise, rad."""
    velocity: float = 0.0
    """World-velocity noise, m/s."""
    rate: float = 0.0
    """Body-rate (gyro) noise, rad/s."""
    bias_position: float = 0.0
    """Std of the per-episode constant position bias, m (0: no bias)."""
    bias_angle: float = 0.0
    """Std of the per-episode constant attitude bias, rad (an IMU misalignment)."""
    bias_velocity: float = 0.0
    """Std of the per-episode constant velocity bias, m/s."""
    bias_rate: float = 0.0
    """Std of the per-episode constant gyro bias, rad/s."""
    tau_position: float = 0.0
    """Correlation time of the position noise, s (0: white)."""
    tau_angle: float = 0.0
    """Correlation time of the attitude noise, s (0: white)."""
    tau_velocity: float = 0.0
    """Correlation time of the velocity noise, s (0: white)."""
    tau_rate: float = 0.0
    """Correlation time of the gyro noise, s (0: white)."""

    def __post_init__(self) -> None:
        _check_nonneg("SensorNoise", self)

    @property
    def active(self) -> bool:
        """True if the measurement differs from the true observation."""
        return any(getattr(self, f.name) > 0 for f in dataclasses.fields(self) if not f.name.startswith("tau_"))

    def scaled(self, factor: float) -> SensorNoise:
        """Every standard deviation multiplied by ``factor`` (the correlation times kept)."""
        return SensorNoise(*(getattr(self, f.name) * (1.0 if f.name.startswith("tau_") else factor)
                             for f in dataclasses.fields(self)))


@dataclass(frozen=True)
class RotorAero:
    """Airframe aerodynamics beyond the paper's linear drag: rotor drag (H force) and blade flapping
    (RotorPy's names), translational lift and the frame's quadratic (parasitic) drag.

    See :func:`quadhover_env.dynamics.rotor_aero_wrench` and :mod:`quadhover_env.aero` for the
    equations. All 0 (the paper's vehicle): wind acts only through the linear drag at the centre of mass.
    """

    k_d: float = 0.0
    """In-plane rotor drag coefficient, N per (rad/s of rotor speed x m/s of hub airspeed)."""
    k_z: float = 0.0
    """Axial (induced-inflow) rotor drag coefficient, same unit."""
    k_flap: float = 0.0
    """Blade-flapping moment coefficient, N.m per (rad/s x m/s): a moment besides that of the H force
    at the hub (a hinge offset or a stiff hub); 0 when the flapping is modelled as the H force alone."""
    hub_height: float = 0.0
    """Height of the rotor plane above the centre of mass, m (the lever arm of the H force)."""
    frame_drag_xy: float = 0.0
    """Quadratic parasitic drag of the frame along body x and y, N per (m/s)^2: D = -|v| c v, body airspeed v."""
    frame_drag_z: float = 0.0
    """Quadratic parasitic drag of the frame along body z, N per (m/s)^2."""
    k_h: float = 0.0
    """Translational lift coefficient, N per (m/s)^2 of in-plane hub airspeed, per rotor (RotorPy's k_h)."""

    def __post_init__(self) -> None:
        _check_nonneg("RotorAero", self)

    @property
    def active(self) -> bool:
        return any(getattr(self, f.name) > 0 for f in dataclasses.fields(self) if f.name != "hub_height")


def _triple(owner: str, value) -> tuple[float, float, float]:
    try:
        out = tuple(float(v) for v in value)
        ok = len(out) == 3 and all(math.isfinite(v) for v in out) and not isinstance(value, (str, bytes))
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ValueError(f"{owner} must be 3 finite numbers (body x, y, z), got {value!r}")
    return out  # type: ignore[return-value]


MIN_THRUST_TO_WEIGHT = 1.5
"""The default floor on a vehicle's thrust-to-weight ratio (``Vehicle.min_thrust_to_weight`` and
``Randomization.min_thrust_to_weight``): Learning-to-Fly's lowest; RotorPy's vehicles start at 1.44.
Below it the motors saturate holding attitude and altitude together in a gust."""


@dataclass(frozen=True)
class Vehicle:
    """One quadrotor: its parameters (incl. motor constants and layout), actuation delay, sensors,
    aerodynamics, ground effect and constant trim disturbances."""

    params: QuadParams = field(default_factory=QuadParams)
    """Rigid-body, rotor and motor constants."""
    delay_steps: int = 0
    """Whole control steps between a command and its reaching the motors (0: none)."""
    sensor: SensorNoise = field(default_factory=SensorNoise)
    """Measurement noise and bias of the observation."""
    aero: RotorAero = field(default_factory=RotorAero)
    """Rotor drag, flapping, translational lift and frame drag (the wind's forces and moments on the airframe)."""
    ground_effect: bool = False
    """Each rotor's thrust grows near the ground (Cheeseman-Bennett, from ``params.rotor_radius`` and the
    rotor's height; :func:`quadhover_env.aero.ground_effect_gain`)."""
    trim_force: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant body-frame force, N (a thrust line off the body axis, a mismatched motor)."""
    trim_torque: tuple[float, float, float] = (0.0, 0.0, 0.0)
    """A constant body-frame torque, N.m (a centre-of-mass offset: tau = (c_y T, -c_x T, 0) for an
    offset (c_x, c_y) at hover thrust T; mismatched motors)."""
    min_thrust_to_weight: float = MIN_THRUST_TO_WEIGHT
    """Refuse (ValueError) a vehicle whose maximum thrust over weight is below this (>= 1)."""

    def __post_init__(self) -> None:
        if not isinstance(self.params, QuadParams):
            raise ValueError(f"Vehicle.params must be a QuadParams, got {self.params!r}")
        d = self.delay_steps
        if isinstance(d, (bool, np.bool_)) or not isinstance(d, numbers.Integral) or d < 0:
            raise ValueError(f"Vehicle.delay_steps must be an int >= 0 (control steps of 10 ms), got {d!r}")
        object.__setattr__(self, "delay_steps", int(d))
        if not isinstance(self.sensor, SensorNoise):
            raise ValueError(f"Vehicle.sensor must be a SensorNoise, got {self.sensor!r}")
        if not isinstance(self.aero, RotorAero):
            raise ValueError(f"Vehicle.aero must be a RotorAero, got {self.aero!r}")
        if not isinstance(self.ground_effect, (bool, np.bool_)):
            raise ValueError(f"Vehicle.ground_effect must be True or False, got {self.ground_effect!r}")
        object.__setattr__(self, "ground_effect", bool(self.ground_effect))
        object.__setattr__(self, "trim_force", _triple("Vehicle.trim_force", self.trim_force))
        object.__setattr__(self, "trim_torque", _triple("Vehicle.trim_torque", self.trim_torque))
        floor = self.min_thrust_to_weight
        if not (isinstance(floor, numbers.Real) and not isinstance(floor, (bool, np.bool_)) and floor >= 1.0
                and math.isfinite(floor)):
            raise ValueError(f"Vehicle.min_thrust_to_weight must be a number >= 1, got {floor!r}")
        object.__setattr__(self, "min_thrust_to_weight", float(floor))
        tw = self.params.thrust_to_weight
        if tw < floor * (1.0 - 1e-12):  # a ratio set to the floor exactly may come back a rounding below it
            raise ValueError(
                f"Vehicle: thrust-to-weight {tw:.3f} is below min_thrust_to_weight {floor:g} (max thrust "
                f"{4 * self.params.b * self.params.max_omega ** 2:.4g} N for a weight of {self.params.weight:.4g} N): "
                "raise QuadParams.omega_max or b, or lower m; or pass Vehicle(min_thrust_to_weight=...) to fly it "
                "anyway")

    @property
    def thrust_to_weight(self) -> float:
        """Maximum total thrust over weight (what ``info["vehicle"]["thrust_to_weight"]`` reports)."""
        return self.params.thrust_to_weight

    def as_array(self) -> np.ndarray:
        """The description as a float64 row, columns :class:`P`: the vehicle's one packed form, which
        the kernel reads (``info["vehicle"]`` and domain randomisation use the same rows)."""
        return np.fromiter(self.describe().values(), dtype=np.float64, count=len(DESCRIPTION_KEYS))

    def describe(self) -> dict[str, float]:
        """Flat {name: value} of every number of the vehicle (what ``info["vehicle"]`` reports).

        ``motor_tau_down`` is the one in effect (``motor_tau`` if None), ``omega_max`` the motor limit
        in effect, ``layout`` the index in :data:`~quadhover_env.params.LAYOUTS`, ``ground_effect`` 0 or 1.
        """
        p = self.params
        out = {f.name: float(getattr(p, f.name)) for f in dataclasses.fields(p)
               if f.name not in ("omega_max", "motor_tau_down", "layout")}
        out["motor_tau_down"] = p.spin_down_tau
        out["layout"] = float(LAYOUTS.index(p.layout))
        out["omega_max"] = p.max_omega
        out["delay_steps"] = float(self.delay_steps)
        out["ground_effect"] = float(self.ground_effect)
        out.update({f"trim_force_{a}": v for a, v in zip("xyz", self.trim_force)})
        out.update({f"trim_torque_{a}": v for a, v in zip("xyz", self.trim_torque)})
        out.update({f"noise_{f.name}": float(getattr(self.sensor, f.name)) for f in dataclasses.fields(self.sensor)})
        out.update({f.name: float(getattr(self.aero, f.name)) for f in dataclasses.fields(self.aero)})
        out["min_thrust_to_weight"] = self.min_thrust_to_weight
        return out

    @classmethod
    def from_description(cls, row) -> Vehicle:
        """The vehicle of a :meth:`describe` row (a dict, or an array in :data:`DESCRIPTION_KEYS` order).

        The motor limit comes back as the fixed number it resolved to (``omega_max`` is never None), a
        ``motor_tau_down`` equal to ``motor_tau`` as None. A dict may lack keys added to the description
        after it was written: they take their defaults.
        """
        if not isinstance(row, dict):
            row = dict(zip(DESCRIPTION_KEYS, (float(v) for v in row), strict=True))
        row = {**_DEFAULT_DESCRIPTION, **row}
        plain = [f.name for f in dataclasses.fields(QuadParams) if f.name not in ("motor_tau_down", "layout")]
        tau_down = row["motor_tau_down"]
        params = QuadParams(**{name: row[name] for name in plain},
                            motor_tau_down=None if tau_down == row["motor_tau"] else tau_down,
                            layout=LAYOUTS[int(row["layout"])])
        return cls(
            params=params,
            delay_steps=int(row["delay_steps"]),
            sensor=SensorNoise(**{f.name: row[f"noise_{f.name}"] for f in dataclasses.fields(SensorNoise)}),
            aero=RotorAero(**{f.name: row[f.name] for f in dataclasses.fields(RotorAero)}),
            ground_effect=bool(row["ground_effect"]),
            trim_force=tuple(row[f"trim_force_{a}"] for a in "xyz"),
            trim_torque=tuple(row[f"trim_torque_{a}"] for a in "xyz"),
            min_thrust_to_weight=row["min_thrust_to_weight"],
        )


_DEFAULT_DESCRIPTION = Vehicle().describe()
DESCRIPTION_KEYS: tuple[str, ...] = tuple(_DEFAULT_DESCRIPTION)
"""The columns of a vehicle description (:meth:`Vehicle.describe`, ``info["vehicle"]``), in order."""

class P(IntEnum):
    """Columns of a description row, named by their :data:`DESCRIPTION_KEYS` (``P.m``, ``P.motor_tau``,
    ``P.noise_angle``, ...): the indices the compiled kernel reads a vehicle's numbers at."""

    g = 0
    m = 1
    d = 2
    b = 3
    k = 4
    Ix = 5
    Iy = 6
    Iz = 7
    drag_xy = 8
    drag_z = 9
    motor_tau = 10
    rotor_radius = 11
    rotor_inertia = 12
    motor_tau_down = 13
    layout = 14
    omega_max = 15
    delay_steps = 16
    ground_effect = 17
    trim_force_x = 18
    trim_force_y = 19
    trim_force_z = 20
    trim_torque_x = 21
    trim_torque_y = 22
    trim_torque_z = 23
    noise_position = 24
    noise_angle = 25
    noise_velocity = 26
    noise_rate = 27
    noise_bias_position = 28
    noise_bias_angle = 29
    noise_bias_velocity = 30
    noise_bias_rate = 31
    noise_tau_position = 32
    noise_tau_angle = 33
    noise_tau_velocity = 34
    noise_tau_rate = 35
    k_d = 36
    k_z = 37
    k_flap = 38
    hub_height = 39
    frame_drag_xy = 40
    frame_drag_z = 41
    k_h = 42
    min_thrust_to_weight = 43

assert tuple(P.__members__) == DESCRIPTION_KEYS, "P must name the columns of Vehicle.describe(), in order"

N_SENSOR = len(SN)
for _first in (P.noise_position, P.noise_bias_position, P.noise_tau_position):
    assert [_first + s for s in SN] == [_first + k for k in range(N_SENSOR)]
assert P.noise_bias_position == P.noise_position + N_SENSOR and P.noise_tau_position == P.noise_bias_position + N_SENSOR
