"""Wall time from scratch to the first PPO checkpoint that beats the paper-literal fuzzy controller on `gust`.

    python benchmarks/bench_time_to_beat.py [--timesteps 500000] [--checkpoint-every 20000] [--seed 0]
    python benchmarks/bench_time_to_beat.py --n-envs 512 --n-steps 128 --batch-size 2048 --n-epochs 2 \
        --learning-rate 6e-4 --timesteps 10000000 --checkpoint-every 1000000     # the many-env setting

Trains ``quadhover train`` with its defaults (``--scenario all``: PPO trained on ``gust`` alone,
where all 20 envs start identically on the ground, crashed every evaluation up to 300 k steps,
while the scenario mix, whose ``tilted`` starts in the air, hovers by ~300 k), a checkpoint every
``--checkpoint-every`` steps and no periodic evaluation (so the clock measures training alone).
Afterwards every checkpoint is scored on the gust scenario (the same seeds for PPO and the fuzzy
controller) and the wall time at which the first one beating the fuzzy controller on both the gust
peak deviation and the altitude IAE was written is reported, with zero crashes required.
"""

from __future__ import annotations

import argparse
import re
import tempfile
import time
from pathlib import Path

import numpy as np

from agents.config import TrainConfig
from agents.policies import load_sb3_policy, make_policy
from agents.train import run_train
from quadhover_env.rollout import rollout
from quadhover_env.scoring import score

SEEDS = list(range(5))


def gust_score(policy) -> dict[str, float]:
    s = score(rollout(policy, "gust", SEEDS))
    return {"peak": float(np.nanmax(s["gust_peak_deviation"])), "iae": float(np.max(s["iae"])),
            "crashes": int(s["crashed"].sum())}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--timesteps", type=int, default=500_000)
    parser.add_argument("--checkpoint-every", type=int, default=20_000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--scenario", default="all", help="training scenario(s), as for quadhover train")
    for name in ("n_envs", "n_steps", "batch_size", "n_epochs", "learning_rate"):
        default = getattr(TrainConfig, name)
        parser.add_argument(f"--{name.replace('_', '-')}", type=type(default), default=default,
                            help=f"as for quadhover train (default {default})")
    args = parser.parse_args()

    fuzzy = gust_score(make_policy("fuzzy"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run"
        cfg = TrainConfig(scenario=args.scenario, timesteps=args.timesteps, seed=args.seed, out=str(out),
                          checkpoint_freq=args.checkpoint_every, eval_freq=0, progress_bar=False, verbose=0,
                          n_envs=args.n_envs, n_steps=args.n_steps, batch_size=args.batch_size,
                          n_epochs=args.n_epochs, learning_rate=args.learning_rate)
        start = time.time()
        run_train(cfg)
        total = time.time() - start
        found = None
        rows = []
        checkpoints = sorted((out / "checkpoints").glob("*_steps.zip"),
                             key=lambda p: int(re.search(r"_(\d+)_steps", p.name).group(1)))
        for path in checkpoints:
            steps = int(re.search(r"_(\d+)_steps", path.name).group(1))
            wall = path.stat().st_mtime - start
            s = gust_score(load_sb3_policy(path))
            beats = s["crashes"] == 0 and s["peak"] < fuzzy["peak"] and s["iae"] < fuzzy["iae"]
            rows.append((steps, wall, s, beats))
            if beats and found is None:
                found = (steps, wall, s)
                break
    print(f"fuzzy (paper) on gust: peak deviation {fuzzy['peak']:.3f} m, IAE {fuzzy['iae']:.3f} m.s")
    print("| steps | wall time, s | crashes | gust peak deviation, m | IAE, m.s | beats fuzzy |")
    print("|---:|---:|---:|---:|---:|:---:|")
    for steps, wall, s, beats in rows:
        print(f"| {steps:,} | {wall:.1f} | {s['crashes']} | {s['peak']:.3f} | {s['iae']:.3f} | {'yes' if beats else 'no'} |")
    if found:
        print(f"first checkpoint beating the fuzzy controller: {found[0]:,} steps, {found[1]:.1f} s wall time "
              f"from scratch (training ran {total:.1f} s in all)")
    else:
        print(f"no checkpoint within {args.timesteps:,} steps beat the fuzzy controller ({total:.1f} s)")


if __name__ == "__main__":
    main()
