"""What torch's thread count costs an outside client: SB3 PPO on QuadHover-v0, default threads vs 1.

    python benchmarks/bench_torch_threads.py                      # PPO, SB3 defaults, 1 env
    python benchmarks/bench_torch_threads.py --algo sac --steps 1000

The client is what CleanRL, rl-zoo3 or a plain SB3 script builds: ``DummyVecEnv`` over
``gym.make("QuadHover-v0")`` and the algorithm's SB3 defaults (PPO: n_steps 2048, batch 64,
10 epochs, 64x64 MLP). One model is trained in alternating windows of ``--steps`` env steps, one
window with torch's default intra-op thread count (``torch.get_num_threads()`` at start-up: the
number of cores) and one with ``torch.set_num_threads(1)``, ``--windows`` times each; the table gives
the best window of each and their ratio. Alternating in one process keeps the comparison fair when
the machine is shared (the load changes under both settings alike); the first window (numba
compile, torch warm-up) is not timed.
"""

from __future__ import annotations

import argparse
import os
import time

import gymnasium as gym
import torch

import quadhover_env  # noqa: F401  (registers QuadHover-v0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--algo", choices=("ppo", "sac"), default="ppo")
    p.add_argument("--steps", type=int, default=2048, help="env steps per timed window")
    p.add_argument("--windows", type=int, default=3, help="timed windows per thread setting")
    a = p.parse_args()

    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.vec_env import DummyVecEnv

    default_threads = torch.get_num_threads()
    env = DummyVecEnv([lambda: gym.make("QuadHover-v0")])
    model = (PPO if a.algo == "ppo" else SAC)("MlpPolicy", env, seed=0, device="cpu",
                                             **({} if a.algo == "ppo" else {"learning_starts": 0}))
    settings = {f"default ({default_threads})": default_threads, "1": 1}
    best = dict.fromkeys(settings, 0.0)
    model.learn(a.steps, reset_num_timesteps=False)  # warm-up, not timed
    for _ in range(a.windows):
        for name, threads in settings.items():
            torch.set_num_threads(threads)
            t0 = time.perf_counter()
            model.learn(a.steps, reset_num_timesteps=False)
            best[name] = max(best[name], a.steps / (time.perf_counter() - t0))
    ref = best["1"]
    print(f"{a.algo.upper()} (SB3 defaults, 1 env), {a.steps} steps x {a.windows} windows each, "
          f"{os.cpu_count()} cores, OMP_NUM_THREADS={os.environ.get('OMP_NUM_THREADS', 'unset')}\n")
    print("| torch threads | env-steps/s (best window) | slowdown vs 1 thread |")
    print("|---|---|---|")
    for name, sps in best.items():
        print(f"| {name} | {sps:.0f} | {ref / sps:.2f}x |")


if __name__ == "__main__":
    main()
