"""``error_integral=True``: the time integrals of the observed position errors, the observation's last 3 entries.

Each step adds (control periods flown) x 0.01 s x the error the step's observation reports, clipped to
+-INTEGRAL_LIMIT; 0 at every episode start (the vector env's autoresets too); copy i of a vector env is
the single env seeded seed + i, bit for bit.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

from quadhover_env import EnvOptions, QuadHoverEnv, QuadHoverVectorEnv
from quadhover_env.spaces import INTEGRAL_LIMIT, N_OBS, O, observation_bounds

DT = 0.01
ERRORS = slice(O.EX, O.EZ + 1)


def expected_integral(integral: np.ndarray, obs: np.ndarray, periods) -> np.ndarray:
    """The definition, written out: integral + periods x dt x observed error, clipped (float64, as kept)."""
    error = np.asarray(obs, dtype=np.float32)[..., ERRORS].astype(np.float64)
    return np.clip(integral + np.asarray(periods * DT)[..., None] * error, -INTEGRAL_LIMIT, INTEGRAL_LIMIT)


def test_layout_and_bounds():
    env = gym.make("QuadHover-v0", action_history=2, error_integral=True)
    assert env.observation_space.shape == (N_OBS + 8 + 3,)
    np.testing.assert_array_equal(env.observation_space.high[-3:], INTEGRAL_LIMIT)
    np.testing.assert_array_equal(env.observation_space.low[-3:], -INTEGRAL_LIMIT)
    np.testing.assert_array_equal(env.observation_space.high[12:20], 1.0)  # the history stays before it
    low, high = observation_bounds(0, True)
    assert low.dtype == high.dtype == np.float32 and high.shape == (15,)
    obs, _ = env.reset(seed=0)
    assert obs.dtype == np.float32 and obs.shape == (23,)
    np.testing.assert_array_equal(obs[-3:], 0.0)
    assert gym.make("QuadHover-v0").observation_space.shape == (N_OBS,)  # off by default


def test_integral_is_the_sum_of_the_observed_errors_times_dt():
    """Noisy sensors, random commands: the integral is what the policy saw, summed, not the true error."""
    env = QuadHoverEnv("turbulence", vehicle="realistic", randomize="realistic", error_integral=True)
    obs, _ = env.reset(seed=4)
    integral = np.zeros(3)
    rng = np.random.default_rng(0)
    for _ in range(150):
        obs, _, terminated, _, _ = env.step(np.clip(-0.05 + 0.1 * rng.standard_normal(4), -1, 1))
        integral = expected_integral(integral, obs, 1)
        np.testing.assert_array_equal(obs[-3:], integral.astype(np.float32))
        assert not terminated
    true = env.sim.true_observation()[0, ERRORS]
    assert not np.array_equal(obs[ERRORS], true)  # the observed error is the noisy one


def test_a_held_error_integrates_linearly_then_clips_at_the_limit():
    """On the ground with the motors off the altitude error is a constant 1 m: 1 m x t, up to INTEGRAL_LIMIT."""
    env = QuadHoverEnv("hover", error_integral=True)
    obs, _ = env.reset(seed=0)
    ez = float(obs[O.EZ])
    assert ez == pytest.approx(1.0)
    off = -np.ones(4, dtype=np.float32)
    for step in range(1, 301):
        obs, *_ = env.step(off)
        assert obs[O.EZ] == ez
        assert obs[-1] == pytest.approx(min(step * DT * ez, INTEGRAL_LIMIT), rel=1e-6)
        assert env.observation_space.contains(obs)
    assert obs[-1] == INTEGRAL_LIMIT  # clipped exactly, and held there
    np.testing.assert_array_equal(obs[-3:-1], 0.0)  # no horizontal error, no horizontal integral


def test_a_clipped_integral_keeps_no_windup_beyond_the_limit():
    """Clipping is anti-windup: at the limit, one step of the opposite error moves the integral off it."""
    env = QuadHoverEnv("hover", error_integral=True)
    env.reset(seed=0)
    env.sim.integral[:] = [[INTEGRAL_LIMIT, -INTEGRAL_LIMIT, -INTEGRAL_LIMIT]]
    obs, *_ = env.step(-np.ones(4, dtype=np.float32))  # on the ground: errors (0, 0, +1 m)
    np.testing.assert_allclose(obs[-3:], [INTEGRAL_LIMIT, -INTEGRAL_LIMIT, -INTEGRAL_LIMIT + DT * obs[O.EZ]], rtol=1e-6)


@pytest.mark.parametrize("k", [3, 7])
def test_frame_skip_adds_k_periods_of_the_observed_error_per_step(k):
    env = QuadHoverEnv("gust", vehicle="realistic", error_integral=True, frame_skip=k)
    obs, _ = env.reset(seed=1)
    integral = np.zeros(3)
    for _ in range(60):
        obs, *_ = env.step(np.full(4, -0.1, dtype=np.float32))
        integral = expected_integral(integral, obs, k)
        np.testing.assert_array_equal(obs[-3:], integral.astype(np.float32))


def test_an_episode_ending_inside_a_frame_skip_step_adds_only_the_periods_flown():
    k = 7
    env = QuadHoverVectorEnv(3, "tilted", frame_skip=k, error_integral=True)
    obs, _ = env.reset(seed=[3, 4, 5])
    roll = np.array([[0.6, -0.05, -1.0, -0.05]] * 3, dtype=np.float32)
    integral = np.zeros((3, 3))
    ended_inside = 0
    alive = np.ones(3, dtype=bool)
    for _ in range(20):
        before = env.sim.steps.copy()
        obs, _, terminated, _, _ = env.step(roll)
        flown = env.sim.steps - before
        new = expected_integral(integral, obs, flown)
        np.testing.assert_array_equal(obs[alive, -3:], new[alive].astype(np.float32))
        ended_inside += int((terminated & alive & (flown < k)).sum())
        integral = new
        alive &= ~terminated
        if not alive.any():
            break
    assert not alive.any() and ended_inside >= 1


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_autoreset_starts_the_integral_at_zero(mode):
    venv = QuadHoverVectorEnv(2, "hover", error_integral=True, autoreset_mode=mode, max_episode_steps=20)
    venv.reset(seed=0)
    off = -np.ones((2, 4), dtype=np.float32)
    for step in range(1, 21):
        obs, _, _, truncated, info = venv.step(off)
    assert truncated.all()
    if mode is AutoresetMode.SAME_STEP:
        np.testing.assert_array_equal(obs[:, -3:], 0.0)  # the new episodes' start
        assert (info["final_obs"][:, -1] == pytest.approx(20 * DT * info["final_obs"][:, O.EZ], rel=1e-6))
    else:
        assert (obs[:, -1] > 0.19).all()
        obs, *_ = venv.step(off)  # the reset step
        np.testing.assert_array_equal(obs[:, -3:], 0.0)
    obs, *_ = venv.step(off)
    np.testing.assert_allclose(obs[:, -1], DT * obs[:, O.EZ], rtol=1e-6)


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP])
def test_vector_copy_equals_single_env_through_crashes_and_autoresets(mode):
    kw = dict(vehicle="realistic", randomize="realistic", action_history=2, error_integral=True)
    venv = QuadHoverVectorEnv(3, "tilted", autoreset_mode=mode, max_episode_steps=40, **kw)
    singles = [gym.make("QuadHover-v0", scenario="tilted", max_episode_steps=40, **kw) for _ in range(3)]
    obs, _ = venv.reset(seed=7)
    for i, env in enumerate(singles):
        assert np.array_equal(obs[i], env.reset(seed=7 + i)[0])
    rng = np.random.default_rng(2)
    pending = np.zeros(3, dtype=bool)
    resets = 0
    for _ in range(130):
        action = np.clip(-0.05 + 0.4 * rng.standard_normal((3, 4)), -1, 1).astype(np.float32)
        obs, rew, term, trunc, info = venv.step(action)
        for i, env in enumerate(singles):
            if mode is AutoresetMode.NEXT_STEP and pending[i]:
                o, _ = env.reset()
                assert np.array_equal(obs[i], o) and rew[i] == 0
                resets += 1
                continue
            o, r, t, tr, _ = env.step(action[i])
            final = info["final_obs"][i] if mode is AutoresetMode.SAME_STEP and (t or tr) else obs[i]
            assert np.array_equal(final, o) and rew[i] == r and term[i] == t and trunc[i] == tr
            if mode is AutoresetMode.SAME_STEP and (t or tr):
                o, _ = env.reset()
                assert np.array_equal(obs[i], o)
                resets += 1
        pending = term | trunc
    assert resets >= 3


def test_env_checker_passes():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic", randomize="realistic",
                   action_history=2, error_integral=True, frame_skip=2)
    check_env(env.unwrapped, skip_render_check=True)


def test_option_is_a_policy_option_and_a_bool():
    assert EnvOptions.role("error_integral") == "policy"
    assert EnvOptions(error_integral=np.bool_(True)).error_integral is True
    for bad in (1, "yes", None):
        with pytest.raises(ValueError, match="error_integral must be True or False"):
            EnvOptions(error_integral=bad)
    with pytest.raises(ValueError, match="error_integral"):
        gym.make("QuadHover-v0", error_integral="on")


@pytest.mark.parametrize("zone", [0.02, 0.3])
def test_an_integral_zone_integrates_an_entry_only_while_its_error_is_inside_it(zone):
    """Conditional integration: an entry adds dt x its observed error only while |error| <= integral_zone, the
    others hold; noisy sensors and random commands from the ground, where the 1 m altitude error is outside."""
    env = QuadHoverEnv("turbulence", vehicle="realistic", randomize="realistic", error_integral=True,
                       integral_zone=zone, frame_skip=2)
    obs, _ = env.reset(seed=7)
    integral = np.zeros(3)
    rng = np.random.default_rng(1)
    inside = outside = 0
    for _ in range(150):
        obs, _, terminated, _, _ = env.step(np.clip(0.3 + 0.2 * rng.standard_normal(4), -1, 1))
        error = np.asarray(obs[ERRORS], dtype=np.float64)
        held = np.abs(error) <= zone
        inside, outside = inside + held.sum(), outside + (~held).sum()
        integral = np.clip(integral + np.where(held, 2 * DT * error, 0.0), -INTEGRAL_LIMIT, INTEGRAL_LIMIT)
        np.testing.assert_array_equal(obs[-3:], integral.astype(np.float32))
        if terminated:
            break
    assert inside > 0 and outside > 0  # both branches flown


def test_no_zone_is_the_integral_over_the_whole_episode_bit_for_bit():
    """integral_zone 0 (the default) and a zone no error reaches give the same observations."""
    runs = []
    for zone in (0.0, 1e9):
        env = QuadHoverVectorEnv(3, "gust", vehicle="realistic", error_integral=True, integral_zone=zone)
        obs, _ = env.reset(seed=2)
        seen = [obs]
        for _ in range(200):
            seen.append(env.step(np.full((3, 4), 0.45))[0])
        runs.append(np.array(seen))
    np.testing.assert_array_equal(runs[0], runs[1])
    assert np.abs(runs[0][-1, :, -1]).max() > 0


@pytest.mark.parametrize("kwargs, message", [
    (dict(error_integral=True, integral_zone=-0.1), "integral_zone must be a finite number >= 0"),
    (dict(error_integral=True, integral_zone=float("nan")), "integral_zone must be a finite number"),
    (dict(error_integral=True, integral_zone="0.1"), "integral_zone must be a finite number"),
    (dict(integral_zone=0.1), "integral_zone=0.1 needs error_integral=True"),
])
def test_a_bad_integral_zone_is_a_value_error_naming_it(kwargs, message):
    with pytest.raises(ValueError, match=message):
        gym.make("QuadHover-v0", **kwargs)
    assert EnvOptions.role("integral_zone") == "policy"
    options = EnvOptions(error_integral=True, integral_zone=0.25)
    assert EnvOptions.from_json(options.to_json()) == options
