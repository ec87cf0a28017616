"""Domain randomisation: a frozen distribution over vehicles, sampled per episode from the episode's seed stream.

    from quadhover_env import Randomization, Range
    dist = Randomization.from_dict({"m": {"relative": (-0.2, 0.2)}, "motor_tau": (0.02, 0.1), "delay_steps": (0, 3)})
    env = gym.make("QuadHover-v0", vehicle="realistic", randomize=dist)     # or randomize="realistic"

A :class:`Range` is uniform on [low, high], either *absolute* (the value itself) or *relative* to the
base vehicle's value (value = base * (1 + u), u ~ U[low, high]). ``delay_steps`` is drawn as an
integer, uniform on {low, ..., high}. ``inertia`` scales Ix, Iy and Iz by one factor; ``noise``
scales every standard deviation of the sensor model (its base value is 1). Fields are drawn in the
order of :data:`FIELDS`, one draw each, so a seed gives the same vehicle whatever else is randomised.

The frozen presets are in :data:`RANDOMIZATIONS`.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .vehicle import Vehicle

__all__ = ["Range", "Randomization", "RANDOMIZATIONS", "FIELDS", "get_randomization"]

_PARAM_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "k", "d", "drag_xy", "drag_z", "motor_tau")
_AERO_FIELDS = ("k_d", "k_z", "k_flap", "hub_height")
FIELDS = (*_PARAM_FIELDS, "inertia", *_AERO_FIELDS, "delay_steps", "noise")
"""Randomisable fields, in draw order."""


def _real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) and math.isfinite(value)


@dataclass(frozen=True)
class Range:
    """Uniform on [low, high]; ``relative``: a fraction of the base value (value = base (1 + u))."""

    low: float
    high: float
    relative: bool = False

    def __post_init__(self) -> None:
        if not (_real(self.low) and _real(self.high)):
            raise ValueError(f"Range bounds must be finite numbers, got ({self.low!r}, {self.high!r})")
        if self.low > self.high:
            raise ValueError(f"Range is inverted: low {self.low!r} > high {self.high!r}; swap them")
        if self.relative and self.low <= -1.0:
            raise ValueError(f"relative Range low {self.low!r} must be > -1 (the value would be <= 0)")

    def bounds(self, base: float) -> tuple[float, float]:
        """The absolute [low, high] for a base value."""
        if self.relative:
            return base * (1.0 + self.low), base * (1.0 + self.high)
        return float(self.low), float(self.high)


def _parse_range(name: str, spec) -> Range:
    """``Range``, ``(low, high)`` (absolute), ``{"relative": (lo, hi)}`` or ``{"absolute": (lo, hi)}``."""
    if isinstance(spec, Range):
        return spec
    relative = False
    if isinstance(spec, Mapping):
        keys = set(spec)
        if keys not in ({"relative"}, {"absolute"}):
            raise ValueError(f"randomize[{name!r}]: a dict must have exactly one key, 'relative' or 'absolute', "
                             f"got {sorted(map(str, keys))}")
        relative = "relative" in keys
        spec = spec["relative" if relative else "absolute"]
    if isinstance(spec, (str, bytes)) or not hasattr(spec, "__len__") or len(spec) != 2:
        raise ValueError(f"randomize[{name!r}] must be a (low, high) pair, Range(...) or "
                         f"{{'relative': (low, high)}}; got {spec!r} (an empty range has no values)")
    try:
        return Range(spec[0], spec[1], relative)
    except ValueError as e:
        raise ValueError(f"randomize[{name!r}]: {e}") from None


@dataclass(frozen=True)
class Randomization:
    """A distribution over vehicles: ``ranges`` is ((field, Range), ...), fields from :data:`FIELDS`."""

    ranges: tuple[tuple[str, Range], ...] = ()
    name: str = "custom"

    def __post_init__(self) -> None:
        seen = set()
        for item in self.ranges:
            if not (isinstance(item, tuple) and len(item) == 2 and isinstance(item[1], Range)):
                raise ValueError(f"Randomization.ranges entries must be (field, Range) pairs, got {item!r}")
            key = item[0]
            if key not in FIELDS:
                raise ValueError(f"randomize: unknown field {key!r}; valid: {', '.join(FIELDS)}")
            if key in seen:
                raise ValueError(f"randomize: field {key!r} given twice")
            seen.add(key)
        order = {k: i for i, k in enumerate(FIELDS)}
        object.__setattr__(self, "ranges", tuple(sorted(self.ranges, key=lambda kv: order[kv[0]])))
        for key, rng in self.ranges:
            if key == "delay_steps":
                lo, hi = rng.bounds(0.0) if not rng.relative else (None, None)
                if rng.relative:
                    raise ValueError("randomize['delay_steps'] must be an absolute range of whole steps, e.g. (0, 3)")
                if math.ceil(lo) > math.floor(hi) or lo < 0:
                    raise ValueError(f"randomize['delay_steps']: ({lo!r}, {hi!r}) holds no whole number of "
                                     "steps >= 0; e.g. (0, 3)")
            elif not rng.relative and rng.low < 0:
                raise ValueError(f"randomize[{key!r}]: absolute low {rng.low!r} must be >= 0")

    @classmethod
    def from_dict(cls, spec: Mapping, name: str = "custom") -> Randomization:
        """From ``{field: (low, high) | {"relative": (lo, hi)} | {"absolute": (lo, hi)} | Range}``."""
        if not isinstance(spec, Mapping):
            raise ValueError(f"randomize must be a dict of field -> range, got {spec!r}")
        return cls(tuple((str(k), _parse_range(str(k), v)) for k, v in spec.items()), name)

    def as_dict(self) -> dict:
        """JSON-ready form (the inverse of :meth:`from_dict`)."""
        return {k: {"relative" if r.relative else "absolute": [r.low, r.high]} for k, r in self.ranges}

    @property
    def max_delay(self) -> int | None:
        """Largest delay it can draw, or None if it leaves the delay alone."""
        for key, rng in self.ranges:
            if key == "delay_steps":
                return int(math.floor(rng.high))
        return None

    # ---- sampling ---------------------------------------------------------------------------
    def _bounds(self, key: str, rng: Range, base: Vehicle) -> tuple[float, float]:
        if key == "inertia" or key == "noise":
            return rng.bounds(1.0)
        if key in _PARAM_FIELDS:
            return rng.bounds(float(getattr(base.params, key)))
        if key in _AERO_FIELDS:
            return rng.bounds(float(getattr(base.aero, key)))
        return rng.bounds(float(base.delay_steps))

    def _build(self, base: Vehicle, values: dict[str, float]) -> Vehicle:
        params = {k: v for k, v in values.items() if k in _PARAM_FIELDS}
        if "inertia" in values:
            s = values["inertia"]
            for axis in ("Ix", "Iy", "Iz"):
                params[axis] = params.get(axis, getattr(base.params, axis)) * s
        aero = {k: v for k, v in values.items() if k in _AERO_FIELDS}
        try:
            p = dataclasses.replace(base.params, **params) if params else base.params
        except ValueError as e:
            raise ValueError(f"randomize: a sampled vehicle is invalid ({e}); narrow the ranges") from None
        return Vehicle(
            params=p,
            delay_steps=int(values.get("delay_steps", base.delay_steps)),
            sensor=base.sensor.scaled(values["noise"]) if "noise" in values else base.sensor,
            aero=dataclasses.replace(base.aero, **aero) if aero else base.aero,
        )

    def check(self, base: Vehicle) -> None:
        """ValueError if a vehicle in the support cannot be built or cannot hover within its motor limit."""
        corner: dict[str, float] = {}
        for key, rng in self.ranges:
            lo, hi = self._bounds(key, rng, base)
            if lo < 0 and key != "delay_steps":
                raise ValueError(f"randomize[{key!r}] reaches {lo!r} < 0 for this vehicle")
            if key in ("m", "b"):
                corner[key] = hi if key == "m" else lo  # heaviest, weakest: the hardest to hold up
        if corner:
            p = base.params
            m, b = corner.get("m", p.m), corner.get("b", p.b)
            hover = math.sqrt(m * p.g / (4.0 * b))
            limit = p.max_omega if p.omega_max is not None else None
            if b <= 0 or m <= 0:
                raise ValueError("randomize: m and b must stay > 0 over their ranges")
            if limit is not None and hover >= limit:
                raise ValueError(f"randomize: the vehicle with m={m:.4g} kg and b={b:.4g} cannot hover within its "
                                 f"motor limit (needs {hover:.1f} rad/s, omega_max {limit:.1f}); narrow the m or b range")

    def sample(self, base: Vehicle, rng: np.random.Generator) -> tuple[Vehicle, dict[str, float]]:
        """One vehicle drawn from ``rng`` (one draw per field, in :data:`FIELDS` order) and the drawn values."""
        values: dict[str, float] = {}
        for key, r in self.ranges:
            lo, hi = self._bounds(key, r, base)
            if key == "delay_steps":
                values[key] = float(rng.integers(math.ceil(lo), math.floor(hi) + 1))
            else:
                values[key] = float(rng.uniform(lo, hi))
        return self._build(base, values), values


RANDOMIZATIONS: dict[str, Randomization] = {
    "realistic": Randomization.from_dict({
        "m": {"relative": (-0.2, 0.2)},
        "inertia": {"relative": (-0.3, 0.3)},
        "b": {"relative": (-0.1, 0.1)},
        "k": {"relative": (-0.2, 0.2)},
        "d": {"relative": (-0.05, 0.05)},
        "drag_xy": {"relative": (-0.3, 0.3)},
        "drag_z": {"relative": (-0.3, 0.3)},
        "motor_tau": (0.02, 0.1),
        "k_d": {"relative": (-0.5, 0.5)},
        "k_flap": {"relative": (-0.5, 0.5)},
        "delay_steps": (0, 3),
        "noise": (0.5, 2.0),
    }, name="realistic"),
}
"""Frozen distributions. ``realistic``: mass +-20 %, inertia x0.7-1.3, thrust coefficient +-10 %, drag
torque coefficient +-20 %, arm +-5 %, linear drags +-30 %, motor time constant 20-100 ms, rotor drag
and flapping +-50 %, delay 0-3 steps, sensor noise x0.5-2 (of the base vehicle's; use it with
``vehicle="realistic"``, whose noise is not zero)."""


def get_randomization(spec) -> Randomization | None:
    """None / "none" -> None; a name of :data:`RANDOMIZATIONS`; a dict (:meth:`Randomization.from_dict`); a Randomization."""
    if spec is None or (isinstance(spec, str) and spec == "none"):
        return None
    if isinstance(spec, Randomization):
        return spec
    if isinstance(spec, str):
        if spec in RANDOMIZATIONS:
            return RANDOMIZATIONS[spec]
        raise ValueError(f"unknown randomize {spec!r}; valid names: none, {', '.join(RANDOMIZATIONS)} (or a dict)")
    if isinstance(spec, Mapping):
        return Randomization.from_dict(spec)
    raise ValueError(f"randomize must be None, a name ({', '.join(RANDOMIZATIONS)}), a dict or a Randomization, "
                     f"got {spec!r}")

