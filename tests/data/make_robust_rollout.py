"""Record a short flight of the shipped ``pretrained-robust`` policy, to hold it (and the code it runs on) to it.

    python tests/data/make_robust_rollout.py

Writes ``robust_rollout.npz``: 2 s of ``gust`` on the ``realistic`` vehicle and 2 s of ``hover`` on the
``crazyflie`` (seeds 0 and 1, deterministic actions, the policy flown with its own options), the actions
it applied and the true states. ``tests/agents/training/test_pretrained_robust.py`` flies the same and
compares bit for bit. Re-record only when the shipped policy changes (it names the model's SHA-256).
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from agents.training.policies import ROBUST_MODEL, make_policy
from quadhover_env.rollout import rollout

OUT = Path(__file__).with_name("robust_rollout.npz")
FLIGHTS = (("gust", "realistic"), ("hover", "crazyflie"))
SEEDS = [0, 1]
STEPS = 200


def fly(scenario: str, vehicle: str):
    """(actions, states) of the recorded flight."""
    traj = rollout(make_policy("pretrained-robust"), scenario, SEEDS, vehicle=vehicle, max_steps=STEPS)
    return traj.actions, traj.states


def main() -> None:
    arrays = {"model_sha256": np.array(hashlib.sha256(ROBUST_MODEL.read_bytes()).hexdigest())}
    for scenario, vehicle in FLIGHTS:
        actions, states = fly(scenario, vehicle)
        arrays[f"{scenario}_{vehicle}_actions"] = actions
        arrays[f"{scenario}_{vehicle}_states"] = states
    np.savez_compressed(OUT, **arrays)
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
