"""The batched simulation core shared by :class:`QuadHoverEnv` (N = 1) and :class:`QuadHoverVectorEnv`.

It holds the arrays of N vehicles -- state, target, step counter, wind process, and per vehicle its
parameter row, motor speeds, delay line, sensor model and action history -- and advances all of
them with one call of the compiled kernel. It knows nothing of Gymnasium.

The copies may fly different scenarios (one per copy): each copy has its scenario's target, start
distribution, start in the air or on the ground, and wind, drawn by one wind process per distinct
scenario over its copies; the kernel is per-vehicle, so a mix still steps in one compiled call.

Randomness at a reset: vehicle ``index[j]`` draws only from ``rngs[j]``, in this order: the initial
state (the scenario), the wind realisation, the vehicle (if ``randomize``), then the sensor's noise
key and biases (if its sensor model is on). The ideal vehicle without randomisation draws only the
initial state and the wind, so its recorded trajectories (tests/data) stay as they are.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from . import kernel
from .options import EnvOptions
from .scenarios import DT, Scenario, get_scenario
from .spaces import INTEGRAL_LIMIT, N_ACTION, N_INTEGRAL, N_OBS, O, omega_to_action
from .state import N_STATE
from .validation import check_int
from .vehicle import DESCRIPTION_KEYS, N_SENSOR, P, Vehicle
from .wind import NoWind

__all__ = ["HoverSimulator", "check_action", "per_copy_scenarios", "thrust_to_weight"]


def per_copy_scenarios(scenario, num_envs: int) -> tuple[Scenario, ...]:
    """One scenario per copy from ``scenario``: a name or :class:`Scenario` (every copy), or a list of
    ``num_envs`` names / scenarios (copy i flies ``scenario[i]``); ValueError naming ``scenario`` otherwise."""
    if isinstance(scenario, (str, Scenario)):
        return (get_scenario(scenario),) * num_envs
    if not isinstance(scenario, (list, tuple)):
        raise ValueError(f"scenario must be a name, a Scenario or a list of {num_envs} of them (one per copy), "
                         f"got {scenario!r}")
    if len(scenario) != num_envs:
        raise ValueError(f"scenario: a list needs one scenario per copy ({num_envs}), got {len(scenario)}"
                         + ("" if scenario else " (an empty list)"))
    out = []
    for i, s in enumerate(scenario):
        if not isinstance(s, (str, Scenario)):
            raise ValueError(f"scenario[{i}] must be a name or a Scenario, got {s!r}")
        try:
            out.append(get_scenario(s))
        except ValueError as err:
            raise ValueError(f"scenario[{i}]: {err}") from None
    return tuple(out)


def _rows(index: np.ndarray):
    """``index`` (sorted ints) as a slice if it is a contiguous run (a view: cheaper to read and write)."""
    if len(index) and index[-1] - index[0] + 1 == len(index):
        return slice(int(index[0]), int(index[-1]) + 1)
    return index


class HoverSimulator:
    """N quadrotors, each flying its scenario (one for all, or one per copy)."""

    def __init__(self, num_envs: int, options: EnvOptions, num_threads: int | None = None):
        if not isinstance(options, EnvOptions):
            raise ValueError(f"options must be an EnvOptions (quadhover_env.EnvOptions), got {options!r}")
        self.num_envs = n = check_int("num_envs", num_envs, 1, meaning="the number of copies")
        self.options = options
        """Every option of the env (:class:`~quadhover_env.options.EnvOptions`)."""
        self.frame_skip = options.frame_skip
        """Control periods (10 ms each) per :meth:`step`, the action held over them (1: one period)."""
        substeps = options.substeps
        vehicle, params = options.vehicle, options.params
        self.scenarios = scenarios = per_copy_scenarios(options.scenario, n)
        """Each copy's scenario."""
        self.scenario = scenarios[0]
        """The scenario of copy 0 (of every copy unless a list was given)."""
        distinct = list({id(s): s for s in scenarios}.values())  # in order of first use
        self.mixed = len(distinct) > 1
        """Whether the copies fly more than one scenario."""
        if isinstance(vehicle, (list, tuple)):  # one vehicle per copy
            if len(vehicle) != n:
                raise ValueError(f"vehicle: a list needs one vehicle per copy ({n}), got {len(vehicle)}")
            bases = [s.resolve_vehicle(v, params) for s, v in zip(scenarios, vehicle)]
        else:
            resolved = {id(s): s.resolve_vehicle(vehicle, params) for s in distinct}
            bases = [resolved[id(s)] for s in scenarios]
        self.base_vehicles: list[Vehicle] = bases
        """Each copy's base vehicle (with the scenario's ``param_overrides``); it flies it or a draw around it."""
        self.vehicle = bases[0]
        """The base vehicle of copy 0 (of every copy unless a list was given)."""
        self.params = self.vehicle.params
        self.randomize = options.randomize
        if self.randomize is not None:
            for base in dict.fromkeys(bases):
                self.randomize.check(base)
        self.action_history = options.action_history
        self.error_integral = options.error_integral
        """Whether the observation ends with the integrals of the observed position errors."""
        self.integral_zone = options.integral_zone
        """An error entry is integrated only while its magnitude is at most this, m (0: always)."""
        self.reward_weights = options.reward_weights
        """The weights of the reward's terms (:class:`~quadhover_env.reward.RewardWeights`)."""
        self._weights = self.reward_weights.as_array()
        self.substeps = substeps
        self.dt = DT
        max_delay = max(max(b.delay_steps for b in bases), (self.randomize.max_delay or 0) if self.randomize else 0)

        self.description_keys: tuple[str, ...] = DESCRIPTION_KEYS
        """Names of the columns of :attr:`description`."""
        unique = {v: list(v.describe().values()) for v in dict.fromkeys(bases)}
        self._base_description = np.array([unique[v] for v in bases])
        self._floating_limit = np.array([v.params.omega_max is None for v in bases])
        self.description = self._base_description.copy()
        """(N, F): every number of each copy's vehicle this episode (``Vehicle.describe``, columns
        :class:`~quadhover_env.vehicle.P`): what ``info`` reports and the kernel reads."""
        self._bias_std = self.description[:, P.noise_bias_position:P.noise_bias_position + N_SENSOR]  # a view
        self.hover_action = np.empty(n)
        self.hover_omega = np.empty(n)
        """(N,) each copy's hover rotor speed this episode, rad/s."""
        self.sensing = np.empty(n, dtype=bool)
        self._pack(np.arange(n))
        self.line = np.zeros((n, max_delay + 1, N_ACTION))
        self.bias = np.zeros((n, N_OBS))
        self.keys = np.zeros(n, dtype=np.uint64)
        self.drift = np.zeros((n, N_OBS))
        self._derived = np.zeros((n, int(kernel.D.END)))  # the kernel's per-vehicle constants (kernel.derive)
        """(N, 12) the time-correlated part of each copy's sensor noise (Gauss-Markov state; 0 for white groups)."""
        self.history = np.zeros((n, self.action_history, N_ACTION), dtype=np.float32)
        self._last_action = np.zeros((n, N_ACTION))  # the previous clipped actions (only with an action_rate weight)
        self.integral = np.zeros((n, N_INTEGRAL if self.error_integral else 0))
        """(N, 3) the time integral of each copy's observed position error (O.EX, O.EY, O.EZ) over its episode,
        m.s, each clipped to +-:data:`~quadhover_env.spaces.INTEGRAL_LIMIT` (N, 0 without ``error_integral``)."""

        self.state = np.zeros((n, N_STATE))
        self.target = np.array([s.target for s in scenarios], dtype=np.float64)
        self.airborne = np.array([s.airborne for s in scenarios])
        """(N,) whether each copy's episodes start in the air (hovering) rather than on the ground."""
        self.wind_models = np.array([s.wind.name for s in scenarios])
        """(N,) str: the name of each copy's wind model."""
        periods = np.array([s.max_episode_steps for s in scenarios], dtype=np.int64)
        self.max_episode_steps = -(-periods // self.frame_skip)
        """(N,) each copy's scenario's time limit in steps: duration / 0.01 s control periods, divided by
        ``frame_skip`` and rounded up."""
        self.steps = np.zeros(n, dtype=np.int64)
        self.wind = np.zeros((n, 3))
        self.rotor_speeds = np.zeros((n, 4))
        """Actual rotor speeds (N, 4), rad/s: the motor state (equal to the command with instant motors)."""
        self.command = np.zeros((n, 4))
        """The rotor-speed commands (N, 4) that reached the motors in the last step (after the delay)."""
        self.obs = np.zeros((n, N_OBS), dtype=np.float32)
        """The measured observation (N, 12) (the true one for a vehicle without sensor noise)."""
        self.reward = np.zeros(n)
        """(N,) the reward of the last step: the mean of its control periods' rewards."""
        self.code = np.zeros(n, dtype=np.int64)
        """(N,) the episode-end code of the last step (0: flying on)."""
        self._frame_winds = np.zeros((self.frame_skip, n, 3)) if self.frame_skip > 1 else None  # each period's wind
        if num_threads is not None and (isinstance(num_threads, bool) or not isinstance(num_threads, (int, np.integer))
                                        or num_threads < 1):
            raise ValueError(f"num_threads must be an int >= 1 (or None: numba's thread count), got {num_threads!r}")
        self.chunks = kernel.parallel_chunks(n, num_threads)
        """Blocks the batch is stepped in on numba's threads (1: serial; see :mod:`quadhover_env.kernel`)."""
        # one wind process per distinct scenario, over its copies (local index 0.. in copy order)
        group = np.array([next(k for k, d in enumerate(distinct) if d is s) for s in scenarios], dtype=np.int64)
        self._group = group
        self._local = np.empty(n, dtype=np.int64)
        self._winds = []
        """(rows, process) per distinct scenario: ``wind[rows]`` is its process's velocity."""
        for k, s in enumerate(distinct):
            members = np.flatnonzero(group == k)
            self._local[members] = np.arange(len(members))
            process = s.wind.process(len(members), DT)
            chunks = kernel.parallel_chunks(len(members), num_threads)
            if chunks > 1 and hasattr(process, "set_chunks"):
                process.set_chunks(chunks)
            self._winds.append((_rows(members), process))
        self._wind_process = self._winds[0][1]
        self._blowing = [(rows, p) for (rows, p), s in zip(self._winds, distinct) if not isinstance(s.wind, NoWind)]
        """The processes whose air moves (a NoWind copy's wind stays the 0 of its reset)."""
        self.fleet = kernel.Fleet(
            vehicle=self.description, hover_action=self.hover_action, sensing=self.sensing, target=self.target,
            state=self.state, motor=self.rotor_speeds, line=self.line, command=self.command, steps=self.steps,
            bias=self.bias, keys=self.keys, drift=self.drift, derived=self._derived, last=self._last_action)
        self._derives = self.randomize is not None or kernel.needs_derived(self._base_description)
        if self._derives:
            kernel.derive(self.fleet, np.arange(n), self.dt, self.substeps)
        self.paper_only = self.randomize is None and kernel.paper_only(self._base_description)
        """Whether every copy flies the paper's model (the kernel is then compiled without the others)."""
        """The kernel's view of the arrays above (the same arrays, updated in place)."""
        winds = self.wind if self._frame_winds is None else self._frame_winds  # (N, 3), or (F, N, 3) periods
        self._io = kernel.StepIO(
            wind=winds, weights=self._weights, dt=self.dt,
            substeps=self.substeps, obs=self.obs, reward=self.reward, code=self.code, last_wind=self.wind)

    def _pack(self, index: np.ndarray) -> None:
        """Refill the numbers derived from the descriptions of rows ``index``: hover speed and action, sensing."""
        rows = self.description[index]
        self.sensing[index] = (rows[:, P.noise_position:P.noise_bias_position + N_SENSOR] > 0).any(axis=1)
        hover = np.sqrt(rows[:, P.m] * rows[:, P.g] / (4.0 * rows[:, P.b]))
        self.hover_omega[index] = hover
        self.hover_action[index] = omega_to_action(hover, rows[:, P.omega_max])

    @property
    def vehicles(self) -> list[Vehicle]:
        """The vehicle each copy flies this episode (built from :attr:`description`)."""
        return [Vehicle.from_description(row) for row in self.description]

    @property
    def time(self) -> np.ndarray:
        """(N,) time since each episode start, s."""
        return self.steps * self.dt

    @property
    def observation_size(self) -> int:
        """Length of the observation: 12 + 4 per remembered action (+ 3 with the error integral)."""
        return N_OBS + N_ACTION * self.action_history + (N_INTEGRAL if self.error_integral else 0)

    def observation(self, index=None) -> np.ndarray:
        """A new array of the observation the policy sees (all copies, or rows ``index``): the measured
        12, then the action history, then the error integral."""
        obs = self.obs if index is None else self.obs[index]
        if not self.action_history and not self.error_integral:
            return obs.copy()
        parts = [obs]
        if self.action_history:
            hist = self.history if index is None else self.history[index]
            parts.append(hist.reshape(len(obs), -1))
        if self.error_integral:
            parts.append((self.integral if index is None else self.integral[index]).astype(np.float32))
        return np.concatenate(parts, axis=1)

    def true_observation(self) -> np.ndarray:
        """(N, 12) float32: the observation without sensor noise (what the reward sees)."""
        out = np.empty((self.num_envs, N_OBS), dtype=np.float32)
        kernel.observe(self.fleet, out)
        return out

    def vehicle_info(self, i: int | None = None, rows=None):
        """``info["vehicle"]``: {name: float} for copy ``i``, or {name: (N,) array} for all copies.

        The description's columns (:data:`~quadhover_env.vehicle.DESCRIPTION_KEYS`) and the derived
        ``thrust_to_weight`` (4 b omega_max^2 / m g). With ``rows`` (indices), only those copies' entries
        are filled (the rest are 0): what an autoreset step reports, under its ``_vehicle`` mask, at a
        cost that grows with the resets only.
        """
        if i is not None:
            one = {k: float(self.description[i, j]) for j, k in enumerate(self.description_keys)}
            one["thrust_to_weight"] = float(thrust_to_weight(self.description[i]))
            return one
        if rows is None:
            columns = self.description.T.copy()
        else:
            columns = np.zeros((len(self.description_keys), self.num_envs))
            columns[:, rows] = self.description[rows].T
        out: dict[str, np.ndarray] = dict(zip(self.description_keys, columns))
        ratio = np.zeros(self.num_envs)
        ratio[slice(None) if rows is None else rows] = thrust_to_weight(self.description if rows is None
                                                                        else self.description[rows])
        out["thrust_to_weight"] = ratio
        return out

    def reset(self, index: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Start new episodes for the vehicles in ``index``; vehicle index[j] draws only from rngs[j]."""
        index = np.asarray(index, dtype=np.int64)
        if not self.mixed:
            self.state[index] = self.scenario.sample_initial_states(rngs)
            self._wind_process.reset(index, rngs)
        else:  # the scenario's initial state, then its wind process: each copy draws them in this order
            for j, row in enumerate(index):
                self.state[row] = self.scenarios[row].sample_initial_state(rngs[j])
            group = self._group[index]
            for k, (_, process) in enumerate(self._winds):
                sel = np.flatnonzero(group == k)
                if len(sel):
                    process.reset(self._local[index[sel]], [rngs[int(j)] for j in sel])
        if self.randomize is not None:
            u = np.array([rng.random(len(self.randomize.ranges)) for rng in rngs]).reshape(len(index), -1)
            self.description[index] = self.randomize.draw(self._base_description[index], u, self._floating_limit[index])
            self._pack(index)
            if self._derives:
                kernel.derive(self.fleet, index, self.dt, self.substeps)
        sensed = np.flatnonzero(self.sensing[index])
        if len(sensed):  # each sensing copy draws its noise key, then its 12 bias normals
            keys, normals = np.empty(len(sensed), dtype=np.uint64), np.empty((len(sensed), N_OBS))
            for n, copy in enumerate(sensed.tolist()):
                rng = rngs[copy]
                keys[n] = rng.integers(0, 2**64, dtype=np.uint64)
                normals[n] = rng.standard_normal(N_OBS)
            rows = index[sensed]
            self.keys[rows] = keys
            self.bias[rows] = np.repeat(self._bias_std[rows], 3, axis=1) * normals
        # motors at rest on the ground; at hover speed for a start in the air (it was hovering)
        speed = np.where(self.airborne[index], self.hover_omega[index], 0.0)
        self.rotor_speeds[index] = speed[:, None]
        self.command[index] = speed[:, None]
        self.line[index] = speed[:, None, None]
        initial = omega_to_action(speed, self.description[index, P.omega_max])
        self.history[index] = initial[:, None, None]
        self._last_action[index] = initial[:, None]
        self.steps[index] = 0
        self.integral[index] = 0.0
        self.wind[index] = 0.0
        kernel.observe_measured(index, self.fleet, self.obs, self.paper_only)

    def step(self, action: np.ndarray) -> None:
        """Advance every vehicle by ``frame_skip`` control periods under ``action`` (held), or until its
        episode ends in one of them (one kernel call); results land in ``obs``, ``reward`` (the mean over
        the periods flown), ``code``; ``wind`` is the wind of each vehicle's last period flown."""
        before = self.steps.copy() if self.error_integral else None
        if self.frame_skip == 1:
            if not self.mixed:
                self.wind[:] = self._wind_process.velocity(self.steps * self.dt)
            else:
                for rows, process in self._blowing:
                    self.wind[rows] = process.velocity(self.steps[rows] * self.dt)
            kernel.step(self.fleet, self._io, action, self.chunks, self.paper_only)  # advances steps
        else:
            self._step_frames(action)
        if self.action_history:
            self.history[:, 1:] = self.history[:, :-1]
            self.history[:, 0] = np.clip(action, -1.0, 1.0)
        if before is not None:
            self._integrate(self.steps - before)

    def _integrate(self, periods: np.ndarray) -> None:
        """Add each copy's observed position error, held over the ``periods`` (N,) control periods it just
        flew (``frame_skip``, fewer if its episode ended in one), to its error integral (an entry only while
        its magnitude is at most ``integral_zone``, if that is > 0); clip it."""
        error = self.obs[:, O.EX:O.EZ + 1].astype(np.float64)
        if self.integral_zone > 0.0:
            error[np.abs(error) > self.integral_zone] = 0.0
        self.integral += (periods * self.dt)[:, None] * error
        np.clip(self.integral, -INTEGRAL_LIMIT, INTEGRAL_LIMIT, out=self.integral)

    def _step_frames(self, action: np.ndarray) -> None:
        """``frame_skip`` > 1: every period's wind up front (it does not depend on the vehicle), then one
        :func:`~quadhover_env.kernel.step` call over the periods, which advances ``steps`` and sets ``wind``."""
        winds = self._frame_winds
        assert winds is not None  # allocated for frame_skip > 1
        for j in range(self.frame_skip):
            t = (self.steps + j) * self.dt if j else self.steps * self.dt
            if not self.mixed:
                winds[j] = self._wind_process.velocity(t)
            else:
                for rows, process in self._blowing:
                    winds[j, rows] = process.velocity(t[rows])
        kernel.step(self.fleet, self._io, action, self.chunks, self.paper_only)


def thrust_to_weight(description: np.ndarray) -> np.ndarray:
    """Maximum thrust over weight, 4 b omega_max^2 / (m g), of description rows (..., F)."""
    d = np.asarray(description)
    with np.errstate(over="ignore", invalid="ignore"):  # a vehicle whose numbers overflow reports inf or NaN
        return 4.0 * d[..., P.b] * d[..., P.omega_max] ** 2 / (d[..., P.m] * d[..., P.g])


def check_action(action, num_envs: int | None) -> np.ndarray:
    """Validate an action (4,) or (N, 4): finite numbers of the right shape, else ValueError."""
    arr = np.asarray(action)
    if arr.dtype.kind not in "iuf":
        raise ValueError(f"action must be real numbers (an int or float array), got dtype {arr.dtype}: {action!r}")
    arr = arr.astype(np.float64, copy=False)
    expected = (N_ACTION,) if num_envs is None else (num_envs, N_ACTION)
    if arr.shape != expected:
        raise ValueError(f"action must have shape {expected}, got shape {arr.shape}: {action!r}")
    if not np.isfinite(arr).all():
        raise ValueError(f"action must be finite (NaN/inf is not a command), got {action!r}")
    return arr.reshape(-1, N_ACTION)
