"""Perturbations of the robustness benchmark, as data parsed from short specs.

A perturbation changes the vehicle or the scenario's wind, never the policy (which is not told).
Its spec is one or more changes joined by ``+``:

| spec | change |
|------|--------|
| ``nominal`` | none |
| ``FIELD*F`` | multiply a vehicle number (FIELD, below) by F |
| ``FIELD=V`` | set it: the same fields, plus ``motor_tau`` (s) and ``delay_steps`` |
| ``noise*F`` | the sensor noise of the ``realistic`` preset, times F (the base vehicle's own, if it has one) |
| ``updraft*F`` | the step gust's speed times F (scenarios with a StepGust; else not applicable) |
| ``dryden=I`` | Dryden intensity I (light, moderate, severe) for scenarios with Dryden turbulence |
| ``vehicle=NAME`` | a preset of ``quadhover_env.VEHICLES`` instead of the base vehicle |

The vehicle numbers FIELD: ``m``, ``Ix``, ``Iy``, ``Iz``, ``inertia`` (all three), ``b``, ``k``, ``d``,
``drag_xy``, ``drag_z``, ``k_d``, ``k_z``, ``k_flap``, ``hub_height``.

``family`` (the field changed) and ``magnitude`` (the factor or value) place a perturbation on the
degradation plots. :data:`DEFAULT_GRID` is the benchmark's documented grid.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from quadhover_env import VEHICLES, Scenario, Vehicle
from quadhover_env.wind import DrydenTurbulence, StepGust, SumWind

_PARAM_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "k", "d", "drag_xy", "drag_z", "motor_tau")
_AERO_FIELDS = ("k_d", "k_z", "k_flap", "hub_height")
_SCALABLE = (*_PARAM_FIELDS, "inertia", *_AERO_FIELDS)
FAMILIES = (*_SCALABLE, "delay_steps", "noise", "updraft", "dryden", "vehicle", "nominal")

DEFAULT_GRID = (
    "nominal",
    "m*0.8", "m*1.2", "m*1.5",
    "inertia*0.7", "inertia*1.5",
    "b*0.9", "b*0.8",
    "motor_tau=0.02", "motor_tau=0.05", "motor_tau=0.1",
    "delay_steps=1", "delay_steps=3", "delay_steps=5",
    "noise*1", "noise*2",
    "updraft*2", "updraft*3",
    "dryden=severe",
    "vehicle=realistic",
)
"""The grid of ``quadhover robustness``: the nominal vehicle, then each change on its own."""

_DRYDEN_LEVEL = {"light": 0.5, "moderate": 1.0, "severe": 1.5}  # W20 15 / 30 / 45 kt, relative


@dataclass(frozen=True)
class Change:
    """One change: ``field`` ``op`` (``*`` or ``=``) ``value``."""

    field: str
    op: str
    value: float | str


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
        """The factor or value of a single change (1 for nominal); NaN for a preset or a combination."""
        if not self.changes:
            return 1.0
        if len(self.changes) > 1:
            return math.nan
        c = self.changes[0]
        if c.field == "dryden":
            return _DRYDEN_LEVEL[str(c.value)]
        return float(c.value) if isinstance(c.value, (int, float)) else math.nan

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

        ValueError if a change cannot be made: a relative change (``FIELD*F``) of a number that is 0 on the
        vehicle it applies to (it would change nothing, and the table would show nominal numbers under its
        name), or a result the vehicle refuses (e.g. ``m*0``; :class:`~quadhover_env.params.QuadParams`)."""
        v = base
        try:
            for c in self.changes:
                if c.field == "vehicle":
                    v, name = VEHICLES[str(c.value)], str(c.value)
                elif c.field == "delay_steps":
                    v = dataclasses.replace(v, delay_steps=int(c.value))
                elif c.field == "noise":
                    source = v.sensor if v.sensor.active else VEHICLES["realistic"].sensor
                    v = dataclasses.replace(v, sensor=source.scaled(float(c.value)))
                elif c.field in _PARAM_FIELDS or c.field == "inertia":
                    fields = ("Ix", "Iy", "Iz") if c.field == "inertia" else (c.field,)
                    new = {f: _apply(v.params, f, c, name) for f in fields}
                    v = dataclasses.replace(v, params=dataclasses.replace(v.params, **new))  # type: ignore[arg-type]
                elif c.field in _AERO_FIELDS:
                    v = dataclasses.replace(v, aero=dataclasses.replace(v.aero, **{c.field: _apply(v.aero, c.field, c,
                                                                                                    name)}))
        except ValueError as e:
            raise ValueError(f"perturbation {self.spec!r}: {e}") from None
        return v


def _apply(owner, field: str, c: Change, name: str) -> float:
    current = getattr(owner, field)
    if c.op == "*" and current == 0:
        presets = [n for n, preset in VEHICLES.items()
                   if getattr(preset.aero if field in _AERO_FIELDS else preset.params, field) != 0]
        hint = f"use --vehicle {presets[0]} or an absolute value" if presets else "use an absolute value"
        raise ValueError(f"{c.field}*{c.value:g} changes nothing on the {name} vehicle ({field} = 0); "
                         f"{hint} {c.field}=...")
    return current * float(c.value) if c.op == "*" else float(c.value)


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


def _find(wind, cls) -> bool:
    parts = wind.models if isinstance(wind, SumWind) else (wind,)
    return any(isinstance(p, cls) for p in parts)


def _map_wind(wind, cls, fn):
    if isinstance(wind, SumWind):
        return SumWind(tuple(fn(p) if isinstance(p, cls) else p for p in wind.models))
    return fn(wind) if isinstance(wind, cls) else wind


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
        if field == "vehicle":
            if op != "=" or raw not in VEHICLES:
                raise ValueError(f"perturbation {spec!r}: use vehicle=NAME with NAME in {', '.join(VEHICLES)}")
            changes.append(Change(field, op, raw))
            continue
        if field == "dryden":
            if op != "=" or raw not in _DRYDEN_LEVEL:
                raise ValueError(f"perturbation {spec!r}: use dryden=light|moderate|severe")
            changes.append(Change(field, op, raw))
            continue
        try:
            value = float(raw)
        except ValueError:
            raise ValueError(f"perturbation {spec!r}: {raw!r} is not a number") from None
        if not math.isfinite(value) or value < 0:
            raise ValueError(f"perturbation {spec!r}: the value must be a finite number >= 0, got {raw!r}")
        if field in ("noise", "updraft") and op != "*":
            raise ValueError(f"perturbation {spec!r}: {field} takes a factor: {field}*F")
        if field in ("motor_tau", "delay_steps") and op != "=":
            raise ValueError(f"perturbation {spec!r}: {field} takes a value: {field}=V")
        if field == "delay_steps" and not (value.is_integer() and value <= MAX_DELAY_STEPS):
            raise ValueError(f"perturbation {spec!r}: delay_steps must be a whole number of steps "
                             f"<= {MAX_DELAY_STEPS}")
        changes.append(Change(field, op, int(value) if field == "delay_steps" else value))
    return Perturbation(text, tuple(changes))
