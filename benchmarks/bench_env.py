"""Environment throughput, measured against references in the same process.

    python benchmarks/bench_env.py            # single env vs CartPole-v1, vector env at N = 1 .. 4096
    python benchmarks/bench_env.py --numpy    # also the pure-numpy RK4 step (why the kernel is compiled)
    python benchmarks/bench_env.py --vehicles # N = 4096: ideal vs realistic vehicles, and the pre-realism kernel

``--vehicles`` times, at N = 4096 on gust and turbulence, the vector env with the ideal vehicle, the
``realistic`` one and ``realistic`` + domain randomisation (every realism stage on), on numba's
threads (the default at this N) and serial (``num_threads=1``), and the serial simulator step against
``benchmarks/reference_kernel_v0.py`` (the serial, ideal-only kernel of commit f68c01d) in the same
process, so "the ideal preset is no slower than before" is a ratio.

Prints a Markdown table. The single-env figure that matters is the ratio to CartPole-v1 (both
through ``gym.make``, random actions sampled the same way), because this machine's speed varies.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from quadhover_env.dynamics import rk4_step
from quadhover_env.params import QuadParams


def steps_per_second(env_id: str, seconds: float, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(1000)]
    if env_id.startswith("QuadHover"):
        actions = [np.clip(a * 0.05 - 0.05, -1, 1).astype(np.float32) for a in actions]  # near hover: long episodes
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for a in actions:
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        n += len(actions)
    return n / (time.perf_counter() - start)


def vector_steps_per_second(num_envs: int, seconds: float, scenario: str, repeats: int = 5, **env_kwargs) -> float:
    """Best of ``repeats`` windows of ``seconds / repeats``: this machine's speed varies by +-30 % from
    second to second (a shared VM), and the best window is the env's own cost.

    Every copy flies its own hover command (the open-loop analogue of a hovering policy), so episodes
    end as they would under a good policy, not because a constant command suits one vehicle only.
    """
    rate, _ = _vector_rate(num_envs, seconds, scenario, repeats, **env_kwargs)
    return rate


def _vector_rate(num_envs, seconds, scenario, repeats, **env_kwargs):
    env = gym.make_vec("QuadHover-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", scenario=scenario,
                       **env_kwargs)
    env.reset(seed=0)
    hover = env.unwrapped.sim.hover_action if hasattr(env, "unwrapped") else env.sim.hover_action
    action = np.empty((num_envs, 4), dtype=np.float32)
    np.copyto(action, hover[:, None])
    env.step(action)  # compile / warm up
    best, resets, steps = 0.0, 0, 0
    for _ in range(repeats):
        n, start = 0, time.perf_counter()
        while time.perf_counter() - start < seconds / repeats:
            for _ in range(20):
                np.copyto(action, hover[:, None])
                _, _, terminated, truncated, _ = env.step(action)
                resets += int(np.count_nonzero(terminated | truncated))
            n += 20 * num_envs
        steps += n
        best = max(best, n / (time.perf_counter() - start))
    return best, resets / steps


def numpy_rk4_steps_per_second(num_envs: int, seconds: float) -> float:
    params = QuadParams()
    state = np.zeros((num_envs, 12))
    state[:, 2] = -1.0
    omega = np.full((num_envs, 4), params.hover_omega)
    wind = np.zeros((num_envs, 3))
    n, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        state = rk4_step(state, omega, params, 0.01, wind=wind)
        n += num_envs
    return n / (time.perf_counter() - start)


def kernel_seconds_per_step(num_envs: int, seconds: float, scenario: str, repeats: int = 6) -> tuple[float, float]:
    """Wall time of one simulator step (wind + kernel), ideal vehicle: (v0 reference, today's kernel).

    The two alternate, window by window, and each keeps its best window, so machine noise hits both alike.
    """
    import reference_kernel_v0 as ref
    from quadhover_env.scenarios import SCENARIOS
    from quadhover_env.simulator import HoverSimulator

    def simulator():
        sim = HoverSimulator(num_envs, SCENARIOS[scenario], num_threads=1)  # the v0 kernel was serial
        sim.reset(np.arange(num_envs), [np.random.default_rng(i) for i in range(num_envs)])
        return sim

    action = np.full((num_envs, 4), -0.049)
    old, new = simulator(), simulator()
    prm = QuadParams().as_array()[:12].copy()

    def step_old():
        old.wind[:] = old._wind_process.velocity(old.steps * old.dt)
        ref.step(old.state, action, old.wind, old.target, prm, old.dt, 1, float(old.hover_action[0]), old.obs,
                 old.reward, old.code, old.rotor_speeds)
        old.steps += 1

    def step_new():
        new.step(action)

    best = {step_old: np.inf, step_new: np.inf}
    for f in best:
        f()  # compile
    for _ in range(repeats):
        for f in best:
            n, start = 0, time.perf_counter()
            while time.perf_counter() - start < seconds / (2 * repeats):
                for _ in range(20):
                    f()
                n += 20
            best[f] = min(best[f], (time.perf_counter() - start) / n)
    return best[step_old], best[step_new]


def vehicles_table(seconds: float) -> None:
    n = 4096
    print(f"| N = {n} | scenario | env-steps/s (best of 5) | vs ideal | episode ends per 1000 steps |")
    print("|---|---|---:|---:|---:|")
    for scenario in ("gust", "turbulence"):
        ideal, ends = _vector_rate(n, seconds, scenario, 5)
        print(f"| ideal vehicle | {scenario} | {ideal:,.0f} | 1.00 | {1000 * ends:.2f} |")
        for label, kw in (("ideal vehicle, serial (num_threads=1)", dict(num_threads=1)),
                          ("realistic", dict(vehicle="realistic")),
                          ("realistic + randomize realistic", dict(vehicle="realistic", randomize="realistic")),
                          ("realistic + randomize realistic, serial (num_threads=1)",
                           dict(vehicle="realistic", randomize="realistic", num_threads=1))):
            v, ends = _vector_rate(n, seconds, scenario, 5, **kw)
            print(f"| {label} | {scenario} | {v:,.0f} | {v / ideal:.2f} | {1000 * ends:.2f} |")
    print()
    print("| N = 4096, ideal vehicle, serial simulator step (wind + kernel) | scenario | ms per step | today / v0 |")
    print("|---|---|---:|---:|")
    for scenario in ("gust", "turbulence"):
        ref, now = kernel_seconds_per_step(n, 2 * seconds, scenario)
        print(f"| v0 kernel (f68c01d) | {scenario} | {ref * 1e3:.3f} | |")
        print(f"| today's kernel | {scenario} | {now * 1e3:.3f} | {now / ref:.2f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--seconds", type=float, default=3.0, help="time per measurement")
    parser.add_argument("--scenario", default="turbulence", help="scenario for the QuadHover rows (wind included)")
    parser.add_argument("--numpy", action="store_true", help="also time the pure-numpy RK4 step")
    parser.add_argument("--vehicles", action="store_true", help="only the ideal-vs-realistic and v0-kernel tables")
    args = parser.parse_args()
    if args.vehicles:
        vehicles_table(args.seconds)
        return

    steps_per_second("QuadHover-v0", 0.5, scenario=args.scenario)  # compile the kernel first
    cart = steps_per_second("CartPole-v1", args.seconds)
    quad = steps_per_second("QuadHover-v0", args.seconds, scenario=args.scenario)
    print(f"| env (scenario `{args.scenario}`) | env-steps/s | ratio |")
    print("|---|---:|---:|")
    print(f"| CartPole-v1, gym.make | {cart:,.0f} | 1.00 |")
    print(f"| QuadHover-v0, gym.make | {quad:,.0f} | {quad / cart:.2f} x CartPole |")
    for n in (1, 64, 1024, 4096):
        v = vector_steps_per_second(n, args.seconds, args.scenario)
        print(f"| QuadHoverVectorEnv N={n} | {v:,.0f} | {v / cart:.1f} x CartPole |")
    if args.numpy:
        for n in (1, 4096):
            v = numpy_rk4_steps_per_second(n, args.seconds)
            print(f"| numpy RK4 physics only, N={n} | {v:,.0f} | {v / cart:.2f} x CartPole |")


if __name__ == "__main__":
    main()
