"""The shipped Crazyflie policy: provenance, its env options, and flights on the Crazyflie."""

from __future__ import annotations

import hashlib
import json

import pytest

from agents.training.policies import CRAZYFLIE_DIR, CRAZYFLIE_MODEL, make_policy
from agents.training.config import parse_randomize
from quadhover_env import EnvOptions
from quadhover_env.options import policy_options
from quadhover_env.rollout import rollout
from quadhover_env.scoring import score


def test_shipped_crazyflie_files_match_their_provenance():
    prov = json.loads((CRAZYFLIE_DIR / "PROVENANCE.json").read_text())
    cmd = prov["command"]
    assert cmd.startswith("quadhover train") and "--vehicle crazyflie" in cmd and "--hover-start" in cmd
    for name, digest in prov["sha256"].items():
        assert hashlib.sha256((CRAZYFLIE_DIR / name).read_bytes()).hexdigest() == digest, name
    from stable_baselines3 import PPO

    assert PPO.load(CRAZYFLIE_MODEL, device="cpu").num_timesteps == prov["timesteps"]
    # the --randomize file of its command is the one shipped, and the distribution it was trained on
    policy = make_policy("pretrained-crazyflie")
    shipped = parse_randomize(str(CRAZYFLIE_DIR / "randomization.json"))
    # the same command from the repository: the shipped file in place of the one it was trained with
    reproduce = prov["reproduce"]
    assert "--randomize agents/pretrained/crazyflie/randomization.json" in reproduce
    assert [w for w in reproduce.split() if "/" not in w] == [w for w in cmd.split() if "/" not in w]
    assert prov["config"]["randomize"] in prov["files"]["randomization.json"]
    assert policy.env_options.randomize.ranges == shipped.ranges
    assert policy.env_options == EnvOptions.from_json(json.loads((CRAZYFLIE_DIR / "env_options.json").read_text())
                                                      ["env_options"])
    assert policy_options(policy) == {"action_history": prov["config"]["action_history"],
                                      "error_integral": prov["config"]["error_integral"],
                                      "integral_zone": prov["config"]["integral_zone"],
                                      "frame_skip": prov["config"]["frame_skip"]}


@pytest.mark.parametrize("scenario", ["hover", "gust", "tilted"])
def test_crazyflie_policy_flies_the_crazyflie_without_crashing(scenario):
    s = score(rollout(make_policy("pretrained-crazyflie"), scenario, [0, 1, 2], vehicle="crazyflie"))
    assert s["crashed"].sum() == 0
    assert (s["iae"] < 3.0).all()  # it reaches the set point and holds it (sitting on the ground: ~20 m.s)
    # and holds it without an offset: its error integral (collected within 0.2 m) trims the hover thrust
    assert (s["steady_state_error"] < 0.01).all()  # (without the zone: 1.2-4.4 cm below the set point)
