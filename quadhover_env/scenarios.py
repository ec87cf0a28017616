"""Scenarios: initial-state distribution, target, duration, wind and parameter overrides.

A :class:`Scenario` is frozen data. The built-in ones (``SCENARIOS``):

| name          | start                                   | wind                                  | duration |
|---------------|-----------------------------------------|---------------------------------------|----------|
| `hover`       | on the ground at (x, y) = (-1, 0)       | none                                  | 20 s     |
| `gust`        | as `hover`                              | paper's vertical StepGust, 15 s + 3 s | 30 s     |
| `cosine_gust` | as `hover`                              | MIL-F-8785C 1-cosine gust, 15 s, random heading | 30 s |
| `turbulence`  | as `hover`                              | Dryden, moderate (MIL-F-8785C)        | 30 s     |
| `tilted`      | hovering at 1 m, |phi|, |theta| <= 0.3 rad uniform | none                       | 10 s     |
| `severe_turbulence` | as `hover`                        | Dryden, severe (MIL-F-8785C)          | 30 s     |

The first five are the scored ones (``quadhover compare``'s default, ``quadhover train --scenario all``);
``severe_turbulence`` is for training and stress tests (the robustness grid's ``dryden=severe`` row).

The target is always 1 m above the start point, (x, y, z) = (-1, 0, -1) in NED, as in the paper.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from .params import QuadParams
from .spaces import POSITION_LIMIT, TILT_LIMIT
from .state import N_STATE, S
from .validation import check_real, is_real
from .presets import get_vehicle
from .vehicle import Vehicle
from .wind import DrydenTurbulence, NoWind, OneMinusCosineGust, StepGust, WindModel, gust_window

DT = 0.01
"""Control period, s (100 Hz)."""

PAPER_START = (-1.0, 0.0, 0.0)
PAPER_TARGET = (-1.0, 0.0, -1.0)


def _check_overrides(overrides) -> tuple[tuple[str, float | None], ...]:
    """``param_overrides`` as (field, value) pairs, each field of QuadParams once, each value valid for it."""
    valid = [f.name for f in dataclasses.fields(QuadParams)]
    if isinstance(overrides, Mapping):
        pairs = list(overrides.items())
    elif isinstance(overrides, (list, tuple)) and all(isinstance(p, (list, tuple)) and len(p) == 2 for p in overrides):
        pairs = [tuple(p) for p in overrides]
    else:
        raise ValueError(f"Scenario.param_overrides must be a dict {{field: value}} or (field, value) pairs of "
                         f"QuadParams fields ({', '.join(valid)}), got {overrides!r}")
    keys = [k for k, _ in pairs]
    for key in keys:
        if key not in valid:
            raise ValueError(f"Scenario.param_overrides names unknown QuadParams field {key!r}; "
                             f"valid: {', '.join(valid)}")
    if len(set(keys)) != len(keys):
        raise ValueError(f"Scenario.param_overrides names a field twice: {keys}")
    for key, value in pairs:  # each value by its field's rule (whether the vehicle can hover is checked when flown)
        try:
            if key == "omega_max":
                if value is not None:
                    check_real("QuadParams.omega_max", value, 0.0, strict=True, meaning="rad/s, or None")
            else:
                QuadParams(omega_max=None, **{key: value})
        except ValueError as err:
            raise ValueError(f"Scenario.param_overrides: {err}") from None
    return tuple(pairs)


@dataclass(frozen=True)
class Scenario:
    """One hover task. Angles in rad, positions in m (NED), times in s."""

    name: str
    """Identifier used by ``gym.make(..., scenario=name)`` and the CLI."""
    duration: float = 20.0
    """Episode length, s; the time limit is duration / 0.01 s steps."""
    start_position: tuple[float, float, float] = PAPER_START
    """Mean initial position (NED); z = 0 is on the ground."""
    start_position_noise: float = 0.0
    """Half-width of a uniform perturbation of x and y (and z if airborne), m."""
    start_tilt: float = 0.0
    """Initial roll and pitch are uniform in [-start_tilt, start_tilt], rad."""
    start_yaw: float = 0.0
    """Initial yaw is uniform in [-start_yaw, start_yaw], rad."""
    target: tuple[float, float, float] = PAPER_TARGET
    """Target position (NED), m."""
    wind: WindModel = field(default_factory=NoWind)
    """Air-velocity model (see :mod:`quadhover_env.wind`)."""
    param_overrides: tuple[tuple[str, float], ...] = ()
    """(field, value) pairs replacing :class:`QuadParams` fields for this scenario; a dict
    ``{"m": 5.0}`` is accepted and stored as pairs. Each value must be valid for its field."""
    disturbance_window: tuple[float, float] | None = None
    """(start, end) of the discrete disturbance for the scorecard's gust metrics, s; None (default) takes it
    from ``wind`` (see :attr:`gust_window`). Set it only for a disturbance the wind model does not describe."""
    vehicle: str | Vehicle | None = None
    """The vehicle flown (a name of ``VEHICLES`` or a :class:`~quadhover_env.vehicle.Vehicle`); None leaves
    the choice to the env (its ``vehicle=`` argument, default ``"ideal"``). An env's ``vehicle=`` wins."""

    def __post_init__(self) -> None:
        """Check every field (ValueError naming it); reject a scenario whose episodes would end at once."""
        if not isinstance(self.name, str) or not self.name:
            raise ValueError(f"Scenario.name must be a non-empty str, got {self.name!r}")
        check_real("Scenario.duration", self.duration, 0.0, strict=True, meaning="s")
        steps = self.duration / DT
        if abs(steps - round(steps)) > 1e-9 or round(steps) < 1:
            raise ValueError(f"Scenario.duration must be a multiple of {DT} s, at least one control step "
                             f"({DT} s), got {self.duration!r}")
        for name in ("start_position", "target"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3 \
                    or not all(is_real(v) and math.isfinite(v) for v in value):
                raise ValueError(f"Scenario.{name} must be 3 finite numbers (x, y, z NED, m), got {value!r}")
            object.__setattr__(self, name, tuple(float(v) for v in value))
            if self.__getattribute__(name)[2] > 0:
                raise ValueError(f"Scenario.{name} z must be <= 0 (NED: z is down and the ground is z = 0; "
                                 f"altitude = -z), got {value[2]!r}: it is below the ground")
        for name in ("start_position_noise", "start_tilt", "start_yaw"):
            check_real(f"Scenario.{name}", getattr(self, name), 0.0)
        if self.start_tilt >= TILT_LIMIT:
            raise ValueError(f"Scenario.start_tilt must be < {TILT_LIMIT} rad (the tilt limit ends the episode), "
                             f"got {self.start_tilt!r}")
        reach = [abs(s - t) for s, t in zip(self.start_position, self.target)]
        reach = [reach[0] + self.start_position_noise, reach[1] + self.start_position_noise,
                 reach[2] + (self.start_position_noise if self.airborne else 0.0)]
        if max(reach) > POSITION_LIMIT:
            raise ValueError(
                f"Scenario: the start (start_position {self.start_position} +- start_position_noise "
                f"{self.start_position_noise}) can be {max(reach):g} m from the target {self.target} along one axis, "
                f"beyond the out-of-bounds limit of {POSITION_LIMIT:g} m: every such episode would end at its first "
                "step; move start_position or target closer")
        if not isinstance(self.wind, WindModel):
            raise ValueError(f"Scenario.wind must be a wind model of quadhover_env.wind (e.g. NoWind(), StepGust(), "
                             f"OneMinusCosineGust(), DrydenTurbulence('severe'), or a sum of them), got {self.wind!r}")
        object.__setattr__(self, "param_overrides", _check_overrides(self.param_overrides))
        if self.disturbance_window is not None:
            w = self.disturbance_window
            if isinstance(w, (str, bytes)) or not hasattr(w, "__len__") or len(w) != 2 \
                    or not all(is_real(v) and math.isfinite(v) for v in w) or not 0 <= w[0] <= w[1] <= self.duration:
                raise ValueError(f"Scenario.disturbance_window must be None or (start, end) in s with "
                                 f"0 <= start <= end <= duration ({self.duration:g}), got {w!r}")
            object.__setattr__(self, "disturbance_window", (float(w[0]), float(w[1])))
        get_vehicle(self.vehicle) if self.vehicle is not None else None  # ValueError naming the valid names

    @property
    def max_episode_steps(self) -> int:
        """duration / 0.01 s."""
        return int(round(self.duration / DT))

    @property
    def gust_window(self) -> tuple[float, float] | None:
        """(start, end) of the gust the scorecard measures, s: ``disturbance_window`` if set, else the window
        of the wind that blows (:func:`~quadhover_env.wind.gust_window`; None for winds without a gust)."""
        return self.disturbance_window if self.disturbance_window is not None else gust_window(self.wind)

    @property
    def airborne(self) -> bool:
        """True if the episode starts in the air (hovering) rather than on the ground."""
        return self.start_position[2] < 0

    def apply(self, params: QuadParams) -> QuadParams:
        """``params`` with this scenario's overrides."""
        return dataclasses.replace(params, **dict(self.param_overrides)) if self.param_overrides else params  # type: ignore[arg-type]

    def resolve_vehicle(self, vehicle: str | Vehicle | None = None, params: QuadParams | None = None) -> Vehicle:
        """The vehicle an env flies: ``vehicle`` (else this scenario's, else ``"ideal"``), its ``params``
        replaced by ``params`` if given, then this scenario's ``param_overrides``."""
        base = get_vehicle(vehicle if vehicle is not None else self.vehicle)
        if params is not None:
            if not isinstance(params, QuadParams):
                raise ValueError(f"params must be None or a QuadParams (e.g. params=QuadParams(m=5.0)); "
                                 f"to change a few fields of the vehicle's own parameters use "
                                 f"Scenario(param_overrides={{...}}); "
                                 f"got {params!r}")
            base = dataclasses.replace(base, params=params)
        if self.param_overrides:
            base = dataclasses.replace(base, params=self.apply(base.params))
        return base

    def sample_initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """One initial state (12,), drawing only from ``rng`` (in a fixed order)."""
        return self.sample_initial_states([rng])[0]

    def sample_initial_states(self, rngs) -> np.ndarray:
        """Initial states (R, 12), row j drawing only from ``rngs[j]`` (six uniforms, in a fixed order)."""
        noise = np.array([rng.uniform(-1.0, 1.0, size=6) for rng in rngs]).reshape(len(rngs), 6)
        x = np.zeros((len(rngs), N_STATE))
        x[:, S.X : S.Z + 1] = self.start_position
        x[:, S.X] += self.start_position_noise * noise[:, 0]
        x[:, S.Y] += self.start_position_noise * noise[:, 1]
        if self.airborne:
            x[:, S.Z] = np.minimum(x[:, S.Z] + self.start_position_noise * noise[:, 2], 0.0)
        x[:, S.PHI] = self.start_tilt * noise[:, 3]
        x[:, S.THETA] = self.start_tilt * noise[:, 4]
        x[:, S.PSI] = self.start_yaw * noise[:, 5]
        return x


SCENARIOS: dict[str, Scenario] = {
    s.name: s
    for s in (
        Scenario("hover", duration=20.0),
        Scenario("gust", duration=30.0, wind=StepGust()),  # the gust windows come from the wind (gust_window)
        Scenario("cosine_gust", duration=30.0, wind=OneMinusCosineGust(random_heading=True)),
        Scenario("turbulence", duration=30.0, wind=DrydenTurbulence("moderate")),
        Scenario("tilted", duration=10.0, start_position=PAPER_TARGET, start_tilt=0.3),
        Scenario("severe_turbulence", duration=30.0, wind=DrydenTurbulence("severe")),
    )
}


SCORED_SCENARIOS = ("hover", "gust", "cosine_gust", "turbulence", "tilted")
"""The scenarios of the scorecard (``quadhover compare``'s default; ``quadhover train --scenario all``)."""


def get_scenario(scenario: str | Scenario) -> Scenario:
    """Look a scenario up by name (or pass a :class:`Scenario` through)."""
    if isinstance(scenario, Scenario):
        return scenario
    if not isinstance(scenario, str) or scenario not in SCENARIOS:
        raise ValueError(f"unknown scenario {scenario!r}; valid names: {', '.join(SCENARIOS)} (or a Scenario)")
    return SCENARIOS[scenario]
