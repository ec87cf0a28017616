"""SB3 PPO training throughput: the batched adapter vs DummyVecEnv over single envs, in one run.

    python benchmarks/bench_train.py                  # the training defaults (n_envs 20), scenario 'all'
    python benchmarks/bench_train.py --n-envs 512 --n-steps 128 --batch-size 2048 --n-epochs 2

Every row runs the same PPO (the ``quadhover train`` defaults unless overridden: n_steps, batch
size, epochs, network), the same VecMonitor + VecNormalize stack, the same n_envs, the same
scenarios in the same env order and the same torch threads:

* ``DummyVecEnv([lambda: gym.make("QuadHover-v0", scenario=s), ...])``: one Python ``step`` per env;
* ``QuadHoverSB3VecEnv`` (:mod:`agents.vec_adapter`): one ``QuadHoverVectorEnv`` call per scenario per step;
* ``ideal VecEnv``: a VecEnv whose ``step`` costs nothing (it returns preallocated arrays and empty
  infos). Its row is what PPO itself costs, so ``ideal / Dummy`` is the largest speed-up *any*
  environment could give at these hyperparameters.

PPO's time splits into rollout collection (env steps + one policy forward per vector step + SB3's
bookkeeping) and the gradient phase (``n_epochs`` passes over the rollout), which is the same work
on every row. The table gives env-steps/s for the whole of ``learn``, for the rollout phase alone,
and for ``VecEnv.step`` alone (no policy), and the speed-ups over DummyVecEnv. Prints a Markdown
table. The first rollout of each row (numba compile, torch warm-up) is not timed.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import gymnasium as gym
import numpy as np
import torch

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from agents.config import TrainConfig
from agents.vec_adapter import QuadHoverSB3VecEnv


def make_ideal(n_envs: int, observation_space, action_space):
    """A VecEnv whose step costs nothing: the PPO-only upper bound on throughput."""
    from stable_baselines3.common.vec_env.base_vec_env import VecEnv

    class IdealVecEnv(VecEnv):
        def __init__(self):
            super().__init__(n_envs, observation_space, action_space)
            self._obs = np.zeros((n_envs, *observation_space.shape), dtype=np.float32)
            self._rewards = np.zeros(n_envs, dtype=np.float32)
            self._dones = np.zeros(n_envs, dtype=bool)
            self._infos = [{} for _ in range(n_envs)]

        def reset(self):
            return self._obs.copy()

        def step_async(self, actions):
            pass

        def step_wait(self):
            return self._obs.copy(), self._rewards.copy(), self._dones.copy(), self._infos

        def close(self):
            pass

        def get_attr(self, attr_name, indices=None):
            return [None] * n_envs

        def set_attr(self, attr_name, value, indices=None):
            pass

        def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
            return [None] * n_envs

        def env_is_wrapped(self, wrapper_class, indices=None):
            return [False] * n_envs

    return IdealVecEnv()


def make_base(kind: str, scenario: str, n_envs: int):
    from stable_baselines3.common.vec_env import DummyVecEnv

    adapter = QuadHoverSB3VecEnv(scenario, n_envs)
    if kind == "adapter":
        return adapter
    if kind == "ideal":
        return make_ideal(n_envs, adapter.observation_space, adapter.action_space)
    scenarios = [adapter.scenarios[k] for k, sl in enumerate(adapter.slices) for _ in range(sl.stop - sl.start)]
    return DummyVecEnv([lambda s=s: gym.make("QuadHover-v0", scenario=s) for s in scenarios])


def measure(kind: str, scenario: str, n_envs: int, rollouts: int, cfg: TrainConfig) -> dict[str, float]:
    """env-steps/s of PPO.learn over ``rollouts`` rollouts, total and rollout phase only."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    from agents.train import algo_kwargs, policy_kwargs

    env = VecNormalize(VecMonitor(make_base(kind, scenario, n_envs)), gamma=cfg.gamma, norm_reward=cfg.norm_reward)
    model = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs=policy_kwargs(cfg), **algo_kwargs(cfg))
    model.set_logger(Logger(None, []))  # no log files (SB3's default makes an SB3-<time> folder in /tmp)
    per_rollout = cfg.n_steps * n_envs
    model.learn(per_rollout)  # warm-up
    gradient_time = 0.0
    train = model.train

    def timed_train() -> None:
        nonlocal gradient_time
        t0 = time.perf_counter()
        train()
        gradient_time += time.perf_counter() - t0

    model.train = timed_train
    t0 = time.perf_counter()
    model.learn(rollouts * per_rollout, reset_num_timesteps=False)
    total = time.perf_counter() - t0
    steps = rollouts * per_rollout
    env.close()
    return {"total": steps / total, "rollout": steps / (total - gradient_time), "gradient_share": gradient_time / total}


def step_only(kind: str, scenario: str, n_envs: int, seconds: float = 1.0) -> float:
    """env-steps/s of ``VecEnv.step`` alone (VecMonitor + VecNormalize included), actions near hover."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize

    env = VecNormalize(VecMonitor(make_base(kind, scenario, n_envs)))
    env.seed(0)
    env.reset()
    rng = np.random.default_rng(0)
    actions = [np.clip(-0.05 + 0.05 * rng.standard_normal((n_envs, 4)), -1, 1).astype(np.float32) for _ in range(50)]
    steps, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for a in actions:
            env.step(a)
        steps += len(actions) * n_envs
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


KINDS = {"dummy": "DummyVecEnv(gym.make)", "adapter": "QuadHoverSB3VecEnv", "ideal": "ideal VecEnv (free step)"}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--n-envs", type=int, nargs="+", default=[TrainConfig.n_envs], help="env counts to measure")
    parser.add_argument("--n-steps", type=int, default=TrainConfig.n_steps, help="PPO rollout length per env")
    parser.add_argument("--batch-size", type=int, default=TrainConfig.batch_size, help="PPO minibatch size")
    parser.add_argument("--n-epochs", type=int, default=TrainConfig.n_epochs, help="PPO epochs per rollout")
    parser.add_argument("--scenario", default="all", help="scenario(s), as for quadhover train")
    parser.add_argument("--rollouts", type=int, default=4, help="timed PPO rollouts (+ updates) per measurement")
    parser.add_argument("--threads", type=int, default=TrainConfig.torch_threads, help="torch threads")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    cfg = dataclasses.replace(TrainConfig(), n_steps=args.n_steps, batch_size=args.batch_size, n_epochs=args.n_epochs)
    print(f"PPO n_steps={cfg.n_steps} batch_size={cfg.batch_size} n_epochs={cfg.n_epochs} net={list(cfg.net_arch)}, "
          f"scenario `{args.scenario}`, torch threads {args.threads}\n")
    print("| vec env | n_envs | PPO learn | rollout phase | gradient share | VecEnv.step only "
          "| speed-up: learn / rollout / step |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for n in args.n_envs:
        rows = {kind: measure(kind, args.scenario, n, args.rollouts, cfg) for kind in KINDS}
        for kind in rows:
            rows[kind]["step"] = step_only(kind, args.scenario, n)
        d = rows["dummy"]
        for kind, row in rows.items():
            speedup = ("1 / 1 / 1" if kind == "dummy" else f"{row['total'] / d['total']:.1f} / "
                       f"{row['rollout'] / d['rollout']:.1f} / {row['step'] / d['step']:.1f}")
            print(f"| {KINDS[kind]} | {n} | {row['total']:,.0f} | {row['rollout']:,.0f} | {row['gradient_share']:.0%} "
                  f"| {row['step']:,.0f} | {speedup} |")
    print("\nAll columns but the share and the speed-ups are env-steps/s.")


if __name__ == "__main__":
    np.set_printoptions(precision=3)
    main()
