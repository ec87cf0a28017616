"""The layout-aware mixer: its allocation comes from the vehicle's mixer_matrix, and a pure collective,
roll, pitch or yaw command gives the wrench it should on the + and the x layout, in closed form."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from baselines.mixer import COMMANDS, allocation, command_gains, mix, mix_to_action
from quadhover_env import VEHICLES
from quadhover_env.dynamics import mixer_matrix, rotor_arms, rotor_wrench, thrust_wrench
from quadhover_env.params import QuadParams
from quadhover_env.spaces import action_to_omega

PLUS = QuadParams()
X = VEHICLES["crazyflie"].params
LAYOUTS = {"+": PLUS, "x": X}

PAPER_TABLE = np.array([  # the paper's + mixer as it was written by hand: u_T, roll, pitch, yaw
    [1.0, 1.0, 0.0, 1.0],  # rotor 1 (left)
    [1.0, 0.0, -1.0, -1.0],  # rotor 2 (rear)
    [1.0, -1.0, 0.0, 1.0],  # rotor 3 (right)
    [1.0, 0.0, 1.0, -1.0],  # rotor 4 (front)
])
X_TABLE = np.array([  # the x layout: 1 rear-left, 2 rear-right, 3 front-right, 4 front-left
    [1.0, 1.0, -1.0, 1.0],
    [1.0, -1.0, -1.0, -1.0],
    [1.0, -1.0, 1.0, 1.0],
    [1.0, 1.0, 1.0, -1.0],
])


def env_wrench(speeds, params):
    """(T, tau_x, tau_y, tau_z) the env's dynamics give for rotor speeds (4,) on the vehicle's layout."""
    s = np.asarray(speeds, dtype=float) ** 2
    return np.array(thrust_wrench(*(params.b * s), *s, rotor_arms(params.d, params.layout == "x"), params.k))


def test_the_allocation_is_the_papers_table_on_plus_and_every_rotor_on_x():
    np.testing.assert_array_equal(allocation(PLUS), PAPER_TABLE)
    assert not np.signbit(allocation(PLUS)[PAPER_TABLE == 0]).any()  # zeros without a sign: bit-identical sums
    np.testing.assert_array_equal(allocation(X), X_TABLE)
    assert COMMANDS == ("collective", "roll", "pitch", "yaw")


@pytest.mark.parametrize("layout", LAYOUTS)
def test_each_command_moves_only_its_own_wrench_component_to_first_order(layout):
    """A P is diagonal: the columns of P are mixer_matrix's inverse up to a scale each."""
    params = LAYOUTS[layout]
    ap = mixer_matrix(params) @ allocation(params)
    np.testing.assert_allclose(ap - np.diag(np.diag(ap)), 0.0, atol=1e-15 * np.abs(ap).max())
    np.testing.assert_allclose(command_gains(params), 2 * params.hover_omega * np.diag(ap), rtol=1e-15)


def test_command_gains_are_the_closed_form_of_each_layout():
    w, b, d, k = PLUS.hover_omega, PLUS.b, PLUS.d, PLUS.k
    gains = command_gains(PLUS)
    assert gains.tolist() == [8 * b * w, 4 * d * b * w, 4 * d * b * w, 8 * k * w]  # bit for bit: eqs (6)-(9)
    w, b, c, k = X.hover_omega, X.b, X.d / math.sqrt(2), X.k
    np.testing.assert_allclose(command_gains(X), [8 * b * w, 8 * c * b * w, 8 * c * b * w, 8 * k * w], rtol=1e-12)
    # the same arm: an x-layout roll command moves four rotors, a + one two, for sqrt(2) times the torque
    x_of_plus = dataclasses.replace(PLUS, layout="x")
    assert command_gains(x_of_plus)[1] / command_gains(PLUS)[1] == pytest.approx(math.sqrt(2), rel=1e-12)


def closed_form(layout, axis, u, params):
    """The exact wrench of command ``axis`` alone, size u, speeds w_h + u P[:, axis] (squares expanded)."""
    w, b, k = params.hover_omega, params.b, params.k
    lever = params.d if layout == "+" else params.d / math.sqrt(2)
    hover = 4 * b * w * w
    if axis == 0:
        return [4 * b * (w + u) ** 2, 0.0, 0.0, 0.0]
    if axis == 3:
        return [hover + 4 * b * u * u, 0.0, 0.0, 8 * k * w * u]
    if layout == "+":  # two rotors move: second-order yaw +-2 k u^2 and thrust 2 b u^2
        torque = [4 * lever * b * w * u, 0.0] if axis == 1 else [0.0, 4 * lever * b * w * u]
        return [hover + 2 * b * u * u, *torque, (2 if axis == 1 else -2) * k * u * u]
    torque = [8 * lever * b * w * u, 0.0] if axis == 1 else [0.0, 8 * lever * b * w * u]
    return [hover + 4 * b * u * u, *torque, 0.0]  # four rotors move: no yaw, thrust 4 b u^2


@settings(max_examples=60, deadline=None)
@given(layout=st.sampled_from(list(LAYOUTS)), axis=st.sampled_from([0, 1, 2, 3]), u=st.floats(-300.0, 300.0))
def test_a_pure_command_gives_its_closed_form_wrench(layout, axis, u):
    params = LAYOUTS[layout]
    commands = [0.0, 0.0, 0.0, 0.0]
    commands[axis] = u
    speeds = mix(*commands, params)
    expected = closed_form(layout, axis, u, params)
    scale = 4 * params.b * params.hover_omega ** 2  # hover thrust; torques compared at the same absolute size
    np.testing.assert_allclose(mixer_matrix(params) @ speeds**2, expected, rtol=1e-9, atol=1e-9 * scale * params.d)
    np.testing.assert_allclose(env_wrench(speeds, params), expected, rtol=1e-9, atol=1e-9 * scale * params.d)
    if layout == "+":  # and the paper's eqs (6)-(9), which the env flies the + layout with
        np.testing.assert_allclose(rotor_wrench(*speeds, params.b, params.d, params.k), expected, rtol=1e-9,
                                   atol=1e-9 * scale * params.d)


@pytest.mark.parametrize("layout", LAYOUTS)
@pytest.mark.parametrize("axis", [1, 2, 3])
def test_a_torque_divided_by_its_gain_is_the_torque_the_env_applies(layout, axis):
    """What the PID and LQR rely on: u = tau / G on one axis gives that torque (exactly: the second-order
    terms of one command fall on the thrust and, on +, the yaw) and no other."""
    params = LAYOUTS[layout]
    tau = 2e-3 * params.weight * params.d
    commands = [0.0, 0.0, 0.0, 0.0]
    commands[axis] = tau / command_gains(params)[axis]
    wrench = env_wrench(mix(*commands, params), params)
    assert wrench[axis] == pytest.approx(tau, rel=1e-9)
    others = [a for a in (1, 2) if a != axis]
    np.testing.assert_allclose(wrench[others], 0.0, atol=1e-12 * tau)


def test_mix_to_action_clips_at_the_motor_limits_and_batches():
    for params in LAYOUTS.values():
        assert mix_to_action(1e5, 0.0, 0.0, 0.0, params).tolist() == [1.0] * 4
        assert mix_to_action(-1e5, 0.0, 0.0, 0.0, params).tolist() == [-1.0] * 4
        hover = action_to_omega(mix_to_action(0.0, 0.0, 0.0, 0.0, params), params.max_omega)
        np.testing.assert_allclose(hover, params.hover_omega, rtol=1e-12)
        assert mix(np.zeros((2, 3)), 1.0, np.arange(3.0), 0.0, params).shape == (2, 3, 4)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_the_fuzzy_controllers_allocate_through_the_same_mixer(layout):
    """The compiled fuzzy law's rotor speeds are mix() of its own commands, on either layout."""
    from baselines import FuzzyHoverPolicy

    params = LAYOUTS[layout]
    policy = FuzzyHoverPolicy("paper", params)
    obs = np.random.default_rng(0).uniform(-0.2, 0.2, (50, 12))
    actions = policy.predict(obs)[0]
    np.testing.assert_allclose(actions, mix_to_action(*policy.commands(obs), params).astype(np.float32), atol=1e-7)
