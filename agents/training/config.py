"""Run configurations: :class:`TrainConfig` (a docstring per field), the parsers of its options, and the
command-line options of any config dataclass (:func:`add_dataclass_arguments`).

Every subcommand's config is a dataclass with a docstring per field (the others sit beside their ``run``:
agents/training/evaluate.py, agents/experiments/*). The docstrings are the ``--help`` text, and every
run saves its configuration next to its outputs as ``config.json`` (:func:`to_json_dict`), so a
run can be repeated from that file alone (CleanRL's habit). A config may group fields in a nested
dataclass (``TrainConfig.ppo``, ``TrainConfig.sac``); their names stay unique, so the command line,
the sweep spec and :func:`flatten` / :func:`replace_flat` address every field by its plain name.
The evidence for the training defaults is in docs/training.md and docs/time_to_beat.md.
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
import inspect
import json
import textwrap
import typing
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from quadhover_env import SCENARIOS, VEHICLES, EnvOptions, Scenario, get_randomization, get_scenario
from quadhover_env.reward import W_EFFORT, RewardWeights, check_weight
from quadhover_env.reward import reward_weights as resolve_reward_weights
from quadhover_env.scenarios import SCORED_SCENARIOS

ALGOS = ("ppo", "sac")
"""Algorithms ``quadhover train`` knows."""


ALL_SCENARIOS = SCORED_SCENARIOS
"""What ``--scenario all`` means: the five scored scenarios (name ``severe_turbulence`` to train on it too)."""


def parse_scenarios(spec: str | Scenario | Sequence[str | Scenario]) -> tuple[Scenario, ...]:
    """``"gust"``, ``"hover,gust"``, ``"all"``, a :class:`Scenario` or a sequence of these -> scenarios.

    Raises ValueError naming the valid choices for an unknown name, an empty list or a repeat.
    """
    if isinstance(spec, Scenario):
        return (spec,)
    items: list[str | Scenario] = []
    for part in [spec] if isinstance(spec, str) else list(spec):
        if isinstance(part, str):
            items += [name.strip() for name in part.split(",")]
        else:
            items.append(part)
    if any(item == "all" for item in items):
        if len(items) > 1:
            raise ValueError(f"scenario 'all' cannot be combined with others, got {spec!r}")
        items = list(ALL_SCENARIOS)
    valid = ", ".join([*SCENARIOS, "all"])
    scenarios = []
    for item in items:
        if isinstance(item, str) and item not in SCENARIOS:
            raise ValueError(f"unknown scenario {item!r}; valid: {valid} (or a comma-separated list)")
        scenarios.append(get_scenario(item))
    if not scenarios:
        raise ValueError(f"no scenario given; valid: {valid} (or a comma-separated list)")
    names = [s.name for s in scenarios]
    if len(set(names)) != len(names):
        raise ValueError(f"scenario listed twice in {names}")
    return tuple(scenarios)


def parse_vehicle(name: str) -> str:
    """``--vehicle``: a name of ``quadhover_env.VEHICLES``; ValueError naming the valid ones."""
    if name not in VEHICLES:
        raise ValueError(f"--vehicle: unknown vehicle {name!r}; valid: {', '.join(VEHICLES)}")
    return name


def parse_vehicles(spec: str) -> tuple[str, ...]:
    """``quadhover train --vehicle``: one name of ``quadhover_env.VEHICLES`` or several, comma-separated (the envs
    of each scenario split between them); ValueError naming the valid ones."""
    names = tuple(name.strip() for name in str(spec).split(","))
    for name in names:
        parse_vehicle(name)
    if len(set(names)) != len(names):
        raise ValueError(f"--vehicle: {spec!r} names a vehicle twice")
    return names


def per_copy_vehicle_names(scenario: str, vehicle: str, n_envs: int) -> str | tuple[str, ...]:
    """The vehicle of each of ``n_envs`` training envs: within each scenario's envs (:func:`per_copy_scenario_names`)
    env j flies vehicle j mod (the number of vehicles); one vehicle: its name (every env flies it)."""
    names = parse_vehicles(vehicle)
    if len(names) == 1:
        return names[0]
    sizes = split_evenly(n_envs, len(parse_scenarios(scenario)))
    return tuple(names[j % len(names)] for size in sizes for j in range(size))


def parse_randomize(spec: str):
    """``--randomize``: ``none``, a name of ``quadhover_env.RANDOMIZATIONS`` or a JSON file of field -> range."""
    if spec.endswith(".json"):
        from .inputs import read_text_limited

        path = Path(spec)
        text = read_text_limited(path, "--randomize", 1_000_000)  # a FIFO or a directory: refused, not opened
        try:
            data = json.loads(text)
        except ValueError as e:
            raise ValueError(f"--randomize: cannot read {path}: {e}") from None
        try:
            return get_randomization(data)
        except ValueError as e:
            raise ValueError(f"--randomize {path}: {e}") from None
    try:
        return get_randomization(spec)
    except ValueError as e:
        raise ValueError(f"--randomize: {e}") from None


def parse_reward_weights(spec: str) -> dict[str, float]:
    """``--reward-weights``: comma-separated ``name=value`` pairs of the env's reward weights
    (:class:`quadhover_env.RewardWeights`: position_l1, position, tilt, yaw, velocity, rate, effort,
    action_rate); "" is none. ValueError naming the pair and what is valid."""
    names = [f.name for f in dataclasses.fields(RewardWeights)]
    out: dict[str, float] = {}
    for part in [p.strip() for p in spec.split(",")] if spec.strip() else []:
        name, sep, value = part.partition("=")
        name = name.strip()
        if not sep or name not in names:
            raise ValueError(f"{part!r} is not name=value with a reward weight's name ({', '.join(names)})")
        if name in out:
            raise ValueError(f"reward weight {name} given twice")
        try:
            number = float(value)
        except ValueError:
            raise ValueError(f"reward weight {name}={value.strip()!r} is not a number") from None
        out[name] = check_weight(f"reward weight {name}", number)
    return out


def split_evenly(n: int, k: int) -> list[int]:
    """n items into k groups as evenly as possible, the first groups taking the remainder."""
    return [n // k + (1 if i < n % k else 0) for i in range(k)]


LR_SCHEDULES = ("constant", "linear")
"""``--lr-schedule`` choices."""

TRAIN_REWARD_WEIGHTS = "position_l1=4,position=0"
"""``quadhover train``'s default ``--reward-weights`` (the env's own default reward is unchanged)."""


@dataclass(frozen=True)
class PPOOptions:
    """PPO's own hyperparameters (``--algo ppo``)."""

    n_steps: int = 256
    """PPO rollout length per env: n_steps * n_envs samples per update (2.56 s of flight per env at 100 Hz)."""
    n_epochs: int = 10
    """PPO epochs over each rollout."""
    gae_lambda: float = 0.95
    """GAE lambda."""
    clip_range: float = 0.2
    """PPO clipping of the probability ratio."""
    ent_coef: float = 0.0
    """Entropy bonus coefficient."""
    max_grad_norm: float = 0.5
    """Gradient-norm clipping."""


@dataclass(frozen=True)
class SACOptions:
    """SAC's own hyperparameters (``--algo sac``)."""

    buffer_size: int = 1_000_000
    """SAC replay buffer size (transitions)."""
    learning_starts: int = 10_000
    """SAC: environment steps collected before the first gradient step."""
    train_freq: int = 1
    """SAC: gradient phase every train_freq vector steps (n_envs env steps each)."""
    gradient_steps: int = 1
    """SAC: gradient steps per gradient phase."""
    tau: float = 0.005
    """SAC target-network soft-update rate."""


@dataclass(frozen=True)
class TrainConfig:
    """``quadhover train``: train an SB3 agent on the batched QuadHover env.

    The evidence for each default is in docs/training.md and docs/time_to_beat.md.
    """

    algo: str = field(default="ppo", metadata={"choices": ALGOS})
    """Algorithm: ppo (on-policy, the tuned default; its deterministic action is the thrust-mean action of
    agents/training/thrust_mean.py) or sac (off-policy, optional)."""
    scenario: str = "all"
    """Training scenario: a name (hover, gust, cosine_gust, turbulence, tilted, severe_turbulence), a
    comma-separated list, or 'all' (the first five, the scored ones); the envs are split evenly over the
    scenarios."""
    timesteps: int = 1_000_000
    """Policy steps to train in this run (with --resume: in addition to the checkpoint's)."""
    seed: int = 0
    """Seed of the model (torch, numpy) and of the training envs (env i resets with seed + i)."""
    n_envs: int = 20
    """Parallel envs, all stepped by one kernel call (a mix of scenarios); 20 = 4 per scenario for 'all'."""
    vehicle: str = "ideal"
    """Vehicle flown in training: a name of quadhover_env.VEHICLES (ideal: the paper's; realistic; crazyflie), or
    several comma-separated (realistic,crazyflie): the envs of each scenario split between them (each env flies its
    own, randomised around it with --randomize), one policy for all."""
    randomize: str = "none"
    """Domain randomisation: none, a name (realistic, wide) or a JSON file {field: [low, high] |
    {"relative": [lo, hi]}}; every training episode draws its own vehicle."""
    action_history: int = 0
    """Append the last k actions to the observation; the trained model is always flown with it."""
    error_integral: bool = False
    """Append the time integrals of the observed position errors x, y, z (m.s, clipped to +-2) to the
    observation (integral action); the trained model is always flown with them."""
    integral_zone: float = 0.0
    """With --error-integral: integrate an error entry only while its magnitude is at most this, m (conditional
    integration: the climb from the ground does not wind the integral up); 0: always."""
    reward_weights: str = TRAIN_REWARD_WEIGHTS
    """Weights of the training reward, comma-separated name=value pairs of the env's reward_weights
    (position_l1, position, tilt, yaw, velocity, rate, effort, action_rate); the others keep the env's
    defaults ('': the env's own reward). Training only: the scorecard does not use the reward."""
    train_episode_s: float = 0.0
    """Time limit of a training episode, s (0: each scenario's own duration). A cut episode is a
    time-out (its value bootstrapped). Evaluation always flies the full scenario."""
    frame_skip: int = 2
    """Control periods (10 ms each) the policy holds each action for (the env's frame_skip): it acts
    at 100 / frame_skip Hz, and --timesteps, --n-steps, --checkpoint-freq and --eval-freq count its
    steps. The trained model is always flown holding its action that long."""
    out: str = ""
    """Output directory, created if missing; one that holds another run is refused (see --overwrite).
    Default runs/<algo>_<scenario>_s<seed>, or a fresh runs/<...>-2, -3, ... if that one is taken (printed)."""
    resume: str = ""
    """Continue from this checkpoint (.zip; its VecNormalize statistics are looked up next to it),
    or from the newest complete checkpoint in this run directory; the run continues in its own folder
    (history appended, step count continued); only training-length, logging and optimiser options may change."""
    overwrite: bool = False
    """Replace the run in --out (all its files are removed first) instead of refusing; only a quadhover run
    folder holding nothing else (docs/runs.md) is ever replaced."""

    # ---- both algorithms ----
    learning_rate: float = 3e-4
    """Adam learning rate (with --lr-schedule linear: at the first step)."""
    lr_schedule: str = field(default="constant", metadata={"choices": LR_SCHEDULES})
    """constant, or linear: decayed linearly from --learning-rate at the run's first step to 0 at its last (over
    the run's whole length: a resumed run decays over its checkpoint's steps plus --timesteps, so a run resumed
    for the rest of its steps follows the same schedule)."""
    gamma: float = 0.99
    """Discount per policy step."""
    batch_size: int = 640
    """Minibatch size (PPO: of each epoch over the rollout; SAC: of each gradient step)."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layer sizes of the policy and of the (separate) value or Q networks."""
    activation: str = field(default="tanh", metadata={"choices": ("tanh", "relu")})
    """Hidden-layer activation."""
    log_std_init: float = -1.0
    """Initial log standard deviation of the Gaussian policy, in action units (hover is -0.05 and
    [-1, 1] spans the motor range; SB3's default 0 flips the vehicle at once)."""
    hover_start: bool = False
    """PPO: start the policy at the vehicle's hover command (the action layer's bias set to the nominal
    vehicle's hover action on every rotor, its weights scaled down), so the first rollouts hover instead of
    sitting on the ground at half the motor range (a vehicle with thrust-to-weight 2 hovers at +0.41)."""
    norm_reward: bool = True
    """Also normalise rewards by VecNormalize (observations are always normalised)."""
    ppo: PPOOptions = field(default_factory=PPOOptions)
    """PPO's own hyperparameters."""
    sac: SACOptions = field(default_factory=SACOptions)
    """SAC's own hyperparameters."""

    # ---- evaluation, checkpoints, logging ----
    eval_freq: int = 100_000
    """Evaluate every this many policy steps (0: never)."""
    n_eval_episodes: int = 10
    """Evaluation episodes per scenario: env j of each scenario uses seed eval_seed + j."""
    eval_seed: int = 10_000
    """First evaluation seed (fixed, so every evaluation flies the same episodes)."""
    checkpoint_freq: int = 250_000
    """Save a checkpoint (model + VecNormalize) every this many policy steps (0: never)."""
    torch_threads: int = 1
    """torch.set_num_threads during training (the networks are tiny: a second thread adds
    synchronisation, not speed, and takes a core from the env)."""
    device: str = "cpu"
    """torch device."""
    progress_bar: bool = True
    """Show SB3's progress bar (needs tqdm and rich; silently off if missing or not a terminal)."""
    verbose: int = 1
    """0: quiet, 1: one line per evaluation, 2: also SB3's training tables."""


LEGACY_DEFAULTS = {"frame_skip": 1, "reward_weights": ""}
"""What a run whose ``config.json`` lacks these fields (written before they existed) was trained with."""

RUN_RECORD_KEYS = ("config", "resumed_from", "start_timesteps", "help")
"""Keys of a run's ``config.json`` besides its TrainConfig's fields."""


def legacy_train_config(data: dict[str, Any]) -> TrainConfig:
    """The :class:`TrainConfig` of any run's ``config.json`` (or a shipped model's PROVENANCE ``config``),
    of this version or an older one: a field it lacks takes its value of the time (:data:`LEGACY_DEFAULTS`);
    the old reward shorthands ``effort_penalty`` / ``action_rate_penalty`` become ``reward_weights``
    entries; PPO / SAC fields written flat move into ``ppo`` / ``sac``; ``deterministic_action`` is
    dropped (a model file's policy class says which action it flies). ValueError for an unknown field."""
    if not isinstance(data, dict):
        raise ValueError("not a JSON object of TrainConfig fields")
    values = {k: v for k, v in data.items() if k not in RUN_RECORD_KEYS}
    values = {**LEGACY_DEFAULTS, **values}
    values.pop("deterministic_action", None)
    weights = parse_reward_weights(values.get("reward_weights", TRAIN_REWARD_WEIGHTS))
    for old, key, default in (("effort_penalty", "effort", W_EFFORT), ("action_rate_penalty", "action_rate", 0.0)):
        if old in values:
            value = values.pop(old)
            if value != default:
                if key in weights:
                    raise ValueError(f"{old} and reward_weights {key}=... set the same weight")
                weights[key] = float(value)
                values["reward_weights"] = ",".join(f"{k}={v!r}" for k, v in weights.items())
    for group in ("ppo", "sac"):
        names = {f.name for f in dataclasses.fields(_GROUPS[group])}
        flat = {k: values.pop(k) for k in list(values) if k in names}
        if flat:
            values[group] = {**values.get(group, {}), **flat}
    return from_json_dict(TrainConfig, values)


_GROUPS = {"ppo": PPOOptions, "sac": SACOptions}


def per_copy_scenario_names(scenario: str, n_envs: int) -> tuple[str, ...]:
    """The scenario of each of ``n_envs`` training envs: ``scenario``'s scenarios split evenly
    (:func:`split_evenly`, the first ones taking the remainder), as QuadHoverSB3VecEnv flies them."""
    scenarios = parse_scenarios(scenario)
    return tuple(s.name for s, k in zip(scenarios, split_evenly(n_envs, len(scenarios))) for _ in range(k))


def training_env_options(cfg: TrainConfig, n_envs: int | None = None) -> EnvOptions:
    """The :class:`~quadhover_env.EnvOptions` of a run's training envs (``n_envs`` copies, default
    ``cfg.n_envs``): its scenarios, vehicle, randomisation, action history, error integral, frame skip and reward
    weights. ValueError naming the option for a bad value."""
    return EnvOptions(
        scenario=per_copy_scenario_names(cfg.scenario, cfg.n_envs if n_envs is None else n_envs),
        vehicle=per_copy_vehicle_names(cfg.scenario, cfg.vehicle, cfg.n_envs if n_envs is None else n_envs),
        randomize=parse_randomize(cfg.randomize),
        action_history=cfg.action_history,
        error_integral=cfg.error_integral,
        integral_zone=cfg.integral_zone,
        frame_skip=cfg.frame_skip,
        reward_weights=resolve_reward_weights(parse_reward_weights(cfg.reward_weights)),
    )


def field_docs(cls: type) -> dict[str, str]:
    """The docstring under each field of a dataclass (a string statement right after it)."""
    docs: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        class_def = tree.body[0]
        assert isinstance(class_def, ast.ClassDef)  # the source of a class is its class statement
        body = class_def.body
        for stmt, nxt in zip(body, body[1:]):
            if (isinstance(stmt, ast.AnnAssign) and isinstance(stmt.target, ast.Name)
                    and isinstance(nxt, ast.Expr) and isinstance(nxt.value, ast.Constant)
                    and isinstance(nxt.value.value, str)):
                docs[stmt.target.id] = " ".join(nxt.value.value.split())
    return docs


# ---- command-line options from a config dataclass (CleanRL style) ---------------------------------
def _int(text: str) -> int:
    """An integer, also written as 3e5 or 300_000."""
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
    if not value.is_integer():
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}")
    return int(value)


def option_docs(cls: type) -> dict[str, str]:
    """:func:`field_docs` of every option by its plain name (a group's options in place of the group)."""
    groups = group_types(cls)
    out: dict[str, str] = {}
    for name, doc in field_docs(cls).items():
        out.update(option_docs(groups[name]) if name in groups else {name: doc})
    return out


def group_types(cls: type) -> dict[str, type]:
    """The fields of dataclass ``cls`` that are dataclasses themselves (groups of options): name -> type."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if dataclasses.is_dataclass(hints[f.name])}


def flat_fields(cls: type) -> dict[str, tuple[type, dataclasses.Field]]:
    """Every option of ``cls`` by its plain name, a group's options in place of the group: name ->
    (the dataclass that holds it, its field). Names are unique across groups (checked)."""
    groups = group_types(cls)
    out: dict[str, tuple[type, dataclasses.Field]] = {}
    for f in dataclasses.fields(cls):
        inner = flat_fields(groups[f.name]) if f.name in groups else {f.name: (cls, f)}
        for name, entry in inner.items():
            if name in out:
                raise TypeError(f"{cls.__name__}: option {name!r} is defined twice")
            out[name] = entry
    return out


def flatten(config: Any) -> dict[str, Any]:
    """Every option of a config by its plain name (a group's options in place of the group)."""
    groups = group_types(type(config))
    out: dict[str, Any] = {}
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        out.update(flatten(value) if f.name in groups else {f.name: value})
    return out


def replace_flat(config: Any, **changes: Any) -> Any:
    """``config`` with options replaced by their plain names (a group's too); TypeError for an unknown name."""
    cls = type(config)
    owner = flat_fields(cls)
    unknown = [k for k in changes if k not in owner]
    if unknown:
        raise TypeError(f"{cls.__name__} has no option(s) {unknown}")
    groups = group_types(cls)
    top = {k: v for k, v in changes.items() if owner[k][0] is cls}
    for name, group in groups.items():
        inner = {k: v for k, v in changes.items() if owner[k][0] is not cls and k in flat_fields(group)}
        if inner:
            top[name] = replace_flat(getattr(config, name), **inner)
    return dataclasses.replace(config, **top)


def add_dataclass_arguments(parser: argparse.ArgumentParser | argparse._ArgumentGroup, cls: type) -> None:
    """One ``--field-name`` option per field of dataclass ``cls``, its docstring as help; a group's
    options (a nested dataclass) under a heading of their own, by their plain names.

    ``bool`` fields become ``--x / --no-x``, ``tuple[int, ...]`` fields take several values, a field's
    ``metadata["choices"]`` become argparse choices. Defaults are SUPPRESSed, so the parsed namespace
    holds only the options actually given (see :func:`config_from_args`).
    """
    docs = field_docs(cls)
    hints = typing.get_type_hints(cls)
    groups = group_types(cls)
    for f in dataclasses.fields(cls):
        if f.name in groups:
            group = groups[f.name]
            title = f"{f.name.upper()} options ({(group.__doc__ or '').strip()})"
            add_dataclass_arguments(parser.add_argument_group(title), group)
            continue
        hint = hints[f.name]
        if f.default is not dataclasses.MISSING:
            default = f.default
        else:
            assert f.default_factory is not dataclasses.MISSING  # every option has a default
            default = f.default_factory()
        shown = ",".join(map(str, default)) if isinstance(default, tuple) else default
        help_text = f"{docs.get(f.name, '')} (default: {shown!r})".replace("%", "%%")
        kwargs: dict[str, Any] = dict(default=argparse.SUPPRESS, help=help_text, dest=f.name)
        if hint is bool:
            kwargs["action"] = argparse.BooleanOptionalAction
        elif typing.get_origin(hint) is tuple:  # several values: "a b", "a,b" or both
            kwargs.update(nargs="+", type=_comma_list(_scalar_type(typing.get_args(hint)[0])), metavar="N")
        else:
            kwargs["type"] = _scalar_type(hint)
            if "choices" in f.metadata:
                kwargs["choices"] = f.metadata["choices"]
            else:
                kwargs["metavar"] = hint.__name__.upper()
        parser.add_argument("--" + f.name.replace("_", "-"), **kwargs)


def _scalar_type(hint) -> Callable[[str], Any]:
    parsers: dict[type, Callable[[str], Any]] = {int: _int, float: float, str: str}
    return parsers[hint]


def _comma_list(scalar: Callable[[str], Any]) -> Callable[[str], list]:
    """One command-line token of a list option: comma-separated values (as ``--help`` shows defaults)."""
    def parse(text: str) -> list:
        parts = [p.strip() for p in text.split(",")]
        if any(not p for p in parts):
            raise argparse.ArgumentTypeError(f"empty item in {text!r}")
        return [scalar(p) for p in parts]

    return parse


def config_from_args(cls: type, given: dict[str, Any], base: Any = None) -> Any:
    """``base`` (default ``cls()``) with the options in ``given`` (plain names) replacing its fields."""
    values = {k: tuple(x for token in v for x in token) if isinstance(v, list) else v for k, v in given.items()}
    return replace_flat(base if base is not None else cls(), **values)


def to_json_dict(config: Any) -> dict[str, Any]:
    """A config dataclass as a JSON-ready dict (a group as a nested dict; tuples become lists)."""
    return {"config": type(config).__name__, **dataclasses.asdict(config)}


def from_json_dict(cls: type, data: dict[str, Any]) -> Any:
    """Inverse of :func:`to_json_dict` (unknown keys are an error, missing ones take defaults)."""
    data = {k: v for k, v in data.items() if k != "config"}
    names = {f.name: f for f in dataclasses.fields(cls)}
    unknown = set(data) - set(names)
    if unknown:
        raise ValueError(f"unknown {cls.__name__} fields {sorted(unknown)}; valid: {sorted(names)}")
    groups = group_types(cls)
    values = {}
    for k, v in data.items():
        if k in groups:
            if not isinstance(v, dict):
                raise ValueError(f"{cls.__name__}.{k} must be a JSON object of {groups[k].__name__} fields, got {v!r}")
            v = from_json_dict(groups[k], v)
        values[k] = tuple(v) if isinstance(v, list) else v
    return cls(**values)
