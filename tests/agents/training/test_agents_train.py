"""``quadhover train``: outputs, resume, Ctrl-C, atomic saves, config, and bad input (exit 2, one line)."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from agents.cli import build_parser, main
from agents.training.config import TrainConfig, flat_fields, flatten, option_docs, to_json_dict
from agents.training.run_options import read_env_options
from train_process import wait_for_first_rollout

# tiny budgets (CleanRL / SB3 test habit): 4 envs x 64 steps per rollout, an 8-unit network
TINY = ["--n-envs", "4", "--n-steps", "64", "--batch-size", "64", "--n-epochs", "1", "--net-arch", "8",
        "--no-progress-bar", "--verbose", "0"]
REPO = Path(__file__).resolve().parents[3]


def run_cli(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "agents.cli", *args], capture_output=True, text=True,
                          timeout=timeout, cwd=REPO)


@pytest.mark.slow
def test_train_writes_loadable_outputs_and_resume_continues(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.training.vec_adapter import QuadHoverSB3VecEnv

    out = tmp_path / "run"
    code = main(["train", "--scenario", "hover,tilted", "--timesteps", "1024", "--seed", "3", "--out", str(out),
                 "--eval-freq", "512", "--n-eval-episodes", "2", "--checkpoint-freq", "512", *TINY])
    assert code == 0
    for name in ("config.json", "model.zip", "vecnormalize.pkl", "best_model.zip", "best_vecnormalize.pkl",
                 "evaluations.npz", "monitor.csv", "progress.csv", "summary.json",
                 "checkpoints/rl_model_512_steps.zip", "checkpoints/rl_model_vecnormalize_512_steps.pkl"):
        assert (out / name).is_file(), name
    assert not list(out.rglob("*.tmp")), "a temporary file was left behind"

    config = json.loads((out / "config.json").read_text())
    assert config["scenario"] == "hover,tilted" and config["seed"] == 3 and config["net_arch"] == [8]
    assert config["timesteps"] == 1024 and config["out"] == str(out) and config["start_timesteps"] == 0

    model = PPO.load(out / "model.zip", device="cpu")  # plain SB3 loading, as the train docstring says
    assert model.num_timesteps == 1024 and model.n_steps == 64
    venv = VecNormalize.load(str(out / "vecnormalize.pkl"), QuadHoverSB3VecEnv("gust", n_envs=1))
    venv.training, venv.norm_reward = False, False
    action, _ = model.predict(venv.reset(), deterministic=True)
    assert action.shape == (1, 4)
    assert venv.norm_obs and venv.obs_rms.count > 1000

    evals = np.load(out / "evaluations.npz")
    assert list(evals["timesteps"]) == [512, 1024]
    assert evals["results"].shape == evals["crashes"].shape == (2, 4)  # 2 episodes x 2 scenarios per eval
    assert list(evals["scenarios"]) == ["hover", "hover", "tilted", "tilted"]
    with open(out / "monitor.csv") as f:
        assert f.readline().startswith("#")  # VecMonitor's JSON header line
        episodes = list(csv.DictReader(f))
    assert len(episodes) > 0 and set(episodes[0]) == {"r", "l", "t", "termination"}

    # resume from the directory: its newest model (here the final model.zip), its normaliser; the step count
    # continues and the run's settings carry over
    code = main(["train", "--resume", str(out), "--timesteps", "512", "--no-progress-bar", "--verbose", "0"])
    assert code == 0
    resumed = PPO.load(out / "model.zip", device="cpu")
    assert resumed.num_timesteps == 1024 + 512 and resumed.n_steps == 64
    config = json.loads((out / "config.json").read_text())
    assert config["start_timesteps"] == 1024 and config["resumed_from"] == str(out / "model.zip")
    assert (out / "resume_1024.monitor.csv").is_file()
    assert list(np.load(out / "evaluations.npz")["timesteps"]) == [512, 1024, 1536]


@pytest.mark.slow
def test_sac_trains_and_its_model_flies_through_the_evaluation_harness(tmp_path):
    from stable_baselines3 import SAC

    from agents.training.policies import load_sb3_policy
    from quadhover_env.rollout import rollout

    out = tmp_path / "sac"
    code = main(["train", "--algo", "sac", "--scenario", "hover", "--timesteps", "400", "--seed", "1",
                 "--out", str(out), "--learning-starts", "100", "--buffer-size", "1000", "--eval-freq", "0",
                 "--checkpoint-freq", "0", "--n-envs", "4", "--batch-size", "32", "--net-arch", "8",
                 "--no-progress-bar", "--verbose", "0"])
    assert code == 0
    model = SAC.load(out / "model.zip", device="cpu")
    assert model.num_timesteps == 400
    assert model.learning_starts == 100 and model.batch_size == 32
    assert json.loads((out / "config.json").read_text())["algo"] == "sac"
    trajectory = rollout(load_sb3_policy(out / "model.zip"), "hover", [0, 1], max_steps=50)
    assert trajectory.states.shape == (2, trajectory.length.max() + 1, 12) and 0 < trajectory.length.max() <= 50
    assert np.isfinite(trajectory.states[0, : trajectory.length[0] + 1]).all()


@pytest.mark.slow
def test_train_on_a_randomized_realistic_vehicle_with_action_history(tmp_path):
    """--vehicle/--randomize/--action-history reach the envs; the model is flown with its history length."""
    from agents.training.policies import load_sb3_policy
    from quadhover_env.rollout import rollout

    dist = tmp_path / "dist.json"
    dist.write_text(json.dumps({"m": {"relative": [-0.1, 0.1]}, "motor_tau": [0.02, 0.06], "delay_steps": [0, 2]}))
    out = tmp_path / "robust"
    code = main(["train", "--scenario", "hover", "--timesteps", "256", "--n-envs", "4", "--n-steps", "64",
                 "--batch-size", "64", "--n-epochs", "1", "--net-arch", "8", "--eval-freq", "0", "--checkpoint-freq",
                 "0", "--vehicle", "realistic", "--randomize", str(dist), "--action-history", "3",
                 "--out", str(out), "--no-progress-bar", "--verbose", "0"])
    assert code == 0
    config = json.loads((out / "config.json").read_text())
    assert (config["vehicle"], config["randomize"], config["action_history"]) == ("realistic", str(dist), 3)
    policy = load_sb3_policy(out / "model.zip")
    assert policy.env_options == read_env_options(out) == read_env_options(out / "checkpoints")
    assert (policy.env_options.action_history, policy.env_options.vehicle) == (3, "realistic")
    assert policy.model.observation_space.shape == (24,)
    traj = rollout(policy, "hover", [0, 1], max_steps=30, vehicle="realistic")  # its action history by itself
    assert traj.length.max() > 0


@pytest.mark.slow
def test_train_with_the_error_integral_saves_it_flies_it_and_resumes(tmp_path):
    """--error-integral reaches the envs and env_options.json; the model is flown with it; a resume keeps it."""
    from agents.training.policies import load_sb3_policy
    from quadhover_env.rollout import rollout

    out = tmp_path / "integral"
    code = main(["train", "--scenario", "hover,gust", "--timesteps", "256", "--action-history", "1", "--error-integral",
                 "--integral-zone", "0.2",
                 "--eval-freq", "128", "--n-eval-episodes", "1", "--checkpoint-freq", "128", "--out", str(out), *TINY])
    assert code == 0
    config = json.loads((out / "config.json").read_text())
    assert config["error_integral"] is True
    saved = json.loads((out / "env_options.json").read_text())["env_options"]
    assert saved["error_integral"] is True and saved["action_history"] == 1 and saved["integral_zone"] == 0.2
    policy = load_sb3_policy(out / "model.zip")
    assert policy.env_options == read_env_options(out) == read_env_options(out / "checkpoints")
    assert policy.env_options.error_integral is True and policy.env_options.integral_zone == 0.2
    assert policy.model.observation_space.shape == (12 + 4 + 3,)
    seen = []
    inner = policy.predict

    def spy(obs, *args, **kwargs):
        seen.append(np.array(obs))
        return inner(obs, *args, **kwargs)

    policy.predict = spy
    traj = rollout(policy, "hover", [0, 1], max_steps=20, vehicle="realistic")  # with its integral by itself
    assert traj.length.max() > 0 and seen[0].shape == (2, 19)
    np.testing.assert_array_equal(seen[0][:, -3:], 0.0)  # an episode starts with a zero integral
    np.testing.assert_array_equal(seen[-1][:, -1], 0.0)  # flown with its zone: the 1 m altitude error is outside
    assert np.abs(seen[-1][:, -3:-1]).max() > 0  # the noisy horizontal errors are inside

    code = main(["train", "--resume", str(out), "--timesteps", "256", "--no-progress-bar", "--verbose", "0"])
    assert code == 0
    resumed = load_sb3_policy(out / "model.zip")
    assert resumed.model.num_timesteps == 256 + 256 and resumed.env_options.error_integral is True
    assert json.loads((out / "config.json").read_text())["error_integral"] is True

    # a bare SB3 file (no env options beside it): its observation size says history 1 and the integral
    bare = tmp_path / "bare"
    bare.mkdir()
    for name in ("model.zip", "vecnormalize.pkl"):
        (bare / name).write_bytes((out / name).read_bytes())
    options = load_sb3_policy(bare / "model.zip").env_options
    assert (options.action_history, options.error_integral) == (1, True)


@pytest.mark.parametrize("vehicle", ["realistic", "crazyflie"])
def test_hover_start_begins_at_the_vehicles_hover_command(tmp_path, vehicle):
    """--hover-start: the new policy's mean action is the vehicle's hover action on every rotor, whatever it sees;
    without it PPO starts at 0 (half the motor range: a vehicle with thrust-to-weight below 4 sits on the ground)."""
    import torch

    from agents.training.policies import load_sb3_policy, nominal_params
    from quadhover_env.spaces import omega_to_action

    p = nominal_params(vehicle)
    hover = float(omega_to_action(np.sqrt(p.m * p.g / (4.0 * p.b)), p.max_omega))
    means = {}
    for flag in ("--hover-start", "--no-hover-start"):
        out = tmp_path / flag
        assert main(["train", "--scenario", "hover", "--vehicle", vehicle, "--timesteps", "64", "--learning-rate",
                     "1e-12", "--eval-freq", "0", "--checkpoint-freq", "0", flag, "--out", str(out), *TINY]) == 0
        policy = load_sb3_policy(out / "model.zip")
        obs = torch.as_tensor(np.random.default_rng(0).normal(size=(50, 12)).astype(np.float32))
        with torch.no_grad():
            means[flag] = policy.model.policy.get_distribution(obs).distribution.mean.numpy()
    np.testing.assert_allclose(means["--hover-start"], hover, atol=0.02)
    assert np.abs(means["--no-hover-start"]).max() < 0.05 and abs(hover) > 0.4
    assert json.loads((tmp_path / "--hover-start" / "config.json").read_text())["hover_start"] is True


def test_one_policy_trains_on_two_airframes(tmp_path):
    """--vehicle realistic,crazyflie: within each scenario's envs the two alternate (training and evaluation), each
    randomised around itself; the run's env options name both; --hover-start starts at the mean hover action."""
    from agents.training.policies import load_sb3_policy
    from agents.training.train import hover_action

    out = tmp_path / "two"
    assert main(["train", "--scenario", "hover,gust", "--vehicle", "realistic,crazyflie", "--randomize", "airframes",
                 "--hover-start", "--timesteps", "64", "--eval-freq", "64", "--n-eval-episodes", "2",
                 "--checkpoint-freq", "0", "--out", str(out), *TINY]) == 0
    options = read_env_options(out)
    assert options.vehicle == ("realistic", "crazyflie") * 2 and options.randomize.name == "airframes"
    assert options.scenario == ("hover", "hover", "gust", "gust")
    assert hover_action("realistic,crazyflie") == pytest.approx((hover_action("realistic")
                                                                 + hover_action("crazyflie")) / 2)
    policy = load_sb3_policy(out / "model.zip")
    assert policy.env_options.vehicle == options.vehicle


@pytest.mark.slow
def test_sigint_saves_a_loadable_checkpoint(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.training.vec_adapter import QuadHoverSB3VecEnv

    out = tmp_path / "sig"
    proc = subprocess.Popen([sys.executable, "-m", "agents.cli", "train", "--scenario", "hover", "--timesteps",
                             "10000000", "--out", str(out), "--eval-freq", "0", "--checkpoint-freq", "0", *TINY],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=REPO)
    try:
        wait_for_first_rollout(proc, out, timeout=60)  # a rollout has been trained on
        proc.send_signal(signal.SIGINT)
        _, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 130, stderr
    assert "Traceback" not in stderr
    checkpoints = sorted((out / "checkpoints").glob("rl_model_*_steps.zip"))
    assert len(checkpoints) == 1 and str(checkpoints[0]) in stderr
    model = PPO.load(checkpoints[0], device="cpu")
    assert model.num_timesteps > 0
    steps = model.num_timesteps
    VecNormalize.load(str(out / "checkpoints" / f"rl_model_vecnormalize_{steps}_steps.pkl"),
                      QuadHoverSB3VecEnv("hover", n_envs=1))


@pytest.mark.slow
@pytest.mark.parametrize("args, message", [
    (["--algo", "dqn"], "invalid choice: 'dqn' (choose from 'ppo', 'sac')"),
    (["--scenario", "windy"],
     "unknown scenario 'windy'; valid: hover, gust, cosine_gust, turbulence, tilted, severe_turbulence, all"),
    (["--scenario", "hover,windy"], "unknown scenario 'windy'"),
    (["--timesteps", "0"], "--timesteps must be an integer >= 1, got 0"),
    (["--timesteps", "-5"], "--timesteps must be an integer >= 1, got -5"),
    (["--timesteps", "lots"], "not an integer: 'lots'"),
    (["--n-envs", "0"], "--n-envs must be an integer in [1, 100000], got 0"),
    (["--n-envs", "3", "--scenario", "all"], "fewer than the 5 scenarios"),
    (["--resume", "no/such/model.zip"], "no/such/model.zip: no such file"),
    (["--resume", "CORRUPT"], "not an SB3 model zip"),
    (["--resume", "TRUNCATED"], "cannot load PPO model"),
    (["--resume", "NO_NORMALIZER"], "VecNormalize statistics"),
    (["--vehicle", "shiny"], "unknown vehicle 'shiny'; valid: ideal, realistic"),
    (["--randomize", "wild"], "unknown randomize 'wild'"),
    (["--randomize", "MISSING.json"], "cannot read"),
    (["--action-history", "-1"], "--action-history must be an integer in [0, 100], got -1"),
    (["--algo", "sac", "--hover-start"], "--hover-start is for PPO"),
    (["--vehicle", "realistic,realistic"], "names a vehicle twice"),
    (["--vehicle", "realistic,shiny"], "unknown vehicle 'shiny'"),
    (["--integral-zone", "0.1"], "--integral-zone 0.1 needs --error-integral"),
    (["--error-integral", "--integral-zone", "-1"], "--integral-zone must be a finite number >= 0, got -1"),
    (["--lr-schedule", "cosine"], "invalid choice: 'cosine' (choose from 'constant', 'linear')"),
])
def test_bad_input_exits_2_with_one_line(tmp_path, args, message):
    import zipfile

    corrupt = tmp_path / "corrupt.zip"
    corrupt.write_bytes(b"not a zip at all")
    truncated = tmp_path / "truncated.zip"  # a zip, but not an SB3 model
    with zipfile.ZipFile(truncated, "w") as z:
        z.writestr("data", "{broken json")
    (tmp_path / "vecnormalize.pkl").write_bytes(b"\x80\x04N.")
    lonely = tmp_path / "lonely" / "model.zip"
    lonely.parent.mkdir()
    lonely.write_bytes(truncated.read_bytes())
    for run_dir in (tmp_path, lonely.parent):  # run folders (a resume needs the run's config.json)
        (run_dir / "config.json").write_text(json.dumps(to_json_dict(TrainConfig())))
    files = {"CORRUPT": str(corrupt), "TRUNCATED": str(truncated), "NO_NORMALIZER": str(lonely)}
    args = [files.get(a, a) for a in args]
    if "--resume" in args:  # a resumed run takes its settings from its config.json and writes in its own folder
        result = run_cli("train", *args)
    else:  # valid defaults first; the bad option comes last, so it wins
        result = run_cli("train", *TINY, "--scenario", "hover", "--timesteps", "64", "--out", str(tmp_path / "out"),
                         *args)
    assert result.returncode == 2, result
    assert "Traceback" not in result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0], result.stderr
    assert lines[0].startswith("quadhover train: error:")


def test_every_config_field_has_a_docstring_in_help():
    docs = option_docs(TrainConfig)
    assert set(docs) == set(flat_fields(TrainConfig))
    help_text = " ".join(build_parser()._subparsers._group_actions[0].choices["train"].format_help().split())
    for text in docs.values():
        assert " ".join(text.split())[:40] in help_text


def test_hyperparams_yml_matches_the_cli_defaults():
    zoo = yaml.safe_load((REPO / "agents" / "hyperparams" / "ppo.yml").read_text())["QuadHover-v0"]
    cfg = TrainConfig()
    assert zoo["n_envs"] == cfg.n_envs and zoo["n_timesteps"] == cfg.timesteps and zoo["policy"] == "MlpPolicy"
    for key in ("n_steps", "batch_size", "n_epochs", "learning_rate", "gamma", "gae_lambda", "clip_range",
                "ent_coef", "max_grad_norm"):
        assert zoo[key] == flatten(cfg)[key], key
    assert zoo["normalize"] == f"dict(norm_obs=True, norm_reward={cfg.norm_reward}, gamma={cfg.gamma})"
    from agents.training.config import parse_reward_weights

    assert zoo["env_kwargs"] == {"frame_skip": cfg.frame_skip,
                                 "reward_weights": parse_reward_weights(cfg.reward_weights)}
    net = list(cfg.net_arch)
    activation = {"tanh": "nn.Tanh", "relu": "nn.ReLU"}[cfg.activation]
    assert zoo["policy_kwargs"] == (f"dict(log_std_init={cfg.log_std_init}, net_arch=dict(pi={net}, vf={net}), "
                                    f"activation_fn={activation})")


def test_an_interrupted_save_leaves_the_old_file(tmp_path):
    from agents.training.checkpoints import save_model

    class Model:  # writes part of its file, then maybe is interrupted (Ctrl-C mid-save)
        def __init__(self, content: bytes, interrupted: bool):
            self.content, self.interrupted = content, interrupted

        def save(self, path):
            Path(path).write_bytes(self.content)
            if self.interrupted:
                raise KeyboardInterrupt

    target = tmp_path / "model.zip"
    save_model(Model(b"complete", interrupted=False), target)
    with pytest.raises(KeyboardInterrupt):
        save_model(Model(b"half", interrupted=True), target)
    assert target.read_bytes() == b"complete" and os.listdir(tmp_path) == ["model.zip"]


def test_each_model_file_has_its_own_normaliser():
    from agents.training.checkpoints import checkpoint_paths, vecnormalize_path_for

    assert vecnormalize_path_for("run/model.zip") == Path("run/vecnormalize.pkl")
    assert vecnormalize_path_for("run/best_model.zip") == Path("run/best_vecnormalize.pkl")
    model, normaliser = checkpoint_paths("run/checkpoints", 5120)
    assert model == Path("run/checkpoints/rl_model_5120_steps.zip")
    assert vecnormalize_path_for(model) == normaliser == Path("run/checkpoints/rl_model_vecnormalize_5120_steps.pkl")


@pytest.mark.slow
def test_a_linear_learning_rate_decays_to_zero_over_the_run_and_its_resume(tmp_path):
    """--lr-schedule linear: the update after the rollout ending at step t uses lr * (1 - t / the run's total steps)
    (progress.csv logs it in the next rollout's row); the saved model carries the schedule; a resume decays over
    the checkpoint's steps plus --timesteps."""
    from agents.training.policies import load_sb3_policy

    def rates(out, rollout=256):  # (steps at the update, its learning rate)
        with open(out / "progress.csv") as f:
            rows = list(csv.DictReader(f))
        return [(int(r["time/total_timesteps"]) - rollout, float(r["train/learning_rate"]))
                for r in rows if r["train/learning_rate"]]

    out = tmp_path / "linear"
    assert main(["train", "--scenario", "hover", "--timesteps", "1024", "--learning-rate", "1e-3", "--lr-schedule",
                 "linear", "--eval-freq", "0", "--checkpoint-freq", "0", "--out", str(out), *TINY]) == 0
    logged = rates(out)
    assert [t for t, _ in logged] == [256, 512, 768]
    np.testing.assert_allclose([lr for _, lr in logged], [1e-3 * (1 - t / 1024) for t, _ in logged], atol=1e-12)
    assert json.loads((out / "config.json").read_text())["lr_schedule"] == "linear"
    model = load_sb3_policy(out / "model.zip").model
    assert model.lr_schedule(0.25) == pytest.approx(2.5e-4)
    assert model.policy.optimizer.param_groups[0]["lr"] == 0.0  # the last update's: 1 - 1024 / 1024

    assert main(["train", "--resume", str(out), "--timesteps", "1024", "--no-progress-bar", "--verbose", "0"]) == 0
    resumed = [(t, lr) for t, lr in rates(out) if t >= 1024]
    assert [t for t, _ in resumed] == [1280, 1536, 1792]
    np.testing.assert_allclose([lr for _, lr in resumed], [1e-3 * (1 - t / 2048) for t, _ in resumed], atol=1e-12)

    constant = tmp_path / "constant"
    assert main(["train", "--scenario", "hover", "--timesteps", "768", "--learning-rate", "1e-3", "--eval-freq", "0",
                 "--checkpoint-freq", "0", "--out", str(constant), *TINY]) == 0
    assert [lr for _, lr in rates(constant)] == [1e-3, 1e-3]


@pytest.mark.slow
def test_training_evaluations_do_not_change_what_is_learnt(tmp_path):
    """--eval-freq only watches: a run with evaluations trains the same weights as one without (the evaluation
    env and its seeds draw nothing from the training streams), so a recipe's time can be measured without them."""
    import zipfile

    weights = []
    for freq in ("0", "256"):
        out = tmp_path / f"eval{freq}"
        assert main(["train", "--scenario", "hover,gust", "--vehicle", "realistic", "--randomize", "robust",
                     "--error-integral", "--integral-zone", "0.2", "--timesteps", "768", "--eval-freq", freq,
                     "--n-eval-episodes", "2", "--checkpoint-freq", "0", "--out", str(out), *TINY]) == 0
        with zipfile.ZipFile(out / "model.zip") as z:
            weights.append(z.read("policy.pth"))
    assert (tmp_path / "eval256" / "evaluations.npz").is_file()
    assert not (tmp_path / "eval0" / "evaluations.npz").exists()
    assert weights[0] == weights[1]
