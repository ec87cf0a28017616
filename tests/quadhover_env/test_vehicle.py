"""The vehicle stages: motor lag, delay, sensor model, wind moments, per-vehicle parameters, randomisation."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import gymnasium as gym
import numba
import numpy as np
import pytest

import quadhover_env  # noqa: F401
from quadhover_env import VEHICLES, QuadParams, Randomization, Range, Scenario, SensorNoise, Vehicle
from quadhover_env.dynamics import rotor_aero_wrench
from quadhover_env.env import QuadHoverEnv
from quadhover_env.scenarios import SCORED_SCENARIOS
from quadhover_env.params import PAPER_OMEGA_MAX
from quadhover_env.spaces import O, omega_to_action
from quadhover_env.state import S
from quadhover_env.vector_env import QuadHoverVectorEnv
from quadhover_env.vehicle import P, RotorAero

DATA = Path(__file__).resolve().parents[1] / "data"
IDEAL = VEHICLES["ideal"]
REALISTIC = VEHICLES["realistic"]


def _load_reference_module():
    spec = importlib.util.spec_from_file_location("make_ideal_reference", DATA / "make_ideal_reference.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def with_params(vehicle: Vehicle, **changes) -> Vehicle:
    return dataclasses.replace(vehicle, params=dataclasses.replace(vehicle.params, **changes))


# ---- the ideal preset flies the recorded trajectories of the paper's model -------------------------
@pytest.mark.parametrize("scenario", SCORED_SCENARIOS)
@pytest.mark.parametrize("mode", ["pid", "random"])
def test_ideal_preset_equals_recorded_trajectories(scenario, mode):
    """tests/data/ideal_reference.npz was recorded before motors, delay, noise and aero existed."""
    ref = np.load(DATA / "ideal_reference.npz")
    states, rewards = _load_reference_module().record(scenario, mode)
    np.testing.assert_allclose(states, ref[f"{scenario}/{mode}/states"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(rewards, ref[f"{scenario}/{mode}/rewards"], rtol=0, atol=1e-12)


def test_default_vehicle_is_ideal_and_paper_params():
    env = gym.make("QuadHover-v0")
    assert env.unwrapped.vehicle == IDEAL == Vehicle()
    assert env.unwrapped.params == QuadParams()
    assert IDEAL.params.motor_tau == 0 and IDEAL.delay_steps == 0
    assert not IDEAL.sensor.active and not IDEAL.aero.active


# ---- motor lag ------------------------------------------------------------------------------------
@pytest.mark.parametrize("tau", [0.02, 0.05, 0.15])
def test_motor_lag_step_response_is_first_order(tau):
    env = QuadHoverEnv("hover", vehicle=with_params(IDEAL, motor_tau=tau))
    env.reset(seed=0)
    action = np.full(4, 0.2, dtype=np.float32)
    command = 0.5 * (float(np.float32(0.2)) + 1.0) * env.params.max_omega
    speeds = []
    for _ in range(60):
        _, _, terminated, _, info = env.step(action)
        speeds.append(info["rotor_speeds"].copy())
        assert not terminated
    t = env.sim.dt * np.arange(1, 61)
    expected = command * (1.0 - np.exp(-t / tau))
    np.testing.assert_allclose(np.array(speeds), np.repeat(expected[:, None], 4, axis=1), rtol=1e-12)


def test_motor_lag_slows_the_climb_and_instant_motors_are_tau_zero():
    def altitude_after(vehicle, steps=80):
        env = QuadHoverEnv("hover", vehicle=vehicle)
        env.reset(seed=0)
        for _ in range(steps):
            _, _, _, _, info = env.step(np.full(4, 0.3, dtype=np.float32))
        return info["altitude"]

    fast, slow = altitude_after(IDEAL), altitude_after(with_params(IDEAL, motor_tau=0.1))
    assert fast > slow > 0


def test_motor_speeds_stay_within_the_motor_limit():
    env = QuadHoverEnv("hover", vehicle=with_params(IDEAL, motor_tau=0.03))
    env.reset(seed=1)
    rng = np.random.default_rng(0)
    for _ in range(200):
        _, _, terminated, _, info = env.step(rng.uniform(-3, 3, 4).astype(np.float32))
        assert np.all(info["rotor_speeds"] >= 0) and np.all(info["rotor_speeds"] <= env.params.max_omega + 1e-9)
        if terminated:
            env.reset()


def test_airborne_start_has_motors_at_hover_speed():
    env = QuadHoverEnv("tilted", vehicle=with_params(IDEAL, motor_tau=0.05))
    _, info = env.reset(seed=0)
    np.testing.assert_allclose(info["rotor_speeds"], env.params.hover_omega)


# ---- delay ------------------------------------------------------------------------------------------
@pytest.mark.parametrize("k", [1, 3, 5])
def test_delay_shifts_the_response_by_exactly_k_steps(k):
    rng = np.random.default_rng(7)
    actions = np.clip(0.3 + 0.2 * rng.standard_normal((150, 4)), -1, 1).astype(np.float32)

    def fly(vehicle):
        env = QuadHoverEnv("hover", vehicle=vehicle)
        env.reset(seed=3)
        states = [env.state.copy()]
        for a in actions:
            env.step(a)
            states.append(env.state.copy())
        return np.array(states)

    base = fly(IDEAL)
    late = fly(dataclasses.replace(IDEAL, delay_steps=k))
    assert np.array_equal(late[: k + 1], np.repeat(base[:1], k + 1, axis=0))  # nothing happens for k steps
    assert np.array_equal(late[k:], base[: len(base) - k])


def test_delay_and_lag_together_are_reproducible_and_vector_equals_single():
    vehicle = dataclasses.replace(with_params(IDEAL, motor_tau=0.04), delay_steps=2)
    single = QuadHoverEnv("gust", vehicle=vehicle)
    vec = QuadHoverVectorEnv(3, "gust", vehicle=vehicle)
    vobs, _ = vec.reset(seed=10)
    obs, _ = single.reset(seed=11)
    assert np.array_equal(vobs[1], obs)
    for k in range(100):
        a = np.full((3, 4), 0.1 * math.sin(k / 7.0), dtype=np.float32)
        vobs, vrew, *_ = vec.step(a)
        obs, rew, *_ = single.step(a[1])
        assert np.array_equal(vobs[1], obs) and vrew[1] == rew


# ---- sensor model -----------------------------------------------------------------------------------
def test_sensor_noise_standard_deviations_and_seeding():
    sensor = SensorNoise(position=0.01, angle=0.02, velocity=0.05, rate=0.1)
    vehicle = dataclasses.replace(IDEAL, sensor=sensor)
    env = QuadHoverVectorEnv(500, "hover", vehicle=vehicle)
    obs, _ = env.reset(seed=0)
    residuals = [obs - env.sim.true_observation()]
    for _ in range(40):
        obs, *_ = env.step(np.full((500, 4), -1.0, dtype=np.float32))  # motors off: resting, far from the clip bounds
        residuals.append(obs - env.sim.true_observation())
    r = np.array(residuals, dtype=np.float64)  # (41, 500, 12)
    expected = np.repeat([0.01, 0.02, 0.05, 0.1], 3)
    std = r.reshape(-1, 12).std(axis=0)
    np.testing.assert_allclose(std, expected, rtol=0.03)
    assert abs(np.corrcoef(r[:, :, 0].ravel(), r[:, :, 1].ravel())[0, 1]) < 0.02
    # a rerun with the same seed is bit-identical; copy i equals the single env seeded i
    env2 = QuadHoverVectorEnv(500, "hover", vehicle=vehicle)
    o2, _ = env2.reset(seed=0)
    assert np.array_equal(o2 - env2.sim.true_observation(), residuals[0])  # a rerun is bit-identical
    single = QuadHoverEnv("hover", vehicle=vehicle)
    s_obs, _ = single.reset(seed=7)
    assert np.array_equal(o2[7], s_obs)
    for _ in range(5):
        o2, *_ = env2.step(np.full((500, 4), -1.0, dtype=np.float32))
        s_obs, *_ = single.step(np.full(4, -1.0, dtype=np.float32))
        assert np.array_equal(o2[7], s_obs)


def test_sensor_bias_is_constant_over_an_episode_and_redrawn_per_episode():
    sensor = SensorNoise(bias_position=0.05, bias_angle=0.01, bias_velocity=0.02, bias_rate=0.03)
    env = QuadHoverEnv("hover", vehicle=dataclasses.replace(IDEAL, sensor=sensor))
    obs, _ = env.reset(seed=4)
    first = obs - env.sim.true_observation()[0]
    assert np.all(first != 0)
    for _ in range(50):
        obs, *_ = env.step(np.full(4, -1.0, dtype=np.float32))
        np.testing.assert_allclose(obs - env.sim.true_observation()[0], first, atol=2e-7)
    obs, _ = env.reset()
    assert not np.allclose(obs - env.sim.true_observation()[0], first)
    # bias std across many episodes
    vec = QuadHoverVectorEnv(4000, "hover", vehicle=dataclasses.replace(IDEAL, sensor=sensor))
    vobs, _ = vec.reset(seed=0)
    bias = (vobs - vec.sim.true_observation()).astype(np.float64)
    np.testing.assert_allclose(bias.std(axis=0), np.repeat([0.05, 0.01, 0.02, 0.03], 3), rtol=0.05)


def test_scorecard_info_and_reward_use_the_true_state():
    noisy = dataclasses.replace(IDEAL, sensor=SensorNoise(position=0.05, angle=0.05, velocity=0.2, rate=0.2))
    a, b = QuadHoverEnv("hover"), QuadHoverEnv("hover", vehicle=noisy)
    a.reset(seed=1), b.reset(seed=1)
    for _ in range(30):
        act = np.full(4, 0.0, dtype=np.float32)  # same actions: same true flight
        oa, ra, _, _, ia = a.step(act)
        ob, rb, _, _, ib = b.step(act)
        assert ra == rb and ia["altitude"] == ib["altitude"]
        assert np.array_equal(a.state, b.state) and not np.array_equal(oa, ob)


# ---- wind moments -------------------------------------------------------------------------------------
def test_wind_moment_sign_and_magnitude_against_hand_calculation():
    w, u, d, h, k_d, k_flap = 906.0, 2.0, 0.165, 0.05, 1.6e-4, 6e-6
    # level, at rest, air blowing from ahead (wind velocity -U along x): relative velocity +U
    fx, fy, fz, mx, my, mz = rotor_aero_wrench(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -u, 0.0, 0.0,
                                               w, w, w, w, d, h, k_d, 0.0, k_flap)
    assert fx == pytest.approx(-4 * w * k_d * u) and fy == pytest.approx(0) and fz == pytest.approx(0)
    assert my == pytest.approx(4 * w * u * (h * k_d + k_flap)) and my > 0  # nose up: tilts away from the wind
    assert mx == pytest.approx(0, abs=1e-15) and mz == pytest.approx(0, abs=1e-15)
    # air from the right (wind -U along y): roll left (negative), same magnitude
    fx, fy, fz, mx, my, mz = rotor_aero_wrench(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -u, 0.0,
                                               w, w, w, w, d, h, k_d, 0.0, k_flap)
    assert mx == pytest.approx(-4 * w * u * (h * k_d + k_flap)) and fy == pytest.approx(-4 * w * k_d * u)
    # yawed 90 deg (nose east), wind from the north: in the body the air comes from the left
    _, _, _, mx, my, _ = rotor_aero_wrench(0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, -u, 0.0, 0.0,
                                           w, w, w, w, d, h, k_d, 0.0, k_flap)
    assert mx == pytest.approx(4 * w * u * (h * k_d + k_flap)) and my == pytest.approx(0, abs=1e-12)
    # k_z damps roll: a roll rate p moves rotor 3 (right, +y) down through the air
    _, _, fz, mx, _, _ = rotor_aero_wrench(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                           w, w, w, w, d, 0.0, 0.0, 2e-4, 0.0)
    assert mx == pytest.approx(-2 * w * 2e-4 * d * d) and fz == pytest.approx(0, abs=1e-12)


def test_wind_moment_tilts_the_airframe_in_the_kernel():
    aero = RotorAero(k_d=1.6e-4, k_flap=6e-6, hub_height=0.05)
    scenario = Scenario("calm_hover", duration=1.0, start_position=(-1.0, 0.0, -1.0))
    wind_cfg = quadhover_env.wind.StepGust(speed=3.0, start=0.0, duration=10.0, direction=(-1.0, 0.0, 0.0))
    scenario = dataclasses.replace(scenario, wind=wind_cfg)
    env = QuadHoverEnv(scenario, vehicle=dataclasses.replace(IDEAL, aero=aero))
    env.reset(seed=0)
    hover = float(omega_to_action(env.params.hover_omega, env.params.max_omega))
    env.step(np.full(4, hover, dtype=np.float32))
    my = 4 * env.params.hover_omega * 3.0 * (0.05 * 1.6e-4 + 6e-6)
    assert env.state[S.Q] == pytest.approx(my / env.params.Iy * 0.01, rel=0.02)
    plain = QuadHoverEnv(scenario)
    plain.reset(seed=0)
    plain.step(np.full(4, hover, dtype=np.float32))
    assert plain.state[S.Q] == 0.0


# ---- per-vehicle parameters and randomisation --------------------------------------------------------
def test_each_copy_draws_its_own_vehicle_within_the_ranges_reproducibly():
    dist = Randomization.from_dict({"m": {"relative": (-0.2, 0.2)}, "motor_tau": (0.02, 0.1),
                                    "delay_steps": (1, 3), "inertia": {"relative": (-0.3, 0.5)}})
    env = QuadHoverVectorEnv(64, "hover", randomize=dist)
    _, info = env.reset(seed=5)
    v = info["vehicle"]
    m0 = QuadParams().m
    assert np.all((v["m"] >= 0.8 * m0) & (v["m"] <= 1.2 * m0)) and len(np.unique(v["m"])) == 64
    assert np.all((v["motor_tau"] >= 0.02) & (v["motor_tau"] <= 0.1))
    assert set(np.unique(v["delay_steps"])) == {1.0, 2.0, 3.0}
    np.testing.assert_allclose(v["Ix"] / QuadParams().Ix, v["Iz"] / QuadParams().Iz)
    assert np.all(v["omega_max"] == PAPER_OMEGA_MAX)  # the motor limit does not move with m
    np.testing.assert_array_equal(env.sim.description[:, P.m], v["m"])
    again = QuadHoverVectorEnv(64, "hover", randomize=dist)
    _, info2 = again.reset(seed=5)
    for key in v:
        assert np.array_equal(v[key], info2["vehicle"][key])
    single = QuadHoverEnv("hover", randomize=dist)
    _, sinfo = single.reset(seed=5 + 9)
    assert sinfo["vehicle"]["m"] == v["m"][9] and sinfo["vehicle"]["delay_steps"] == v["delay_steps"][9]


@pytest.mark.parametrize("name", ["realistic", "wide", "airframes"])
@pytest.mark.parametrize("base", ["ideal", "realistic", "crazyflie"])
def test_every_drawn_field_is_its_range_at_its_uniform(name, base):
    """Randomization.draw, field by field in closed form: low + (high - low) u from each row's own base value
    (relative) or the bounds (absolute); inertia and noise scale their columns; delay_steps is whole steps."""
    from agents.experiments.perturbations import max_torque
    from quadhover_env.randomization import RANDOMIZATIONS, _COLUMN, _INERTIA_COLUMNS, _NOISE_COLUMNS

    dist = RANDOMIZATIONS[name]
    rows = np.array([list(VEHICLES[base].describe().values())] * 40)
    rows[:, P.m] *= np.linspace(0.9, 1.1, 40)  # rows with their own base values
    u = np.random.default_rng(3).random((40, len(dist.ranges)))
    out = dist.draw(rows, u)
    for c, (key, r) in enumerate(dist.ranges):
        if key == "thrust_to_weight":
            ratio = r.low + (r.high - r.low) * u[:, c]
            np.testing.assert_array_equal(out[:, P.omega_max], np.sqrt(ratio * out[:, P.m] * out[:, P.g]
                                                                         / (4.0 * out[:, P.b])))
        elif key == "delay_steps":
            assert set(np.unique(out[:, P.delay_steps])) <= set(range(math.ceil(r.low), math.floor(r.high) + 1))
            np.testing.assert_array_equal(out[:, P.delay_steps], np.floor(r.low + u[:, c] * (r.high - r.low + 1)))
        elif key in ("trim_roll", "trim_pitch"):  # of each drawn vehicle's largest torque about that axis
            axis = ("trim_roll", "trim_pitch").index(key)
            largest = [max_torque(Vehicle.from_description(row).params, axis) for row in out]
            np.testing.assert_allclose(out[:, P.trim_torque_x + axis], (r.low + (r.high - r.low) * u[:, c]) * largest,
                                       rtol=1e-12, err_msg=key)
        elif key in ("inertia", "noise"):
            cols = _INERTIA_COLUMNS if key == "inertia" else _NOISE_COLUMNS
            lo, hi = r.bounds(1.0)
            np.testing.assert_array_equal(out[:, cols], rows[:, cols] * (lo + (hi - lo) * u[:, c])[:, None])
        else:
            j = _COLUMN[key]
            lo, hi = (rows[:, j] * (1.0 + r.low), rows[:, j] * (1.0 + r.high)) if r.relative else (r.low, r.high)
            np.testing.assert_array_equal(out[:, j], lo + (hi - lo) * u[:, c], err_msg=key)


@pytest.mark.parametrize("error_integral", [False, True])
def test_randomized_realistic_vector_copy_equals_single_env(error_integral):
    kw = dict(vehicle="realistic", randomize="realistic", action_history=3, error_integral=error_integral)
    vec = QuadHoverVectorEnv(4, "turbulence", autoreset_mode="SameStep", **kw)
    single = QuadHoverEnv("turbulence", **kw)
    vobs, _ = vec.reset(seed=20)
    obs, _ = single.reset(seed=22)
    assert vobs.shape == (4, 24 + 3 * error_integral) and np.array_equal(vobs[2], obs)
    rng = np.random.default_rng(0)
    for _ in range(300):
        a = np.clip(-0.05 + 0.3 * rng.standard_normal((4, 4)), -1, 1).astype(np.float32)
        vobs, vrew, vterm, _, vinfo = vec.step(a)
        obs, rew, term, _, info = single.step(a[2])
        assert vrew[2] == rew and vterm[2] == term
        if term:
            assert np.array_equal(vinfo["final_obs"][2], obs)
            obs, info = single.reset()
            assert vinfo["vehicle"]["m"][2] == info["vehicle"]["m"]
        assert np.array_equal(vobs[2], obs)


def test_vehicle_redrawn_at_each_reset_and_recorded_in_info():
    env = QuadHoverEnv("hover", randomize={"m": {"relative": (-0.2, 0.2)}})
    masses = {env.reset(seed=s)[1]["vehicle"]["m"] for s in range(5)}
    assert len(masses) == 5
    assert env.reset(seed=3)[1]["vehicle"]["m"] == env.reset(seed=3)[1]["vehicle"]["m"]


def test_one_airframe_relative_randomization_fits_a_4_kg_vehicle_and_a_32_g_one():
    """``airframes`` draws around each copy's own vehicle: the Crazyflie's trims in mN.m, the realistic one's in N.m,
    each within 6 % of its own largest torque; its motors within 40 % of its own constants."""
    from agents.experiments.perturbations import max_torque

    env = QuadHoverVectorEnv(40, "hover", vehicle=["realistic", "crazyflie"] * 20, randomize="airframes")
    _, info = env.reset(seed=1)
    v = info["vehicle"]
    for j, name in ((0, "realistic"), (1, "crazyflie")):
        base = VEHICLES[name].params
        rows = [Vehicle.from_description(env.sim.description[i]) for i in range(j, 40, 2)]
        fractions = [r.trim_torque[0] / max_torque(r.params, 0) for r in rows]
        assert max(map(abs, fractions)) <= 0.06 and np.ptp(fractions) > 0.05
        taus = v["motor_tau"][j::2] / base.motor_tau
        assert taus.min() >= 0.6 - 1e-12 and taus.max() <= 1.4 + 1e-12
    assert np.abs(v["trim_torque_x"][1::2]).max() < 1e-3 < np.abs(v["trim_torque_x"][0::2]).max()


@pytest.mark.parametrize("spec, match", [
    ({"trim_roll": {"relative": (-0.1, 0.1)}}, "fractions of the vehicle's largest torque"),
    ({"trim_pitch": (-0.5, 1.0)}, r"inside \(-1, 1\)"),
    ({"mass": (1, 2)}, "unknown field 'mass'"),
    ({"m": (5.0, 4.0)}, "inverted"),
    ({"m": ()}, "empty range"),
    ({"m": {"relative": (-0.2,)}}, r"\(low, high\)"),
    ({"m": {"between": (1, 2)}}, "'relative' or 'absolute'"),
    ({"delay_steps": (1.2, 1.8)}, "no whole number"),
    ({"delay_steps": {"relative": (0, 1)}}, "absolute range"),
    ({"m": {"relative": (-1.5, 0.2)}}, "must be > -1"),
    ({"motor_tau": (-0.1, 0.1)}, ">= 0"),
    ({"m": (float("nan"), 1.0)}, "finite"),
    ({"m": {"relative": (0.0, 4.0)}, "b": {"relative": (-0.5, 0.0)}}, "thrust-to-weight"),
])
def test_bad_randomization_is_a_clear_value_error(spec, match):
    with pytest.raises(ValueError, match=match):
        gym.make("QuadHover-v0", randomize=spec)


@pytest.mark.parametrize("kwargs, match", [
    (dict(vehicle="fancy"), "unknown vehicle 'fancy'"),
    (dict(randomize="wild"), "unknown randomize 'wild'"),
    (dict(action_history=-1), "action_history"),
    (dict(action_history=2.5), "action_history"),
    (dict(vehicle=dataclasses.replace(IDEAL, params=dataclasses.replace(QuadParams(), omega_max=None))), None),
])
def test_bad_env_options_are_clear_value_errors(kwargs, match):
    if match is None:
        gym.make("QuadHover-v0", **kwargs)  # a valid variant
        return
    with pytest.raises(ValueError, match=match):
        gym.make("QuadHover-v0", **kwargs)


@pytest.mark.parametrize("build, match", [
    (lambda: Vehicle(delay_steps=-1), "delay_steps"),
    (lambda: Vehicle(delay_steps=1.5), "delay_steps"),
    (lambda: SensorNoise(position=-0.1), "SensorNoise.position"),
    (lambda: RotorAero(k_flap=float("inf")), "RotorAero.k_flap"),
    (lambda: QuadParams(motor_tau=-0.01), "motor_tau"),
    (lambda: QuadParams(m=20.0), "cannot hover within its motor limit"),
    (lambda: Range(0.3, 0.1), "inverted"),
    (lambda: Scenario("x", vehicle="nope"), "unknown vehicle"),
])
def test_bad_vehicle_data_is_a_clear_value_error(build, match):
    with pytest.raises(ValueError, match=match):
        build()


# ---- the motor-limit trap -------------------------------------------------------------------------------
def test_overriding_mass_or_thrust_keeps_the_motor_limit():
    assert QuadParams(m=5.2).max_omega == QuadParams().max_omega == PAPER_OMEGA_MAX
    assert QuadParams(b=1.1e-5).max_omega == PAPER_OMEGA_MAX
    heavy = Scenario("heavy", param_overrides=(("m", 5.2),))
    env = gym.make("QuadHover-v0", scenario=heavy)
    assert env.unwrapped.params.m == 5.2 and env.unwrapped.params.max_omega == PAPER_OMEGA_MAX
    # asked for: omega_max=None follows the vehicle's own hover speed
    assert QuadParams(m=5.2, omega_max=None).max_omega == pytest.approx(QuadParams(m=5.2).hover_omega + 1000)
    assert PAPER_OMEGA_MAX == QuadParams().hover_omega + 1000.0


# ---- presets and options ------------------------------------------------------------------------------------
def test_realistic_preset_is_one_argument_away_everywhere():
    env = gym.make("QuadHover-v0", vehicle="realistic")
    assert env.unwrapped.vehicle == REALISTIC
    vec = gym.make_vec("QuadHover-v0", num_envs=3, vectorization_mode="vector_entry_point", vehicle="realistic",
                       action_history=2, randomize="realistic")
    assert vec.unwrapped.vehicle == REALISTIC and vec.single_observation_space.shape == (20,)
    scen = dataclasses.replace(quadhover_env.SCENARIOS["gust"], vehicle="realistic")
    assert gym.make("QuadHover-v0", scenario=scen).unwrapped.vehicle == REALISTIC
    # the env's vehicle= wins over the scenario's
    assert gym.make("QuadHover-v0", scenario=scen, vehicle="ideal").unwrapped.vehicle == IDEAL
    p = REALISTIC.params
    assert p.motor_tau == 0.05 and REALISTIC.delay_steps == 2 and REALISTIC.sensor.active and REALISTIC.aero.active
    # total horizontal drag at hover is the paper's
    assert p.drag_xy + 4 * p.hover_omega * REALISTIC.aero.k_d == pytest.approx(QuadParams().drag_xy)


def test_action_history_appends_the_last_k_actions_newest_first():
    env = gym.make("QuadHover-v0", action_history=3)
    assert env.observation_space.shape == (24,)
    assert np.all(env.observation_space.low[12:] == -1) and np.all(env.observation_space.high[12:] == 1)
    obs, _ = env.reset(seed=0)
    np.testing.assert_array_equal(obs[12:], -1.0)  # on the ground, motors off
    acts = [np.full(4, v, dtype=np.float32) for v in (0.1, 0.2, 0.3, 2.0)]
    for a in acts:
        obs, *_ = env.step(a)
        assert env.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[12:16], 1.0)  # clipped
    np.testing.assert_allclose(obs[16:20], 0.3)
    np.testing.assert_allclose(obs[20:24], 0.2)
    tilted = gym.make("QuadHover-v0", scenario="tilted", action_history=1)
    obs, _ = tilted.reset(seed=0)
    hover = omega_to_action(tilted.unwrapped.params.hover_omega, tilted.unwrapped.params.max_omega)
    np.testing.assert_allclose(obs[12:], hover, rtol=1e-6)
    assert O.PSI == 5


def test_env_checker_passes_with_every_realism_option():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic", randomize="realistic", action_history=2)
    check_env(env.unwrapped, skip_render_check=True)
    env = gym.make("QuadHover-v0", scenario="turbulence", vehicle="realistic", randomize="realistic", action_history=2,
                   error_integral=True)
    check_env(env.unwrapped, skip_render_check=True)


def test_a_list_of_vehicles_flies_one_per_copy_each_equal_to_its_single_env():
    heavy = with_params(IDEAL, m=5.2)
    vehicles = [IDEAL, heavy, REALISTIC, dataclasses.replace(IDEAL, delay_steps=4)]
    vec = QuadHoverVectorEnv(4, "gust", vehicle=vehicles)
    np.testing.assert_array_equal(vec.sim.description[:, P.m], [4.34, 5.2, 4.34, 4.34])
    vobs, info = vec.reset(seed=0)
    assert list(info["vehicle"]["delay_steps"]) == [0, 0, 2, 4]
    singles = [QuadHoverEnv("gust", vehicle=v) for v in vehicles]
    for i, e in enumerate(singles):
        e.reset(seed=i)
    for _ in range(120):
        a = np.full((4, 4), 0.02, dtype=np.float32)
        vobs, vrew, *_ = vec.step(a)
        for i, e in enumerate(singles):
            o, r, *_ = e.step(a[i])
            assert np.array_equal(vobs[i], o) and vrew[i] == r
    with pytest.raises(ValueError, match="one vehicle per copy"):
        QuadHoverVectorEnv(3, "hover", vehicle=vehicles)


@pytest.mark.parametrize("layout", ["+", "x"])
def test_closed_form_rotor_sums_equal_a_per_rotor_loop(layout):
    """rotor_aero_wrench sums the four rotors in closed form; here each rotor is summed one by one (both layouts)."""
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(3)
    d, h, k_d, k_z, k_flap = 0.2, 0.04, 1.5e-4, 2e-4, 5e-6
    c = d / math.sqrt(2)
    positions = ([(0, -d, -h), (-d, 0, -h), (0, d, -h), (d, 0, -h)] if layout == "+"
                 else [(-c, -c, -h), (-c, c, -h), (c, c, -h), (c, -c, -h)])
    for _ in range(50):
        phi, theta, psi = rng.uniform(-0.8, 0.8, 3)
        v, wind, rates = rng.normal(0, 3, 3), rng.normal(0, 3, 3), rng.normal(0, 2, 3)
        ws = rng.uniform(300, 1500, 4)
        got = rotor_aero_wrench(phi, theta, psi, *v, *rates, *wind, *ws, d, h, k_d, k_z, k_flap, int(layout == "x"))
        rot = Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()
        force, moment = np.zeros(3), np.zeros(3)
        for r_i, w in zip(np.array(positions, dtype=float), ws):
            v_i = rot.T @ (v - wind) + np.cross(rates, r_i)
            h_i = -w * np.array([k_d, k_d, k_z]) * v_i
            force += h_i
            moment += np.cross(r_i, h_i) - k_flap * w * np.cross(v_i, [0.0, 0.0, 1.0])
        np.testing.assert_allclose(got[:3], rot @ force, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(got[3:], moment, rtol=1e-10, atol=1e-12)


@pytest.mark.slow
def test_threaded_batch_equals_serial_batch_bit_for_bit():
    """From kernel.PARALLEL_MIN_ENVS copies on, the step runs on numba's threads: the same numbers."""
    from quadhover_env.kernel import PARALLEL_MIN_ENVS

    n = PARALLEL_MIN_ENVS
    kw = dict(vehicle="realistic", randomize="realistic", action_history=1)
    threaded = QuadHoverVectorEnv(n, "turbulence", num_threads=2, **kw)
    serial = QuadHoverVectorEnv(n, "turbulence", num_threads=1, **kw)
    assert threaded.sim.chunks == min(2, numba.config.NUMBA_NUM_THREADS) and serial.sim.chunks == 1
    a, _ = threaded.reset(seed=3)
    b, _ = serial.reset(seed=3)
    rng = np.random.default_rng(1)
    for _ in range(30):
        act = np.clip(-0.05 + 0.2 * rng.standard_normal((n, 4)), -1, 1).astype(np.float32)
        a, ra, ta, _, _ = threaded.step(act)
        b, rb, tb, _, _ = serial.step(act)
        assert np.array_equal(a, b) and np.array_equal(ra, rb) and np.array_equal(ta, tb)
    assert np.array_equal(threaded.sim.state, serial.sim.state)
    with pytest.raises(ValueError, match="num_threads"):
        QuadHoverVectorEnv(4, "hover", num_threads=0)


def test_description_rows_are_the_packed_vehicle_and_round_trip():
    from quadhover_env.vehicle import DESCRIPTION_KEYS

    dist = Randomization.from_dict({"m": {"relative": (-0.2, 0.2)}, "inertia": {"relative": (-0.3, 0.3)},
                                    "k_d": (0.0, 2e-4), "delay_steps": (0, 4), "noise": (0.5, 2.0)})
    drawn = [dist.sample(VEHICLES["realistic"], np.random.default_rng(s)) for s in range(5)]
    for v in [VEHICLES["ideal"], VEHICLES["realistic"], *drawn]:
        row = np.array([list(v.describe().values())])
        assert tuple(v.describe()) == DESCRIPTION_KEYS == tuple(p.name for p in P)
        np.testing.assert_array_equal(row[0], v.as_array())
        p, s = v.params, v.sensor
        assert [row[0, c] for c in (P.m, P.g, P.b, P.omega_max, P.motor_tau, P.delay_steps, P.k_flap)] == \
            [p.m, p.g, p.b, p.max_omega, p.motor_tau, v.delay_steps, v.aero.k_flap]
        assert list(row[0, P.noise_position:P.noise_position + 4]) == [s.position, s.angle, s.velocity, s.rate]
        assert list(row[0, P.noise_bias_position:P.noise_bias_position + 4]) == \
            [s.bias_position, s.bias_angle, s.bias_velocity, s.bias_rate]
        assert Vehicle.from_description(row[0]) == v
    assert len({v.delay_steps for v in drawn}) > 1 and len({v.params.m for v in drawn}) == 5
    # the inertia factor scales all three axes alike; the noise factor every std
    for v in drawn:
        s = v.params.Ix / VEHICLES["realistic"].params.Ix
        assert v.params.Iz / VEHICLES["realistic"].params.Iz == pytest.approx(s) and 0.7 <= s <= 1.3
        f = v.sensor.position / VEHICLES["realistic"].sensor.position
        assert v.sensor.rate / VEHICLES["realistic"].sensor.rate == pytest.approx(f) and 0.5 <= f <= 2.0


def test_action_rate_and_effort_penalties_enter_the_reward_in_closed_form():
    """reward = exp(-cost): a weight w on sum (a - a_prev)^2 (or on the effort) multiplies it by
    exp(-w * that sum), and the defaults leave the reward exactly as before."""
    plain = QuadHoverEnv("hover")
    rate = QuadHoverEnv("hover", action_rate_penalty=0.7)
    effort = QuadHoverEnv("hover", effort_penalty=0.3)
    for env in (plain, rate, effort):
        env.reset(seed=4)
    a1 = np.array([0.1, -0.2, 0.3, 0.0], np.float32)
    a2 = np.array([-0.3, 0.2, 0.1, 0.05], np.float32)
    hover = float(plain.sim.hover_action[0])
    for action, prev in ((a1, np.full(4, -1.0)), (a2, a1)):  # on the ground the motors start at rest (-1)
        r0 = plain.step(action)[1]
        rr = rate.step(action)[1]
        re = effort.step(action)[1]
        a, p = action.astype(np.float64), prev.astype(np.float64)
        assert rr == pytest.approx(r0 * np.exp(-0.7 * np.sum((a - p) ** 2)), rel=1e-12)
        assert re == pytest.approx(r0 * np.exp(-(0.3 - 0.05) * np.sum((a - hover) ** 2)), rel=1e-12)
    for kw in (dict(action_rate_penalty=-1.0), dict(effort_penalty=float("nan")), dict(action_rate_penalty="1")):
        with pytest.raises(ValueError, match="finite number >= 0"):
            QuadHoverEnv("hover", **kw)
