"""Every field of every run configuration is checked up front (agents/training/validation.py): one line naming the
field and the valid range, exit 2, no traceback; the Python API raises ValueError."""

from __future__ import annotations

import pytest

from agents.cli import main
from agents.experiments.compare import CompareConfig
from agents.experiments.robustness import RobustnessConfig
from agents.training.config import TrainConfig, flat_fields, replace_flat
from agents.training.errors import ConfigError
from agents.training.evaluate import EvaluateConfig
from agents.training.validation import RULES, check_config

CONFIGS = (TrainConfig, EvaluateConfig, CompareConfig, RobustnessConfig)

BAD = {
    "TrainConfig": dict(
        algo="dqn", scenario="windy", timesteps=0, seed=-1, n_envs=0, vehicle="shiny", randomize="wild",
        action_history=101, error_integral="yes", integral_zone=-0.5, reward_weights="tilt=-1",
        train_episode_s=float("nan"), frame_skip=0, out=5, resume=None,
        overwrite="yes", n_steps=0, batch_size=1, n_epochs=0, learning_rate=float("nan"), lr_schedule="cosine",
        gamma=1.5,
        gae_lambda=-0.1, clip_range=float("nan"), ent_coef=-0.01, max_grad_norm=-1.0, net_arch=(64, 0),
        activation="sigmoid", log_std_init=float("nan"), hover_start="yes", norm_reward=1, buffer_size=0,
        learning_starts=-1,
        train_freq=0, gradient_steps=0, tau=0.0, eval_freq=-1, n_eval_episodes=0, eval_seed=2**40,
        checkpoint_freq=-5, torch_threads=0, device="abc", progress_bar="no", verbose=3),
    "EvaluateConfig": dict(
        policy="dqn", scenario="storm", episodes=0, seed=-1, vehicle="shiny", out=5, overwrite="yes",
        save_trajectories=-1, chunk=0),
    "CompareConfig": dict(
        policies=("pid", "pid"), scenarios=(), episodes=1.5, seed=-3, vehicle="shiny", bootstrap=0, out=None,
        overwrite=1, plots="yes", chunk=0),
    "RobustnessConfig": dict(
        policies=("lqr", "dqn"), scenarios=("hover", "hover"), grid=("nominal", "m**2"), vehicle="shiny",
        episodes=0, seed=-1, max_steps=-1, bootstrap=0, out=3, overwrite="no", plots=None, chunk=100_001),
}
"""A bad value for every field of every config (the test below checks that none is missing)."""


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_every_field_has_a_rule_and_a_bad_value_here(cls):
    fields = set(flat_fields(cls))  # a group's options (TrainConfig.ppo, .sac) by their plain names
    assert set(RULES[cls.__name__]) == fields
    assert set(BAD[cls.__name__]) == fields
    check_config(cls())  # the defaults are valid


@pytest.mark.parametrize("cls, field", [(cls, name) for cls in CONFIGS for name in flat_fields(cls)],
                         ids=lambda x: x.__name__ if isinstance(x, type) else x)
def test_each_bad_field_is_named_in_a_value_error(cls, field):
    cfg = replace_flat(cls(), **{field: BAD[cls.__name__][field]})
    with pytest.raises(ValueError) as info:
        check_config(cfg)
    assert isinstance(info.value, ConfigError)
    message = str(info.value)
    assert message.startswith("--" + field.replace("_", "-")), message
    assert "\n" not in message


SMALL = {
    "train": ["--scenario", "hover", "--timesteps", "256", "--n-envs", "4", "--n-steps", "64", "--batch-size", "64",
              "--eval-freq", "0", "--checkpoint-freq", "0", "--no-progress-bar", "--verbose", "0"],
    "evaluate": ["--policy", "lqr", "--scenario", "tilted", "--episodes", "1"],
    "compare": ["--policies", "lqr", "--scenarios", "tilted", "--episodes", "1", "--no-plots"],
    "robustness": ["--policies", "lqr", "--scenarios", "hover", "--grid", "nominal", "--episodes", "1",
                   "--max-steps", "10", "--no-plots"],
}
"""Valid, quick settings (were the bad option accepted, the command would finish fast and the test fail)."""


@pytest.mark.parametrize("argv, message", [
    (["train", "--seed", "-1"], "--seed must be an integer in [0, 2147483647], got -1"),
    (["train", "--learning-rate", "nan"], "--learning-rate must be a finite number > 0, got nan"),
    (["train", "--device", "abc"], "--device must be cpu, cuda, cuda:N, mps or auto, got 'abc'"),
    (["train", "--log-std-init", "nan"], "--log-std-init must be a finite number in [-20, 5], got nan"),
    (["train", "--clip-range", "nan"], "--clip-range must be a finite number > 0, got nan"),
    (["train", "--max-grad-norm", "-1"], "--max-grad-norm must be a finite number > 0, got -1.0"),
    (["train", "--gamma", "inf"], "--gamma must be a finite number in (0, 1], got inf"),
    (["train", "--n-steps", "1", "--n-envs", "1", "--scenario", "hover"], "--n-steps x --n-envs must be >= 2"),
    (["compare", "--policies", "pid,lqr,pid"], "--policies: lists 'pid' more than once"),
    (["compare", "--scenarios", "hover", "hover"], "--scenarios: lists 'hover' more than once"),
    (["robustness", "--policies", "pid,pid"], "--policies: lists 'pid' more than once"),
    (["robustness", "--grid", "nominal,nominal"], "--grid: lists 'nominal' more than once"),
    (["evaluate", "--chunk", "0"], "--chunk must be an integer in [1, 100000], got 0"),
    (["evaluate", "--seed", "-2"], "--seed must be an integer in [0, 2147483647], got -2"),
])
def test_cli_bad_options_are_one_line_errors(argv, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main([argv[0], *SMALL[argv[0]], *argv[1:]])  # the bad option comes last, so it wins
    err = capsys.readouterr().err.strip()
    assert code == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"quadhover {argv[0]}: error: {message}"), err
    assert not (tmp_path / "runs").exists()  # refused before any folder was made
