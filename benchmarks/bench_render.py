"""Frame cost of ``render_mode="rgb_array"``: today's renderer against the one it replaced, in one process.

    python benchmarks/bench_render.py                 # 5 windows, the history of a 10 s PID flight in the gust
    python benchmarks/bench_render.py --windows 9 --steps 2000

Both renderers get the same recorded history (a PID flight through the paper's gust) and
draw the frame of its last step. The old renderer is ``benchmarks/reference_render_v0.py`` (commit
7027ec9: a matplotlib figure rebuilt per frame). Windows alternate old / new; each renderer's figure
is its best window (the machine is shared, so the least-disturbed window is the one that measures
the code), and the ratio is taken between the two bests. Also timed: a whole recorded episode through
``env.render()``, the way ``gymnasium.wrappers.RecordVideo`` calls it (step + record + frame).
Prints a Markdown table.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import gymnasium as gym
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import quadhover_env  # noqa: F401,E402  (registers QuadHover-v0)
from quadhover_env.render import Renderer  # noqa: E402
from quadhover_env.scenarios import get_scenario  # noqa: E402
from reference_render_v0 import Renderer as RendererV0  # noqa: E402


def flight(steps: int, scenario: str = "gust"):
    """(t, state, wind) of each step of a PID flight, reset included."""
    from baselines import PIDHoverPolicy

    env = gym.make("QuadHover-v0", scenario=scenario)
    policy = PIDHoverPolicy()
    obs, info = env.reset(seed=0)
    sim = env.unwrapped.sim
    rows = [(info["time"], sim.state[0].copy(), sim.wind[0].copy())]
    for _ in range(steps):
        action, _ = policy.predict(obs, deterministic=True)
        obs, _, terminated, truncated, info = env.step(action)
        rows.append((info["time"], sim.state[0].copy(), sim.wind[0].copy()))
        if terminated or truncated:
            break
    env.close()
    return rows


def seconds_per_frame(renderer, frames: int) -> float:
    renderer.frame()  # the first frame builds what a renderer caches
    start = time.perf_counter()
    for _ in range(frames):
        renderer.frame()
    return (time.perf_counter() - start) / frames


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--windows", type=int, default=5)
    parser.add_argument("--steps", type=int, default=1000, help="history length (steps flown before the frame)")
    parser.add_argument("--old-frames", type=int, default=5, help="frames per window, old renderer")
    parser.add_argument("--new-frames", type=int, default=100, help="frames per window, new renderer")
    args = parser.parse_args(argv)
    scenario = get_scenario("gust")
    rows = flight(args.steps)
    old, new = RendererV0(scenario), Renderer(scenario)
    for t, x, w in rows:
        old.record(t, x, w)
        new.record(t, x, w)
    best_old, best_new = np.inf, np.inf
    for _ in range(args.windows):
        best_old = min(best_old, seconds_per_frame(old, args.old_frames))
        best_new = min(best_new, seconds_per_frame(new, args.new_frames))
    old.close()
    new.close()

    env = gym.make("QuadHover-v0", scenario="hover", render_mode="rgb_array")
    env.reset(seed=0)
    action = np.full(4, -0.049, dtype=np.float32)
    env.render()
    start, n = time.perf_counter(), 0
    while n < 500:
        env.step(action)
        env.render()
        n += 1
    loop = (time.perf_counter() - start) / n
    env.close()

    print(f"history: {len(rows)} steps of the gust scenario; best of {args.windows} windows "
          f"({args.old_frames} old / {args.new_frames} new frames each); the machine is shared, so absolute "
          "times are noisy, the ratio less so\n")
    print("| renderer | ms / frame | frames / s |")
    print("|---|---:|---:|")
    print(f"| reference_render_v0 (figure rebuilt per frame) | {best_old * 1e3:.1f} | {1 / best_old:.1f} |")
    print(f"| quadhover_env.render (numpy on a cached background) | {best_new * 1e3:.2f} | {1 / best_new:.0f} |")
    print(f"| env.step + env.render(), hover, 500 steps | {loop * 1e3:.2f} | {1 / loop:.0f} |")
    print(f"\nspeed-up (old / new, best windows): {best_old / best_new:.0f}x")


if __name__ == "__main__":
    main()
