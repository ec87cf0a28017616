"""Every field of every run configuration, checked up front: one table of rules per config.

The rule makers and :func:`check_config` are generic; the tables of the library's configs (train,
evaluate) are here, each experiment's next to its config (agents/experiments/compare.py, robustness.py),
added to :data:`RULES` by :func:`register_rules`.

A rule returns None for a valid value or the text of what is valid; :func:`check_config` turns the
first failure into a :class:`~agents.training.errors.ConfigError` (a UserError for the CLI: one line, exit 2;
a ValueError for the Python API) that names the field and the valid range, e.g.
``--learning-rate must be a finite number > 0, got nan``. A value read from a file (``config.json``
on ``--resume``) is named ``<file>: field <name>``.

Each table must cover every field of its config (tests/agents/training/test_validation.py checks it), so a new field
cannot go unchecked.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from typing import Any

from quadhover_env import SCENARIOS

from .config import (LR_SCHEDULES, flatten, parse_randomize, parse_reward_weights, parse_scenarios, parse_vehicle,
                     parse_vehicles)
from .errors import ConfigError, UserError
from .policies import check_policy_name

Rule = Callable[[Any], "str | None"]
"""value -> None if valid, else 'must be ...' text (or a full message starting with '!')."""

SEED_MAX = 2**31 - 1
"""Largest first seed (episode/env i is seeded seed + i; numpy seeds must stay below 2**32)."""


def integer(lo: int | None = None, hi: int | None = None) -> Rule:
    valid = ("an integer" + (f" in [{lo}, {hi}]" if lo is not None and hi is not None
                             else f" >= {lo}" if lo is not None else f" <= {hi}" if hi is not None else ""))

    def rule(v):
        ok = isinstance(v, int) and not isinstance(v, bool) and (lo is None or v >= lo) and (hi is None or v <= hi)
        return None if ok else valid

    return rule


def number(lo: float | None = None, hi: float | None = None, lo_open: bool = False, hi_open: bool = False) -> Rule:
    if lo is not None and hi is not None:
        bounds = f" in {'(' if lo_open else '['}{lo:g}, {hi:g}{')' if hi_open else ']'}"
    elif lo is not None:
        bounds = f" {'>' if lo_open else '>='} {lo:g}"
    elif hi is not None:
        bounds = f" {'<' if hi_open else '<='} {hi:g}"
    else:
        bounds = ""
    valid = "a finite number" + bounds

    def rule(v):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return valid
        if lo is not None and (v <= lo if lo_open else v < lo):
            return valid
        if hi is not None and (v >= hi if hi_open else v > hi):
            return valid
        return None

    return rule


def flag(v) -> str | None:
    return None if isinstance(v, bool) else "true or false"


def text(v) -> str | None:
    return None if isinstance(v, str) else "a string"


def choice(*names: str) -> Rule:
    return lambda v: None if v in names else "one of " + ", ".join(names)


def int_tuple(lo: int = 1) -> Rule:
    def rule(v):
        ok = (isinstance(v, (tuple, list)) and len(v) > 0
              and all(isinstance(x, int) and not isinstance(x, bool) and x >= lo for x in v))
        return None if ok else f"one or more integers >= {lo}"

    return rule


def names_tuple(check_one: Callable[[str], object], what: str) -> Rule:
    """A non-empty tuple of distinct names, each passing ``check_one`` (which raises UserError/ValueError)."""
    def rule(v):
        if not isinstance(v, (tuple, list)) or not v or not all(isinstance(x, str) for x in v):
            return f"one or more {what}"
        repeated = sorted({x for x in v if list(v).count(x) > 1})
        if repeated:
            return f"!lists {', '.join(map(repr, repeated))} more than once; give each one once"
        for x in v:
            try:
                check_one(x)
            except (UserError, ValueError) as e:
                return "!" + str(e)
        return None

    return rule


def raises(check_one: Callable[[Any], Any], valid: str) -> Rule:
    """A rule from a parser that raises ValueError/UserError with its own message."""
    def rule(v):
        if not isinstance(v, str):
            return valid
        try:
            check_one(v)
        except (UserError, ValueError) as e:
            return "!" + str(e)
        return None

    return rule


_DEVICE_RE = re.compile(r"^(cpu|auto|mps|cuda(:\d+)?)$")


def device(v) -> str | None:
    return None if isinstance(v, str) and _DEVICE_RE.match(v) else "cpu, cuda, cuda:N, mps or auto"


def check_scenario(v) -> None:
    """One scenario name (ValueError naming the valid ones); lists: :func:`agents.training.config.parse_scenarios`."""
    if v not in SCENARIOS:
        raise ValueError(f"unknown scenario {v!r}; valid names: {', '.join(SCENARIOS)}")


OUT = text
"""``out``: any path (the run-folder rules of agents/training/run_folder.py decide whether it may be used)."""

TRAIN_RULES: dict[str, Rule] = {
    "algo": choice("ppo", "sac"),
    "scenario": raises(parse_scenarios, "a scenario name, a comma-separated list or 'all'"),
    "timesteps": integer(1),
    "seed": integer(0, SEED_MAX),
    "n_envs": integer(1, 100_000),
    "vehicle": raises(parse_vehicles, "a vehicle name or several, comma-separated"),
    "randomize": raises(parse_randomize, "none, a randomization name or a JSON file"),
    "action_history": integer(0, 100),
    "error_integral": flag,
    "integral_zone": number(0),
    "reward_weights": raises(parse_reward_weights, "comma-separated name=value reward weights"),
    "train_episode_s": number(0),
    "frame_skip": integer(1, 100),
    "out": OUT,
    "resume": text,
    "overwrite": flag,
    "n_steps": integer(1),
    "batch_size": integer(2),
    "n_epochs": integer(1),
    "learning_rate": number(0, lo_open=True),
    "lr_schedule": choice(*LR_SCHEDULES),
    "gamma": number(0, 1, lo_open=True),
    "gae_lambda": number(0, 1),
    "clip_range": number(0, lo_open=True),
    "ent_coef": number(0),
    "max_grad_norm": number(0, lo_open=True),
    "net_arch": int_tuple(1),
    "activation": choice("tanh", "relu"),
    "log_std_init": number(-20, 5),
    "hover_start": flag,
    "norm_reward": flag,
    "buffer_size": integer(1),
    "learning_starts": integer(0),
    "train_freq": integer(1),
    "gradient_steps": integer(1),
    "tau": number(0, 1, lo_open=True),
    "eval_freq": integer(0),
    "n_eval_episodes": integer(1, 10_000),
    "eval_seed": integer(0, SEED_MAX),
    "checkpoint_freq": integer(0),
    "torch_threads": integer(1, 1024),
    "device": device,
    "progress_bar": flag,
    "verbose": integer(0, 2),
}

EVALUATE_RULES: dict[str, Rule] = {
    "policy": raises(check_policy_name, "a policy name or a model .zip"),
    "scenario": raises(check_scenario, "a scenario name"),
    "episodes": integer(1),
    "seed": integer(0, SEED_MAX),
    "vehicle": raises(parse_vehicle, "a vehicle name"),
    "out": OUT,
    "overwrite": flag,
    "save_trajectories": integer(0),
    "chunk": integer(1, 100_000),
}

RULES: dict[str, dict[str, Rule]] = {"TrainConfig": TRAIN_RULES, "EvaluateConfig": EVALUATE_RULES}
"""Config class name -> its table: the library's here, each experiment's added by :func:`register_rules`."""


def register_rules(config: type, rules: dict[str, Rule]) -> None:
    """Make ``rules`` the table of config class ``config`` (an experiment's config, next to its definition)."""
    RULES[config.__name__] = rules


def cli_name(field: str) -> str:
    return "--" + field.replace("_", "-")


def check_config(config: Any, source: str = "") -> None:
    """Check every field of ``config`` against its table; ConfigError on the first bad one.

    ``source``: where the values came from, if not the command line (e.g. a config.json path).
    """
    rules = RULES[type(config).__name__]
    values = flatten(config)  # a group's options (TrainConfig.ppo, .sac) by their plain names
    missing = set(values) - set(rules)
    if missing:  # a programming error: a new field without a rule
        raise RuntimeError(f"{type(config).__name__} fields without a validation rule: {sorted(missing)}")
    for name, value in values.items():
        problem = rules[name](value)
        if problem is None:
            continue
        label = f"{source}: field {name}" if source else cli_name(name)
        if problem.startswith("!"):
            raise ConfigError(f"{label}: {problem[1:]}")
        raise ConfigError(f"{label} must be {problem}, got {_show(value)}")


def _show(value: Any) -> str:
    if isinstance(value, (tuple, list)):
        return ",".join(map(str, value)) if value else "nothing"
    return repr(value) if isinstance(value, str) else str(value)
