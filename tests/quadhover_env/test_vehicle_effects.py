"""The credible-vehicle stages, each against a hand calculation: the exact motor lag (every tau >= 0,
spin-up and spin-down), ground effect, trim force and torque, frame drag, translational lift, the x
layout, Gauss-Markov sensor noise, the thrust-margin errors; and determinism with every effect on."""

from __future__ import annotations

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

from quadhover_env import VEHICLES, QuadHoverEnv, QuadHoverVectorEnv, QuadParams, Randomization, RotorAero, \
    SensorNoise, Vehicle
from quadhover_env import aero, kernel
from quadhover_env.dynamics import mixer_matrix, rotor_aero_wrench
from quadhover_env.state import S

G = 9.81
BARE = QuadParams(drag_xy=0.0, drag_z=0.0)  # the paper's vehicle without drag: accelerations in closed form


def fly(vehicle: Vehicle, state, motor, command, wind=(0.0, 0.0, 0.0), dt=0.01, substeps=1):
    """One integrate stage of the kernel: (new state, rotor speeds at the end)."""
    x = np.array(state, dtype=np.float64)[None].copy()
    fleet = kernel.Fleet(
        vehicle=vehicle.as_array()[None], hover_action=np.zeros(1), sensing=np.zeros(1, bool), target=np.zeros((1, 3)),
        state=x, motor=np.array(motor, dtype=np.float64)[None].copy(), line=np.zeros((1, 1, 4)),
        command=np.array(command, dtype=np.float64)[None].copy(), steps=np.zeros(1, np.int64),
        bias=np.zeros((1, 12)), keys=np.zeros(1, np.uint64), drift=np.zeros((1, 12)),
        derived=np.zeros((1, int(kernel.D.END))), last=np.zeros((1, 4)))
    kernel.integrate(fleet, np.array([wind], dtype=np.float64), dt, substeps)
    return fleet.state[0], fleet.motor[0]


def in_air(altitude=5.0, **angles):
    x = np.zeros(12)
    x[S.Z] = -altitude
    for name, value in angles.items():
        x[S[name.upper()]] = value
    return x


def acceleration(vehicle, state, speeds, wind=(0.0, 0.0, 0.0), dt=1e-7):
    """The state derivative at ``state`` with the rotors at ``speeds`` (instant motors), by a tiny step."""
    new, _ = fly(vehicle, state, speeds, speeds, wind, dt)
    return (new - state) / dt


# ---- the motor lag ----------------------------------------------------------------------------------
def exact_mean_square(w0, c, tau, h):
    """(1/h) int_0^h (c + (w0 - c) e^(-t/tau))^2 dt."""
    if tau == 0.0:
        return c * c
    d = w0 - c
    return c * c + 2 * c * d * tau / h * -math.expm1(-h / tau) + d * d * tau / (2 * h) * -math.expm1(-2 * h / tau)


@pytest.mark.parametrize("tau", [0.0, 1e-12, 1e-6, 1e-4, 1e-3, 3e-3, 5e-3, 0.02, 0.05, 1.0, 1e3])
def test_motor_lag_gives_the_exact_thrust_impulse_of_the_first_step_for_every_tau(tau):
    """A step of the command from hover: the first step's vertical velocity change is the exact integral of the
    lagged thrust (the former RK4 point sampling lost 15.7 % of it at tau = 0.1 ms and jumped at tau = 0)."""
    p = dataclasses.replace(BARE, motor_tau=tau)
    w0, c, h = p.hover_omega, 1.3 * p.hover_omega, 0.01
    new, motor = fly(Vehicle(params=p), in_air(), [w0] * 4, [c] * 4, dt=h)
    expected = h * (G - 4 * p.b * exact_mean_square(w0, c, tau, h) / p.m)
    assert abs(new[S.VZ] - expected) <= 1e-3 * abs(expected)
    # the thrust impulse's error is below 1.5e-4 of the step in squared speed (quadhover_env.motor)
    assert abs(new[S.VZ] - expected) <= 1.5e-4 * h * 4 * p.b * (c * c - w0 * w0) / p.m + 1e-15
    np.testing.assert_allclose(motor, c + (w0 - c) * (math.exp(-h / tau) if tau else 0.0), rtol=1e-12)


def test_the_stage_values_integrate_the_lagged_thrust_within_its_bound_for_every_tau():
    from quadhover_env.motor import interval_means, lag_coefficients

    h, worst = 0.01, 0.0
    for x in np.logspace(-3, 4, 2000):
        tau = h / x
        for w0, c in ((1.0, 0.0), (0.0, 1.0), (1.3, 1.0), (0.7, 1.0)):
            v = interval_means(w0, c, lag_coefficients(tau, h))
            simpson = (v[1] + 4 * v[3] + v[5]) / 6
            worst = max(worst, abs(simpson - exact_mean_square(w0, c, tau, h)) / abs(w0 * w0 - c * c))
            assert v[9] == pytest.approx(c + (w0 - c) * math.exp(-x), rel=1e-12, abs=1e-15)
    assert worst < 1.5e-4


def test_a_slow_motor_lag_keeps_rk4s_fourth_order():
    """tau = 50 ms >> h: a roll doublet's attitude error against 64 sub-steps falls ~16x per halving of h."""
    p = dataclasses.replace(BARE, motor_tau=0.05, motor_tau_down=0.08)
    v = Vehicle(params=p)
    w = p.hover_omega
    doublet = [[w * 1.1, w, w * 0.9, w]] * 10 + [[w * 0.9, w, w * 1.1, w]] * 10

    def roll(substeps):
        x, m = in_air(), np.full(4, w)
        for command in doublet:
            x, m = fly(v, x, m, command, substeps=substeps)
        return x

    ref = roll(64)
    errors = [np.max(np.abs(roll(k) - ref)[[S.PHI, S.P]]) for k in (1, 2, 4)]
    assert errors[0] < 5e-7
    assert errors[0] / errors[1] > 10 and errors[1] / errors[2] > 10


def test_motor_lag_is_continuous_as_tau_goes_to_zero():
    p = BARE
    ref, _ = fly(Vehicle(params=p), in_air(), [p.hover_omega] * 4, [1.2 * p.hover_omega] * 4)
    for tau in (1e-9, 1e-12, 1e-15):
        got, _ = fly(Vehicle(params=dataclasses.replace(p, motor_tau=tau)), in_air(), [p.hover_omega] * 4,
                     [1.2 * p.hover_omega] * 4)
        np.testing.assert_allclose(got, ref, rtol=1e-6, atol=1e-12)


def test_spin_down_follows_motor_tau_down_and_spin_up_motor_tau():
    p = dataclasses.replace(BARE, motor_tau=0.02, motor_tau_down=0.09)
    w0, h = p.hover_omega, 0.01
    commands = [1.2 * w0, 0.8 * w0, 1.1 * w0, 0.5 * w0]  # up, down, up, down
    _, motor = fly(Vehicle(params=p), in_air(), [w0] * 4, commands, dt=h)
    taus = [0.02, 0.09, 0.02, 0.09]
    np.testing.assert_allclose(motor, [c + (w0 - c) * math.exp(-h / t) for c, t in zip(commands, taus)], rtol=1e-12)
    assert p.spin_down_tau == 0.09 and BARE.spin_down_tau == BARE.motor_tau


# ---- ground effect --------------------------------------------------------------------------------------
def test_ground_effect_gain_is_cheeseman_bennett_clipped_at_half_a_radius():
    r = 0.165
    assert aero.ground_effect_gain(r, r) == pytest.approx(1 / (1 - 1 / 16))
    assert aero.ground_effect_gain(3 * r, r) == pytest.approx(1 / (1 - 1 / 144))
    assert aero.ground_effect_gain(0.5 * r, r) == pytest.approx(4 / 3)
    assert aero.ground_effect_gain(0.1 * r, r) == pytest.approx(4 / 3)  # clipped
    assert aero.ground_effect_gain(-1.0, r) == pytest.approx(4 / 3)


def test_ground_effect_raises_each_rotors_thrust_by_its_own_height():
    p = dataclasses.replace(BARE, rotor_radius=0.165)
    on = Vehicle(params=p, ground_effect=True, aero=RotorAero(hub_height=0.05))
    w = p.hover_omega
    for altitude in (0.1, 0.3, 1.0):
        acc = acceleration(on, in_air(altitude), [w] * 4)
        gain = 1 / (1 - (p.rotor_radius / (4 * (altitude + 0.05))) ** 2) if altitude + 0.05 > 0.0825 else 4 / 3
        assert acc[S.VZ] == pytest.approx(G - 4 * p.b * w * w * gain / p.m, rel=1e-6)
    # rolled right near the ground: the right rotor (3) is lower, gets more thrust and rolls the vehicle back
    phi, altitude = 0.1, 0.2
    acc = acceleration(on, in_air(altitude, phi=phi), [w] * 4)
    centre = altitude + 0.05 * math.cos(phi)
    g1 = aero.ground_effect_gain(centre + p.d * math.sin(phi), p.rotor_radius)  # left rotor, ry = -d
    g3 = aero.ground_effect_gain(centre - p.d * math.sin(phi), p.rotor_radius)
    assert acc[S.P] == pytest.approx(p.d * p.b * w * w * (g1 - g3) / p.Ix, rel=1e-5)
    assert acc[S.P] < 0
    off = acceleration(Vehicle(params=p), in_air(altitude), [w] * 4)
    assert off[S.VZ] == pytest.approx(G - 4 * p.b * w * w / p.m, rel=1e-6)


# ---- trim, frame drag, translational lift -------------------------------------------------------------------
def test_trim_force_and_torque_act_in_body_axes():
    p = BARE
    v = Vehicle(params=p, trim_force=(0.4, 0.0, 0.0), trim_torque=(0.02, -0.03, 0.01))
    w = p.hover_omega
    acc = acceleration(v, in_air(psi=math.pi / 2), [w] * 4)  # nose east: body x is world +y
    assert acc[S.VY] == pytest.approx(0.4 / p.m, rel=1e-6) and abs(acc[S.VX]) < 1e-9
    assert acc[S.P] == pytest.approx(0.02 / p.Ix, rel=1e-6)
    assert acc[S.Q] == pytest.approx(-0.03 / p.Iy, rel=1e-6)
    assert acc[S.R] == pytest.approx(0.01 / p.Iz, rel=1e-6)


def test_frame_drag_is_quadratic_in_airspeed():
    p = BARE
    c_xy, c_z, wind = 0.02, 0.04, 3.0
    v = Vehicle(params=p, aero=RotorAero(frame_drag_xy=c_xy, frame_drag_z=c_z))
    w = p.hover_omega
    acc = acceleration(v, in_air(), [w] * 4, wind=(wind, 0.0, 0.0))
    assert acc[S.VX] == pytest.approx(c_xy * wind * wind / p.m, rel=1e-6)  # pushed downwind
    acc = acceleration(v, in_air(), [w] * 4, wind=(0.0, 0.0, -wind))  # an updraft
    assert acc[S.VZ] == pytest.approx(G - 4 * p.b * w * w / p.m - c_z * wind * wind / p.m, rel=1e-6)


def test_translational_lift_adds_k_h_times_the_edgewise_airspeed_squared_per_rotor():
    p = BARE
    k_h, wind = 9e-3, 3.0
    v = Vehicle(params=p, aero=RotorAero(k_h=k_h))
    w = p.hover_omega
    acc = acceleration(v, in_air(), [w] * 4, wind=(wind, 0.0, 0.0))
    assert acc[S.VZ] == pytest.approx(G - (4 * p.b * w * w + 4 * k_h * wind * wind) / p.m, rel=1e-6)


# ---- the x layout -------------------------------------------------------------------------------------
@pytest.mark.parametrize("layout", ["+", "x"])
def test_the_kernels_torques_are_the_mixer_matrix_of_the_layout(layout):
    p = dataclasses.replace(BARE, layout=layout, Ix=0.05, Iy=0.09)
    rng = np.random.default_rng(1)
    for _ in range(5):
        w = rng.uniform(700, 1100, 4)
        acc = acceleration(Vehicle(params=p), in_air(), w)
        thrust, tx, ty, tz = mixer_matrix(p) @ (w * w)
        np.testing.assert_allclose([acc[S.VZ], acc[S.P], acc[S.Q], acc[S.R]],
                                   [G - thrust / p.m, tx / p.Ix, ty / p.Iy, tz / p.Iz], rtol=1e-5, atol=1e-6)


def test_x_layout_rotor_positions_and_directions():
    """x: 1 rear-left, 2 rear-right, 3 front-right, 4 front-left; the left pair rolls right, the front pair pitches
    up, the counter-clockwise pair (1, 3) yaws nose-right."""
    p = dataclasses.replace(BARE, layout="x")
    a = mixer_matrix(p)
    c = p.d / math.sqrt(2)
    np.testing.assert_allclose(a[1] / p.b, [c, -c, -c, c])  # tau_x = -sum ry f
    np.testing.assert_allclose(a[2] / p.b, [-c, -c, c, c])  # tau_y = sum rx f
    np.testing.assert_allclose(a[3] / p.k, [1, -1, 1, -1])


# ---- Gauss-Markov sensor noise -----------------------------------------------------------------------------
def test_correlated_noise_is_stationary_gauss_markov_with_the_given_std_and_time():
    """On the ground at rest the true observation is constant: the measured minus the true observation is the
    noise. Over 2048 copies its std is the given one at every step (from the first: stationary) and its lag-1
    correlation exp(-dt / tau); a white group (tau 0) stays uncorrelated."""
    sigma, tau, n, steps = 0.02, 0.05, 2048, 30
    vehicle = Vehicle(sensor=SensorNoise(position=sigma, tau_position=tau, velocity=0.1))
    env = QuadHoverVectorEnv(n, "hover", vehicle=vehicle, num_threads=1)
    obs, _ = env.reset(seed=5)
    true = env.sim.true_observation()
    action = np.full((n, 4), -1.0, dtype=np.float32)  # rotors off: it stays on the ground
    errors = [obs - true]
    for _ in range(steps):
        obs, *_ = env.step(action)
        errors.append(obs - env.sim.true_observation())
    e = np.array(errors, dtype=np.float64)  # (steps + 1, n, 12)
    pos, vel = e[:, :, 0:3].reshape(steps + 1, -1), e[:, :, 6:9].reshape(steps + 1, -1)
    assert np.all(np.abs(pos.std(axis=1) / sigma - 1) < 0.06)
    a = math.exp(-0.01 / tau)
    corr = np.mean([np.corrcoef(pos[k], pos[k + 1])[0, 1] for k in range(steps)])
    assert corr == pytest.approx(a, abs=0.01)
    assert abs(np.mean([np.corrcoef(vel[k], vel[k + 1])[0, 1] for k in range(steps)])) < 0.02


def test_sensor_correlation_times_are_not_scaled_with_the_noise():
    s = SensorNoise(position=0.01, tau_position=0.5)
    assert s.scaled(2.0) == SensorNoise(position=0.02, tau_position=0.5)
    assert not SensorNoise(tau_angle=1.0).active


# ---- the thrust margin -----------------------------------------------------------------------------------
def test_a_vehicle_below_the_thrust_margin_is_a_value_error_naming_thrust_to_weight():
    weak = dataclasses.replace(QuadParams(), omega_max=QuadParams().hover_omega * math.sqrt(1.3))
    with pytest.raises(ValueError, match="thrust-to-weight 1.300 is below min_thrust_to_weight 1.5"):
        Vehicle(params=weak)
    assert Vehicle(params=weak, min_thrust_to_weight=1.2).thrust_to_weight == pytest.approx(1.3)
    with pytest.raises(ValueError, match="min_thrust_to_weight must be a number >= 1"):
        Vehicle(min_thrust_to_weight=0.5)


def test_a_randomisation_whose_worst_vehicle_is_below_the_margin_is_a_value_error():
    heavy = Randomization.from_dict({"m": {"relative": (0.0, 0.4)}})  # realistic: T/W 2 / 1.4 = 1.43 at the top
    with pytest.raises(ValueError, match="thrust-to-weight 1.429 below min_thrust_to_weight 1.5"):
        gym.make("QuadHover-v0", vehicle="realistic", randomize=heavy)
    relaxed = Randomization.from_dict({"m": {"relative": (0.0, 0.4)}}, min_thrust_to_weight=1.4)
    env = gym.make("QuadHover-v0", vehicle="realistic", randomize=relaxed)
    _, info = env.reset(seed=0)
    assert info["vehicle"]["thrust_to_weight"] >= 1.4
    with pytest.raises(ValueError, match="thrust_to_weight"):
        Randomization.from_dict({"thrust_to_weight": (0.9, 2.0)})
    with pytest.raises(ValueError, match="thrust-to-weight 1.200 below"):
        Randomization.from_dict({"thrust_to_weight": (1.2, 2.0)}).check(VEHICLES["realistic"])


def test_info_reports_thrust_to_weight_in_the_single_and_the_vector_env():
    env = QuadHoverEnv("hover", vehicle="realistic", randomize="realistic")
    _, info = env.reset(seed=3)
    v = Vehicle.from_description(info["vehicle"] | {})
    assert info["vehicle"]["thrust_to_weight"] == pytest.approx(v.thrust_to_weight, rel=1e-12)
    assert 1.8 <= info["vehicle"]["thrust_to_weight"] <= 2.5
    vec = QuadHoverVectorEnv(3, "hover", vehicle="realistic", randomize="realistic")
    _, vinfo = vec.reset(seed=3)
    assert vinfo["vehicle"]["thrust_to_weight"][0] == info["vehicle"]["thrust_to_weight"]


def test_a_randomised_spin_up_constant_carries_a_tied_spin_down_constant_with_it():
    dist = Randomization.from_dict({"motor_tau": (0.02, 0.08)})
    env = QuadHoverEnv("hover", vehicle=Vehicle(params=QuadParams(motor_tau=0.05)), randomize=dist)
    _, info = env.reset(seed=1)
    assert info["vehicle"]["motor_tau_down"] == info["vehicle"]["motor_tau"] != 0.05


# ---- every effect on: determinism, vector copy i == single env seed + i ------------------------------------
EVERYTHING = dataclasses.replace(
    VEHICLES["realistic"], params=dataclasses.replace(VEHICLES["realistic"].params, layout="x"),
    trim_force=(0.3, -0.2, 0.1), aero=dataclasses.replace(VEHICLES["realistic"].aero, k_z=1e-5, k_flap=1e-6))


@pytest.mark.parametrize("vehicle", [EVERYTHING, VEHICLES["crazyflie"]], ids=["everything", "crazyflie"])
def test_every_effect_on_vector_copies_equal_single_envs_and_repeat(vehicle):
    n, steps = 3, 150
    randomize = "realistic" if vehicle is EVERYTHING else None
    vec = QuadHoverVectorEnv(n, "gust", vehicle=vehicle, randomize=randomize)
    singles = [QuadHoverEnv("gust", vehicle=vehicle, randomize=randomize) for _ in range(n)]
    vobs, _ = vec.reset(seed=11)
    for i, e in enumerate(singles):
        obs, _ = e.reset(seed=11 + i)
        np.testing.assert_array_equal(vobs[i], obs)
    hover = vec.sim.hover_action[:, None].copy()

    def actions(rng):  # near each copy's hover, so it takes off and flies
        return (hover + rng.uniform(-0.05, 0.15, (n, 4))).astype(np.float32)

    rng = np.random.default_rng(0)
    trace, flying = [], np.ones(n, bool)
    for _ in range(steps):
        a = actions(rng)
        vobs, vrew, vterm, _, vinfo = vec.step(a)
        trace.append(vobs.copy())
        for i in np.flatnonzero(flying):
            o, r, term, _, info = singles[i].step(a[i])
            np.testing.assert_array_equal(vobs[i], o)
            assert vrew[i] == r and vterm[i] == term
            np.testing.assert_array_equal(vinfo["state"][i], info["state"])
            flying[i] = not term
    assert np.min(np.array(trace)[:, :, 2]) < 0.9  # some copy took off (its altitude error below the 1 m of the ground)
    again = QuadHoverVectorEnv(n, "gust", vehicle=vehicle, randomize=randomize)
    again.reset(seed=11)
    rng = np.random.default_rng(0)
    for k in range(steps):
        obs, *_ = again.step(actions(rng))
        np.testing.assert_array_equal(obs, trace[k])


def test_the_realistic_presets_wind_moment_is_the_flapping_tilt_of_the_thrust_at_the_hub_once():
    """The double count fixed: in a headwind U at hover the pitching moment is that of the thrust tilted by
    a1s = 2.723e-3 rad per m/s, acting at the 7 mm hub: T a1s U h (8.1e-4 N.m per m/s), no second flapping term."""
    v = VEHICLES["realistic"]
    p, a = v.params, v.aero
    w, u = p.hover_omega, 1.0
    moment = rotor_aero_wrench(0, 0, 0, u, 0, 0, 0, 0, 0, 0, 0, 0, w, w, w, w, p.d, a.hub_height, a.k_d, a.k_z,
                               a.k_flap)[4]
    assert a.k_flap == 0.0
    assert moment == pytest.approx(p.weight * 2.723e-3 * u * 0.007, rel=1e-12)
    assert moment == pytest.approx(8.115e-4, rel=1e-3)
    # the linear horizontal drag at hover is the paper's 1 N/(m/s): drag_xy + the rotors' share
    assert p.drag_xy + 4 * w * a.k_d == pytest.approx(1.0, rel=1e-12)
    assert v.thrust_to_weight == pytest.approx(2.0)


# ---- rotor inertia ----------------------------------------------------------------------------------------
def test_rotor_spin_up_reacts_in_yaw_and_rotor_momentum_is_gyroscopic():
    """The rotors' angular momentum L = -J_r (w1 - w2 + w3 - w4) e3: spinning up the counter-clockwise pair (1, 3)
    yaws the body nose-right by J_r dW/dt; rolling with unequal pairs pitches it by -J_r W p."""
    j_r, tau, dw = 3e-5, 0.05, 50.0
    p = dataclasses.replace(BARE, k=1e-30, rotor_inertia=j_r, motor_tau=tau)  # no drag torque: the reaction alone
    v = Vehicle(params=p)
    w = p.hover_omega
    acc = (fly(v, in_air(), [w] * 4, [w + dw, w, w + dw, w], dt=1e-7)[0] - in_air()) / 1e-7
    assert acc[S.R] == pytest.approx(j_r * 2 * dw / tau / p.Iz, rel=1e-4)
    spin = 100.0  # W = w1 - w2 + w3 - w4
    x = in_air()
    x[S.P] = 0.5
    speeds = [w + spin / 4, w - spin / 4, w + spin / 4, w - spin / 4]
    acc = acceleration(Vehicle(params=dataclasses.replace(BARE, k=1e-30, rotor_inertia=j_r)), x, speeds)
    assert acc[S.Q] == pytest.approx((-j_r * spin * 0.5 - (p.Ix - p.Iz) * 0.5 * 0.0) / p.Iy, rel=1e-4)


@pytest.mark.parametrize("tau", [0.0, 1e-9, 1e-3, 0.05])
def test_rotor_inertia_conserves_the_angular_momentum_about_the_yaw_axis(tau):
    """Without drag torque, Iz r + L_z stays 0: a step of the counter-clockwise pair's speed by dw leaves the body
    yawing at J_r (2 dw_actual) / Iz, for every motor constant (an instant motor gives the whole impulse at once,
    in the first stage's share of the step)."""
    j_r, dw = 3e-5, 80.0
    p = dataclasses.replace(BARE, k=1e-30, rotor_inertia=j_r, motor_tau=tau)
    w = p.hover_omega
    x, m = in_air(), np.full(4, w)
    for _ in range(3):
        x, m = fly(Vehicle(params=p), x, m, [w + dw, w, w + dw, w])
    spin_change = (m[0] - w) + (m[2] - w) - (m[1] - w) - (m[3] - w)
    # exact for a fast lag (the interval means); a slow one keeps RK4's point values: Simpson's (h/tau)^4 / 2880
    assert x[S.R] == pytest.approx(j_r * spin_change / p.Iz, rel=1e-9 if tau < 1e-3 else 1e-6)


def test_state_derivative_follows_the_layout_as_the_kernel_does():
    from quadhover_env.dynamics import state_derivative

    p = dataclasses.replace(BARE, layout="x")
    w = np.array([900.0, 950.0, 870.0, 910.0])
    x = in_air(phi=0.1, theta=-0.05)
    np.testing.assert_allclose(state_derivative(x, w, p)[S.VX:], acceleration(Vehicle(params=p), x, w)[S.VX:],
                               rtol=1e-5, atol=1e-6)


def test_only_the_paper_vehicle_flies_the_paper_kernel():
    """A fleet of paper vehicles compiles a kernel without the lag, the full model and the sensors: any vehicle that
    has one of them (a motor lag alone, too) must not be flown by it."""
    lagging = Vehicle(params=QuadParams(motor_tau=0.05))
    assert QuadHoverEnv("hover").sim.paper_only
    for v in (lagging, Vehicle(params=QuadParams(rotor_inertia=1e-5)), VEHICLES["realistic"], VEHICLES["crazyflie"]):
        assert not QuadHoverEnv("hover", vehicle=v).sim.paper_only
    assert not QuadHoverEnv("hover", randomize={"m": (4.0, 4.5)}).sim.paper_only
    a, b = QuadHoverEnv("gust"), QuadHoverEnv("gust", vehicle=lagging)
    a.reset(seed=0)
    b.reset(seed=0)
    for _ in range(5):
        oa, *_ = a.step(np.full(4, 0.2, np.float32))
        ob, *_ = b.step(np.full(4, 0.2, np.float32))
    assert not np.array_equal(oa, ob)  # the lag is flown
