"""A trained model's env options: saved beside every model and checkpoint, read back by one reader,
and flown with by every harness."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from agents.cli import main
from agents.training.config import TrainConfig, replace_flat, training_env_options
from agents.training.errors import UserError
from agents.training.policies import PRETRAINED_DIR, ROBUST_DIR, load_sb3_policy
from agents.training.run_options import ENV_OPTIONS_FILE, read_env_options, write_env_options
from quadhover_env import EnvOptions
from quadhover_env.options import policy_options
from quadhover_env.rollout import rollout


def test_every_field_survives_the_file(tmp_path, env_options_cases):
    options = EnvOptions(**env_options_cases)
    write_env_options(tmp_path, options)
    assert read_env_options(tmp_path / "model.zip") == options
    (tmp_path / "checkpoints").mkdir()
    assert read_env_options(tmp_path / "checkpoints" / "rl_model_10_steps.zip") == options  # a checkpoint's run


def test_nothing_beside_a_model_is_none_and_a_bad_file_is_a_user_error(tmp_path):
    assert read_env_options(tmp_path / "model.zip") is None
    (tmp_path / ENV_OPTIONS_FILE).write_text("{not json")
    with pytest.raises(UserError, match="cannot read the env options"):
        read_env_options(tmp_path / "model.zip")


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """A tiny run with a non-default value for every env option `quadhover train` sets."""
    out = tmp_path_factory.mktemp("run") / "r"
    argv = ["train", "--scenario", "hover,tilted", "--timesteps", "256", "--n-envs", "4", "--n-steps", "32",
            "--batch-size", "64", "--n-epochs", "1", "--net-arch", "8", "--eval-freq", "0", "--checkpoint-freq", "64",
            "--vehicle", "realistic", "--randomize", "realistic", "--action-history", "2", "--error-integral",
            "--frame-skip", "3",
            "--reward-weights", "tilt=1.5,action_rate=0.3", "--out", str(out), "--no-progress-bar", "--verbose", "0"]
    assert main(argv) == 0
    return out


@pytest.mark.slow
def test_train_saves_its_env_options_beside_every_model_and_checkpoint(run):
    config = json.loads((run / "config.json").read_text())
    cfg = replace_flat(TrainConfig(), **{k: v for k, v in config.items() if k in (
        "scenario", "n_envs", "vehicle", "randomize", "action_history", "error_integral", "frame_skip",
        "reward_weights")})
    expected = training_env_options(cfg)
    assert expected.scenario == ("hover", "hover", "tilted", "tilted")
    assert (expected.vehicle, expected.randomize.name, expected.action_history, expected.frame_skip) == \
        ("realistic", "realistic", 2, 3)
    assert expected.error_integral is True and config["error_integral"] is True
    assert (expected.reward_weights.tilt, expected.reward_weights.action_rate) == (1.5, 0.3)
    checkpoints = sorted((run / "checkpoints").glob("*_steps.zip"))
    assert checkpoints
    for model in [run / "model.zip", *checkpoints]:
        assert read_env_options(model) == expected, model
        assert load_sb3_policy(model).env_options == expected
    assert (run / "checkpoints" / ENV_OPTIONS_FILE).is_file()


@pytest.mark.slow
def test_the_model_is_flown_with_its_policy_options_whatever_the_experiment(run):
    policy = load_sb3_policy(run / "model.zip")
    assert policy_options(policy) == {"action_history": 2, "error_integral": True, "integral_zone": 0.0,
                                      "frame_skip": 3}
    seen = []
    inner = policy.predict

    def spy(obs, *args, **kwargs):
        seen.append(np.shape(obs))
        return inner(obs, *args, **kwargs)

    policy.predict = spy
    traj = rollout(policy, "gust", [0, 1], max_steps=30, vehicle="ideal")  # the experiment's vehicle
    assert seen[0] == (2, 12 + 4 * 2 + 3) and len(seen) == 10  # its observation, one decision per 3 periods
    assert traj.states.shape[1] == 31  # the scorecard's 100 Hz trajectory
    held = traj.actions[:, :3]
    assert (held == held[:, :1]).all()
    with pytest.raises(ValueError, match="was trained with action_history=2"):
        rollout(policy, "gust", [0], max_steps=10, action_history=0)


def test_shipped_models_carry_their_env_options(tmp_path):
    for folder in (PRETRAINED_DIR, ROBUST_DIR):
        saved = EnvOptions.from_json(json.loads((folder / ENV_OPTIONS_FILE).read_text())["env_options"])
        config = json.loads((folder / "PROVENANCE.json").read_text())["config"]
        assert (saved.action_history, saved.frame_skip, saved.error_integral) == (
            config.get("action_history", 0), config.get("frame_skip", 1), config.get("error_integral", False))
        assert read_env_options(folder) == saved
        bare = tmp_path / folder.name
        bare.mkdir()
        shutil.copy(folder / "PROVENANCE.json", bare)  # without env_options.json: read from its PROVENANCE
        assert read_env_options(bare) == saved
