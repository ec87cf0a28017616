"""Perturbations of the robustness benchmark, as data parsed from short specs.

A perturbation changes the vehicle or the scenario's wind, never the policy (which is not told).
Its spec is one or more changes joined by ``+``, applied left to right:

| spec | change |
|------|--------|
| ``nominal`` | none |
| ``FIELD*F`` | multiply a vehicle number (FIELD, below) by F |
| ``FIELD=V`` | set it: the same fields, plus ``delay_steps`` |
| ``thrust_to_weight=R`` (``*F``) | max thrust over weight R (F x the vehicle's) by moving ``omega_max`` |
| ``trim_roll=F``, ``trim_pitch=F`` | a constant body torque about x (y): F x the vehicle's max one, 0 <= F < 1 |
| ``ground_effect=on``, ``ground_effect=off`` | the ground effect on or off |
| ``noise*F`` | the sensor noise of the ``realistic`` preset, times F (the base vehicle's own, if it has one) |
| ``noise_tau=T`` | that noise correlated over T s in every group (Gauss-Markov; ``SensorNoise.tau_*``), 0: white |
| ``updraft*F`` | the step gust's speed times F (scenarios with a StepGust; else not applicable) |
| ``dryden=I`` | Dryden intensity I (light, moderate, severe) for scenarios with Dryden turbulence |
| ``vehicle=NAME`` | a preset of ``quadhover_env.VEHICLES`` instead of the base vehicle |

The vehicle numbers FIELD: ``m``, ``Ix``, ``Iy``, ``Iz``, ``inertia`` (all three), ``b``, ``k``, ``d``,
``drag_xy``, ``drag_z``, ``motor_tau`` (s; the spin-up constant where the vehicle has a spin-down one of its
own), ``motor_tau_down`` (s; ``*F`` multiplies the spin-down constant in effect, which is ``motor_tau`` on a
vehicle without one), ``rotor_radius``, ``rotor_inertia``, ``k_d``, ``k_z``, ``k_flap``, ``hub_height``,
``frame_drag_xy``, ``frame_drag_z``, ``k_h``.

Across vehicles of different sizes (the 4.34 kg ``ideal`` and the 32 g ``crazyflie``) the levels are relative
where an absolute number would not carry over: ``*F`` factors, the thrust-to-weight ratio, and the trim torque
as a fraction of the vehicle's maximum torque about that axis (every rotor on one side at ``omega_max``, the
others stopped: d b omega_max^2 about either axis for the ``+`` layout, sqrt(2) d b omega_max^2 for ``x``).
``trim_roll=0.05`` is 0.39 N.m on the ideal vehicle (a 9 mm centre-of-mass offset at hover thrust) and
0.39 mN.m on the Crazyflie (1.2 mm). Time constants (``motor_tau``, ``motor_tau_down``, ``noise_tau``) are in
seconds, ``delay_steps`` in control steps, and the ``noise`` levels are the realistic preset's sensor errors.

A perturbation must change something its vehicle flies, or it is refused (ValueError naming the spec): a
relative change of a number that is 0 on the vehicle (``k_d*2`` on the ideal vehicle), a number the vehicle
does not use (``rotor_radius`` without ground effect, ``hub_height`` without it or rotor aerodynamics), a
switch already in that position (``ground_effect=on`` on the Crazyflie), or a vehicle equal to the base one;
so is one whose thrust-to-weight falls below the vehicle's floor (``Vehicle.min_thrust_to_weight``). The error
says what to use instead.

``family`` (the field changed) and ``magnitude`` (the factor or value) place a perturbation on the
degradation plots. :data:`DEFAULT_GRID` is the benchmark's documented grid; :func:`default_grid` the part of it
a base vehicle flies.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable
from dataclasses import dataclass

from quadhover_env import VEHICLES, Scenario, Vehicle
from quadhover_env.dynamics import mixer_matrix
from quadhover_env.params import QuadParams
from quadhover_env.wind import DrydenTurbulence, StepGust, SumWind

_PARAM_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "k", "d", "drag_xy", "drag_z", "motor_tau", "motor_tau_down",
                 "rotor_radius", "rotor_inertia")
_AERO_FIELDS = ("k_d", "k_z", "k_flap", "hub_height", "frame_drag_xy", "frame_drag_z", "k_h")
_SCALABLE = (*_PARAM_FIELDS, "inertia", *_AERO_FIELDS)
_TRIM_AXES = {"trim_roll": 0, "trim_pitch": 1}
_SWITCHES = {"on": True, "off": False}
FAMILIES = (*_SCALABLE, "thrust_to_weight", *_TRIM_AXES, "ground_effect", "delay_steps", "noise", "noise_tau",
            "updraft", "dryden", "vehicle", "nominal")
_VALUE_ONLY = ("delay_steps", "noise_tau", *_TRIM_AXES)  # FIELD=V only
_FACTOR_ONLY = ("noise", "updraft")  # FIELD*F only
_WIND_FIELDS = ("updraft", "dryden")

DEFAULT_GRID = (
    "nominal",
    "m*0.8", "m*1.2", "m*1.5",
    "inertia*0.7", "inertia*1.5",
    "b*0.9", "b*0.8",
    "thrust_to_weight=2", "thrust_to_weight=1.5",
    "motor_tau=0.02", "motor_tau=0.05", "motor_tau=0.1",
    "motor_tau_down=0.05", "motor_tau_down=0.15",
    "delay_steps=1", "delay_steps=3", "delay_steps=5",
    "trim_roll=0.05", "trim_roll=0.1",
    "ground_effect=on", "ground_effect=off",
    "noise*1", "noise*2",
    "noise_tau=0.1", "noise_tau=1",
    "updraft*2", "updraft*3",
    "dryden=severe",
    "vehicle=realistic",
)
"""The grid of ``quadhover robustness``: the nominal vehicle, then each change on its own. A base vehicle flies
the rows it can (:func:`default_grid`): the ideal one all but ``ground_effect=off``."""

_DEFAULT_GRID_BASES = {"vehicle=realistic": ("ideal",)}
"""Rows of :data:`DEFAULT_GRID` flown only on these base vehicles: the realistic vehicle is the ideal one's
airframe with a real one's imperfections, another airframe than any other base's."""

_DRYDEN_LEVEL = {"light": 0.5, "moderate": 1.0, "severe": 1.5}  # W20 15 / 30 / 45 kt, relative


@dataclass(frozen=True)
class Change:
    """One change: ``field`` ``op`` (``*`` or ``=``) ``value``."""

    field: str
    op: str
    value: float | str

    def __str__(self) -> str:
        return f"{self.field}{self.op}{self.value:g}" if isinstance(self.value, float) else \
            f"{self.field}{self.op}{self.value}"


@dataclass(frozen=True)
class Perturbation:
    """A named set of changes (see the module docstring)."""

    spec: str
    changes: tuple[Change, ...]

    @property
    def family(self) -> str:
        return "nominal" if not self.changes else "+".join(c.field for c in self.changes)

    @property
    def magnitude(self) -> float:
        """The factor or value of a single change (1 for nominal, 0/1 for a switch off/on); NaN for a preset or
        a combination."""
        if not self.changes:
            return 1.0
        if len(self.changes) > 1:
            return math.nan
        c = self.changes[0]
        if c.field == "dryden":
            return _DRYDEN_LEVEL[str(c.value)]
        if c.field == "ground_effect":
            return float(_SWITCHES[str(c.value)])
        return float(c.value) if isinstance(c.value, (int, float)) else math.nan

    @property
    def changes_vehicle(self) -> bool:
        return any(c.field not in _WIND_FIELDS for c in self.changes)

    def applies_to(self, scenario: Scenario) -> bool:
        """Wind changes apply only to scenarios that have that wind."""
        for c in self.changes:
            if c.field == "updraft" and not _find(scenario.wind, StepGust):
                return False
            if c.field == "dryden" and not _find(scenario.wind, DrydenTurbulence):
                return False
        return True

    def scenario(self, scenario: Scenario) -> Scenario:
        """The scenario with this perturbation's wind changes."""
        wind = scenario.wind
        for c in self.changes:
            if c.field == "updraft":
                wind = _map_wind(wind, StepGust, lambda g, f=c.value: dataclasses.replace(g, speed=g.speed * f))
            elif c.field == "dryden":
                wind = _map_wind(wind, DrydenTurbulence, lambda d, i=c.value: dataclasses.replace(d, intensity=i))
        return scenario if wind is scenario.wind else dataclasses.replace(scenario, wind=wind)

    def vehicle(self, base: Vehicle, name: str = "base") -> Vehicle:
        """The base vehicle (called ``name`` in messages) with this perturbation's vehicle changes.

        ValueError if a change cannot be made or would change nothing the vehicle flies (module docstring), or
        for a result the vehicle refuses (e.g. ``m*0``; :class:`~quadhover_env.params.QuadParams`)."""
        v, where = base, name
        try:
            for c in self.changes:
                v, where = _change(v, c, where)
            _check_used(v, self.changes, where)
        except ValueError as e:
            raise ValueError(f"perturbation {self.spec!r}: {e}") from None
        if self.changes_vehicle and v.describe() == base.describe():  # the numbers flown, not their spelling
            raise ValueError(f"perturbation {self.spec!r} changes nothing on the {name} vehicle (it gives that "
                             "vehicle's own numbers); leave it out or give another level")
        return v


def _change(v: Vehicle, c: Change, name: str) -> tuple[Vehicle, str]:
    """``v`` with the change ``c`` (``name``: what ``v`` is called); returns it and its name."""
    if c.field in _WIND_FIELDS:  # Perturbation.scenario's
        return v, name
    if c.field == "vehicle":
        return VEHICLES[str(c.value)], str(c.value)
    if c.field == "delay_steps":
        return dataclasses.replace(v, delay_steps=int(c.value)), name
    if c.field in ("noise", "noise_tau"):
        source = v.sensor if v.sensor.active else VEHICLES["realistic"].sensor
        if c.field == "noise":
            return dataclasses.replace(v, sensor=source.scaled(float(c.value))), name
        taus = {f"tau_{group}": float(c.value) for group in ("position", "angle", "velocity", "rate")}
        return dataclasses.replace(v, sensor=dataclasses.replace(source, **taus)), name
    if c.field == "ground_effect":
        on = _SWITCHES[str(c.value)]
        if v.ground_effect == on:
            raise ValueError(f"{c} changes nothing on the {name} vehicle (its ground effect is {c.value} already); "
                             f"use ground_effect={'off' if on else 'on'}")
        return dataclasses.replace(v, ground_effect=on), name
    if c.field in _TRIM_AXES:
        axis = _TRIM_AXES[c.field]
        x, y, z = v.trim_torque
        tau = float(c.value) * max_torque(v.params, axis)
        return dataclasses.replace(v, trim_torque=(tau, y, z) if axis == 0 else (x, tau, z)), name
    if c.field == "thrust_to_weight":
        p = v.params
        target = float(c.value) if c.op == "=" else float(c.value) * p.thrust_to_weight
        _check_floor(target, v, c, name)
        omega_max = math.sqrt(target * p.weight / (4.0 * p.b))
        while 4.0 * p.b * omega_max ** 2 / p.weight < target:  # not a rounding error below the floor
            omega_max = math.nextafter(omega_max, math.inf)
        return _with_params(v, dataclasses.replace(p, omega_max=omega_max), c, name), name
    if c.field in _PARAM_FIELDS or c.field == "inertia":
        fields = ("Ix", "Iy", "Iz") if c.field == "inertia" else (c.field,)
        new = {f: _apply(v.params, f, c, name) for f in fields}
        return _with_params(v, dataclasses.replace(v.params, **new), c, name), name  # type: ignore[arg-type]
    assert c.field in _AERO_FIELDS, c
    return dataclasses.replace(v, aero=dataclasses.replace(v.aero, **{c.field: _apply(v.aero, c.field, c, name)})), \
        name


def max_torque(params: QuadParams, axis: int) -> float:
    """The largest body torque about ``axis`` (0 roll, 1 pitch, 2 yaw), N.m: every rotor that turns the vehicle
    that way at ``omega_max``, the others stopped (:func:`quadhover_env.dynamics.mixer_matrix`)."""
    row = mixer_matrix(params)[1 + axis]
    return float(row[row > 0].sum()) * params.max_omega ** 2


def _current(owner, field: str) -> float:
    if field == "motor_tau_down":  # the constant in effect: motor_tau on a vehicle without one of its own
        return owner.spin_down_tau
    return getattr(owner, field)


def _apply(owner, field: str, c: Change, name: str) -> float:
    current = _current(owner, field)
    if c.op == "*" and current == 0:
        presets = [n for n, preset in VEHICLES.items()
                   if _current(preset.aero if field in _AERO_FIELDS else preset.params, field) != 0]
        hint = f"use --vehicle {presets[0]} or an absolute value" if presets else "use an absolute value"
        raise ValueError(f"{c} changes nothing on the {name} vehicle ({field} = 0); {hint} {c.field}=...")
    return current * float(c.value) if c.op == "*" else float(c.value)


def _check_floor(thrust_to_weight: float, v: Vehicle, c: Change, name: str) -> None:
    floor = v.min_thrust_to_weight
    if thrust_to_weight < floor * (1.0 - 1e-12):  # the Vehicle's own test
        raise ValueError(f"{c} {'asks for' if c.field == 'thrust_to_weight' else 'gives'} a thrust-to-weight of "
                         f"{thrust_to_weight:.3g}, below the {name} vehicle's floor "
                         f"of {floor:g} (Vehicle.min_thrust_to_weight); "
                         + (f"use a thrust-to-weight of at least {floor:g}" if c.field == "thrust_to_weight"
                            else "use a smaller change"))


def _with_params(v: Vehicle, params: QuadParams, c: Change, name: str) -> Vehicle:
    _check_floor(params.thrust_to_weight, v, c, name)
    return dataclasses.replace(v, params=params)


def _check_used(v: Vehicle, changes: Iterable[Change], name: str) -> None:
    """ValueError if a change sets a number that the resulting vehicle ``v`` never uses."""
    a = v.aero
    for c in changes:
        if c.field == "rotor_radius" and not v.ground_effect:
            raise ValueError(f"{c} changes nothing on the {name} vehicle: the rotor radius is the ground effect's "
                             "length scale, and its ground effect is off; add +ground_effect=on")
        if c.field == "hub_height" and not (a.k_d or a.k_z or a.k_flap or a.k_h or v.ground_effect):
            raise ValueError(f"{c} changes nothing on the {name} vehicle: the hub height is the lever arm of rotor "
                             "drag, flapping and translational lift and the discs' height in the ground effect, "
                             "which it has none of (k_d = k_z = k_flap = k_h = 0, ground effect off); use --vehicle "
                             "realistic or add +k_d=...")


def base_magnitude(field: str, op: str, base: Vehicle) -> float | None:
    """Where the base vehicle sits on the axis of the ``field`` ``op`` family's magnitudes (the x of the nominal
    row on its degradation plot); None if it is not on that axis (a preset, correlated noise on a noise-free
    vehicle)."""
    if field in ("vehicle", "nominal"):
        return None
    if field == "dryden":
        return 1.0  # the turbulence scenario's moderate intensity
    if field == "noise":
        return 1.0 if base.sensor.active else 0.0
    if op == "*":
        return 1.0
    if field in _PARAM_FIELDS:
        return _current(base.params, field)
    if field in _AERO_FIELDS:
        return getattr(base.aero, field)
    if field == "thrust_to_weight":
        return base.thrust_to_weight
    if field in _TRIM_AXES:
        axis = _TRIM_AXES[field]
        return base.trim_torque[axis] / max_torque(base.params, axis)
    if field == "ground_effect":
        return float(base.ground_effect)
    if field == "delay_steps":
        return float(base.delay_steps)
    if field == "noise_tau":
        s = base.sensor
        taus = {s.tau_position, s.tau_angle, s.tau_velocity, s.tau_rate}
        return taus.pop() if s.active and len(taus) == 1 else None
    return None  # "inertia=V" (three numbers)


MAX_DELAY_STEPS = 1000
"""The largest ``delay_steps`` (10 s of delay: longer than any controlled flight of a scenario)."""


def check_perturbation(p: Perturbation, base: Vehicle, name: str, scenarios) -> None:
    """Build ``p``'s vehicle from ``base`` (called ``name``) and its wind for each scenario it applies to;
    ValueError naming the spec if any cannot be built (see :meth:`Perturbation.vehicle`)."""
    vehicle = p.vehicle(base, name)
    for scenario in scenarios:
        if p.applies_to(scenario):
            try:
                p.scenario(scenario).resolve_vehicle(vehicle)
            except ValueError as e:
                raise ValueError(f"perturbation {p.spec!r}: {e}") from None


def default_grid(base: Vehicle, name: str, scenarios) -> tuple[tuple[str, ...], tuple[tuple[str, str], ...]]:
    """The rows of :data:`DEFAULT_GRID` the base vehicle ``name`` flies, and (spec, why) for those it does not:
    rows it refuses (:func:`check_perturbation`: a thrust-to-weight below its floor, a change of nothing) and
    rows meant for other base vehicles (``vehicle=realistic`` is the ideal vehicle's counterpart)."""
    kept, left_out = [], []
    for spec in DEFAULT_GRID:
        bases = _DEFAULT_GRID_BASES.get(spec)
        if bases is not None and name not in bases:
            left_out.append((spec, f"a row for the {', '.join(bases)} base vehicle"))
            continue
        try:
            check_perturbation(parse_perturbation(spec), base, name, scenarios)
        except ValueError as e:
            left_out.append((spec, str(e).removeprefix(f"perturbation {spec!r}: ")))
            continue
        kept.append(spec)
    return tuple(kept), tuple(left_out)


def _find(wind, cls) -> bool:
    parts = wind.models if isinstance(wind, SumWind) else (wind,)
    return any(isinstance(p, cls) for p in parts)


def _map_wind(wind, cls, fn):
    if isinstance(wind, SumWind):
        return SumWind(tuple(fn(p) if isinstance(p, cls) else p for p in wind.models))
    return fn(wind) if isinstance(wind, cls) else wind


_NAMED = {"vehicle": ("vehicle=NAME with NAME in " + ", ".join(VEHICLES), tuple(VEHICLES)),
          "dryden": ("dryden=light|moderate|severe", tuple(_DRYDEN_LEVEL)),
          "ground_effect": ("ground_effect=on or ground_effect=off", tuple(_SWITCHES))}
"""Fields that take a name: (the valid form, the names)."""


def parse_perturbation(spec: str) -> Perturbation:
    """Parse a spec (module docstring); ValueError naming the part that is wrong and the valid forms."""
    text = spec.strip()
    if text == "nominal":
        return Perturbation("nominal", ())
    changes = []
    for part in text.split("+"):
        part = part.strip()
        op = "*" if "*" in part else "=" if "=" in part else None
        if op is None:
            raise ValueError(f"perturbation {spec!r}: {part!r} is not FIELD*FACTOR or FIELD=VALUE (or 'nominal')")
        field, _, raw = part.partition(op)
        field, raw = field.strip(), raw.strip()
        if field not in FAMILIES or field == "nominal":
            raise ValueError(f"perturbation {spec!r}: unknown field {field!r}; valid: "
                             f"{', '.join(f for f in FAMILIES if f != 'nominal')}")
        if field in _NAMED:
            form, names = _NAMED[field]
            if op != "=" or raw not in names:
                raise ValueError(f"perturbation {spec!r}: use {form}")
            changes.append(Change(field, op, raw))
        else:
            changes.append(_number_change(spec, field, op, raw))
    return Perturbation(text, tuple(changes))


def _number_change(spec: str, field: str, op: str, raw: str) -> Change:
    try:
        value = float(raw)
    except ValueError:
        raise ValueError(f"perturbation {spec!r}: {raw!r} is not a number") from None
    if not math.isfinite(value) or value < 0:
        raise ValueError(f"perturbation {spec!r}: the value must be a finite number >= 0, got {raw!r}")
    if field in _FACTOR_ONLY and op != "*":
        raise ValueError(f"perturbation {spec!r}: {field} takes a factor: {field}*F")
    if field in _VALUE_ONLY and op != "=":
        raise ValueError(f"perturbation {spec!r}: {field} takes a value: {field}=V")
    if field == "delay_steps" and not (value.is_integer() and value <= MAX_DELAY_STEPS):
        raise ValueError(f"perturbation {spec!r}: delay_steps must be a whole number of steps <= {MAX_DELAY_STEPS}")
    if field in _TRIM_AXES and not value < 1:
        raise ValueError(f"perturbation {spec!r}: {field}=F is a fraction of the vehicle's maximum "
                         f"{field.removeprefix('trim_')} torque, 0 <= F < 1; got {raw!r}")
    if field == "thrust_to_weight" and value == 0:
        raise ValueError(f"perturbation {spec!r}: thrust_to_weight must be > 0 (a ratio of at least the "
                         "vehicle's floor Vehicle.min_thrust_to_weight, 1.5 on the presets)")
    return Change(field, op, int(value) if field == "delay_steps" else value)
