"""Record the ideal vehicle's trajectories, to hold every later change of the simulator to them.

Generated once, at commit f68c01d (before motor dynamics, delay, sensor noise, wind moments and
per-vehicle parameters existed), with ``python tests/data/make_ideal_reference.py``;
``tests/quadhover_env/test_vehicle.py::test_ideal_preset_equals_recorded_trajectories`` replays the same
episodes on today's code and compares. Rerunning this script on later code only re-records.

Per scenario: 3 seeded episodes flown by the PID baseline and 3 by seeded random actions (which
saturate the motors and crash), batched in one vector env; every 25th state and reward is stored.
The PID is :class:`RecordedPID`, the baseline as it was at f68c01d (frozen here: the shipped PID
has since gained an always-on integrator, and the recording must not move with it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from baselines.mixer import mix_to_action
from quadhover_env.scenarios import SCORED_SCENARIOS
from quadhover_env.params import QuadParams
from quadhover_env.scenarios import DT
from quadhover_env.spaces import O
from quadhover_env.vector_env import QuadHoverVectorEnv

STRIDE = 25
SEEDS = [3, 4, 5]
OUT = Path(__file__).with_name("ideal_reference.npz")


class RecordedPID:
    """baselines/pid.py's PIDHoverPolicy at f68c01d (bandwidth 4 rad/s), verbatim in its arithmetic."""

    def __init__(self, params: QuadParams = QuadParams(), w: float = 4.0):
        self.params = params
        self.kp, self.ki, self.kd = w**2, 0.1 * w**3, 2 * w

    def predict(self, obs, state=None, episode_start=None):
        batch = np.asarray(obs, dtype=np.float64)
        n = batch.shape[0]
        integral = np.zeros(n) if state is None else np.array(state, dtype=np.float64).reshape(n)
        if episode_start is not None:
            integral = np.where(np.asarray(episode_start, dtype=bool).reshape(n), 0.0, integral)
        prm = self.params
        error = batch[:, O.EZ]
        climb = -batch[:, O.VZ]
        near = np.abs(error) < 0.02
        integral = np.where(near, np.clip(integral + error * DT, -2.0, 2.0), integral)
        a_cmd = self.kp * error + self.ki * integral - self.kd * climb
        tilt = np.clip(np.cos(batch[:, O.PHI]) * np.cos(batch[:, O.THETA]), 0.5, 1.0)
        thrust = np.maximum(prm.m * (prm.g + a_cmd) / tilt, 0.0)
        collective = np.sqrt(thrust / (4 * prm.b)) - prm.hover_omega
        wp = 1.0
        ax = -wp**2 * batch[:, O.EX] - 2 * wp * batch[:, O.VX]
        ay = -wp**2 * batch[:, O.EY] - 2 * wp * batch[:, O.VY]
        c, s = np.cos(batch[:, O.PSI]), np.sin(batch[:, O.PSI])
        theta_cmd = np.clip(-(ax * c + ay * s) / prm.g, -0.3, 0.3)
        phi_cmd = np.clip((-ax * s + ay * c) / prm.g, -0.3, 0.3)
        wa, wy = 8.0, 3.0
        tau_x = prm.Ix * (wa**2 * (phi_cmd - batch[:, O.PHI]) - 2 * wa * batch[:, O.P])
        tau_y = prm.Iy * (wa**2 * (theta_cmd - batch[:, O.THETA]) - 2 * wa * batch[:, O.Q])
        tau_z = prm.Iz * (-wy**2 * batch[:, O.PSI] - 2 * wy * batch[:, O.R])
        w_h = prm.hover_omega
        action = mix_to_action(
            collective, tau_x / (4 * prm.d * prm.b * w_h), tau_y / (4 * prm.d * prm.b * w_h),
            tau_z / (8 * prm.k * w_h), prm,
        ).astype(np.float32)
        return action, integral


def record(scenario: str, mode: str) -> tuple[np.ndarray, np.ndarray]:
    env = QuadHoverVectorEnv(len(SEEDS), scenario)
    obs, _ = env.reset(seed=SEEDS)
    policy = RecordedPID()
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
    for name in SCORED_SCENARIOS:
        for mode in ("pid", "random"):
            data[f"{name}/{mode}/states"], data[f"{name}/{mode}/rewards"] = record(name, mode)
    np.savez_compressed(OUT, stride=STRIDE, seeds=np.array(SEEDS), **data)
    print(f"wrote {OUT} ({OUT.stat().st_size / 1024:.0f} kB)")


if __name__ == "__main__":
    main()
