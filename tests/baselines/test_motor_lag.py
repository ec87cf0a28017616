"""The controllers' motor model: its estimate follows the env's motors, and the lag compensation makes them
follow as the target lag (closed form)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from baselines import motor_lag
from baselines.mixer import mix
from baselines.pid import PIDHoverPolicy
from quadhover_env import VEHICLES
from quadhover_env.params import QuadParams
from quadhover_env.scenarios import DT
from quadhover_env.vector_env import QuadHoverVectorEnv

CRAZYFLIE = VEHICLES["crazyflie"]
SYMMETRIC = dataclasses.replace(CRAZYFLIE, params=dataclasses.replace(CRAZYFLIE.params, motor_tau_down=None))
"""The Crazyflie with one motor time constant (spin-down = spin-up), where the linear model is exact."""


def fly_pid(vehicle, steps=150):
    """The PID's motor estimate and the differential commands the env's rotors carry, step by step (tilted)."""
    env = QuadHoverVectorEnv(2, "tilted", vehicle=vehicle)
    obs, _ = env.reset(seed=[0, 1])
    pid, state = PIDHoverPolicy(vehicle.params), None
    estimates, carried = [], []
    for _ in range(steps):
        action, state = pid.predict(obs, state=state)
        obs, *_ = env.step(action)
        estimates.append(state[:, 3:].copy())
        carried.append(motor_lag.carried_commands(env.sim.rotor_speeds, vehicle.params))
    return np.array(estimates), np.array(carried)


def test_the_estimate_is_the_env_rotors_differential_speeds_with_one_time_constant():
    estimates, carried = fly_pid(SYMMETRIC)
    assert np.abs(carried).max() > 20.0  # the tilted start asks for tens of rad/s of roll and pitch
    np.testing.assert_allclose(estimates, carried, atol=1e-6)


def test_with_spin_up_and_spin_down_constants_the_estimate_stays_close():
    """Spin-up 136 ms, spin-down 108 ms, modelled as their mean: within 10 % of the largest command."""
    estimates, carried = fly_pid(CRAZYFLIE)
    assert np.abs(estimates - carried).max() < 0.1 * np.abs(carried).max()


def test_the_lead_makes_the_rotors_follow_as_the_target_lag():
    params = SYMMETRIC.params
    target = 0.02
    estimate = np.array([[10.0, -5.0, 2.0]])
    wanted = np.array([[40.0, 15.0, -8.0]])
    command = motor_lag.lead(wanted, estimate, params, target)
    speeds = mix(0.0, *command.T, params)  # within the motor range: nothing clipped
    after = motor_lag.advance(estimate, speeds, params)
    np.testing.assert_allclose(after, wanted + (estimate - wanted) * math.exp(-DT / target), rtol=1e-12)
    gain = (1 - math.exp(-DT / target)) / (1 - motor_lag.decay(CRAZYFLIE.params))
    assert gain == pytest.approx(5.0, abs=0.1)  # the Crazyflie's 108-136 ms motors made a 20 ms lag


def test_motors_as_fast_as_the_target_are_left_alone():
    fast = dataclasses.replace(SYMMETRIC.params, motor_tau=0.005)
    wanted = np.array([[40.0, 15.0, -8.0]])
    np.testing.assert_array_equal(motor_lag.lead(wanted, np.zeros((1, 3)), fast, 0.02), wanted)
    assert not motor_lag.has_lag(QuadParams()) and motor_lag.has_lag(CRAZYFLIE.params)
    p = CRAZYFLIE.params  # spin-up 136 ms, spin-down 108 ms: the linear model takes their mean
    assert motor_lag.design_tau(p) == pytest.approx(0.122, abs=1e-3) and p.spin_down_tau < p.motor_tau


def test_the_estimate_starts_at_equal_rotors_and_restarts_with_an_episode():
    assert motor_lag.start_or_resume(None, None, 2).tolist() == [[0.0] * 3] * 2
    carried = np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0]])
    again = motor_lag.start_or_resume(carried, np.array([True, False]), 2)
    assert again.tolist() == [[0.0] * 3, [4.0, 5.0, 6.0]]
