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

HOVER = float(omega_to_action(QuadParams().hover_omega, QuadParams().max_omega))
SHORT_TURBULENCE = dataclasses.replace(get_scenario("turbulence"), name="short_turbulence", duration=0.25,
                                       start_position=(-1.0, 0.0, -1.0), start_tilt=0.3)
"""25 steps, airborne, random tilt and Dryden wind: time limits, crashes and resets come fast, and the
start state, the wind and (randomised) the vehicle differ from episode to episode."""


class Single:
    """``gym.make("QuadHover-v0", ...)``: the env with Gymnasium's TimeLimit, written out here because rl_zoo3,
    once imported (tests/test_rl_zoo.py), replaces Gymnasium's TimeLimit with one that edits the info."""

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
    n, steps, seed = 4, 120, 21
    venv = QuadHoverVectorEnv(n, SHORT_TURBULENCE, autoreset_mode=mode, randomize="realistic")
    singles = [Single(SHORT_TURBULENCE, randomize="realistic") for _ in range(n)]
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
        actions[0, [0, 2]] = (0.5, -0.5)  # copy 0 rolls over: crash after crash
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
