"""``QuadHover-v0``: the single Gymnasium environment."""

from __future__ import annotations

import sys
import weakref
from typing import TYPE_CHECKING, Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces as gym_spaces

from .info import single_info
from .options import SUBSTEPS, EnvOptions
from .params import QuadParams
from .randomization import Randomization
from .scenarios import DT, Scenario, get_scenario
from .simulator import HoverSimulator, check_action
from .spaces import N_ACTION, TERMINATION_REASONS, observation_bounds
from .reward import RewardWeights
from .validation import check_int, check_keywords, check_seed, is_int
from .vehicle import Vehicle

if TYPE_CHECKING:
    from .render import Renderer  # imported when first rendering (it loads matplotlib)


class QuadHoverEnv(gym.Env):
    r"""
    ## Description

    A quadrotor (the 12-state model of Setiawan et al., "Hovering Control of Quadrotor Based on Fuzzy
    Logic", Table 1 parameters, NED frame) must take off, climb to 1 m and hover there, through
    gusts and turbulence. The physics is full Newton-Euler with the paper's rotor equations (6)-(9),
    integrated with RK4 at 100 Hz; see :mod:`quadhover_env.dynamics` for the rotor layout and the
    corrections to the paper's equations.

    ## Action Space

    ``Box(-1, 1, (4,), float32)``: one command per rotor, mapped affinely onto the motor range,
    ``omega_i = (a_i + 1) / 2 * omega_max`` with ``omega_max`` = hover speed + 1000 rad/s
    (1906.49 rad/s; hover at a = -0.0490). Finite actions outside [-1, 1] are clipped; NaN, inf or a
    wrong shape raises ValueError.

    | Num | Action            | Min | Max | Maps to                 |
    |-----|-------------------|-----|-----|-------------------------|
    | 0   | rotor 1 (left)    | -1  | 1   | 0 .. omega_max rad/s    |
    | 1   | rotor 2 (rear)    | -1  | 1   | 0 .. omega_max rad/s    |
    | 2   | rotor 3 (right)   | -1  | 1   | 0 .. omega_max rad/s    |
    | 3   | rotor 4 (front)   | -1  | 1   | 0 .. omega_max rad/s    |

    ## Observation Space

    ``Box(low, high, (12 + 4 k (+ 3),), float32)``; values are clipped to the bounds (the episode ends before a
    bound is passed, except the angles, which are wrapped or end the episode at 1 rad). With a
    sensor model (``vehicle="realistic"``) these are the *measured* values: true + bias + noise.

    | Num | Observation                         | Min   | Max  | Unit  |
    |-----|-------------------------------------|-------|------|-------|
    | 0   | x - x_target (north)                | -5    | 5    | m     |
    | 1   | y - y_target (east)                 | -5    | 5    | m     |
    | 2   | z - z_target (down; + = too low)    | -5    | 5    | m     |
    | 3   | roll phi                            | -pi   | pi   | rad   |
    | 4   | pitch theta                         | -pi   | pi   | rad   |
    | 5   | yaw psi, wrapped                    | -pi   | pi   | rad   |
    | 6   | world velocity north                | -20   | 20   | m/s   |
    | 7   | world velocity east                 | -20   | 20   | m/s   |
    | 8   | world velocity down                 | -20   | 20   | m/s   |
    | 9   | body roll rate p                    | -20   | 20   | rad/s |
    | 10  | body pitch rate q                   | -20   | 20   | rad/s |
    | 11  | body yaw rate r                     | -20   | 20   | rad/s |
    | 12+4j .. 15+4j | action of j + 1 steps ago (``action_history=k``, j < k) | -1 | 1 | |
    | 12+4k .. 14+4k | integral of entries 0, 1, 2 over the episode (``error_integral=True``) | -2 | 2 | m.s |

    The action history (off by default, k = 0) holds the policy's last k actions, clipped to [-1, 1],
    newest first; at an episode start it is filled with the action of the motors' initial speed
    (motors off on the ground, hover speed for a start in the air).

    The error integral (off by default) is the time integral of the *observed* position errors (entries
    0-2, noise included: what the policy sees), 0 at every episode start; each step adds ``n x 0.01 s x``
    the error observed after it, n the control periods flown (``frame_skip``, fewer if the episode ended
    in one; with ``integral_zone`` > 0 an entry only while its magnitude is at most that), and clips each
    entry to +-``spaces.INTEGRAL_LIMIT`` (2 m.s). It gives a policy integral
    action: the hover thrust of a randomised vehicle is not in the state.

    ## Rewards

    ``reward = exp(-cost)`` in (0, 1], with
    ``cost = |e_pos| + |e_pos|^2 + 0.5 (phi^2 + theta^2) + 0.05 psi^2 + 0.05 |v|^2 + 0.02 |omega|^2
    + 0.05 sum_i (a_i - a_hover)^2`` (SI units; every weight is the argument ``reward_weights``, see
    :mod:`quadhover_env.reward`). The step whose state became non-finite has reward 0.

    ## Starting State

    Given by the scenario: resting on the ground at (-1, 0, 0) for ``hover``, ``gust``,
    ``cosine_gust`` and ``turbulence``; hovering at 1 m with roll and pitch uniform in
    [-0.3, 0.3] rad for ``tilted``.

    ## Episode End

    ``terminated`` (crash), with ``info["termination"]`` the reason:
    ``"tilt"`` (|roll| or |pitch| > 1 rad), ``"ground_impact"`` (meeting the ground faster than
    1 m/s), ``"out_of_bounds"`` (a position error > 5 m, a speed component > 20 m/s or a body rate
    > 20 rad/s), ``"non_finite"`` (the state holds a NaN or an infinity, e.g. parameters that
    overflow; checked first; the observation's NaN entries then read 0, so it stays in the
    observation space). ``truncated`` when the scenario's duration is reached: exactly duration /
    0.01 s steps (2000 for ``hover``; divided by ``frame_skip``, rounded up), applied by the ``TimeLimit``
    that ``gym.make`` returns; ``gym.make(..., max_episode_steps=K)`` sets K steps instead, longer or shorter.

    ## Arguments

    ``gym.make("QuadHover-v0", scenario="hover", vehicle=None, randomize=None, action_history=0,
    error_integral=False, integral_zone=0.0, params=None, render_mode=None, substeps=1,
    reward_weights=None)``; an unknown argument or a bad value raises ValueError naming it and what it may be
    (docs/developing-api.md).

    * ``scenario``: a name (``hover``, ``gust``, ``cosine_gust``, ``turbulence``, ``tilted``) or a
      :class:`~quadhover_env.scenarios.Scenario`.
    * ``vehicle``: ``"ideal"`` (the paper's vehicle, the default), ``"realistic"`` (motor lag, delay,
      sensor noise, rotor drag and flapping moments) or a :class:`~quadhover_env.vehicle.Vehicle`;
      see :mod:`quadhover_env.vehicle`. The scenario's own ``vehicle`` is used if this is None.
    * ``randomize``: domain randomisation, a vehicle drawn per episode from the seed stream: a name
      (``"realistic"``), a dict or a :class:`~quadhover_env.randomization.Randomization`; the drawn
      vehicle is ``info["vehicle"]`` at reset.
    * ``action_history``: append the last k actions to the observation (0: off).
    * ``error_integral``: append the time integrals of the observed position errors (3 entries, m.s; False: off).
    * ``integral_zone``: with ``error_integral``, integrate an error entry only while its magnitude is at most
      this, m (conditional integration, the usual anti-windup: the take-off's climb leaves the integral at 0);
      0 (the default): always.
    * ``reward_weights``: the weights of the reward's terms, a dict of some of ``position_l1``,
      ``position``, ``tilt``, ``yaw``, ``velocity``, ``rate``, ``effort``, ``action_rate`` (the rest
      keep their defaults) or a :class:`~quadhover_env.reward.RewardWeights`; each finite and >= 0.
    * ``action_rate_penalty``: the ``action_rate`` weight w on sum_i (a_i - a_i,prev)^2 (default 0:
      off); ``effort_penalty``: the ``effort`` weight on sum_i (a_i - a_hover)^2 (default 0.05).
      Shorthands for ``reward_weights``; giving one and the same weight there is an error.
    * ``params``: :class:`~quadhover_env.params.QuadParams` replacing the vehicle's (default: its own).
    * ``render_mode``: ``"rgb_array"`` (480 x 640 x 3 uint8: a 3D view of the vehicle, target and wind over
      an altitude and attitude strip; see docs/rendering.md) or ``"human"`` (a window; warns once if
      there is no display).
    * ``substeps``: RK4 sub-steps per 10 ms control step (an int in [1, 1000]).
    * ``frame_skip``: control periods per step (an int in [1, 100], default 1): the action is held for
      ``frame_skip`` x 10 ms, the reward is the mean of those periods' rewards, and an episode that
      ends in one of them stops there. The time limit becomes duration / (0.01 s x ``frame_skip``)
      steps, rounded up, and ``metadata["render_fps"]`` 100 / ``frame_skip`` (videos stay real time).
      The physics is unchanged: k steps of the default env under one held action fly the same.

    ``info`` holds ``time`` (s), ``wind`` (m/s, world frame), ``wind_model`` (its name),
    ``rotor_speeds`` (the actual, lagged rotor speeds, rad/s), ``altitude`` (the true altitude, m)
    and ``termination`` (reason or ""); at reset also ``vehicle`` (a dict of every number of the
    vehicle of this episode, see :meth:`~quadhover_env.vehicle.Vehicle.describe`). The keys are
    defined and built by :mod:`quadhover_env.info` (docs/info.md), shared with the vector env.

    ## Version History

    * v0: initial release.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": round(1.0 / DT)}  # 100: videos play in real time

    def __init__(
        self,
        scenario: str | Scenario = "hover",
        params: QuadParams | None = None,
        render_mode: str | None = None,
        substeps: int = SUBSTEPS,
        vehicle: str | Vehicle | None = None,
        randomize: str | dict | Randomization | None = None,
        action_history: int = 0,
        error_integral: bool = False,
        integral_zone: float = 0.0,
        action_rate_penalty: float | None = None,
        effort_penalty: float | None = None,
        reward_weights: dict[str, float] | RewardWeights | None = None,
        frame_skip: int = 1,
    ):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None, got {render_mode!r}")
        self.scenario = get_scenario(scenario)
        self.options = EnvOptions.create(
            scenario=scenario, vehicle=vehicle, params=params, randomize=randomize, action_history=action_history,
            error_integral=error_integral, integral_zone=integral_zone, frame_skip=frame_skip,
            reward_weights=reward_weights, substeps=substeps, effort_penalty=effort_penalty,
            action_rate_penalty=action_rate_penalty)
        """Every option of this env (:class:`~quadhover_env.options.EnvOptions`)."""
        self.sim = HoverSimulator(1, self.options)
        self.frame_skip = self.sim.frame_skip
        if self.frame_skip != 1:  # one frame per step: a video of it plays in real time
            self.metadata = {**self.metadata, "render_fps": 1.0 / (DT * self.frame_skip)}
        self.reward_weights = self.sim.reward_weights
        self.vehicle = self.sim.vehicle
        self.params = self.sim.params
        self.render_mode = render_mode
        self.action_space = gym_spaces.Box(-1.0, 1.0, (N_ACTION,), np.float32)
        self.observation_space = gym_spaces.Box(*observation_bounds(self.sim.action_history, self.sim.error_integral),
                                                 dtype=np.float32)
        self._renderer: Renderer | None = None
        self._index = np.zeros(1, dtype=np.int64)

    @property
    def state(self) -> np.ndarray:
        """The 12-element physical state (a view; see :class:`~quadhover_env.state.S`)."""
        return self.sim.state[0]

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=check_seed("seed", seed))
        self.sim.reset(self._index, [self.np_random])
        if self._renderer is not None:
            self._renderer.clear()
        if self.render_mode is not None:
            self._record()
        return self.sim.observation()[0], single_info(self.sim, 0, vehicle=True)

    def step(self, action):
        self.sim.step(check_action(action, None))
        code = int(self.sim.code[0])
        info = single_info(self.sim, 0, TERMINATION_REASONS[code])
        if self.render_mode is not None:  # keep the history for the altitude trace (matplotlib loads lazily)
            self._record()
        if self.render_mode == "human":
            self.render()
        return self.sim.observation()[0], float(self.sim.reward[0]), code != 0, False, info

    def _record(self) -> None:
        if self._renderer is None:
            from .render import Renderer

            self._renderer = Renderer(self.scenario)
            # a window is closed when the env is collected without close() (it would leak otherwise)
            self._renderer_finalizer = weakref.finalize(self, self._renderer.close)
        self._renderer.record(float(self.sim.steps[0]) * self.sim.dt, self.sim.state[0], self.sim.wind[0])

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gym.make")
            return None
        if self._renderer is None:
            self._record()
        frame = self._renderer.frame()
        if self.render_mode == "human":
            self._renderer.show(frame)
            return None
        return frame

    def close(self):
        if self._renderer is not None:
            self._renderer_finalizer()  # Renderer.close, once
            self._renderer = None


def make_env(scenario: str | Scenario = "hover", **kwargs) -> gym.Env:
    """Entry point of ``QuadHover-v0``: the env inside a ``TimeLimit`` of the scenario's duration.

    The episode length belongs to the scenario (hover 2000 steps, gust 3000), so the time limit is
    applied here rather than by one fixed ``max_episode_steps`` in the registration (which is None);
    ``env.spec.max_episode_steps`` reports it. ``gym.make(..., max_episode_steps=K)`` is honoured as
    Gymnasium users expect, longer or shorter than the scenario: gym.make puts its own ``TimeLimit(K)``
    outside and does not pass K on, so it is read from gym.make's call (:func:`_requested_time_limit`)
    and this inner limit is K too (K = -1, Gymnasium's "no time limit": no inner limit either).
    Unknown keyword arguments raise ValueError listing the valid ones.
    """
    check_keywords(QuadHoverEnv.__init__, kwargs, "gym.make('QuadHover-v0')")
    requested = _requested_time_limit()
    env = QuadHoverEnv(scenario=scenario, **kwargs)
    if requested == -1:
        return env
    limit = int(env.sim.max_episode_steps[0]) if requested is None else requested
    return gym.wrappers.TimeLimit(env, max_episode_steps=limit)


def _requested_time_limit() -> int | None:
    """The ``max_episode_steps`` of the ``gym.make`` call running :func:`make_env` (its argument, else
    that of the spec it was given), checked; None if none was asked for or make_env was called directly."""
    frame = sys._getframe(2)  # make_env's caller
    try:
        if frame.f_code is not gym.envs.registration.make.__code__:
            return None
        requested = frame.f_locals.get("max_episode_steps")
        if requested is None:
            requested = getattr(frame.f_locals.get("env_spec"), "max_episode_steps", None)
    finally:
        del frame
    if requested is None or is_int(requested) and requested == -1:
        return requested
    return check_int("max_episode_steps", requested, 1, meaning="the time limit in steps; -1: none; None: the "
                     "scenario's duration / 0.01 s")

