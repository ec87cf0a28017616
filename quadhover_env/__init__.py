"""QuadHover: a Gymnasium quadrotor hover benchmark (the 12-state model of Setiawan et al.).

    import gymnasium as gym
    import quadhover_env  # registers QuadHover-v0

    env = gym.make("QuadHover-v0", scenario="gust")
    env = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic", randomize="realistic",
                   action_history=4)    # a real vehicle: motor lag, delay, noise, wind moments, domain randomisation
    env = gym.make("QuadHover-v0", reward_weights={"tilt": 1.0}, max_episode_steps=5000)  # reward weights, time limit

Importing this package does not import torch.
"""

from __future__ import annotations

import gymnasium as gym

from . import jit_cache

jit_cache.invalidate_stale_caches(jit_cache.package_roots())  # before anything is compiled

from . import wind
from .options import EnvOptions
from .params import QuadParams
from .randomization import RANDOMIZATIONS, Randomization, Range, get_randomization
from .reward import RewardWeights
from .scenarios import SCENARIOS, Scenario, get_scenario
from .state import N_STATE, S
from .presets import VEHICLES, get_vehicle
from .vehicle import RotorAero, SensorNoise, Vehicle

__version__ = "0.1.0"
ENV_ID = "QuadHover-v0"

__all__ = [
    "ENV_ID", "EnvOptions", "N_STATE", "S", "SCENARIOS", "QuadParams", "Scenario", "get_scenario",
    "VEHICLES", "Vehicle", "SensorNoise", "RotorAero", "get_vehicle",
    "RANDOMIZATIONS", "Randomization", "Range", "get_randomization", "RewardWeights",
    "QuadHoverEnv", "QuadHoverVectorEnv", "wind",
]


def __getattr__(name: str):
    # the env classes import numba kernels; load them on first use
    if name == "QuadHoverEnv":
        from .env import QuadHoverEnv

        return QuadHoverEnv
    if name == "QuadHoverVectorEnv":
        from .vector_env import QuadHoverVectorEnv

        return QuadHoverVectorEnv
    raise AttributeError(f"module 'quadhover_env' has no attribute {name!r}")


if ENV_ID not in gym.registry:
    gym.register(
        id=ENV_ID,
        entry_point="quadhover_env.env:make_env",
        vector_entry_point="quadhover_env.vector_env:make_vector_env",
        # The time limit is the scenario's duration / 0.01 s (hover 2000, gust 3000 steps); the entry
        # point wraps the env in that TimeLimit, because one registered number cannot fit every scenario.
        max_episode_steps=None,
    )
