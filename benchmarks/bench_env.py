"""Environment throughput, measured against references in the same process.

    python benchmarks/bench_env.py            # single env vs CartPole-v1, vector env at N = 1 .. 4096
    python benchmarks/bench_env.py --numpy    # also the pure-numpy RK4 step (why the kernel is compiled)
    python benchmarks/bench_env.py --vehicles # N = 4096: realistic vs ideal vehicles; ideal vs the v1 and v0 kernels
    python benchmarks/bench_env.py --realism  # only the first table of --vehicles

``--vehicles`` times first, at N = 4096 in turbulence, the vector env with the ``realistic`` vehicle
(with and without domain randomisation) and the ``crazyflie`` against the ideal vehicle in the same
run, windows interleaved, serial (``num_threads=1``) and on numba's threads, at frame skip 1 and 2
(the cost of realism as a ratio). Then, at N = 4096 on gust and turbulence, the ideal vehicle, on
numba's threads (the default at this N) and serial, at frame skip 1 and (turbulence) 2, each
against the same env stepped by ``benchmarks/reference_kernel_v1.py`` (the kernel of commit
9ab6976, positional arrays), windows alternating in the same process after a check that both fly
the same numbers bit for bit (``--single``: the same A/B for the single env, us per step); then
the serial simulator step against
``benchmarks/reference_kernel_v0.py`` (the serial, ideal-only kernel of commit f68c01d), so "the
ideal preset is no slower than before" is a ratio.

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
from quadhover_env.vehicle import Vehicle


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
    import reference_kernel_v1
    from quadhover_env.options import EnvOptions
    from quadhover_env.simulator import HoverSimulator

    def simulator():
        sim = HoverSimulator(num_envs, EnvOptions(scenario=scenario), num_threads=1)  # the v0 kernel was serial
        sim.reset(np.arange(num_envs), [np.random.default_rng(i) for i in range(num_envs)])
        return sim

    action = np.full((num_envs, 4), -0.049)
    old, new = simulator(), simulator()
    prm = reference_kernel_v1.pack(Vehicle().as_array()[None])[0][0, :12].copy()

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


def _vector_env(num_envs, scenario, v1_kernel=False, **env_kwargs):
    env = gym.make_vec("QuadHover-v0", num_envs=num_envs, vectorization_mode="vector_entry_point", scenario=scenario,
                       **env_kwargs)
    if v1_kernel:
        import reference_kernel_v1

        reference_kernel_v1.V1Stepper(env.unwrapped.sim).install()
    env.reset(seed=0)
    return env


def ab_rates(num_envs, seconds, scenario, repeats=5, **env_kwargs):
    """Env-steps/s of the vector env stepped by the v1 reference kernel and by today's, each the best of
    ``repeats`` windows of ``seconds / (2 repeats)``, windows alternating; first both fly 50 steps and
    must agree bit for bit (observations, rewards, flags, states)."""
    envs = [_vector_env(num_envs, scenario, v1, **env_kwargs) for v1 in (True, False)]
    hover = envs[1].unwrapped.sim.hover_action
    action = np.empty((num_envs, 4), dtype=np.float32)
    for _ in range(50):  # compile / warm up, and the bit-for-bit check
        np.copyto(action, hover[:, None])
        old, new = envs[0].step(action), envs[1].step(action)
        for a, b in zip(old[:4], new[:4]):
            assert np.array_equal(a, b), "the v1 kernel and today's fly different numbers"
        assert np.array_equal(envs[0].unwrapped.sim.state, envs[1].unwrapped.sim.state)
    best = [0.0, 0.0]
    for _ in range(repeats):
        for k, env in enumerate(envs):
            sim = env.unwrapped.sim
            n, start = 0, time.perf_counter()
            while time.perf_counter() - start < seconds / (2 * repeats):
                for _ in range(20):
                    np.copyto(action, sim.hover_action[:, None])
                    env.step(action)
                n += 20 * num_envs
            best[k] = max(best[k], n / (time.perf_counter() - start))
    return best[0], best[1]


AB_CONFIGS = (
    ("ideal", dict()),
    ("ideal, serial (num_threads=1)", dict(num_threads=1)),
)
AB_FRAME_SKIP_2 = (
    ("ideal, frame_skip 2", dict(frame_skip=2)),
    ("ideal, frame_skip 2, serial", dict(frame_skip=2, num_threads=1)),
)
VEHICLE_CONFIGS = (
    ("ideal", dict()),
    ("realistic", dict(vehicle="realistic")),
    ("realistic + randomize realistic", dict(vehicle="realistic", randomize="realistic")),
    ("realistic + randomize wide", dict(vehicle="realistic", randomize="wide")),
    ("crazyflie", dict(vehicle="crazyflie")),
)
"""The realism rows: each against the ideal vehicle in the same run, windows interleaved (the v1 kernel
has none of the effects the realistic and crazyflie vehicles now fly, so it cannot be their reference)."""


def trim_actions(sim, rows=None) -> np.ndarray:
    """Each copy's trim command: the constant action whose rotor wrench is its weight and cancels its trim
    torque (what a hovering policy holds on average; the hover speed on every rotor without a trim torque)."""
    from quadhover_env.vehicle import P

    d = sim.description if rows is None else sim.description[rows]
    c = d[:, P.d] * np.where(d[:, P.layout] != 0, np.sqrt(0.5), 1.0)
    b, k = d[:, P.b], d[:, P.k]
    plus = d[:, P.layout] == 0
    # rows of A (T, tau_x, tau_y, tau_z) = A w^2, as quadhover_env.dynamics.mixer_matrix
    a = np.zeros((len(d), 4, 4))
    a[:, 0] = b[:, None]
    a[:, 1] = np.where(plus[:, None], [1.0, 0.0, -1.0, 0.0], [1.0, -1.0, -1.0, 1.0]) * (b * c)[:, None]
    a[:, 2] = np.where(plus[:, None], [0.0, -1.0, 0.0, 1.0], [-1.0, -1.0, 1.0, 1.0]) * (b * c)[:, None]
    a[:, 3] = np.array([1.0, -1.0, 1.0, -1.0]) * k[:, None]
    wrench = np.stack([d[:, P.m] * d[:, P.g], -d[:, P.trim_torque_x], -d[:, P.trim_torque_y], -d[:, P.trim_torque_z]],
                      axis=1)
    omega = np.sqrt(np.maximum(np.linalg.solve(a, wrench[..., None])[..., 0], 0.0))
    return np.clip(2.0 * omega / d[:, P.omega_max, None] - 1.0, -1.0, 1.0).astype(np.float32)


def interleaved_rates(num_envs, seconds, scenario, configs, repeats=8):
    """Env-steps/s of each env of ``configs`` ((label, kwargs), ...), each the best of ``repeats`` windows
    of ``seconds / (len(configs) repeats)``, the windows of the configurations alternating, and each env's
    resets per env-step. Every copy flies its trim command (:func:`trim_actions`): the open-loop analogue of a
    hovering policy, so episodes end as they would under a good policy, not because an untrimmed command tips
    a vehicle with a trim torque over. A copy that ends is trimmed again once it has reset (NEXT_STEP
    autoreset: on the step after its last, when its new vehicle is drawn), and the time counted is the time
    in ``env.step`` only: computing the trims is the policy's work, not the env's."""
    envs = [_vector_env(num_envs, scenario, **kw) for _, kw in configs]
    actions = [trim_actions(env.unwrapped.sim) for env in envs]
    for env, action in zip(envs, actions):  # compile / warm up
        for _ in range(5):
            env.step(action)
    best = [0.0] * len(envs)
    resets = [0] * len(envs)
    steps = [0] * len(envs)
    pending = [np.zeros(0, dtype=np.int64) for _ in envs]  # copies that ended on the last step: they reset next
    for _ in range(repeats):
        for k, env in enumerate(envs):
            sim, action = env.unwrapped.sim, actions[k]
            n, stepping, start = 0, 0.0, time.perf_counter()
            while time.perf_counter() - start < seconds / (len(envs) * repeats):
                for _ in range(10):
                    t0 = time.perf_counter()
                    _, _, terminated, truncated, _ = env.step(action)
                    stepping += time.perf_counter() - t0
                    if len(pending[k]):  # reset by this step: trim them for their new vehicles
                        action[pending[k]] = trim_actions(sim, pending[k])
                    pending[k] = np.flatnonzero(terminated | truncated)
                    resets[k] += len(pending[k])
                n += 10 * num_envs
            steps[k] += n
            best[k] = max(best[k], n / stepping)
    return best, [r / s for r, s in zip(resets, steps)]


def realism_table(seconds: float, rounds: int = 1) -> None:
    """The cost of realism: N = 4096, turbulence, every vehicle against the ideal one in the same run."""
    n = 4096
    print(f"| N = {n}, turbulence | threads | frame skip | env-steps/s | vs ideal (same run, interleaved) | resets per "
          "1000 env-steps |")
    print("|---|---|---:|---:|---:|---:|")
    for threads, kw_threads in (("serial", dict(num_threads=1)), ("numba's", dict())):
        for skip in (1, 2):
            configs = [(label, {**kw, **kw_threads, "frame_skip": skip}) for label, kw in VEHICLE_CONFIGS]
            rates = [0.0] * len(configs)
            for _ in range(rounds):
                new, resets = interleaved_rates(n, seconds * len(configs), "turbulence", configs)
                rates = [max(a, b) for a, b in zip(rates, new)]
            for (label, _), rate, reset in zip(configs, rates, resets):
                row = f"| {label} | {threads} | {skip} | {rate:,.0f} | **{rate / rates[0]:.2f}** |"
                print(f"{row} {1000 * reset:.2f} |")
    print()


def single_env_table(windows: int = 10, steps: int = 2000) -> None:
    """``gym.make`` single env, us per step, stepped by the v1 kernel and by today's (windows alternating,
    best of ``windows`` windows of ``steps`` steps each); both first fly 200 steps and must agree."""
    import reference_kernel_v1

    print("| single env (`gym.make`) | v1 kernel: us per step | today: us per step | today / v1 |")
    print("|---|---:|---:|---:|")
    for label, kw in (("turbulence (frame_skip 2, the default)", dict(scenario="turbulence")),
                      ("turbulence, frame_skip 1", dict(scenario="turbulence", frame_skip=1)),
                      ):
        envs = [gym.make("QuadHover-v0", **kw) for _ in range(2)]
        reference_kernel_v1.V1Stepper(envs[0].unwrapped.sim).install()
        for env in envs:
            env.reset(seed=0)
        action = np.full(4, -0.049, np.float32)
        for _ in range(200):
            old, new = (env.step(action) for env in envs)
            assert all(np.array_equal(a, b) for a, b in zip(old[:4], new[:4])), "v1 and today's kernels differ"
        best = [np.inf, np.inf]
        for _ in range(windows):
            for k, env in enumerate(envs):
                start = time.perf_counter()
                for _ in range(steps):
                    _, _, terminated, truncated, _ = env.step(action)
                    if terminated or truncated:
                        env.reset()
                best[k] = min(best[k], (time.perf_counter() - start) / steps)
        print(f"| {label} | {best[0] * 1e6:.2f} | {best[1] * 1e6:.2f} | **{best[1] / best[0]:.2f}** |")
    print()


def vehicles_table(seconds: float, rounds: int = 1) -> None:
    """``rounds`` > 1 repeats the whole table's windows that many times and keeps each side's best."""
    n = 4096
    print(f"| N = {n} | scenario | v1 kernel (9ab6976): env-steps/s | today: env-steps/s | today / v1 | vs ideal |")
    print("|---|---|---:|---:|---:|---:|")
    configs = [(s, label, kw) for s in ("gust", "turbulence") for label, kw in AB_CONFIGS]
    configs += [("turbulence", label, kw) for label, kw in AB_FRAME_SKIP_2]
    rates = {}
    for _ in range(rounds):
        for scenario, label, kw in configs:
            old, new = ab_rates(n, seconds, scenario, 5, **kw)
            prev = rates.get((scenario, label), (0.0, 0.0))
            rates[scenario, label] = (max(prev[0], old), max(prev[1], new))
    for (scenario, label), (old, new) in rates.items():
        ideal = rates[scenario, "ideal, frame_skip 2" if "frame_skip 2" in label else "ideal"][1]
        print(f"| {label} | {scenario} | {old:,.0f} | {new:,.0f} | **{new / old:.2f}** | {new / ideal:.2f} |")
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
    parser.add_argument("--vehicles", action="store_true", help="only the ideal-vs-realistic and v1 / v0-kernel tables")
    parser.add_argument("--rounds", type=int, default=1, help="--vehicles: passes over the table (best of all kept)")
    parser.add_argument("--single", action="store_true", help="only the single-env table of --vehicles (v1 vs today)")
    parser.add_argument("--realism", action="store_true", help="only the realism table of --vehicles (vs ideal)")
    args = parser.parse_args()
    if args.vehicles:
        realism_table(args.seconds, args.rounds)
        vehicles_table(args.seconds, args.rounds)
        single_env_table()
        return
    if args.realism:
        realism_table(args.seconds, args.rounds)
        return
    if args.single:
        single_env_table()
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
