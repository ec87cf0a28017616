"""Steady hover offset (issue #19): mean |altitude error| over the last 5 s of ``hover``, nominal vehicle.

    python benchmarks/hover_offset.py runs/r/model.zip pid --vehicle realistic --episodes 20

Per policy: the mean over the episodes of each episode's mean |z - z_target| (true state, not the
measurement) over its last ``--window`` seconds, the worst episode's, and the mean signed offset
(+: above the target). The floor of issue #19 is 1 cm on the realistic vehicle. A crashed episode
counts as inf.
"""

from __future__ import annotations

import argparse

import numpy as np


def hover_offsets(policy, vehicle: str, seeds, window: float) -> tuple[np.ndarray, np.ndarray]:
    """(E,) mean |altitude error| and (E,) mean signed altitude offset (m, + above) over the last ``window`` s."""
    from quadhover_env.rollout import rollout
    from quadhover_env.state import S

    traj = rollout(policy, "hover", list(seeds), vehicle=vehicle)
    n = int(round(window / traj.dt))
    altitude_error = traj.states[:, -n:, S.Z] - traj.target[:, None, 2]  # NED: + below the target
    crashed = traj.termination != ""
    absolute = np.where(crashed, np.inf, np.abs(altitude_error).mean(axis=1))
    signed = np.where(crashed, np.nan, -altitude_error.mean(axis=1))
    return absolute, signed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("policies", nargs="+", help="policy names or model .zip paths")
    ap.add_argument("--vehicle", default="realistic")
    ap.add_argument("--episodes", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--window", type=float, default=5.0, help="the last this many seconds of the 20 s episode")
    ap.add_argument("--json", default="", help="also write {policy: mean offset, m} to this file")
    args = ap.parse_args()
    from agents.training.policies import make_policy, nominal_params

    params = nominal_params(args.vehicle)
    means = {}
    for name in args.policies:
        policy = make_policy(name, params)
        absolute, signed = hover_offsets(policy, args.vehicle, range(args.seed, args.seed + args.episodes),
                                         args.window)
        print(f"{name}: hover offset mean {100 * absolute.mean():.2f} cm, worst {100 * absolute.max():.2f} cm, "
              f"signed mean {100 * np.nanmean(signed):+.2f} cm ({args.episodes} episodes, last {args.window:g} s)")
        means[name] = float(absolute.mean())
    if args.json:
        import json

        with open(args.json, "w") as f:
            json.dump(means, f)


if __name__ == "__main__":
    main()
