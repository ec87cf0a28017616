"""The batched simulation core shared by :class:`QuadHoverEnv` (N = 1) and :class:`QuadHoverVectorEnv`.

It holds the arrays of N vehicles -- state, target, step counter, wind process, and per vehicle its
parameter row, motor speeds, delay line, sensor model and action history -- and advances all of
them with one call of the compiled kernel. It knows nothing of Gymnasium.

Randomness at a reset: vehicle ``index[j]`` draws only from ``rngs[j]``, in this order: the initial
state (the scenario), the wind realisation, the vehicle (if ``randomize``), then the sensor's noise
key and biases (if its sensor model is on). The ideal vehicle without randomisation draws exactly
what earlier releases drew.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import kernel
from .params import N_PARAMS, QuadParams
from .randomization import Randomization, get_randomization
from .scenarios import DT, Scenario
from .spaces import N_ACTION, N_OBS, omega_to_action
from .state import N_STATE
from .vehicle import N_SENSOR, Vehicle

SUBSTEPS = 1
"""RK4 sub-steps per 10 ms control step. One suffices: against solve_ivp (DOP853, rtol 1e-10) the
position error over a 30 s gust episode is 2e-9 m (2 sub-steps: 1e-10 m), far inside the 1 mm the
benchmark needs, and the open-loop dynamics have no fast modes (the linear drag's time constant is
m / c_z = 2.2 s). See tests/test_dynamics.py and docs/physics.md. The motor lag needs no sub-steps
either: it is solved exactly (see :mod:`quadhover_env.kernel`)."""

MAX_ACTION_HISTORY = 100
"""Largest ``action_history`` (1 s of commands)."""


def check_action_history(k) -> int:
    """``action_history`` must be an int in [0, MAX_ACTION_HISTORY]."""
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, (int, np.integer)) or not 0 <= k <= MAX_ACTION_HISTORY:
        raise ValueError(f"action_history must be an int in [0, {MAX_ACTION_HISTORY}] (the number of past actions "
                         f"appended to the observation), got {k!r}")
    return int(k)


class HoverSimulator:
    """N quadrotors flying one scenario."""

    def __init__(self, num_envs: int, scenario: Scenario, vehicle=None,
                 substeps: int = SUBSTEPS, randomize: Randomization | str | dict | None = None,
                 action_history: int = 0, params: QuadParams | None = None):
        if int(num_envs) < 1:
            raise ValueError(f"num_envs must be >= 1, got {num_envs!r}")
        if int(substeps) < 1:
            raise ValueError(f"substeps must be >= 1, got {substeps!r}")
        self.num_envs = n = int(num_envs)
        self.scenario = scenario
        if isinstance(vehicle, (list, tuple)):  # one vehicle per copy
            if len(vehicle) != n:
                raise ValueError(f"vehicle: a list needs one vehicle per copy ({n}), got {len(vehicle)}")
            bases = [scenario.resolve_vehicle(v, params) for v in vehicle]
        else:
            bases = [scenario.resolve_vehicle(vehicle, params)] * n
        self.base_vehicles: list[Vehicle] = bases
        """Each copy's base vehicle (with the scenario's ``param_overrides``); it flies it or a draw around it."""
        self.vehicle = bases[0]
        """The base vehicle of copy 0 (of every copy unless a list was given)."""
        self.params = self.vehicle.params
        self.randomize = get_randomization(randomize)
        if self.randomize is not None:
            for base in dict.fromkeys(bases):
                self.randomize.check(base)
        self.action_history = check_action_history(action_history)
        self.substeps = int(substeps)
        self.dt = DT
        max_delay = max(max(b.delay_steps for b in bases), (self.randomize.max_delay or 0) if self.randomize else 0)

        self.vehicles: list[Vehicle] = list(bases)
        """The vehicle each copy flies this episode."""
        self.vehicle_values: list[dict[str, float]] = [{} for _ in range(n)]
        """The randomised values each copy drew at its last reset (empty without ``randomize``)."""
        self.description_keys: tuple[str, ...] = tuple(self.vehicle.describe())
        """Names of the columns of :attr:`description`."""
        unique = {v: (list(v.describe().values()), v.as_array(), self._hover_action(v), v.sensor.as_array()[0])
                  for v in dict.fromkeys(bases)}
        self.description = np.array([unique[v][0] for v in bases])
        """(N, F): every number of each copy's vehicle this episode (``Vehicle.describe``), for ``info``."""
        self.prm = np.array([unique[v][1] for v in bases])
        self.hover_action = np.array([unique[v][2] for v in bases])
        self.delay = np.array([v.delay_steps for v in bases], dtype=np.int64)
        self.line = np.zeros((n, max_delay + 1, N_ACTION))
        self.sensing = np.array([v.sensor.active for v in bases])
        self.sensor = np.array([unique[v][3] for v in bases])
        self.bias = np.zeros((n, N_OBS))
        self.keys = np.zeros(n, dtype=np.uint64)
        self.history = np.zeros((n, self.action_history, N_ACTION), dtype=np.float32)

        self.state = np.zeros((n, N_STATE))
        self.target = np.tile(np.asarray(scenario.target, dtype=np.float64), (n, 1))
        self.steps = np.zeros(n, dtype=np.int64)
        self.wind = np.zeros((n, 3))
        self.rotor_speeds = np.zeros((n, 4))
        """Actual rotor speeds (N, 4), rad/s: the motor state (equal to the command with instant motors)."""
        self.command = np.zeros((n, 4))
        """The rotor-speed commands (N, 4) that reached the motors in the last step (after the delay)."""
        self.obs = np.zeros((n, N_OBS), dtype=np.float32)
        """The measured observation (N, 12) (the true one for a vehicle without sensor noise)."""
        self.reward = np.zeros(n)
        self.code = np.zeros(n, dtype=np.int64)
        self._wind_process = scenario.wind.process(n, DT)
        assert self.prm.shape == (n, N_PARAMS) and self.sensor.shape == (n, N_SENSOR)

    @staticmethod
    def _hover_action(vehicle: Vehicle) -> float:
        return float(omega_to_action(vehicle.params.hover_omega, vehicle.params.max_omega))

    @property
    def time(self) -> np.ndarray:
        """(N,) time since each episode start, s."""
        return self.steps * self.dt

    @property
    def observation_size(self) -> int:
        """Length of the observation: 12 + 4 per remembered action."""
        return N_OBS + N_ACTION * self.action_history

    def observation(self, index=None) -> np.ndarray:
        """A new array of the observation the policy sees (all copies, or rows ``index``)."""
        obs = self.obs if index is None else self.obs[index]
        if not self.action_history:
            return obs.copy()
        hist = self.history if index is None else self.history[index]
        return np.concatenate([obs, hist.reshape(len(obs), -1)], axis=1)

    def true_observation(self) -> np.ndarray:
        """(N, 12) float32: the observation without sensor noise (what the reward sees)."""
        out = np.empty((self.num_envs, N_OBS), dtype=np.float32)
        kernel.observe(self.state, self.target, out)
        return out

    def vehicle_info(self, i: int | None = None):
        """``info["vehicle"]``: {name: float} for copy ``i``, or {name: (N,) array} for all copies."""
        if i is None:
            return {k: self.description[:, j].copy() for j, k in enumerate(self.description_keys)}
        return {k: float(self.description[i, j]) for j, k in enumerate(self.description_keys)}

    def reset(self, index: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes for the vehicles in ``index``; vehicle index[j] draws only from rngs[j]."""
        index = np.asarray(index, dtype=np.int64)
        for j, i in enumerate(index):
            self.state[i] = self.scenario.sample_initial_state(rngs[j])
        self._wind_process.reset(index, rngs)
        for j, i in enumerate(index):
            self._reset_vehicle(int(i), rngs[j])
        self.steps[index] = 0
        self.wind[index] = 0.0
        kernel.observe_measured(index, self.state, self.target, self.obs, self.sensing, self.sensor, self.bias,
                                self.keys)

    def _reset_vehicle(self, i: int, rng: np.random.Generator) -> None:
        vehicle = self.base_vehicles[i]
        if self.randomize is not None:
            vehicle, self.vehicle_values[i] = self.randomize.sample(vehicle, rng)
            self.vehicles[i] = vehicle
            self.prm[i] = vehicle.as_array()
            self.hover_action[i] = self._hover_action(vehicle)
            self.delay[i] = vehicle.delay_steps
            self.sensing[i] = vehicle.sensor.active
            self.sensor[i] = vehicle.sensor.as_array()[0]
            self.description[i] = list(vehicle.describe().values())
        if self.sensing[i]:
            self.keys[i] = rng.integers(0, 2**64, dtype=np.uint64)
            bias_std = np.repeat(vehicle.sensor.as_array()[1], 3)
            self.bias[i] = bias_std * rng.standard_normal(N_OBS)
        # motors at rest on the ground; at hover speed for a start in the air (it was hovering)
        speed = vehicle.params.hover_omega if self.scenario.airborne else 0.0
        self.rotor_speeds[i] = speed
        self.command[i] = speed
        self.line[i] = speed
        self.history[i] = omega_to_action(speed, vehicle.params.max_omega)

    def step(self, action: np.ndarray) -> None:
        """Advance every vehicle by one control step; results land in ``obs``, ``reward``, ``code``."""
        self.wind[:] = self._wind_process.velocity(self.steps * self.dt)
        kernel.step(
            self.state, action, self.wind, self.target, self.prm, self.dt, self.substeps,
            self.hover_action, self.obs, self.reward, self.code, self.rotor_speeds,
            self.steps, self.delay, self.line, self.command, self.sensing, self.sensor, self.bias, self.keys,
        )
        if self.action_history:
            self.history[:, 1:] = self.history[:, :-1]
            self.history[:, 0] = np.clip(action, -1.0, 1.0)
        self.steps += 1


def check_action(action, num_envs: int | None) -> np.ndarray:
    """Validate an action (4,) or (N, 4): finite numbers of the right shape, else ValueError."""
    arr = np.asarray(action, dtype=np.float64)
    expected = (N_ACTION,) if num_envs is None else (num_envs, N_ACTION)
    if arr.shape != expected:
        raise ValueError(f"action must have shape {expected}, got shape {arr.shape}: {action!r}")
    if not np.isfinite(arr).all():
        raise ValueError(f"action must be finite (NaN/inf is not a command), got {action!r}")
    return arr.reshape(-1, N_ACTION)
