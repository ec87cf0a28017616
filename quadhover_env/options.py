"""``EnvOptions``: every option of a QuadHover env, in one frozen dataclass, checked in one place.

The single env, the vector env and the simulator they share all take their options from here;
``gym.make("QuadHover-v0", **kw)`` and ``gym.make_vec`` accept the same names as keywords::

    from quadhover_env import EnvOptions
    opts = EnvOptions(scenario="gust", vehicle="realistic", action_history=4)
    env = gym.make("QuadHover-v0", **opts.keywords())        # the same env as the keywords themselves
    EnvOptions.from_json(opts.to_json()) == opts              # what `quadhover train` saves beside a model

Each field has a *role* (``EnvOptions.role(name)``), which says who chooses it when a trained policy
is flown:

* ``"policy"`` -- what the policy sees and how often it acts (``action_history``, ``error_integral``,
  ``frame_skip``).
  A trained model is always flown with its own values (``policy_options``).
* ``"experiment"`` -- the task and the vehicle (``scenario``, ``vehicle``, ``params``, ``randomize``,
  ``substeps``): chosen by whoever runs the experiment (a scorecard flies every policy on the same).
* ``"training"`` -- the reward (``reward_weights``): used by training only; scorecards do not read it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .params import QuadParams
from .randomization import RANDOMIZATIONS, Randomization, get_randomization
from .reward import RewardWeights, reward_weights as resolve_reward_weights
from .scenarios import SCENARIOS, Scenario, get_scenario
from .validation import check_int, check_real
from .presets import VEHICLES, get_vehicle
from .vehicle import MIN_THRUST_TO_WEIGHT, Vehicle

__all__ = ["EnvOptions", "ROLES", "MAX_ACTION_HISTORY", "MAX_FRAME_SKIP", "MAX_SUBSTEPS", "SUBSTEPS",
           "policy_options"]

SUBSTEPS = 1
"""Default RK4 sub-steps per 10 ms control step (the accuracy behind it: docs/physics.md)."""

MAX_SUBSTEPS = 1000
"""Largest ``substeps`` (a 10 us RK4 step)."""

MAX_ACTION_HISTORY = 100
"""Largest ``action_history`` (1 s of commands)."""

MAX_FRAME_SKIP = 100
"""Largest ``frame_skip`` (an action held for 1 s)."""

ROLES = ("policy", "experiment", "training")
"""Who chooses a field when a trained policy is flown (see the module docstring)."""

ScenarioArg = str | Scenario | tuple[str | Scenario, ...]
VehicleArg = str | Vehicle | tuple[str | Vehicle, ...] | None


def _role(role: str) -> dict:
    assert role in ROLES
    return {"role": role}


@dataclass(frozen=True)
class EnvOptions:
    """Every option of ``QuadHover-v0`` (single and vector env); a bad value raises ValueError naming it.

    Values are stored normalised: ``randomize`` as a :class:`Randomization` or None, ``reward_weights``
    as a :class:`RewardWeights`, a list of scenarios or vehicles (one per copy of a vector env) as a tuple.
    """

    scenario: ScenarioArg = field(default="hover", metadata=_role("experiment"))
    """A name of ``SCENARIOS``, a :class:`Scenario`, or one per copy of a vector env (a list)."""
    vehicle: VehicleArg = field(default=None, metadata=_role("experiment"))
    """A name of ``VEHICLES``, a :class:`Vehicle`, one per copy (a list), or None: the scenario's, else ideal."""
    params: QuadParams | None = field(default=None, metadata=_role("experiment"))
    """:class:`QuadParams` replacing the vehicle's own (None: the vehicle's)."""
    randomize: Randomization | None = field(default=None, metadata=_role("experiment"))
    """Domain randomisation (a name of ``RANDOMIZATIONS``, a dict or a :class:`Randomization`; None: off)."""
    action_history: int = field(default=0, metadata=_role("policy"))
    """The last k actions appended to the observation (0: off)."""
    error_integral: bool = field(default=False, metadata=_role("policy"))
    """The time integrals of the observed position errors x, y, z appended to the observation, m.s."""
    integral_zone: float = field(default=0.0, metadata=_role("policy"))
    """With ``error_integral``: an error entry is integrated only while its magnitude is at most this, m
    (conditional integration: the climb from the ground does not wind the integral up); 0: always."""
    frame_skip: int = field(default=1, metadata=_role("policy"))
    """Control periods of 10 ms each action is held for."""
    reward_weights: RewardWeights = field(default_factory=RewardWeights, metadata=_role("training"))
    """The weights of the reward's terms (a dict of some of them, or a :class:`RewardWeights`)."""
    substeps: int = field(default=SUBSTEPS, metadata=_role("experiment"))
    """RK4 sub-steps per 10 ms control step."""

    def __post_init__(self) -> None:
        put = object.__setattr__
        put(self, "scenario", _check_scenario(self.scenario))
        put(self, "vehicle", _check_vehicle(self.vehicle))
        if self.params is not None and not isinstance(self.params, QuadParams):
            raise ValueError(f"params must be None or a QuadParams (e.g. params=QuadParams(m=5.0)); to change a few "
                             f"fields of the vehicle's own parameters use Scenario(param_overrides={{...}}); "
                             f"got {self.params!r}")
        put(self, "randomize", get_randomization(self.randomize))
        put(self, "action_history", check_int("action_history", self.action_history, 0, MAX_ACTION_HISTORY,
                                              "the number of past actions appended to the observation"))
        if not isinstance(self.error_integral, (bool, np.bool_)):
            raise ValueError(f"error_integral must be True or False (append the position-error integrals to the "
                             f"observation), got {self.error_integral!r}")
        put(self, "error_integral", bool(self.error_integral))
        put(self, "integral_zone", check_real("integral_zone", self.integral_zone, 0.0, meaning=(
            "integrate a position error only while its magnitude is at most this, m; 0: always")))
        if self.integral_zone > 0.0 and not self.error_integral:
            raise ValueError(f"integral_zone={self.integral_zone:g} needs error_integral=True (it limits where the "
                             f"position-error integral accumulates); set error_integral=True or integral_zone=0")
        put(self, "frame_skip", check_int("frame_skip", self.frame_skip, 1, MAX_FRAME_SKIP,
                                          "the 10 ms control periods each action is held for"))
        if not isinstance(self.reward_weights, RewardWeights):
            put(self, "reward_weights", resolve_reward_weights(self.reward_weights))
        put(self, "substeps", check_int("substeps", self.substeps, 1, MAX_SUBSTEPS,
                                        "RK4 sub-steps per 10 ms control step"))

    @classmethod
    def create(cls, *, effort_penalty: float | None = None, action_rate_penalty: float | None = None,
               **options: Any) -> EnvOptions:
        """From the env's keywords, including the reward shorthands ``effort_penalty`` and
        ``action_rate_penalty`` (the ``effort`` / ``action_rate`` weights; giving one with the same
        weight in ``reward_weights`` is an error)."""
        if effort_penalty is not None or action_rate_penalty is not None:
            weights = options.get("reward_weights")
            options["reward_weights"] = resolve_reward_weights(weights, effort_penalty, action_rate_penalty)
        return cls(**options)

    @staticmethod
    def role(name: str) -> str:
        """The role of field ``name``: ``"policy"``, ``"experiment"`` or ``"training"``."""
        return _FIELDS[name].metadata["role"]

    @classmethod
    def fields_of(cls, role: str) -> tuple[str, ...]:
        """The names of the fields of one role."""
        if role not in ROLES:
            raise ValueError(f"role must be one of {', '.join(ROLES)}, got {role!r}")
        return tuple(name for name, f in _FIELDS.items() if f.metadata["role"] == role)

    def keywords(self) -> dict[str, Any]:
        """The fields that differ from their defaults, as ``gym.make`` / ``make_vec`` keywords."""
        default = _DEFAULT
        return {name: getattr(self, name) for name in _FIELDS if getattr(self, name) != getattr(default, name)}

    def replace(self, **changes: Any) -> EnvOptions:
        """A copy with some fields changed (checked like the constructor's)."""
        return dataclasses.replace(self, **changes)

    # ---- JSON ---------------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict of every field (:meth:`from_json` inverts it). Presets are saved by name;
        a custom vehicle, params or randomisation by its numbers; a custom :class:`Scenario` cannot be
        saved (ValueError naming it): register it or use a built-in name. A field of a JSON type
        (int, float, bool, str) needs no code here."""
        return {name: _CODECS.get(name, (_same, _same))[0](getattr(self, name)) for name in _FIELDS}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> EnvOptions:
        """The options of a :meth:`to_json` dict (missing keys take their defaults; unknown keys are an error)."""
        if not isinstance(data, Mapping):
            raise ValueError(f"env options must be a JSON object of field -> value, got {data!r}")
        unknown = sorted(set(data) - set(_FIELDS))
        if unknown:
            raise ValueError(f"env options: unknown field(s) {unknown}; valid: {', '.join(_FIELDS)}")
        return cls(**{name: _CODECS.get(name, (_same, _same))[1](value) for name, value in data.items()})


def policy_options(policy) -> dict[str, Any]:
    """The ``"policy"``-role options a policy must be flown with: those of its ``env_options``
    attribute (an :class:`EnvOptions`, as a trained model carries), {} for a policy without one."""
    options = getattr(policy, "env_options", None)
    if options is None:
        return {}
    if not isinstance(options, EnvOptions):
        raise ValueError(f"{type(policy).__name__}.env_options must be an EnvOptions, got {options!r}")
    return {name: getattr(options, name) for name in EnvOptions.fields_of("policy")}


def _check_scenario(scenario) -> ScenarioArg:
    if isinstance(scenario, (str, Scenario)):
        get_scenario(scenario)  # ValueError naming the valid names
        return scenario
    if not isinstance(scenario, Sequence) or isinstance(scenario, (bytes, bytearray)):
        raise ValueError(f"scenario must be a name, a Scenario or a list of them (one per copy), got {scenario!r}")
    for i, s in enumerate(scenario):
        if not isinstance(s, (str, Scenario)):
            raise ValueError(f"scenario[{i}] must be a name or a Scenario, got {s!r}")
        try:
            get_scenario(s)
        except ValueError as err:
            raise ValueError(f"scenario[{i}]: {err}") from None
    return tuple(scenario)


def _check_vehicle(vehicle) -> VehicleArg:
    if vehicle is None or isinstance(vehicle, (str, Vehicle)):
        if vehicle is not None:
            get_vehicle(vehicle)
        return vehicle
    if not isinstance(vehicle, Sequence) or isinstance(vehicle, (bytes, bytearray)):
        raise ValueError(f"vehicle must be a name ({', '.join(VEHICLES)}), a Vehicle, a list of them (one per copy) "
                         f"or None, got {vehicle!r}")
    for i, v in enumerate(vehicle):
        try:
            get_vehicle(v)
        except ValueError as err:
            raise ValueError(f"vehicle[{i}]: {err}") from None
    return tuple(vehicle)


def _scenario_json(scenario):
    def one(s):
        if isinstance(s, str):
            return s
        if SCENARIOS.get(s.name) == s:
            return s.name
        raise ValueError(f"scenario: the custom Scenario {s.name!r} cannot be saved as JSON; use a built-in "
                         f"name ({', '.join(SCENARIOS)})")

    return [one(s) for s in scenario] if isinstance(scenario, tuple) else one(scenario)


def _vehicle_json(vehicle):
    def one(v):
        if v is None or isinstance(v, str):
            return v
        name = next((k for k, preset in VEHICLES.items() if preset == v), None)
        return name if name is not None else {"describe": v.describe()}

    return [one(v) for v in vehicle] if isinstance(vehicle, tuple) else one(vehicle)


def _vehicle_from_json(data):
    def one(v):
        if isinstance(v, Mapping):
            if set(v) != {"describe"}:
                raise ValueError(f"env options: vehicle must be a name or {{'describe': {{...}}}}, got {v!r}")
            return Vehicle.from_description(dict(v["describe"]))
        return v

    return tuple(one(v) for v in data) if isinstance(data, list) else one(data)


def _randomize_json(randomize: Randomization | None):
    if randomize is None:
        return None
    if RANDOMIZATIONS.get(randomize.name) == randomize:
        return randomize.name
    out: dict[str, Any] = {"name": randomize.name, "ranges": randomize.as_dict()}
    if randomize.min_thrust_to_weight != MIN_THRUST_TO_WEIGHT:
        out["min_thrust_to_weight"] = randomize.min_thrust_to_weight
    return out


def _randomize_from_json(data):
    if isinstance(data, Mapping) and set(data) in ({"name", "ranges"}, {"name", "ranges", "min_thrust_to_weight"}):
        return Randomization.from_dict(data["ranges"], name=str(data["name"]),
                                       min_thrust_to_weight=data.get("min_thrust_to_weight", MIN_THRUST_TO_WEIGHT))
    return data  # None, a preset's name, or a plain {field: range} dict


def _same(value):
    return value


def _tuple_of_lists(value):
    return tuple(value) if isinstance(value, list) else value


_CODECS = {  # field -> (to JSON, from JSON), for the fields that are not JSON values themselves
    "scenario": (_scenario_json, _tuple_of_lists),
    "vehicle": (_vehicle_json, _vehicle_from_json),
    "params": (lambda p: None if p is None else dataclasses.asdict(p),
               lambda d: None if d is None else QuadParams(**d)),
    "randomize": (_randomize_json, _randomize_from_json),
    "reward_weights": (dataclasses.asdict, _same),
}

_FIELDS = {f.name: f for f in dataclasses.fields(EnvOptions)}
_DEFAULT = EnvOptions()
