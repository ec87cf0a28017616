"""Record the ideal vehicle's trajectories, to hold every later change of the simulator to them.

Generated once, at commit f68c01d (before motor dynamics, delay, sensor noise, wind moments and
per-vehicle parameters existed), with ``python tests/data/make_ideal_reference.py``;
``tests/test_vehicle.py::test_ideal_preset_equals_recorded_trajectories`` replays the same
episodes on today's code and compares. Rerunning this script on later code only re-records.

Per scenario: 3 seeded episodes flown by the PID baseline and 3 by seeded random actions (which
saturate the motors and crash), batched in one vector env; every 25th state and reward is stored.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.pid import PIDHoverPolicy
from quadhover_env import SCENARIOS
from quadhover_env.vector_env import QuadHoverVectorEnv

STRIDE = 25
SEEDS = [3, 4, 5]
OUT = Path(__file__).with_name("ideal_reference.npz")


def record(scenario: str, mode: str) -> tuple[np.ndarray, np.ndarray]:
    env = QuadHoverVectorEnv(len(SEEDS), scenario)
    obs, _ = env.reset(seed=SEEDS)
    policy = PIDHoverPolicy()
    rng = np.random.default_rng(12345)
    state, states, rewards = None, [env.sim.state.copy()], []
    for k in range(env.max_episode_steps):
        if mode == "pid":
            action, state = policy.predict(obs, state=state, episode_start=np.full(len(SEEDS), k == 0))
        else:
            action = rng.uniform(-1.0, 1.0, size=(len(SEEDS), 4))
        obs, reward, _, _, _ = env.step(action)
        if (k + 1) % STRIDE == 0:
            states.append(env.sim.state.copy())
            rewards.append(reward.copy())
    return np.stack(states, axis=1), np.stack(rewards, axis=1)


def main() -> None:
    data = {}
    for name in SCENARIOS:
        for mode in ("pid", "random"):
            data[f"{name}/{mode}/states"], data[f"{name}/{mode}/rewards"] = record(name, mode)
    np.savez_compressed(OUT, stride=STRIDE, seeds=np.array(SEEDS), **data)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1024:.0f} kB)")


if __name__ == "__main__":
    main()
