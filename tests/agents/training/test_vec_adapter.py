"""QuadHoverSB3VecEnv: the batched env as an SB3 VecEnv, with exactly DummyVecEnv's semantics."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from stable_baselines3.common.vec_env import DummyVecEnv, VecCheckNan, VecMonitor

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from agents.training.vec_adapter import ALL_SCENARIOS, QuadHoverSB3VecEnv, parse_scenarios, split_evenly
from quadhover_env import QuadParams, Scenario
from quadhover_env.spaces import omega_to_action

HOVER = float(omega_to_action(QuadParams().hover_omega, QuadParams().max_omega))
SHORT = Scenario("short", duration=0.3, start_position=(-1.0, 0.0, -1.0), start_tilt=0.2)
"""30 steps, airborne, random tilt: time limits come fast and the start state depends on the seed."""


def dummy_like(adapter: QuadHoverSB3VecEnv) -> DummyVecEnv:
    """The DummyVecEnv over single envs that the adapter must reproduce, env for env."""
    scenarios = [adapter.scenarios[k] for k in range(len(adapter.slices))
                 for _ in range(adapter.slices[k].stop - adapter.slices[k].start)]
    return DummyVecEnv([lambda s=s: gym.make("QuadHover-v0", scenario=s) for s in scenarios])


def assert_same_step(a, b, t):
    (obs_a, rew_a, done_a, info_a), (obs_b, rew_b, done_b, info_b) = a, b
    np.testing.assert_array_equal(obs_a, obs_b, err_msg=f"obs, step {t}")
    np.testing.assert_array_equal(rew_a, rew_b, err_msg=f"reward, step {t}")
    np.testing.assert_array_equal(done_a, done_b, err_msg=f"done, step {t}")
    assert obs_a.dtype == obs_b.dtype and rew_a.dtype == rew_b.dtype and done_a.dtype == done_b.dtype
    assert_same_infos(info_a, info_b, t)


def assert_same_infos(info_a, info_b, t):
    assert len(info_a) == len(info_b)
    for i, (ia, ib) in enumerate(zip(info_a, info_b)):
        # the adapter reports exactly the single env's keys (+ DummyVecEnv's), with the same values
        assert set(ia) == set(ib), (t, i, set(ia) ^ set(ib))
        for key in ia:
            np.testing.assert_array_equal(ia[key], ib[key], err_msg=f"info[{key!r}], env {i}, step {t}")
            assert type(ia[key]) is type(ib[key]), (key, type(ia[key]), type(ib[key]))


def test_matches_dummy_vec_env_with_time_limits_and_crashes():
    adapter = QuadHoverSB3VecEnv(["hover", SHORT, "turbulence", "tilted"], n_envs=8)
    dummy = dummy_like(adapter)
    assert adapter.seed(7) == dummy.seed(7)
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())
    assert_same_infos(adapter.reset_infos, dummy.reset_infos, "reset")
    rng = np.random.default_rng(0)
    seen_truncation = seen_crash = seen_reset_obs = False
    for t in range(250):
        actions = np.full((8, 4), HOVER, dtype=np.float32)
        actions[[0, 4]] += rng.normal(0.0, 0.5, (2, 4)).astype(np.float32)  # these two crash, over and over
        actions[[2, 3]] += rng.normal(0.0, 0.02, (2, 4)).astype(np.float32)
        actions = np.clip(actions, -1, 1)  # as SB3 clips before stepping
        a, b = adapter.step(actions), dummy.step(actions)
        assert_same_step(a, b, t)
        assert_same_infos(adapter.reset_infos, dummy.reset_infos, t)  # the reset info of each autoreset
        for i in np.flatnonzero(a[2]):
            assert a[3][i]["TimeLimit.truncated"] == (a[3][i]["termination"] == "")
            seen_truncation |= a[3][i]["TimeLimit.truncated"]
            seen_crash |= a[3][i]["termination"] != ""
            seen_reset_obs |= not np.array_equal(a[3][i]["terminal_observation"], a[0][i])
    assert seen_truncation and seen_crash and seen_reset_obs


def test_reset_without_seed_continues_each_stream_like_dummy_vec_env():
    adapter = QuadHoverSB3VecEnv([SHORT, "tilted"], n_envs=4)
    dummy = dummy_like(adapter)
    adapter.seed(3)
    dummy.seed(3)
    first = adapter.reset()
    np.testing.assert_array_equal(first, dummy.reset())
    second = adapter.reset()  # no pending seed: the generators continue, not restart, not fresh
    np.testing.assert_array_equal(second, dummy.reset())
    assert not np.array_equal(first, second)
    # env i seeded with seed + i is the single env reset with that seed
    adapter.seed(100)
    obs = adapter.reset()
    for i, name in enumerate(["short", "short", "tilted", "tilted"]):
        env = gym.make("QuadHover-v0", scenario=SHORT if name == "short" else name)
        np.testing.assert_array_equal(obs[i], env.reset(seed=100 + i)[0])


def test_seed_per_scenario_gives_every_scenario_the_same_seeds():
    adapter = QuadHoverSB3VecEnv(["tilted", SHORT], n_envs=6)
    adapter.seed_per_scenario(10_000)
    obs = adapter.reset()
    for k, scenario in enumerate(adapter.scenarios):
        for j in range(3):
            env = gym.make("QuadHover-v0", scenario=scenario)
            np.testing.assert_array_equal(obs[adapter.slices[k]][j], env.reset(seed=10_000 + j)[0])


def test_vec_env_api_checks():
    adapter = QuadHoverSB3VecEnv("all", n_envs=10)
    assert adapter.num_envs == 10 and [s.name for s in adapter.scenarios] == list(ALL_SCENARIOS)
    assert adapter.scenario_names == [n for n in ALL_SCENARIOS for _ in range(2)]
    assert adapter.observation_space == gym.make("QuadHover-v0").observation_space
    assert adapter.action_space == gym.make("QuadHover-v0").action_space
    venv = VecCheckNan(VecMonitor(adapter), raise_exception=True)  # SB3's NaN / inf check on every step
    venv.seed(0)
    obs = venv.reset()
    assert obs.shape == (10, 12) and obs.dtype == np.float32
    adapter.action_space.seed(0)
    for _ in range(60):
        obs, rewards, dones, infos = venv.step(np.stack([adapter.action_space.sample() for _ in range(10)]))
        assert all(adapter.observation_space.contains(o) for o in obs)
        assert rewards.shape == (10,) and rewards.dtype == np.float32 and ((rewards > 0) & (rewards <= 1)).all()
        assert dones.dtype == bool and isinstance(infos, list) and len(infos) == 10
        for i in np.flatnonzero(dones):
            assert "episode" in infos[i] and adapter.observation_space.contains(infos[i]["terminal_observation"])
    assert venv.render_mode is None and adapter.get_attr("render_mode") == [None] * 10
    assert [s.name for s in adapter.get_attr("scenario", [0, 9])] == ["hover", "tilted"]
    assert adapter.has_attr("params") and not adapter.has_attr("no_such_attribute")
    with pytest.raises(AttributeError):
        adapter.get_attr("no_such_attribute")
    assert len(adapter.get_attr("np_random")) == 10
    assert adapter.get_attr("max_episode_steps", [0, 2, 9]) == [2000, 3000, 1000]  # each env's scenario's
    adapter.set_attr("max_episode_steps", 5, indices=[0, 1])  # a per-env time limit: allowed for some envs
    assert adapter.get_attr("max_episode_steps", [0, 1, 2]) == [5, 5, 3000]
    with pytest.raises(ValueError, match="must target all 10 envs"):
        adapter.set_attr("reward_weights", None, indices=2)
    assert adapter.env_method("close", indices=[0]) == [None]
    assert adapter.env_is_wrapped(gym.Wrapper) == [False] * 10
    assert adapter.seed(5) == list(range(5, 15))


def test_parse_scenarios_and_split():
    assert [s.name for s in parse_scenarios("all")] == list(ALL_SCENARIOS)
    assert [s.name for s in parse_scenarios("gust, hover")] == ["gust", "hover"]
    assert [s.name for s in parse_scenarios(["tilted", SHORT])] == ["tilted", "short"]
    valid = "valid: hover, gust, cosine_gust, turbulence, tilted, severe_turbulence, all"
    with pytest.raises(ValueError, match=f"unknown scenario 'windy'; {valid}"):
        parse_scenarios("hover,windy")
    with pytest.raises(ValueError, match="twice"):
        parse_scenarios("gust,gust")
    with pytest.raises(ValueError, match="fewer than the 5 scenarios"):
        QuadHoverSB3VecEnv("all", n_envs=3)
    assert split_evenly(7, 3) == [3, 2, 2] and split_evenly(10, 5) == [2] * 5


class PublicOnly:
    """A vector env seen through its public Gymnasium interface only: ``sim`` and private names raise."""

    def __init__(self, venv):
        self._venv = venv

    def __getattr__(self, name):
        if name.startswith("_") or name == "sim":
            raise AttributeError(f"the adapter reached into the vector env: {name!r}")
        return getattr(self._venv, name)


def test_adapter_uses_only_the_public_vector_env_interface():
    adapter = QuadHoverSB3VecEnv([SHORT, "tilted"], n_envs=4)
    adapter.vector_env = PublicOnly(adapter.vector_env)
    dummy = dummy_like(adapter)
    adapter.seed(11)
    dummy.seed(11)
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())
    np.testing.assert_array_equal(adapter.reset(), dummy.reset())  # unseeded: every stream continues
    assert_same_infos(adapter.reset_infos, dummy.reset_infos, "reset")
    for t in range(35):  # through the time limit of the SHORT envs
        actions = np.full((4, 4), HOVER, dtype=np.float32)
        assert_same_step(adapter.step(actions), dummy.step(actions), t)
        assert_same_infos(adapter.reset_infos, dummy.reset_infos, t)


def test_all_scenarios_step_in_one_kernel_call(monkeypatch):
    """``--scenario all``: one vector env flies the mix, so one kernel call steps all envs (not one per scenario)."""
    from quadhover_env import kernel

    adapter = QuadHoverSB3VecEnv("all", n_envs=10)
    adapter.seed(0)
    adapter.reset()
    calls = []
    step = kernel.step
    monkeypatch.setattr(kernel, "step", lambda fleet, *args: calls.append(len(fleet.state)) or step(fleet, *args))
    for _ in range(3):
        adapter.step(np.full((10, 4), HOVER, dtype=np.float32))
    assert calls == [10] * 3
    assert [s.name for s in adapter.get_attr("scenario")] == adapter.scenario_names


def test_info_state_is_the_noise_free_observation_in_the_sb3_adapter():
    """An asymmetric critic reads info["state"]: the true state in the observation's layout, here as in the envs."""
    import dataclasses

    from quadhover_env import VEHICLES, SensorNoise

    noisy = QuadHoverSB3VecEnv("gust", n_envs=3, vehicle="realistic")
    quiet = dataclasses.replace(VEHICLES["realistic"], sensor=SensorNoise())
    clean = QuadHoverSB3VecEnv("gust", n_envs=3, vehicle=quiet)
    for venv in (noisy, clean):
        venv.seed(4)
    obs_n, obs_c = noisy.reset(), clean.reset()
    assert not np.array_equal(obs_n, obs_c)
    for i in range(3):
        np.testing.assert_array_equal(noisy.reset_infos[i]["state"], obs_c[i])
    action = np.full((3, 4), VEHICLES["realistic"].params.hover_omega / VEHICLES["realistic"].params.max_omega * 2 - 1,
                     dtype=np.float32)
    for _ in range(30):
        obs_n, _, _, infos_n = noisy.step(action)
        obs_c, _, _, infos_c = clean.step(action)
        for i in range(3):
            np.testing.assert_array_equal(infos_n[i]["state"], obs_c[i])
            np.testing.assert_array_equal(infos_c[i]["state"], obs_c[i])
