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
from dataclasses import dataclass, field

import numpy as np

from .vehicle import DESCRIPTION_KEYS, MIN_THRUST_TO_WEIGHT, Vehicle

__all__ = ["Range", "Randomization", "RANDOMIZATIONS", "FIELDS", "get_randomization"]

_COLUMN = {k: j for j, k in enumerate(DESCRIPTION_KEYS)}
_INERTIA_COLUMNS = [_COLUMN[k] for k in ("Ix", "Iy", "Iz")]
_NOISE_COLUMNS = [j for k, j in _COLUMN.items() if k.startswith("noise_") and not k.startswith("noise_tau_")]
_PARAM_FIELDS = ("m", "Ix", "Iy", "Iz", "b", "k", "d", "drag_xy", "drag_z", "motor_tau", "motor_tau_down",
                 "rotor_radius", "rotor_inertia")
_AERO_FIELDS = ("k_d", "k_z", "k_flap", "hub_height", "frame_drag_xy", "frame_drag_z", "k_h")
_TRIM_FIELDS = tuple(f"trim_{kind}_{axis}" for kind in ("force", "torque") for axis in "xyz")
FIELDS = ("m", "Ix", "Iy", "Iz", "b", "k", "d", "drag_xy", "drag_z", "motor_tau", "inertia", "k_d", "k_z", "k_flap",
          "hub_height", "delay_steps", "noise", "motor_tau_down", "rotor_radius", "frame_drag_xy", "frame_drag_z",
          "k_h", *_TRIM_FIELDS, "thrust_to_weight", "rotor_inertia", "trim_roll", "trim_pitch")
"""Randomisable fields, in draw order (fields added later come last, so a distribution over the older
ones draws as it did). ``thrust_to_weight`` sets the motor limit omega_max = sqrt(T/W m g / 4 b) from
the drawn m and b; the ``trim_*`` fields (body-frame N and N.m) may be negative. ``trim_roll`` and
``trim_pitch`` set the trim torque about body x (y) as a fraction (in (-1, 1)) of the drawn vehicle's
largest torque about that axis (:func:`max_torques`), so one range fits airframes of any size."""
_FRACTION_TRIMS = {"trim_roll": 0, "trim_pitch": 1}
assert set(FIELDS) == {*_PARAM_FIELDS, *_AERO_FIELDS, *_TRIM_FIELDS, "inertia", "delay_steps", "noise",
                       "thrust_to_weight", *_FRACTION_TRIMS}


def max_torques(rows: np.ndarray) -> np.ndarray:
    """(R, 2) the largest roll and pitch torques of description rows (R, F), N.m: every rotor on one side at
    ``omega_max``, the others stopped: d b omega_max^2 for the ``+`` layout, sqrt(2) d b omega_max^2 for ``x``
    (all four rotors turn it, each at d / sqrt(2); :func:`quadhover_env.dynamics.mixer_matrix`)."""
    arm = rows[:, _COLUMN["d"]] * np.where(rows[:, _COLUMN["layout"]] != 0.0, math.sqrt(2.0), 1.0)
    torque = arm * rows[:, _COLUMN["b"]] * rows[:, _COLUMN["omega_max"]] ** 2
    return np.stack([torque, torque], axis=1)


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


_SPECIAL_FIELDS = ("thrust_to_weight", "delay_steps", "inertia", "noise", *_FRACTION_TRIMS)


@dataclass(frozen=True)
class _DrawPlan:
    """How :meth:`Randomization.draw` fills the columns, worked out once per distribution."""

    plain: tuple | None
    """The fields drawn as value = low + (high - low) u into their own column, as arrays (columns, index into
    u, low, high, relative), or None if there are none."""
    ratio: tuple | None
    """(index into u, low, high) of ``thrust_to_weight``, or None."""
    delay: tuple | None
    """(index into u, column, first, last) of ``delay_steps``, or None."""
    scales: tuple
    """((index into u, columns, low, high), ...) of ``inertia`` and ``noise``: factors on several columns."""
    tied: bool
    """``motor_tau`` drawn without ``motor_tau_down``: a spin-down equal to spin-up follows it."""
    fractions: tuple
    """((index into u, axis, low, high), ...) of the trim torques given as fractions of the largest torque."""


def _draw_plan(ranges: tuple[tuple[str, Range], ...]) -> _DrawPlan:
    plain = [(c, key, r) for c, (key, r) in enumerate(ranges) if key not in _SPECIAL_FIELDS]
    keys = {key: (c, r) for c, (key, r) in enumerate(ranges)}
    ratio = delay = None
    scales, fractions = [], []
    for c, (key, r) in enumerate(ranges):
        if key == "thrust_to_weight":
            ratio = (c, r.low, r.high)
        elif key == "delay_steps":
            delay = (c, _COLUMN[key], math.ceil(r.low), math.floor(r.high))
        elif key in ("inertia", "noise"):
            scales.append((c, _INERTIA_COLUMNS if key == "inertia" else _NOISE_COLUMNS, *r.bounds(1.0)))
        elif key in _FRACTION_TRIMS:
            fractions.append((c, _FRACTION_TRIMS[key], r.low, r.high))
    return _DrawPlan(
        plain=None if not plain else (
            np.array([_COLUMN[key] for _, key, _ in plain]), np.array([c for c, _, _ in plain]),
            np.array([r.low for _, _, r in plain]), np.array([r.high for _, _, r in plain]),
            np.array([r.relative for _, _, r in plain])),
        ratio=ratio, delay=delay, scales=tuple(scales), tied="motor_tau" in keys and "motor_tau_down" not in keys,
        fractions=tuple(fractions))


@dataclass(frozen=True)
class Randomization:
    """A distribution over vehicles: ``ranges`` is ((field, Range), ...), fields from :data:`FIELDS`."""

    ranges: tuple[tuple[str, Range], ...] = ()
    name: str = "custom"
    min_thrust_to_weight: float = MIN_THRUST_TO_WEIGHT
    """Refuse (ValueError) a distribution whose worst vehicle has a thrust-to-weight ratio below this (>= 1)."""
    _plan: _DrawPlan = field(init=False, repr=False, compare=False)
    """How :meth:`draw` fills the columns (from ``ranges``, set once)."""

    def __post_init__(self) -> None:
        floor = self.min_thrust_to_weight
        if not (_real(floor) and floor >= 1.0):
            raise ValueError(f"Randomization.min_thrust_to_weight must be a number >= 1, got {floor!r}")
        object.__setattr__(self, "min_thrust_to_weight", float(floor))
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
            elif key in _FRACTION_TRIMS:
                if rng.relative or not -1.0 < rng.low <= rng.high < 1.0:
                    raise ValueError(f"randomize[{key!r}] must be an absolute range of fractions of the vehicle's "
                                     f"largest torque, inside (-1, 1), e.g. (-0.03, 0.03); got {rng!r}")
            elif key == "thrust_to_weight":
                if rng.relative or rng.low < 1.0:
                    raise ValueError(f"randomize['thrust_to_weight'] must be an absolute range >= 1 (a vehicle below "
                                     f"1 cannot hover), e.g. (1.8, 2.5); got {rng!r}")
            elif not rng.relative and rng.low < 0 and key not in _TRIM_FIELDS:
                raise ValueError(f"randomize[{key!r}]: absolute low {rng.low!r} must be >= 0")
        object.__setattr__(self, "_plan", _draw_plan(self.ranges))

    @classmethod
    def from_dict(cls, spec: Mapping, name: str = "custom",
                  min_thrust_to_weight: float = MIN_THRUST_TO_WEIGHT) -> Randomization:
        """From ``{field: (low, high) | {"relative": (lo, hi)} | {"absolute": (lo, hi)} | Range}``."""
        if not isinstance(spec, Mapping):
            raise ValueError(f"randomize must be a dict of field -> range, got {spec!r}")
        return cls(tuple((str(k), _parse_range(str(k), v)) for k, v in spec.items()), name, min_thrust_to_weight)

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
        if key in ("inertia", "noise", "thrust_to_weight", *_FRACTION_TRIMS):
            return rng.bounds(1.0)
        if key in _PARAM_FIELDS:
            return rng.bounds(float(base.describe()[key]))
        if key in _AERO_FIELDS:
            return rng.bounds(float(getattr(base.aero, key)))
        if key in _TRIM_FIELDS:
            return rng.bounds(float(base.describe()[key]))
        return rng.bounds(float(base.delay_steps))

    def worst_thrust_to_weight(self, base: Vehicle) -> float:
        """The lowest thrust-to-weight ratio of the support around ``base``: its ``thrust_to_weight`` range's
        low end, else the heaviest, weakest corner (m at its high end, b at its low end) at the motor limit."""
        bounds = {key: self._bounds(key, rng, base) for key, rng in self.ranges}
        if "thrust_to_weight" in bounds:
            return bounds["thrust_to_weight"][0]
        p = base.params
        m, b = bounds.get("m", (p.m, p.m))[1], bounds.get("b", (p.b, p.b))[0]
        if m <= 0 or b <= 0:
            raise ValueError("randomize: m and b must stay > 0 over their ranges")
        limit = math.sqrt(m * p.g / (4.0 * b)) + 1000.0 if p.omega_max is None else p.max_omega
        return 4.0 * b * limit**2 / (m * p.g)

    def check(self, base: Vehicle) -> None:
        """ValueError if a vehicle in the support cannot be built or its thrust-to-weight ratio falls below
        :attr:`min_thrust_to_weight`."""
        for key, rng in self.ranges:
            lo, hi = self._bounds(key, rng, base)
            if lo < 0 and key not in ("delay_steps", *_TRIM_FIELDS, *_FRACTION_TRIMS):
                raise ValueError(f"randomize[{key!r}] reaches {lo!r} < 0 for this vehicle")
        worst = self.worst_thrust_to_weight(base)
        if worst < self.min_thrust_to_weight:
            what = ("its thrust_to_weight range starts" if "thrust_to_weight" in dict(self.ranges)
                    else "the heaviest vehicle with the weakest rotors (m at its high end, b at its low end) has")
            raise ValueError(f"randomize: thrust-to-weight {worst:.3f} below min_thrust_to_weight "
                             f"{self.min_thrust_to_weight:g}: {what} {worst:.3f}; narrow the m or b range, raise the "
                             "thrust_to_weight range, or pass Randomization(min_thrust_to_weight=...)")
        row = np.array([list(base.describe().values())])
        for end in (0.0, np.nextafter(1.0, 0.0)):  # every field at its low end, then at its high end
            try:
                Vehicle.from_description(self.draw(row, np.full((1, len(self.ranges)), end))[0])
            except ValueError as e:
                raise ValueError(f"randomize: a vehicle in the support is invalid ({e}); narrow the ranges") from None

    def draw(self, base: np.ndarray, u: np.ndarray, floating_limit: np.ndarray | None = None) -> np.ndarray:
        """Vehicle descriptions (R, F) drawn around the base descriptions ``base`` (R, F).

        ``u`` (R, len(ranges)): uniforms in [0, 1), column c for field ``ranges[c]``: value =
        low + (high - low) u (relative bounds from each row's base value); ``delay_steps`` =
        low + floor(u (high - low + 1)). ``floating_limit`` (R,) bool: rows whose motor limit is the
        hover speed + 1000 rad/s (``omega_max=None``), recomputed from the drawn m and b.
        """
        out = np.array(base, dtype=np.float64, copy=True)
        plan = self._plan
        if plan.plain is not None:  # every plain field at once (the same arithmetic per element as one at a time)
            cols, c, low, high, relative = plan.plain
            b = base[:, cols]
            lo, hi = np.where(relative, b * (1.0 + low), low), np.where(relative, b * (1.0 + high), high)
            out[:, cols] = lo + (hi - lo) * u[:, c]
        ratio = None
        if plan.ratio is not None:
            c, low, high = plan.ratio
            ratio = low + (high - low) * u[:, c]
        if plan.delay is not None:
            c, column, first, last = plan.delay
            out[:, column] = first + np.minimum(np.floor(u[:, c] * (last - first + 1)), last - first)
        for c, cols, lo, hi in plan.scales:  # after the plain fields: Ix, Iy, Iz are drawn first, then scaled
            out[:, cols] *= (lo + (hi - lo) * u[:, c])[:, None]
        if plan.tied:  # a spin-down equal to spin-up follows it
            tied = base[:, _COLUMN["motor_tau_down"]] == base[:, _COLUMN["motor_tau"]]
            out[tied, _COLUMN["motor_tau_down"]] = out[tied, _COLUMN["motor_tau"]]
        m, g, b = out[:, _COLUMN["m"]], out[:, _COLUMN["g"]], out[:, _COLUMN["b"]]
        if ratio is not None:
            out[:, _COLUMN["omega_max"]] = np.sqrt(ratio * m * g / (4.0 * b))
        elif floating_limit is not None and np.any(floating_limit):
            rows = np.flatnonzero(floating_limit)
            out[rows, _COLUMN["omega_max"]] = np.sqrt(m[rows] * g[rows] / (4.0 * b[rows])) + 1000.0
        if plan.fractions:  # of the drawn vehicle's own largest torque
            torque = max_torques(out)
            for c, axis, low, high in plan.fractions:
                column = _COLUMN[("trim_torque_x", "trim_torque_y")[axis]]
                out[:, column] = (low + (high - low) * u[:, c]) * torque[:, axis]
        out[:, _COLUMN["min_thrust_to_weight"]] = np.minimum(base[:, _COLUMN["min_thrust_to_weight"]],
                                                             self.min_thrust_to_weight)
        return out

    def sample(self, base: Vehicle, rng: np.random.Generator) -> Vehicle:
        """One vehicle drawn from ``rng`` (one ``rng.random(len(ranges))`` call; see :meth:`draw`)."""
        u = rng.random(len(self.ranges))[None]
        row = self.draw(np.array([list(base.describe().values())]), u, np.array([base.params.omega_max is None]))
        return Vehicle.from_description(row[0])


_RELATIVE_AIRFRAME = {
    "m": {"relative": (-0.2, 0.2)},
    "inertia": {"relative": (-0.3, 0.3)},
    "b": {"relative": (-0.1, 0.1)},
    "k": {"relative": (-0.2, 0.2)},
    "d": {"relative": (-0.05, 0.05)},
    "drag_xy": {"relative": (-0.3, 0.3)},
    "drag_z": {"relative": (-0.3, 0.3)},
    "k_d": {"relative": (-0.5, 0.5)},
    "frame_drag_xy": {"relative": (-0.5, 0.5)},
    "frame_drag_z": {"relative": (-0.5, 0.5)},
    "noise": (0.5, 2.0),
}
"""The ranges relative to the base vehicle that ``realistic`` and ``airframes`` share (body, rotor and drag
constants; the sensor noise as a factor)."""

_REALISTIC = {
    **_RELATIVE_AIRFRAME,
    "motor_tau": (0.03, 0.08),
    "motor_tau_down": (0.04, 0.15),
    "hub_height": (0.0, 0.03),
    "delay_steps": (1, 3),
    "trim_force_x": (-1.0, 1.0),
    "trim_force_y": (-1.0, 1.0),
    "trim_torque_x": (-0.2, 0.2),
    "trim_torque_y": (-0.2, 0.2),
    "trim_torque_z": (-0.02, 0.02),
    "thrust_to_weight": (1.8, 2.5),
}
"""The ``realistic`` distribution's ranges (``robust`` widens some of them)."""

RANDOMIZATIONS: dict[str, Randomization] = {
    "realistic": Randomization.from_dict(_REALISTIC, name="realistic"),
    "wide": Randomization.from_dict({
        "m": {"relative": (-0.25, 0.35)},
        "inertia": {"relative": (-0.35, 0.6)},
        "b": {"relative": (-0.25, 0.1)},
        "k": {"relative": (-0.2, 0.2)},
        "d": {"relative": (-0.05, 0.05)},
        "drag_xy": {"relative": (-0.3, 0.3)},
        "drag_z": {"relative": (-0.3, 0.3)},
        "motor_tau": (0.0, 0.12),
        "motor_tau_down": (0.0, 0.25),
        "k_d": (0.0, 6.4e-5),
        "hub_height": (0.0, 0.05),
        "frame_drag_xy": (0.0, 0.042),
        "frame_drag_z": (0.0, 0.084),
        "delay_steps": (0, 6),
        "noise": (0.0, 2.5),
        "trim_force_x": (-2.0, 2.0),
        "trim_force_y": (-2.0, 2.0),
        "trim_torque_x": (-0.4, 0.4),
        "trim_torque_y": (-0.4, 0.4),
        "trim_torque_z": (-0.04, 0.04),
        "thrust_to_weight": (1.5, 3.0),
    }, name="wide"),
    "robust": Randomization.from_dict({
        **_REALISTIC,
        "m": {"relative": (-0.25, 0.25)},
        "inertia": {"relative": (-0.35, 0.6)},
        "b": {"relative": (-0.25, 0.1)},
        "motor_tau": (0.015, 0.12),
        "motor_tau_down": (0.04, 0.2),
        "delay_steps": (1, 6),
        "thrust_to_weight": (1.5, 2.5),
    }, name="robust"),
    "airframes": Randomization.from_dict({
        **_RELATIVE_AIRFRAME,
        "motor_tau": {"relative": (-0.4, 0.4)},
        "motor_tau_down": {"relative": (-0.4, 0.4)},
        "delay_steps": (0, 3),
        "thrust_to_weight": (1.5, 2.5),
        "trim_roll": (-0.06, 0.06),
        "trim_pitch": (-0.06, 0.06),
    }, name="airframes"),
}
"""Frozen distributions, around ``vehicle="realistic"`` (the noise scales the base vehicle's, so use
them with a vehicle whose noise is not zero). ``realistic``: mass +-20 %, inertia x0.7-1.3, thrust
coefficient +-10 %, drag torque coefficient +-20 %, arm +-5 %, linear drags +-30 %, thrust-to-weight
1.8-2.5 (the heavy-quadrotor range; the motor limit follows the drawn mass and thrust
coefficient), spin-up 30-80 ms and spin-down 40-150 ms, rotor and frame drag +-50 %, hub 0-3 cm above
the centre of mass, delay 1-3 steps, sensor noise x0.5-2, a trim force up to +-1 N (mg/40) and a trim
torque up to +-0.2 N.m in roll and pitch (a centre-of-mass offset up to 4.7 mm) and +-0.02 N.m in
yaw (Learning-to-Fly draws a constant force and torque every episode). ``wide``: the training
distribution of the robust policy: a margin beyond every vehicle row of the robustness grid (mass
-25..+35 %, inertia x0.65-1.6, thrust coefficient -25..+10 %, thrust-to-weight 1.5-3, motor lag 0-120
ms up and 0-250 ms down, delay 0-6 steps, sensor noise x0-2.5, rotor and frame drag 0-2x the
realistic preset's, trims twice the ``realistic`` range), so the ideal vehicle's dynamics and every
single perturbation of the grid lie inside it. ``robust``: the robust policy's training distribution, the
``realistic`` one with the families the robustness grid varies in the vehicle widened to cover its levels,
the rest (noise, trims, rotor and frame drag) left as they are: mass +-25 %, inertia x0.65-1.6, thrust
coefficient -25..+10 %, thrust-to-weight 1.5-2.5, spin-up 15-120 ms, spin-down 40-200 ms, delay 1-6
steps. ``airframes``: every range relative to the base vehicle's own numbers, so one distribution fits
airframes of any size (training one policy on the realistic vehicle
and the Crazyflie at once): mass +-20 %, inertia +-30 %, thrust coefficient +-10 %, drag torque +-20 %,
arm +-5 %, linear, rotor and frame drags +-30 / 50 / 50 %, both motor constants +-40 %, delay 0-3 steps,
sensor noise x0.5-2, thrust-to-weight 1.5-2.5, a trim torque up to +-6 % of the vehicle's largest roll
and pitch torque (the ``trim_roll`` / ``trim_pitch`` fractions)."""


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

