"""``frame_skip``: an action held over k control periods is k steps of the default env under that action.

The oracle is the default env itself (frame_skip=1) stepped k times with the same action: the
frame-skip env must end each step in the bit-identical state and observation, report the mean of
those k rewards, and stop inside a step at the period where the episode ends.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import quadhover_env  # noqa: F401  (registers QuadHover-v0)
from quadhover_env import QuadHoverEnv, QuadHoverVectorEnv
from quadhover_env.state import S


def _held(env1, action, k):
    """k steps of a frame_skip=1 vector env under one action: (obs, mean reward, terminated, periods flown)."""
    n = env1.num_envs
    alive = np.ones(n, dtype=bool)
    total = np.zeros(n)
    flown = np.zeros(n, dtype=np.int64)
    term = np.zeros(n, dtype=bool)
    state = env1.sim.state.copy()
    obs = None
    for _ in range(k):
        before = env1.sim.state.copy()
        obs_j, r, t, _, _ = env1.step(action)
        obs = obs_j if obs is None else np.where(alive[:, None], obs_j, obs)
        # a copy that ended is frozen: keep its state at the end of its last period
        state = np.where(alive[:, None], env1.sim.state, state)
        env1.sim.state[~alive] = before[~alive]
        total[alive] += r[alive]
        flown += alive
        term |= alive & t
        alive &= ~t
    return obs, total / flown, term, flown, state


@pytest.mark.parametrize("scenario, vehicle", [("turbulence", "realistic"), ("gust", "ideal")])
def test_held_action_equals_k_default_steps(scenario, vehicle):
    k = 3
    fs = QuadHoverVectorEnv(4, scenario, vehicle=vehicle, frame_skip=k)
    one = QuadHoverVectorEnv(4, scenario, vehicle=vehicle)
    o_fs, _ = fs.reset(seed=11)
    o_one, _ = one.reset(seed=11)
    assert np.array_equal(o_fs, o_one)
    rng = np.random.default_rng(0)
    for step in range(40):
        action = rng.uniform(-0.15, 0.05, (4, 4)).astype(np.float32)
        o_fs, r_fs, t_fs, tr_fs, info = fs.step(action)
        rs = []
        for _ in range(k):
            o_one, r, *_ = one.step(action)
            rs.append(r)
        assert np.array_equal(o_fs, o_one) and np.array_equal(fs.sim.state, one.sim.state), step
        assert np.array_equal(fs.sim.rotor_speeds, one.sim.rotor_speeds) and np.array_equal(fs.sim.wind, one.sim.wind)
        np.testing.assert_allclose(r_fs, np.mean(rs, axis=0), rtol=1e-15, atol=0)
        np.testing.assert_allclose(info["time"], (step + 1) * k * 0.01)
        assert not t_fs.any() and not tr_fs.any()


def test_an_episode_ending_inside_a_step_stops_at_that_period():
    """A hard roll command tips copies over in different periods of a 7-period step; each stops where it ends."""
    k = 7
    fs = QuadHoverVectorEnv(3, "tilted", frame_skip=k)
    one = QuadHoverVectorEnv(3, "tilted")
    fs.reset(seed=[3, 4, 5])
    one.reset(seed=[3, 4, 5])
    roll = np.array([[0.6, -0.05, -1.0, -0.05]] * 3, dtype=np.float32)
    ended_inside = 0
    for _ in range(20):
        o_fs, r_fs, t_fs, _, info = fs.step(roll)
        steps_before = one.sim.steps.copy()
        o_one, r_one, t_one, flown, state = _held(one, roll, k)
        assert np.array_equal(t_fs, t_one)
        assert np.array_equal(fs.sim.steps - steps_before, flown)  # periods flown this step
        assert np.array_equal(fs.sim.state, state) and np.array_equal(o_fs, o_one)
        np.testing.assert_allclose(r_fs, r_one, rtol=1e-15)
        ended_inside += int((t_fs & (flown < k)).sum())
        assert (info["termination"][t_fs] == "tilt").all()
        if t_fs.all():
            break
    assert t_fs.all() and ended_inside >= 1


def test_time_limit_and_render_fps_follow_frame_skip():
    env = gym.make("QuadHover-v0", scenario="hover", frame_skip=3)  # 2000 periods -> 667 steps (20.01 s)
    assert env.spec.max_episode_steps == 667 and env.metadata["render_fps"] == pytest.approx(100 / 3)
    env.reset(seed=0)
    hover = np.full(4, -0.0490, dtype=np.float32)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, info = env.step(hover)
        steps += 1
        assert not terminated
    assert steps == 667 and info["time"] == pytest.approx(20.01)
    assert gym.make("QuadHover-v0", scenario="gust", frame_skip=2).spec.max_episode_steps == 1500
    venv = QuadHoverVectorEnv(2, ["hover", "gust"], frame_skip=4)
    assert list(venv.max_episode_steps) == [500, 750]


@pytest.mark.parametrize("error_integral", [False, True])
def test_vector_copies_are_single_envs_with_frame_skip_in_both_autoreset_modes(error_integral):
    k = 2
    scenarios = ["tilted", "hover", "gust"]
    for mode in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
        venv = QuadHoverVectorEnv(3, scenarios, frame_skip=k, autoreset_mode=mode, max_episode_steps=30,
                                  error_integral=error_integral)
        singles = [gym.make("QuadHover-v0", scenario=s, frame_skip=k, max_episode_steps=30,
                            error_integral=error_integral) for s in scenarios]
        obs, _ = venv.reset(seed=5)
        for i, env in enumerate(singles):
            o, _ = env.reset(seed=5 + i)
            assert np.array_equal(obs[i], o)
        rng = np.random.default_rng(1)
        pending = np.zeros(3, dtype=bool)
        for _ in range(45):  # past the 30-step limit: autoresets happen
            action = rng.uniform(-0.1, 0.0, (3, 4)).astype(np.float32)
            obs, rew, term, trunc, info = venv.step(action)
            for i, env in enumerate(singles):
                if mode is AutoresetMode.NEXT_STEP and pending[i]:
                    o, _ = env.reset()
                    assert np.array_equal(obs[i], o) and rew[i] == 0
                    continue
                o, r, t, tr, _ = env.step(action[i])
                final = info["final_obs"][i] if mode is AutoresetMode.SAME_STEP and (t or tr) else obs[i]
                assert np.array_equal(final, o) and rew[i] == r and term[i] == t and trunc[i] == tr
                if mode is AutoresetMode.SAME_STEP and (t or tr):
                    o, _ = env.reset()
                    assert np.array_equal(obs[i], o)
            pending = term | trunc


@pytest.mark.parametrize("bad", [0, -1, 1.5, "2", True, 101])
def test_bad_frame_skip_names_the_argument(bad):
    with pytest.raises(ValueError, match="frame_skip"):
        QuadHoverEnv(frame_skip=bad)
    with pytest.raises(ValueError, match="frame_skip"):
        QuadHoverVectorEnv(2, frame_skip=bad)


def test_frame_skip_1_is_the_default_env_bit_for_bit():
    a, b = QuadHoverVectorEnv(2, "turbulence", frame_skip=1), QuadHoverVectorEnv(2, "turbulence")
    a.reset(seed=2)
    b.reset(seed=2)
    for _ in range(30):
        act = np.full((2, 4), -0.04, dtype=np.float32)
        ra, rb = a.step(act)[1], b.step(act)[1]
        assert np.array_equal(ra, rb) and np.array_equal(a.sim.state, b.sim.state)
    assert a.sim.state[:, S.Z].max() < 0  # it flew


def test_a_frame_skip_step_is_one_kernel_call(monkeypatch):
    """All k periods of a step (and every copy) in one compiled call: the winds are drawn up front."""
    from quadhover_env import kernel

    venv = QuadHoverVectorEnv(3, ["turbulence", "hover", "gust"], frame_skip=4)
    venv.reset(seed=0)
    calls = []
    step = kernel.step
    monkeypatch.setattr(kernel, "step", lambda fleet, io, *args: calls.append(io.wind.shape) or step(fleet, io, *args))
    for _ in range(3):
        venv.step(np.full((3, 4), -0.049, dtype=np.float32))
    assert calls == [(4, 3, 3)] * 3 and list(venv.sim.steps) == [12] * 3
