"""agents/hyperparams/*.yml and agents/experiments/zoo.py against rl-baselines3-zoo.

The key checks need only SB3 and PyYAML; the rest run rl-zoo3 itself (skipped if it is not installed):
tiny trainings from the shipped files, ``record_video`` through ``python -m agents.experiments.zoo`` and ``score``.
"""

from __future__ import annotations

import inspect
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch.nn as nn
import yaml
from stable_baselines3 import PPO, SAC, TD3
from stable_baselines3.common.vec_env import VecNormalize

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from agents.experiments import zoo
from quadhover_env.options import policy_options

ROOT = Path(__file__).resolve().parents[3]
HYPERPARAMS = ROOT / "agents" / "hyperparams"
ENV_ID = "QuadHover-v0"
ALGOS = {"ppo": PPO, "sac": SAC, "td3": TD3}

ZOO_ONLY_KEYS = {"n_envs", "n_timesteps", "normalize", "monitor_kwargs", "env_kwargs", "frame_stack",
                 "env_wrapper", "vec_env_wrapper", "callback", "noise_type", "noise_std"}
"""Keys rl-zoo3's ExperimentManager consumes itself; every other key goes to the algorithm's constructor."""

CHILD_ENV = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": os.pathsep.join(
    [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}


def load_hyperparams(path: Path) -> dict:
    with open(path) as f:
        return yaml.load(f, Loader=yaml.UnsafeLoader)[ENV_ID]  # rl-zoo's loader (``!!float 1e6``)


def config_errors(algo: str, hp: dict) -> list[str]:
    """What rl-zoo3 would reject or crash on: keys the algorithm, its policy or VecNormalize do not take."""
    cls = ALGOS[algo]
    errors = [f"{algo}: unknown key {k!r}" for k in hp
              if k not in ZOO_ONLY_KEYS and k not in inspect.signature(cls.__init__).parameters]
    if isinstance(hp.get("normalize"), str):
        normalize = eval(hp["normalize"])  # rl-zoo evaluates these strings the same way
        errors += [f"normalize: unknown key {k!r}" for k in normalize
                   if k not in inspect.signature(VecNormalize.__init__).parameters]
    if "policy_kwargs" in hp:
        policy_kwargs = eval(hp["policy_kwargs"], {"nn": nn, "dict": dict})
        policy_cls = cls.policy_aliases[hp["policy"]]
        errors += [f"policy_kwargs: unknown key {k!r}" for k in policy_kwargs
                   if k not in inspect.signature(policy_cls.__init__).parameters]
    if hp.get("noise_type") is not None and algo not in ("sac", "td3"):
        errors.append(f"{algo}: noise_type is for off-policy algorithms")
    return errors


@pytest.mark.parametrize("algo", ALGOS)
def test_shipped_file_has_only_keys_its_algorithm_accepts(algo):
    hp = load_hyperparams(HYPERPARAMS / f"{algo}.yml")
    assert hp["policy"] == "MlpPolicy" and hp["n_timesteps"] > 0
    assert config_errors(algo, hp) == []


def test_key_check_rejects_the_ppo_file_used_for_sac():
    # what rl-zoo3 crashed on before sac.yml existed: SAC.__init__() got an unexpected keyword 'n_epochs'
    errors = config_errors("sac", load_hyperparams(HYPERPARAMS / "ppo.yml"))
    assert "sac: unknown key 'n_epochs'" in errors
    assert "sac: unknown key 'gae_lambda'" in errors
    bad = {**load_hyperparams(HYPERPARAMS / "td3.yml"), "policy_kwargs": "dict(net_arch=[8], log_std_inti=-1)"}
    assert config_errors("td3", bad) == ["policy_kwargs: unknown key 'log_std_inti'"]


def test_unknown_script_is_a_one_line_error(capsys):
    assert zoo.main(["trian"]) == zoo.EXIT_USAGE
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown script 'trian'" in err and "record_video" in err


# ------------------------------------------------------------------ rl-zoo3 itself (optional dependency)

needs_zoo = pytest.mark.skipif(not zoo.has_rl_zoo3(), reason="rl-zoo3 is not installed (pip install rl_zoo3)")

TINY = {  # env steps and overrides that make every algorithm do some gradient steps quickly
    "ppo": ["-n", "512", "-params", "n_envs:2", "n_steps:128", "batch_size:128", "n_epochs:2"],
    "sac": ["-n", "400", "-params", "n_envs:2", "learning_starts:200", "batch_size:32"],
    "td3": ["-n", "400", "-params", "n_envs:2", "learning_starts:200", "batch_size:32"],
}


def run_zoo(*args, timeout=900):
    return subprocess.run([sys.executable, "-m", "agents.experiments.zoo", *args], capture_output=True, text=True,
                          timeout=timeout, env=CHILD_ENV, cwd=ROOT)


PROBE_THREADS = """
import gymnasium as gym, numpy as np, torch
env = gym.make("QuadHover-v0")
env.reset(seed=0)
env.step(np.zeros(4, np.float32))
print("torch threads", torch.get_num_threads())
"""


@pytest.mark.slow
@needs_zoo
def test_zoo_scripts_keep_torch_at_omp_num_threads_after_the_env_starts_numba(tmp_path):
    # numba's OpenMP layer, started by the env, set the process's OpenMP thread count to
    # NUMBA_NUM_THREADS, and torch took it: OMP_NUM_THREADS=1 became 2 torch threads inside rl-zoo
    # (SAC's gradient steps 25-70x slower with the other core busy)
    (tmp_path / "probe_threads.py").write_text(PROBE_THREADS)
    child = ("from agents.experiments import zoo\n"
             "zoo.ZOO_SCRIPTS['probe'] = 'probe_threads'\n"
             "zoo.run_zoo_script('probe', [])\n")
    env = {**CHILD_ENV, "NUMBA_NUM_THREADS": "2",
           "PYTHONPATH": os.pathsep.join([str(tmp_path), CHILD_ENV["PYTHONPATH"]])}
    out = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=300, env=env,
                         cwd=ROOT)
    assert out.returncode == 0, out.stderr
    assert "torch threads 1" in out.stdout


@pytest.fixture(scope="module")
def trained(tmp_path_factory):
    """One tiny rl-zoo3 training per shipped file (through agents.experiments.zoo, no --gym-packages): algo -> log
    folder."""
    procs = {}
    for algo in ALGOS:  # concurrently: most of each run is start-up (imports), not training
        log = tmp_path_factory.mktemp(f"zoo_{algo}")
        cmd = [sys.executable, "-m", "agents.experiments.zoo", "train", "--algo", algo, "--env", ENV_ID, "-conf",
               str(HYPERPARAMS / f"{algo}.yml"), "--log-folder", str(log), "--eval-freq", "-1", "--seed", "1",
               *TINY[algo]]
        procs[algo] = log, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                            env=CHILD_ENV, cwd=ROOT)
    out = {}
    for algo, (log, proc) in procs.items():
        stdout, stderr = proc.communicate(timeout=900)
        out[algo] = log, subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    return out


@pytest.mark.slow
@needs_zoo
@pytest.mark.parametrize("algo", ALGOS)
def test_rl_zoo3_trains_from_the_shipped_file(trained, algo):
    log, r = trained[algo]
    assert r.returncode == 0, r.stderr[-2000:]
    run = zoo.find_run(log, algo)
    model = ALGOS[algo].load(run / f"{ENV_ID}.zip", device="cpu")
    n = int(TINY[algo][1])
    assert n <= model.num_timesteps < n + 256  # the -n budget, rounded up to whole rollouts
    assert model._n_updates > 0
    saved = yaml.load((run / ENV_ID / "config.yml").read_text(), Loader=yaml.UnsafeLoader)
    shipped = load_hyperparams(HYPERPARAMS / f"{algo}.yml")
    overridden = {kv.split(":")[0] for kv in TINY[algo][3:]}
    for key, value in dict(saved).items():  # the run used the shipped values except the tiny overrides
        if key in shipped and key not in overridden | {"n_timesteps"}:
            assert value == shipped[key], key
    assert (run / ENV_ID / "vecnormalize.pkl").is_file()  # normalize: the statistics were saved


@pytest.mark.slow
@needs_zoo
def test_record_video_needs_the_entry_point_and_writes_a_video_of_the_episode(trained, tmp_path):
    import gymnasium as gym
    import imageio_ffmpeg

    log, r = trained["ppo"]
    assert r.returncode == 0, r.stderr[-2000:]
    args = ["--algo", "ppo", "--env", ENV_ID, "-f", str(log), "-n", "20", "-o", str(tmp_path)]
    direct = subprocess.run([sys.executable, "-m", "rl_zoo3.record_video", *args], capture_output=True,
                            text=True, timeout=900, env=CHILD_ENV, cwd=tmp_path)
    assert direct.returncode != 0 and "QuadHover" in direct.stderr  # rl-zoo3 alone cannot find the env

    r = run_zoo("record_video", *args)
    assert r.returncode == 0, r.stderr[-2000:]
    (video,) = tmp_path.glob("*.mp4")
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(video))
    fps = gym.make(ENV_ID).metadata["render_fps"]
    assert 20 <= frames <= 21  # VecVideoRecorder keeps the reset frame and -n steps' frames
    assert seconds == pytest.approx(frames / fps, abs=1.5 / fps)


@pytest.mark.slow
@needs_zoo
def test_score_flies_the_trained_agent_and_an_untrained_one(trained):
    from agents.training.evaluate import evaluate_policy
    from agents.training.policies import NormalizedSB3Policy
    from quadhover_env.scoring import summarize

    log, r = trained["td3"]
    assert r.returncode == 0, r.stderr[-2000:]
    run = zoo.find_run(log, "td3")
    policy = zoo.load_zoo_policy(run, "td3")
    obs = np.array([[0, 0, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0]], np.float32)
    normalized = policy.normalizer.normalize_obs(obs)
    assert not np.allclose(normalized, obs)  # the run's VecNormalize statistics are applied
    np.testing.assert_allclose(policy.predict(obs)[0], policy.model.predict(normalized, deterministic=True)[0])

    import shutil

    from agents.training.errors import UserError

    shutil.copy(run / f"{ENV_ID}.zip", run / "rl_model_400_steps.zip")  # rl-zoo3 checkpoints hold no statistics
    with pytest.raises(UserError, match="no observation statistics for rl_model_400_steps.zip"):
        zoo.load_zoo_policy(run, "td3", checkpoint=400)

    summary = zoo.score_run("td3", log, "hover", episodes=1)
    _, direct = evaluate_policy(NormalizedSB3Policy(policy.model, policy.normalizer), "hover", [0])
    assert json.dumps(summary) == json.dumps(summarize(direct))  # NaN-safe equality
    untrained = zoo.score_run("td3", log, "hover", episodes=1, untrained=True)
    assert untrained["iae"]["mean"] != summary["iae"]["mean"]


@pytest.mark.slow
@needs_zoo
def test_score_holds_the_action_of_a_frame_skip_run(trained):
    """ppo.yml trains at frame_skip 2 (its env_kwargs): the scored policy holds each action 2 periods,
    and flies as the model does on the frame_skip=2 env."""
    from quadhover_env import QuadHoverVectorEnv
    from quadhover_env.rollout import rollout

    log, r = trained["ppo"]
    assert r.returncode == 0, r.stderr[-2000:]
    policy = zoo.load_zoo_policy(zoo.find_run(log, "ppo"), "ppo")
    assert policy_options(policy) == {"action_history": 0, "error_integral": False, "integral_zone": 0.0,
                                      "frame_skip": 2}
    traj = rollout(policy, "tilted", [0], max_steps=40)
    env = QuadHoverVectorEnv(1, "tilted", frame_skip=2, max_episode_steps=20)
    obs, _ = env.reset(seed=0)
    for k in range(min(20, traj.length[0] // 2)):
        act, _ = policy.model.predict(policy.normalizer.normalize_obs(obs), deterministic=True)
        obs, _, term, _, _ = env.step(act)
        if term[0]:
            break
        assert np.array_equal(traj.states[0, 2 * (k + 1)], env.sim.state[0]), k
