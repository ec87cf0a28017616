"""Domain randomisation: a frozen distribution over vehicles, sampled per episode from the episode's seed stream.

    from quadhover_env import Randomization, Range
    dist = Randomization.from_dict({"m": {"relative": (-0.2, 0.2)}, "motor_tau": (0.02, 0.1), "delay_steps": (0, 3)})
    env = gym.make("QuadHover-v0", vehicle="realistic", randomize=dist)     # or randomize="realistic"

A :class:`Range` is uniform on [low, high], either *absolute* (the value itself) or *relative* to the
base vehicle's value (value = base * (1 + u), u ~ U[low, high]). ``delay_steps`` is drawn as an
integer, uniform on {low, ..., high}. ``inertia`` scales Ix, Iy and Iz by one factor; ``noise``
scales every standard deviation of the sensor model (its base value is 1). A vehicle is drawn from
one call ``rng.random(len(ranges))``: one uniform per randomised field, in the order of
:data:`FIELDS`. The draws are applied to vehicle descriptions (arrays in
:data:`~quadhover_env.vehicle.DESCRIPTION_KEYS` order) for many vehicles at once (:meth:`Randomization.draw`),
so a batch resets thousands of vehicles without building a dataclass for each.

The frozen presets are in :data:`RANDOMIZATIONS`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .vehicle import DESCRIPTION_KEYS, Vehicle

__all__ = ["Range", "Randomization", "RANDOMIZATIONS", "FIELDS", "get_randomization"]

_COLUMN = {k: j for j, k in enumerate(DESCRIPTION_KEYS)}
_INERTIA_COLUMNS = [_COLUMN[k] for k in ("Ix", "Iy", "Iz")]
_NOISE_COLUMNS = [j for k, j in _COLUMN.items() if k.startswith("noise_") and not k.startswith("noise_tau_")]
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
                if rng.relative:
                    raise ValueError("randomize['delay_steps'] must be an absolute range of whole steps, e.g. (0, 3)")
                lo, hi = rng.bounds(0.0)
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

    def check(self, base: Vehicle) -> None:
        """ValueError if a vehicle in the support cannot be built or cannot hover within its motor limit."""
        row = np.array([list(base.describe().values())])
        for end in (0.0, np.nextafter(1.0, 0.0)):  # every field at its low end, then at its high end
            try:
                Vehicle.from_description(self.draw(row, np.full((1, len(self.ranges)), end))[0])
            except ValueError as e:
                if "cannot hover" in str(e):
                    break  # reported below with the corner that matters
                raise ValueError(f"randomize: a vehicle in the support is invalid ({e}); narrow the ranges") from None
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
                                 f"motor limit (needs {hover:.1f} rad/s, omega_max {limit:.1f}); "
                                 f"narrow the m or b range")

    def draw(self, base: np.ndarray, u: np.ndarray, floating_limit: np.ndarray | None = None) -> np.ndarray:
        """Vehicle descriptions (R, F) drawn around the base descriptions ``base`` (R, F).

        ``u`` (R, len(ranges)): uniforms in [0, 1), column c for field ``ranges[c]``: value =
        low + (high - low) u (relative bounds from each row's base value); ``delay_steps`` =
        low + floor(u (high - low + 1)). ``floating_limit`` (R,) bool: rows whose motor limit is the
        hover speed + 1000 rad/s (``omega_max=None``), recomputed from the drawn m and b.
        """
        out = np.array(base, dtype=np.float64, copy=True)
        for c, (key, r) in enumerate(self.ranges):
            uc = u[:, c]
            if key == "delay_steps":
                first, last = math.ceil(r.low), math.floor(r.high)
                out[:, _COLUMN[key]] = first + np.minimum(np.floor(uc * (last - first + 1)), last - first)
            elif key in ("inertia", "noise"):
                lo, hi = r.bounds(1.0)
                cols = _INERTIA_COLUMNS if key == "inertia" else _NOISE_COLUMNS
                out[:, cols] *= (lo + (hi - lo) * uc)[:, None]
            else:
                j = _COLUMN[key]
                lo, hi = (base[:, j] * (1.0 + r.low), base[:, j] * (1.0 + r.high)) if r.relative else (r.low, r.high)
                out[:, j] = lo + (hi - lo) * uc
        if floating_limit is not None and np.any(floating_limit):
            rows = np.flatnonzero(floating_limit)
            m, g, b = out[rows, _COLUMN["m"]], out[rows, _COLUMN["g"]], out[rows, _COLUMN["b"]]
            out[rows, _COLUMN["omega_max"]] = np.sqrt(m * g / (4.0 * b)) + 1000.0
        return out

    def sample(self, base: Vehicle, rng: np.random.Generator) -> Vehicle:
        """One vehicle drawn from ``rng`` (one ``rng.random(len(ranges))`` call; see :meth:`draw`)."""
        u = rng.random(len(self.ranges))[None]
        row = self.draw(np.array([list(base.describe().values())]), u, np.array([base.params.omega_max is None]))
        return Vehicle.from_description(row[0])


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
    "wide": Randomization.from_dict({
        "m": {"relative": (-0.25, 0.55)},
        "inertia": {"relative": (-0.35, 0.6)},
        "b": {"relative": (-0.25, 0.1)},
        "k": {"relative": (-0.2, 0.2)},
        "d": {"relative": (-0.05, 0.05)},
        "drag_xy": {"relative": (-0.3, 0.3)},
        "drag_z": {"relative": (-0.3, 0.3)},
        "motor_tau": (0.0, 0.12),
        "k_d": (0.0, 3.2e-4),
        "k_flap": (0.0, 1.2e-5),
        "delay_steps": (0, 6),
        "noise": (0.0, 2.5),
    }, name="wide"),
}
"""Frozen distributions. ``realistic``: mass +-20 %, inertia x0.7-1.3, thrust coefficient +-10 %, drag
torque coefficient +-20 %, arm +-5 %, linear drags +-30 %, motor time constant 20-100 ms, rotor drag
and flapping +-50 %, delay 0-3 steps, sensor noise x0.5-2 (of the base vehicle's; use it with
``vehicle="realistic"``, whose noise is not zero). ``wide``: the training distribution of the
robust policy, around ``vehicle="realistic"``: a margin beyond every vehicle row of the robustness
grid (mass -25..+55 %, inertia x0.65-1.6, thrust coefficient -25..+10 %, motor lag 0-120 ms, delay
0-6 steps, sensor noise x0-2.5, rotor drag and flapping 0-2x the realistic preset's), so the ideal
vehicle and every single perturbation of the grid lie inside it."""


def get_randomization(spec) -> Randomization | None:
    """None / "none" -> None; a name of :data:`RANDOMIZATIONS`; a dict (:meth:`Randomization.from_dict`);
    a Randomization."""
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

