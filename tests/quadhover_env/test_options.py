"""EnvOptions (every env option, one owner) and ActionHold (any policy acting every k periods)."""

from __future__ import annotations

import dataclasses
import json

import gymnasium as gym
import numpy as np
import pytest

import quadhover_env  # noqa: F401
from baselines.pid import PIDHoverPolicy
from quadhover_env import RANDOMIZATIONS, VEHICLES, EnvOptions, RewardWeights
from quadhover_env.hold import ActionHold
from quadhover_env.options import ROLES, policy_options
from quadhover_env.rollout import rollout
from quadhover_env.scenarios import SCENARIOS, Scenario
from quadhover_env.vector_env import QuadHoverVectorEnv

FIELDS = [f.name for f in dataclasses.fields(EnvOptions)]
NEEDS = {"integral_zone": {"error_integral": True}}
"""The fields whose non-default value needs another field's (an integral zone without the integral is an error)."""


def one_field(name: str, cases: dict) -> dict:
    """Keywords setting field ``name`` to its case (and what it needs)."""
    return {**NEEDS.get(name, {}), name: cases[name]}


def test_every_field_has_a_role_and_a_non_default_case(env_options_cases):
    assert sorted(env_options_cases) == sorted(FIELDS)
    for name in FIELDS:
        assert EnvOptions.role(name) in ROLES
        assert getattr(EnvOptions(**one_field(name, env_options_cases)), name) != getattr(EnvOptions(), name)
    assert set(EnvOptions.fields_of("policy")) == {"action_history", "error_integral", "integral_zone", "frame_skip"}


@pytest.mark.parametrize("name", FIELDS)
def test_json_round_trip_of_every_field(name, env_options_cases):
    opts = EnvOptions(**one_field(name, env_options_cases))
    text = json.dumps(opts.to_json())  # what is written to env_options.json
    assert EnvOptions.from_json(json.loads(text)) == opts


def test_json_round_trip_of_everything_at_once_and_of_presets(env_options_cases):
    opts = EnvOptions(**env_options_cases)
    assert EnvOptions.from_json(json.loads(json.dumps(opts.to_json()))) == opts
    presets = EnvOptions(vehicle=VEHICLES["realistic"], randomize="wide", scenario=SCENARIOS["gust"])
    data = presets.to_json()
    assert (data["vehicle"], data["randomize"], data["scenario"]) == ("realistic", "wide", "gust")
    back = EnvOptions.from_json(data)
    assert back.randomize == RANDOMIZATIONS["wide"] and back.vehicle == "realistic"


def test_a_custom_vehicle_is_saved_by_its_numbers():
    custom = dataclasses.replace(VEHICLES["realistic"], delay_steps=5)
    back = EnvOptions.from_json(json.loads(json.dumps(EnvOptions(vehicle=custom).to_json())))
    assert back.vehicle.describe() == custom.describe()


def test_a_custom_scenario_cannot_be_saved_and_says_so():
    with pytest.raises(ValueError, match="custom Scenario 'storm'"):
        EnvOptions(scenario=Scenario("storm", duration=5.0)).to_json()


def test_keywords_make_the_same_env_as_the_options():
    opts = EnvOptions(scenario="turbulence", vehicle="realistic", randomize="realistic", action_history=2,
                      reward_weights={"tilt": 1.0})
    assert set(opts.keywords()) == {"scenario", "vehicle", "randomize", "action_history", "reward_weights"}
    a = gym.make("QuadHover-v0", **opts.keywords())
    b = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic", randomize="realistic",
                 action_history=2, reward_weights={"tilt": 1.0})
    assert a.unwrapped.options == b.unwrapped.options == opts
    oa, _ = a.reset(seed=4)
    ob, _ = b.reset(seed=4)
    for _ in range(50):
        act = np.full(4, -0.04, dtype=np.float32)
        oa, ra, *_ = a.step(act)
        ob, rb, *_ = b.step(act)
    np.testing.assert_array_equal(oa, ob)
    assert ra == rb
    venv = QuadHoverVectorEnv(2, **opts.keywords())
    assert venv.options == opts


def test_reward_shorthands_fold_into_reward_weights():
    opts = EnvOptions.create(effort_penalty=0.2, action_rate_penalty=0.1)
    assert opts.reward_weights == RewardWeights(effort=0.2, action_rate=0.1)
    assert gym.make("QuadHover-v0", effort_penalty=0.2, action_rate_penalty=0.1).unwrapped.options == opts
    with pytest.raises(ValueError, match="effort_penalty and reward_weights"):
        EnvOptions.create(effort_penalty=0.2, reward_weights={"effort": 0.1})


@pytest.mark.parametrize("field, bad, message", [
    ("action_history", 101, r"action_history must be an int in \[0, 100\]"),
    ("frame_skip", 0, r"frame_skip must be an int in \[1, 100\]"),
    ("error_integral", 1, "error_integral must be True or False"),
    ("substeps", 1.0, r"substeps must be an int in \[1, 1000\]"),
    ("scenario", "windy", "unknown scenario 'windy'"),
    ("vehicle", "racer", "unknown vehicle 'racer'"),
    ("params", {"m": 1.0}, "params must be None or a QuadParams"),
    ("randomize", "everything", "unknown randomize 'everything'"),
    ("reward_weights", {"speed": 1.0}, "unknown weight"),
])
def test_bad_values_raise_naming_the_field(field, bad, message):
    with pytest.raises(ValueError, match=message):
        EnvOptions(**{field: bad})
    with pytest.raises(ValueError, match=message):  # the env checks through the same dataclass
        gym.make("QuadHover-v0", **{field: bad})


def test_from_json_refuses_unknown_fields():
    with pytest.raises(ValueError, match=r"unknown field\(s\) \['colour'\]"):
        EnvOptions.from_json({"colour": "red"})


# ---- ActionHold --------------------------------------------------------------------------------

class _Recorder:
    """A policy that counts its decisions (and forwards to PID)."""

    def __init__(self):
        self.inner, self.calls = PIDHoverPolicy(), 0

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        self.calls += 1
        return self.inner.predict(observation, state, episode_start, deterministic)


@pytest.mark.parametrize("k", [2, 3])
def test_a_held_pid_at_100_hz_flies_as_pid_on_the_frame_skip_env(k):
    """The hold (policy side) and the env's frame_skip (kernel side) give the same flight."""
    seeds = [3, 4]
    held = rollout(PIDHoverPolicy(), "turbulence", seeds, vehicle="realistic", frame_skip=k, max_steps=300)
    venv = QuadHoverVectorEnv(len(seeds), "turbulence", vehicle="realistic", frame_skip=k, max_episode_steps=100)
    obs, _ = venv.reset(seed=seeds)
    pid = PIDHoverPolicy()
    state, start = None, np.ones(len(seeds), dtype=bool)
    for step in range(100):
        act, state = pid.predict(obs, state, start, True)
        start = np.zeros(len(seeds), dtype=bool)
        obs, *_ = venv.step(act)
        np.testing.assert_array_equal(held.states[:, (step + 1) * k], venv.sim.state)


def test_hold_decides_every_k_periods_and_anew_at_an_episode_start():
    rec = _Recorder()
    hold = ActionHold(rec, 3)
    venv = QuadHoverVectorEnv(2, "hover")
    obs, _ = venv.reset(seed=0)
    state, start = None, np.ones(2, dtype=bool)
    actions = []
    for t in range(7):
        if t == 4:
            start = np.array([False, True])  # copy 1 starts a new episode: it decides now
        act, state = hold.predict(obs, state, start, True)
        actions.append(act.copy())
        start = np.zeros(2, dtype=bool)
        obs, *_ = venv.step(act)
    assert rec.calls == 4  # t = 0, 3, 4 (copy 1 only, but one call), 6
    np.testing.assert_array_equal(actions[0], actions[1])
    np.testing.assert_array_equal(actions[0], actions[2])
    np.testing.assert_array_equal(actions[4][0], actions[3][0])  # copy 0 still holds its t = 3 action
    assert not np.array_equal(actions[4][1], actions[3][1])


def test_periods_1_is_the_policy_itself():
    a = rollout(PIDHoverPolicy(), "gust", [1], max_steps=200)
    b = rollout(ActionHold(PIDHoverPolicy(), 1), "gust", [1], max_steps=200)
    np.testing.assert_array_equal(a.states, b.states)


def test_hold_refuses_a_non_policy_and_bad_periods():
    with pytest.raises(ValueError, match="predict"):
        ActionHold(object(), 2)
    with pytest.raises(ValueError, match="periods must be an int"):
        ActionHold(PIDHoverPolicy(), 0)


class _Trained:
    """A stand-in for a trained model: PID with the options it was 'trained' with."""

    def __init__(self, **options):
        self.pid = PIDHoverPolicy()
        self.env_options = EnvOptions(**options)
        self.name = "trained"

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        return self.pid.predict(np.asarray(observation)[..., :12], state, episode_start, deterministic)


def test_rollout_flies_a_policy_with_its_own_policy_options():
    trained = _Trained(action_history=2, error_integral=True, integral_zone=0.3, frame_skip=2, vehicle="realistic")
    assert policy_options(trained) == {"action_history": 2, "error_integral": True, "integral_zone": 0.3,
                                       "frame_skip": 2}
    seen = []
    inner = trained.predict
    trained.predict = lambda obs, *a, **k: (seen.append(np.shape(obs)), inner(obs, *a, **k))[1]
    traj = rollout(trained, "hover", [0, 1], max_steps=40)
    assert seen[0] == (2, 12 + 4 * 2 + 3) and len(seen) == 20  # its observation layout, one decision per 2 periods
    assert traj.states.shape[1] == 41  # recorded at 100 Hz
    held = rollout(PIDHoverPolicy(), "hover", [0, 1], max_steps=40, frame_skip=2)  # its vehicle is not imposed
    np.testing.assert_array_equal(traj.states, held.states)
    with pytest.raises(ValueError, match="was trained with frame_skip=2"):
        rollout(trained, "hover", [0], max_steps=10, frame_skip=1)
