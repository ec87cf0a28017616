"""PID and LQR baselines: the linearisation, the Riccati gain against python-control, closed-loop hover, and
their gains and allocation derived from the vehicle (the Crazyflie: x layout, 136x lighter, lagging motors)."""

from __future__ import annotations

import dataclasses

import control
import numpy as np
import pytest
from scipy.signal import cont2discrete

from baselines.lqr import BRYSON_MAX, LQRHoverPolicy, bryson_weights, linearize, lqr_gain, with_motor_lag
from baselines.mixer import command_gains
from baselines.pid import ATTITUDE_BANDWIDTH, PIDHoverPolicy, tune
from quadhover_env import VEHICLES
from quadhover_env.dynamics import mixer_matrix, rotor_arms, thrust_wrench
from quadhover_env.params import QuadParams
from quadhover_env.rollout import rollout
from quadhover_env.scoring import score
from quadhover_env.spaces import O, action_to_omega
from quadhover_env.state import S

PARAMS = QuadParams()
CRAZYFLIE = VEHICLES["crazyflie"]


def test_observation_layout_is_state_error_layout():
    """The LQR law uses obs as the state error: the two index sets must line up."""
    assert [o.name for o in O][3:] == [s.name for s in S][3:]
    assert [int(o) for o in O] == [int(s) for s in S]


def test_linearisation_matches_hand_derivation():
    a, b = linearize(PARAMS)
    g, m = PARAMS.g, PARAMS.m
    assert a[S.VX, S.THETA] == pytest.approx(-g, rel=1e-6)  # pitch nose-up tilts thrust backwards
    assert a[S.VY, S.PHI] == pytest.approx(g, rel=1e-6)
    assert a[S.VZ, S.VZ] == pytest.approx(-PARAMS.drag_z / m, rel=1e-6)
    assert a[S.X, S.VX] == pytest.approx(1.0)
    assert a[S.PHI, S.P] == pytest.approx(1.0)
    w_h = PARAMS.hover_omega
    # thrust: dT/dw_i = 2 b w_h per rotor, acting up (-z)
    np.testing.assert_allclose(b[S.VZ], -2 * PARAMS.b * w_h / m, rtol=1e-6)
    assert b[S.P, 0] == pytest.approx(2 * PARAMS.d * PARAMS.b * w_h / PARAMS.Ix, rel=1e-6)
    assert b[S.R, 1] == pytest.approx(-2 * PARAMS.k * w_h / PARAMS.Iz, rel=1e-6)


def test_lqr_gain_matches_python_control_dlqr():
    a, b = linearize(PARAMS)
    ad, bd, *_ = cont2discrete((a, b, np.eye(12), np.zeros((12, 4))), 0.01, method="zoh")
    q, r = bryson_weights(PARAMS)
    k_ref, _, _ = control.dlqr(ad, bd, q, r)
    k = lqr_gain(PARAMS)
    np.testing.assert_allclose(k, k_ref, rtol=1e-6, atol=1e-9)
    assert np.max(np.abs(np.linalg.eigvals(ad - bd @ k))) < 1.0


@pytest.mark.parametrize("policy", [LQRHoverPolicy(), PIDHoverPolicy()], ids=repr)
def test_classical_baselines_hover_without_overshoot(policy):
    s = score(rollout(policy, "hover", [0]))
    assert s["crashed"][0] == 0.0
    assert s["overshoot"][0] < 1.0
    assert s["rise_time"][0] < 2.0
    assert s["steady_state_error"][0] < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("policy", [LQRHoverPolicy(), PIDHoverPolicy()], ids=repr)
def test_classical_baselines_survive_every_scenario(policy):
    for scenario in ("gust", "cosine_gust", "turbulence", "tilted"):
        s = score(rollout(policy, scenario, range(3)))
        assert s["crashed"].sum() == 0, scenario


def test_pid_state_is_integral_and_shaped_reference_and_resets_at_episode_start():
    pid = PIDHoverPolicy()
    w, dt = pid.bandwidth, 0.01
    obs = np.zeros((2, 12), np.float32)
    obs[:, O.EZ] = 1.0  # 1 m below the target, at rest: the reference starts here (d = e)
    _, state = pid.predict(obs)
    d_rate = -w * w * 1.0 * dt
    np.testing.assert_allclose(state[:, 1:], [[1.0 + d_rate * dt, d_rate]] * 2)
    np.testing.assert_allclose(state[:, 0], (1.0 - state[0, 1]) * dt)  # the integral of e - d
    later = state.copy()
    later[1] = [0.3, 0.2, -1.0]
    _, again = pid.predict(obs, state=later, episode_start=np.array([True, False]))
    np.testing.assert_allclose(again[0], state[0])  # copy 0 started over
    assert again[1, 1] < 0.2 and again[1, 0] > 0.3
    single, _ = pid.predict(obs[0])
    assert single.shape == (4,)


@pytest.mark.parametrize("mass_factor", [1.2, 1.5])
def test_pid_integral_removes_a_mass_offset_to_its_closed_form_steady_state(mass_factor):
    """Flown with the nominal model on a heavier vehicle, the thrust feed-forward falls short by
    m_true / m_nom - 1 of g; at rest the integral term must supply exactly that: Ki I = g (f - 1)."""
    import dataclasses

    from quadhover_env import VEHICLES
    from quadhover_env.vector_env import QuadHoverVectorEnv

    ideal = VEHICLES["ideal"]
    heavy = dataclasses.replace(ideal, params=dataclasses.replace(ideal.params, m=ideal.params.m * mass_factor))
    env = QuadHoverVectorEnv(1, "hover", vehicle=heavy)
    obs, _ = env.reset(seed=0)
    pid, state = PIDHoverPolicy(), None
    for _ in range(env.max_episode_steps - 1):
        action, state = pid.predict(obs, state=state)
        obs, _, terminated, _, _ = env.step(action)
        assert not terminated[0]
    assert abs(obs[0, O.EZ]) < 0.005 and abs(obs[0, O.VZ]) < 1e-3
    assert pid.ki * state[0, 0] == pytest.approx(PARAMS.g * (mass_factor - 1.0), rel=0.01)


def test_pid_integral_is_clamped_when_the_offset_is_beyond_its_authority():
    import dataclasses

    from baselines.pid import INTEGRAL_ACCEL_LIMIT
    from quadhover_env import VEHICLES

    ideal = VEHICLES["ideal"]
    heavy = dataclasses.replace(ideal, params=dataclasses.replace(ideal.params, m=ideal.params.m * 2.5))
    pid = PIDHoverPolicy()
    s = score(rollout(pid, "hover", [0], vehicle=heavy))
    assert s["crashed"][0] == 0.0  # it climbs as far as the clamp lets it, and stays up
    obs = np.zeros((1, 12), np.float32)
    obs[0, O.EZ] = 0.5
    state = np.array([[0.0, 0.0, 0.0]])
    for _ in range(3000):
        _, state = pid.predict(obs, state=state)
    assert pid.ki * state[0, 0] == pytest.approx(INTEGRAL_ACCEL_LIMIT)


@pytest.mark.parametrize("policy", [LQRHoverPolicy(), PIDHoverPolicy()], ids=repr)
def test_bad_observations_raise(policy):
    with pytest.raises(ValueError, match=r"\(12,\)"):
        policy.predict(np.zeros(11))
    with pytest.raises(ValueError, match="finite"):
        policy.predict(np.full(12, np.nan))


def test_pid_tuning_picks_the_fastest_bandwidth_within_one_percent_overshoot():
    best, rows = tune(bandwidths=[2.0, 4.0])
    assert best[0] == 4.0 and best[2] <= 1.0
    assert rows[0][1] > rows[1][1]  # a higher bandwidth rises faster


# ---- gains and allocation from the vehicle ---------------------------------------------------------
@pytest.mark.parametrize("params", [PARAMS, CRAZYFLIE.params], ids=["plus", "x"])
def test_the_linearisation_is_the_layouts_mixer_matrix(params):
    """dB/dw_i about hover: thrust and torques 2 w_h A[:, i] (A = mixer_matrix) over mass and inertia."""
    _, b = linearize(params)
    wrench = 2 * params.hover_omega * mixer_matrix(params)
    np.testing.assert_allclose(b[S.VZ], -wrench[0] / params.m, rtol=1e-6)
    for row, inertia, j in ((S.P, params.Ix, 1), (S.Q, params.Iy, 2), (S.R, params.Iz, 3)):
        np.testing.assert_allclose(b[row], wrench[j] / inertia, rtol=1e-6, atol=1e-9 * np.abs(wrench[j]).max())


def test_the_bryson_rotor_limit_is_a_share_of_the_vehicles_headroom():
    _, r = bryson_weights(PARAMS)
    assert r[0, 0] == 1.0 / 400.0**2  # the paper's vehicle: 0.4 x 1000 rad/s, as it always was
    _, r = bryson_weights(CRAZYFLIE.params)
    headroom = CRAZYFLIE.params.max_omega - CRAZYFLIE.params.hover_omega  # 474 rad/s
    assert r[0, 0] == pytest.approx(1.0 / (0.4 * headroom) ** 2)
    with pytest.raises(ValueError, match="rotor_headroom"):
        bryson_weights(PARAMS, {k: v for k, v in BRYSON_MAX.items() if k != "rotor_headroom"})


def closed_loop_radius(params, gain):
    """Spectral radius of the discrete loop: the vehicle's linearisation with its motor lag (12 + 3 states),
    under ``gain`` (4 x 12 on the state error, or 4 x 15 with the carried roll, pitch, yaw commands)."""
    from baselines.mixer import allocation

    a, b = linearize(params)
    a_lag, b_lag = with_motor_lag(a, b, params)
    ad, bd, *_ = cont2discrete((a_lag, b_lag, np.eye(15), np.zeros((15, 4))), 0.01, method="zoh")
    k_commands = np.linalg.solve(allocation(params), gain)  # rotor speeds -> mixer commands
    if k_commands.shape[1] == 12:
        k_commands = np.hstack([k_commands, np.zeros((4, 3))])
    return np.max(np.abs(np.linalg.eigvals(ad - bd @ k_commands)))


def test_the_lqr_of_a_lagging_vehicle_is_designed_with_the_lag_and_is_stable_with_it():
    """On the Crazyflie (108-136 ms motors) the 12-state gain, which ignores the lag, puts roll and pitch
    poles near -60 rad/s and goes unstable once the lag is in the loop; the gain designed with it does not."""
    params = CRAZYFLIE.params
    gain = lqr_gain(params)
    assert gain.shape == (4, 15)
    assert closed_loop_radius(params, gain) < 0.999
    instant = dataclasses.replace(params, motor_tau=0.0, motor_tau_down=None)
    assert closed_loop_radius(params, lqr_gain(instant)) > 1.0
    assert lqr_gain(PARAMS).shape == (4, 12)  # no lag: the 12-state design, unchanged


def test_the_lagged_model_has_the_rotors_spin_up_reaction_in_yaw_only():
    """tau_z = J_r sum_i s_i w_i' with w' = P m', m' = (v - m) / tau: a yaw command of 1 rad/s moves r' by
    4 J_r / (tau Iz) at once; roll and pitch commands leave the net spin (and r) alone."""
    from baselines.motor_lag import design_tau

    params = CRAZYFLIE.params
    a_lag, b_lag = with_motor_lag(*linearize(params), params)
    reaction = 4 * params.rotor_inertia / (design_tau(params) * params.Iz)
    assert b_lag[S.R, 3] == pytest.approx(reaction, rel=1e-12)
    np.testing.assert_allclose(b_lag[S.R, 1:3], 0.0, atol=1e-12 * reaction)
    plain, _ = with_motor_lag(*linearize(params), dataclasses.replace(params, rotor_inertia=0.0))
    assert a_lag[S.R, 14] - plain[S.R, 14] == pytest.approx(-reaction, rel=1e-9)


def test_the_pid_asks_the_env_for_the_torque_its_pd_wants_on_the_x_layout():
    params = dataclasses.replace(CRAZYFLIE.params, motor_tau=0.0, motor_tau_down=None)  # no lag compensation
    pid = PIDHoverPolicy(params)
    obs = np.zeros(12)
    obs[O.PHI], obs[O.Q], obs[O.PSI] = 0.05, -0.2, 0.02
    action, state = pid.predict(obs)
    assert state.shape == (1, 3)
    speeds = action_to_omega(action.astype(np.float64), params.max_omega)
    s = speeds**2
    _, tau_x, tau_y, tau_z = thrust_wrench(*(params.b * s), *s, rotor_arms(params.d, True), params.k)
    wa = ATTITUDE_BANDWIDTH
    assert tau_x == pytest.approx(params.Ix * wa**2 * -0.05, rel=0.02)
    assert tau_y == pytest.approx(params.Iy * -2 * wa * -0.2, rel=0.02)
    assert tau_z == pytest.approx(params.Iz * 3.0**2 * -0.02, rel=0.05)
    assert command_gains(params)[1] > command_gains(dataclasses.replace(params, layout="+"))[1]


def test_the_pid_pins_its_reference_to_the_vehicle_while_the_thrust_saturates():
    """1 m below the target at rest: the reference's first acceleration (w^2 = 16 m/s^2) is more than the
    Crazyflie's thrust-to-weight 1.53 allows, so the reference stays with the vehicle; the paper's vehicle
    (4.4) has the thrust and its reference moves off."""
    obs = np.zeros((1, 12))
    obs[0, O.EZ] = 1.0
    _, state = PIDHoverPolicy(CRAZYFLIE.params).predict(obs)
    assert state.shape == (1, 6)  # with the motor estimate (roll, pitch, yaw carried)
    np.testing.assert_array_equal(state[0, :3], [0.0, 1.0, 0.0])
    _, state = PIDHoverPolicy(PARAMS).predict(obs)
    assert state[0, 1] < 1.0 and state[0, 2] < 0.0


@pytest.mark.parametrize("policy", [PIDHoverPolicy, LQRHoverPolicy], ids=lambda p: p.__name__)
@pytest.mark.parametrize("scenario", ["hover", "gust", "tilted"])
def test_pid_and_lqr_hold_hover_on_the_crazyflie(policy, scenario):
    """Built from the Crazyflie's parameters and flown on it: no crash; take-off within 1 % overshoot,
    at the target within 1 mm; the 2 m/s vertical gust moves the PID 6 cm at most and the LQR 30 cm."""
    s = score(rollout(policy(CRAZYFLIE.params), scenario, [0], vehicle=CRAZYFLIE))
    assert s["crashed"][0] == 0.0
    assert s["steady_state_error"][0] < 1e-3
    if scenario != "tilted":
        assert s["overshoot"][0] < 1.0 and s["rise_time"][0] < 1.5
    if scenario == "gust":
        assert s["gust_peak_deviation"][0] < (0.06 if policy is PIDHoverPolicy else 0.3)
