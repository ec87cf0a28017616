"""The info contract (quadhover_env/info.py): vector copy i's info is the single env's, key for key, at every step."""

from __future__ import annotations

import copy
import dataclasses
import pickle

import numpy as np
import pytest

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from quadhover_env import QuadHoverEnv, QuadHoverVectorEnv, QuadParams, get_scenario
from quadhover_env.info import RESET_KEYS, STEP_KEYS, row, rows
from quadhover_env.spaces import omega_to_action
from quadhover_env.wind import OneMinusCosineGust, StepGust

HOVER = float(omega_to_action(QuadParams().hover_omega, QuadParams().max_omega))
SHORT_TURBULENCE = dataclasses.replace(get_scenario("turbulence"), name="short_turbulence", duration=0.25,
                                       start_position=(-1.0, 0.0, -1.0), start_tilt=0.3)
"""25 steps, airborne, random tilt and Dryden wind: time limits, crashes and resets come fast, and the
start state, the wind and (randomised) the vehicle differ from episode to episode."""
SHORT_GUST = dataclasses.replace(get_scenario("gust"), name="short_gust", duration=0.4,
                                 wind=StepGust(speed=2.0, start=0.1, duration=0.1))
"""40 steps from the ground with a step gust in the middle: another start, wind and time limit."""
SHORT_COSINE = dataclasses.replace(get_scenario("cosine_gust"), name="short_cosine", duration=0.3,
                                   start_position=(-1.0, 0.0, -1.0), start_tilt=0.2,
                                   wind=OneMinusCosineGust(random_heading=True, start=0.05, length=0.5))
"""30 steps, airborne, a 1-cosine gust whose heading is drawn at every reset."""
SHORT_TILTED = dataclasses.replace(get_scenario("tilted"), name="short_tilted", duration=0.15,
                                   target=(-0.5, 0.2, -1.2))
"""15 steps, no wind, its own target."""
MIX = [SHORT_TURBULENCE, SHORT_GUST, SHORT_TURBULENCE, SHORT_COSINE, SHORT_TILTED, SHORT_GUST, SHORT_TURBULENCE]
"""A mix of scenarios over 7 copies, interleaved (a scenario's copies are not contiguous)."""


class Single:
    """``gym.make("QuadHover-v0", ...)``: the env with Gymnasium's TimeLimit, written out here because
    rl_zoo3, once imported (tests/agents/experiments/test_rl_zoo.py), replaces Gymnasium's TimeLimit with
    one that edits the info."""

    def __init__(self, scenario, **kwargs):
        self.env, self.limit, self.t = QuadHoverEnv(scenario, **kwargs), scenario.max_episode_steps, 0

    def reset(self, **kwargs):
        self.t = 0
        return self.env.reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self.t += 1
        return obs, reward, terminated, truncated or self.t >= self.limit, info


def copy_info(info: dict, i: int) -> dict:
    """Copy i's info in a vector info, read through the masks the way Gymnasium defines them."""
    out = {}
    for key, value in info.items():
        if key.startswith("_") or key.startswith("final_") or not info["_" + key][i]:
            continue
        out[key] = {k: v[i] for k, v in value.items()} if isinstance(value, dict) else value[i]
    return out


def assert_same_info(vector_info: dict, single_info: dict, where: str) -> None:
    assert set(vector_info) == set(single_info), (where, set(vector_info) ^ set(single_info))
    for key, expected in single_info.items():
        if key == "vehicle":
            assert vector_info[key] == expected, where
        else:
            np.testing.assert_array_equal(vector_info[key], expected, err_msg=f"info[{key!r}], {where}")


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_vector_copy_infos_equal_single_env_infos_through_resets(mode):
    check_copies_are_single_envs([SHORT_TURBULENCE] * 4, SHORT_TURBULENCE, mode)


@pytest.mark.parametrize("mode", ["NextStep", "SameStep"])
def test_mixed_scenario_copy_is_the_single_env_of_its_scenario_through_resets(mode):
    """Copy i of a vector env flying a scenario mix is the single env of scenario[i] seeded seed + i:
    obs, reward, flags and every info key, through crashes, time limits (each copy its scenario's) and resets."""
    venv = check_copies_are_single_envs(MIX, MIX, mode)
    assert [s.name for s in venv.scenarios] == [s.name for s in MIX] and venv.scenario is MIX[0]
    np.testing.assert_array_equal(venv.max_episode_steps, [s.max_episode_steps for s in MIX])


def check_copies_are_single_envs(scenarios, scenario_arg, mode, steps=120, seed=21):
    """Step a vector env (``scenario=scenario_arg``) and one single env per copy, compare them at every step."""
    n = len(scenarios)
    venv = QuadHoverVectorEnv(n, scenario_arg, autoreset_mode=mode, randomize="realistic")
    singles = [Single(s, randomize="realistic") for s in scenarios]
    vobs, vinfo = venv.reset(seed=seed)
    for i, env in enumerate(singles):
        obs, info = env.reset(seed=seed + i)
        assert set(info) == set(RESET_KEYS)
        np.testing.assert_array_equal(vobs[i], obs)
        assert_same_info(copy_info(vinfo, i), info, f"reset, copy {i}")
    rng = np.random.default_rng(3)
    pending = np.zeros(n, dtype=bool)  # NEXT_STEP: copies whose episode ended on the previous step
    resets = crashes = 0
    for t in range(steps):
        actions = np.clip(HOVER + rng.normal(0.0, 0.2, (n, 4)), -1, 1)
        actions[0] = (1.0, 1.0, -1.0, 1.0)  # copy 0 (any thrust-to-weight >= 1.5) rolls over: crash after crash
        vobs, vrew, vterm, vtrunc, vinfo = venv.step(actions)
        for i, env in enumerate(singles):
            where = f"step {t}, copy {i}, {mode}"
            if pending[i]:  # NEXT_STEP: this step is the copy's reset (its action is ignored)
                obs, info = env.reset()
                np.testing.assert_array_equal(vobs[i], obs, err_msg=where)
                assert (vrew[i], vterm[i], vtrunc[i]) == (0.0, False, False), where
                assert_same_info(copy_info(vinfo, i), info, where)  # the new episode's start, every key
                pending[i] = False
                resets += 1
                continue
            obs, reward, terminated, truncated, info = env.step(actions[i])
            assert set(info) == set(STEP_KEYS)
            assert (vrew[i], vterm[i], vtrunc[i]) == (reward, terminated, truncated), where
            crashes += terminated
            if not (terminated or truncated):
                np.testing.assert_array_equal(vobs[i], obs, err_msg=where)
                assert_same_info(copy_info(vinfo, i), info, where)
            elif mode == "NextStep":
                np.testing.assert_array_equal(vobs[i], obs, err_msg=where)
                assert_same_info(copy_info(vinfo, i), info, where)  # the last step, as the single env's
                pending[i] = True
            else:  # SAME_STEP: the last step in final_obs / final_info, the new episode's start on top
                assert vinfo["_final_obs"][i] and vinfo["_final_info"][i], where
                np.testing.assert_array_equal(vinfo["final_obs"][i], obs, err_msg=where)
                assert_same_info(copy_info(vinfo["final_info"], i), info, where)
                obs, info = env.reset()
                np.testing.assert_array_equal(vobs[i], obs, err_msg=where)
                assert_same_info(copy_info(vinfo, i), info, where)
                resets += 1
        if mode == "SameStep" and "_final_info" in vinfo:  # final_info only for the copies that ended
            ended = vterm | vtrunc
            np.testing.assert_array_equal(vinfo["_final_info"], ended)
            for key in STEP_KEYS:
                np.testing.assert_array_equal(vinfo["final_info"]["_" + key], ended)
    assert resets >= 2 * n and crashes >= 1  # the loop saw many resets, of time limits and of crashes
    return venv


@pytest.mark.parametrize("bad, message", [
    ([], r"scenario: a list needs one scenario per copy \(3\), got 0 \(an empty list\)"),
    (["hover", "gust"], r"scenario: a list needs one scenario per copy \(3\), got 2"),
    (["hover", "gust", "windy"], r"scenario\[2\]: unknown scenario 'windy'; valid names: hover, gust"),
    (["hover", 3, "gust"], r"scenario\[1\] must be a name or a Scenario, got 3"),
    (7, r"scenario must be a name, a Scenario or a list of them \(one per copy\)"),
])
def test_bad_scenario_mixes_raise_naming_the_argument(bad, message):
    with pytest.raises(ValueError, match=message):
        QuadHoverVectorEnv(3, bad)


def test_mixed_scenarios_step_in_one_kernel_call(monkeypatch):
    """A mix is one simulator: one kernel call per step, whatever the number of scenarios."""
    from quadhover_env import kernel

    venv = QuadHoverVectorEnv(len(MIX), MIX)
    venv.reset(seed=0)
    calls = []
    step = kernel.step
    monkeypatch.setattr(kernel, "step", lambda fleet, *args: calls.append(len(fleet.state)) or step(fleet, *args))
    for _ in range(3):
        venv.step(np.full((len(MIX), 4), HOVER))
    assert calls == [len(MIX)] * 3


def test_vector_reset_info_without_seed_continues_each_stream():
    venv = QuadHoverVectorEnv(2, SHORT_TURBULENCE, randomize="realistic")
    venv.reset(seed=[5, 6])
    _, second = venv.reset(seed=[None, 9])  # copy 0 continues its stream, copy 1 restarts with 9
    single = Single(SHORT_TURBULENCE, randomize="realistic")
    single.reset(seed=5)
    assert_same_info(copy_info(second, 0), single.reset()[1], "copy 0")
    assert_same_info(copy_info(second, 1), single.reset(seed=9)[1], "copy 1")


def test_lazy_rows_are_the_eager_rows_under_every_dict_operation():
    venv = QuadHoverVectorEnv(3, SHORT_TURBULENCE, autoreset_mode="SameStep", randomize="realistic")
    _, info = venv.reset(seed=0)
    extra = {"TimeLimit.truncated": False}
    for j in range(3):
        eager = {**row(info, j), **extra}
        assert set(eager) == {*RESET_KEYS, "TimeLimit.truncated"}
        fresh = lambda: rows(info, extra)[j]  # noqa: E731  (a new, unfilled row per check)
        lazy = fresh()
        assert isinstance(lazy, dict) and lazy.get("episode") is None and "episode" not in lazy
        assert dict.__len__(lazy) == 0  # asking for a key it lacks did not fill it
        assert "vehicle" in lazy and "time" in lazy and "TimeLimit.truncated" in lazy
        assert fresh().get("vehicle") == eager["vehicle"] and fresh()["time"] == eager["time"]
        assert fresh().get("termination", "x") == eager["termination"]
        for value in (dict(fresh()), {**fresh()}, fresh().copy(), pickle.loads(pickle.dumps(fresh())),
                      copy.deepcopy(fresh())):
            assert type(value) is dict and set(value) == set(eager)
            for key in eager:
                np.testing.assert_array_equal(value[key], eager[key])
        assert list(fresh()) == list(eager) and list(fresh().keys()) == list(eager) and len(fresh()) == len(eager)
        assert [k for k, _ in fresh().items()] == list(eager) and repr(fresh()) == repr(eager)
        added = fresh()
        added["terminal_observation"] = 1.0  # writing first keeps every key
        assert set(added) == {*eager, "terminal_observation"} and added["altitude"] == eager["altitude"]
        assert fresh().pop("altitude") == eager["altitude"] and fresh().setdefault("wind_model") == eager["wind_model"]
        assert (fresh() | {"x": 1})["x"] == 1 and set({"x": 1} | fresh()) == {"x", *eager}
    step_rows = rows(venv.step(np.full((3, 4), HOVER))[4])
    assert all("vehicle" not in r and r.get("vehicle") is None and set(r) == set(STEP_KEYS) for r in step_rows)


def test_state_is_the_observation_without_sensor_noise():
    """info["state"]: the true state in the observation's layout, what a noise-free sensor would read."""
    import dataclasses

    import gymnasium as gym

    from quadhover_env import VEHICLES, SensorNoise

    noisy = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic")
    clean = gym.make("QuadHover-v0", scenario="turbulence",
                     vehicle=dataclasses.replace(VEHICLES["realistic"], sensor=SensorNoise()))
    obs_n, info_n = noisy.reset(seed=7)
    obs_c, info_c = clean.reset(seed=7)
    np.testing.assert_array_equal(info_n["state"], obs_c)
    assert not np.array_equal(obs_n, obs_c)  # the noisy env does measure something else
    for t in range(60):
        action = np.full(4, -0.02 + 0.01 * np.sin(t), dtype=np.float32)
        obs_n, *_, info_n = noisy.step(action)
        obs_c, *_, info_c = clean.step(action)
        np.testing.assert_array_equal(info_n["state"], obs_c)
        np.testing.assert_array_equal(info_c["state"], obs_c)
    assert info_n["state"].dtype == np.float32 and info_n["state"].shape == (12,)
