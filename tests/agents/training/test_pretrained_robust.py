"""The shipped robust policy: provenance, its env options, and flights on the realistic vehicle."""

from __future__ import annotations

import hashlib
import json

import gymnasium as gym
import numpy as np
import pytest

from agents.training.policies import ROBUST_DIR, ROBUST_MODEL, make_policy
from quadhover_env import EnvOptions
from quadhover_env.options import policy_options
from quadhover_env.rollout import rollout
from quadhover_env.scoring import score


def test_shipped_robust_files_are_small_and_match_their_provenance():
    assert sum(p.stat().st_size for p in ROBUST_DIR.iterdir()) < 2 * 1024 * 1024
    prov = json.loads((ROBUST_DIR / "PROVENANCE.json").read_text())
    cmd = prov["command"]
    assert cmd.startswith("quadhover train") and "--vehicle realistic" in cmd and "--randomize" in cmd
    assert f"--seed {prov['seed']}" in cmd and f"--action-history {prov['config']['action_history']}" in cmd
    for name, digest in prov["sha256"].items():
        assert hashlib.sha256((ROBUST_DIR / name).read_bytes()).hexdigest() == digest, name
    assert {"torch", "stable_baselines3", "gymnasium", "numpy"} <= set(prov["library_versions"])
    from stable_baselines3 import PPO

    assert PPO.load(ROBUST_MODEL, device="cpu").num_timesteps == prov["timesteps"]


def test_robust_policy_carries_its_env_options():
    policy = make_policy("pretrained-robust")
    prov = json.loads((ROBUST_DIR / "PROVENANCE.json").read_text())
    config = prov["config"]
    assert policy_options(policy) == {"action_history": config["action_history"],
                                      "error_integral": config.get("error_integral", False),
                                      "integral_zone": config.get("integral_zone", 0.0),
                                      "frame_skip": config.get("frame_skip", 1)}
    assert policy.env_options == EnvOptions.from_json(
        json.loads((ROBUST_DIR / "env_options.json").read_text())["env_options"])  # the file shipped beside it
    assert (policy.env_options.vehicle, policy.env_options.randomize.name) == (config["vehicle"], config["randomize"])
    for name in ("pid", "lqr", "fuzzy", "fuzzy-tuned", "fuzzy-cascade"):
        assert policy_options(make_policy(name)) == {}, name
    assert policy_options(make_policy("pretrained")) == {"action_history": 0, "error_integral": False,
                                                         "integral_zone": 0.0, "frame_skip": 1}
    # flown in a plain gym.make loop with its policy options (the README's recipe)
    env = gym.make("QuadHover-v0", scenario="hover", vehicle="realistic", **policy_options(policy))
    obs, _ = env.reset(seed=0)
    assert obs.shape == env.observation_space.shape
    for _ in range(50):
        action, _ = policy.predict(obs)
        obs, _, terminated, truncated, _ = env.step(action)
        assert not (terminated or truncated)


@pytest.mark.parametrize("scenario", ["hover", "gust", "tilted", "turbulence"])
def test_robust_policy_flies_the_realistic_vehicle_without_crashing(scenario):
    s = score(rollout(make_policy("pretrained-robust"), scenario, [0, 1, 2], vehicle="realistic"))
    assert s["crashed"].sum() == 0


def test_robust_policy_still_beats_the_paper_fuzzy_controller_on_the_ideal_gust():
    robust = score(rollout(make_policy("pretrained-robust"), "gust", [0, 1]))
    fuzzy = score(rollout(make_policy("fuzzy"), "gust", [0, 1]))
    assert robust["crashed"].sum() == 0
    assert (robust["gust_peak_deviation"] < fuzzy["gust_peak_deviation"]).all()
    assert (robust["iae"] < fuzzy["iae"]).all()
    assert np.isfinite(robust["action_smoothness"]).all()


def test_robust_policy_reproduces_its_recorded_flights_bit_for_bit():
    """tests/data/robust_rollout.npz (tests/data/make_robust_rollout.py): the shipped policy's actions and the
    true states of a short gust on the realistic vehicle and a hover on the Crazyflie, exactly."""
    import importlib.util
    from pathlib import Path

    data = Path(__file__).resolve().parents[2] / "data"
    spec = importlib.util.spec_from_file_location("make_robust_rollout", data / "make_robust_rollout.py")
    maker = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(maker)
    recorded = np.load(data / "robust_rollout.npz")
    assert str(recorded["model_sha256"]) == hashlib.sha256(ROBUST_MODEL.read_bytes()).hexdigest(), \
        "the shipped model changed: re-record with python tests/data/make_robust_rollout.py"
    for scenario, vehicle in maker.FLIGHTS:
        actions, states = maker.fly(scenario, vehicle)
        np.testing.assert_array_equal(actions, recorded[f"{scenario}_{vehicle}_actions"])
        np.testing.assert_array_equal(states, recorded[f"{scenario}_{vehicle}_states"])
