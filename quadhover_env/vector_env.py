"""``QuadHoverVectorEnv``: N copies of ``QuadHover-v0`` stepped by one kernel call (no Python loop over envs).

Copy i seeded with ``seed + i`` is the single env seeded ``seed + i``: same initial state, same wind
realisation, bit-identical observations, rewards and flags under the same actions. The copies may fly
different scenarios (``scenario=["hover", "hover", "gust", ...]``, one per copy), still in one kernel
call; copy i is then the single env of ``scenario[i]`` seeded ``seed + i``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium import spaces as gym_spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .params import QuadParams
from .randomization import Randomization
from .scenarios import Scenario
from .options import SUBSTEPS, EnvOptions
from .simulator import HoverSimulator, check_action
from .info import STEP_KEYS, VectorInfo
from .spaces import N_ACTION, observation_bounds
from .reward import RewardWeights
from .validation import check_int, check_keywords, check_seed
from .vehicle import Vehicle

class QuadHoverVectorEnv(VectorEnv):
    """Batched ``QuadHover-v0``; ``gym.make_vec("QuadHover-v0", num_envs=N, vectorization_mode="vector_entry_point")``.

    Args:
        num_envs: number of copies N.
        scenario: name or :class:`~quadhover_env.scenarios.Scenario` (one for all copies), or a list of
            N of them, one per copy (a mix: each copy has its scenario's start, target, wind and time limit).
        params: :class:`~quadhover_env.params.QuadParams`.
        max_episode_steps: time limit in steps, for every copy; default each copy's scenario's duration /
            (0.01 s x ``frame_skip``), rounded up. The attribute is an int, or an (N,) int array if the
            copies' limits differ (it may be set to either).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after an episode
            ends returns the reset observation with reward 0) or ``AutoresetMode.SAME_STEP`` (the
            finished copy is reset at once; its last observation and info are in
            ``info["final_obs"]`` and ``info["final_info"]``, masked by ``info["_final_obs"]``).
        substeps: RK4 sub-steps per control step.
        frame_skip: control periods (10 ms each) per step, the action held over them; the reward is
            the mean of their rewards, and a copy whose episode ends in one stops there (as the single env).
        vehicle, randomize, action_history, error_integral, integral_zone: as for the single env
            (:class:`~quadhover_env.env.QuadHoverEnv`); with ``randomize`` every copy draws its own vehicle
            at each of its resets. ``vehicle`` may also be a list of N vehicles, one per copy: many different
            vehicles in one kernel call.
        num_threads: numba threads for batches of at least ``kernel.PARALLEL_MIN_ENVS`` (1024) copies
            (default None: numba's thread count; 1: serial). Results are identical either way.
        reward_weights, action_rate_penalty, effort_penalty: the reward's weights, as for the single env.

    A bad argument (an unknown one, a wrong type, a value out of range) raises ValueError naming it
    and what it may be; so does ``reset(seed=...)`` with anything but None, an int >= 0 (copy i gets
    seed + i) or a list of N such values (or None).

    ``info`` of ``reset`` and of every step (built by :mod:`quadhover_env.info`, docs/info.md):
    ``time`` (N,), ``wind`` (N, 3), ``wind_model`` (N,) str, ``rotor_speeds`` (N, 4), ``altitude``
    (N,), ``termination`` (N,) str, each with its ``_key`` mask, as Gymnasium's vector envs do; copy i
    reports what the single env seeded ``seed + i`` reports. ``vehicle`` (a dict of (N,) arrays, one per
    number of :meth:`~quadhover_env.vehicle.Vehicle.describe`) is in the info of ``reset`` and of every
    step in which a copy was reset, its mask ``_vehicle`` marking those copies. Every key of a copy just
    reset describes its new episode's start (the single env's reset info), in both autoreset modes.
    ``truncated`` is set at the time limit even if the copy also crashed then, as Gymnasium's
    ``TimeLimit`` does for the single env.
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str | Scenario | Sequence[str | Scenario] = "hover",
        params: QuadParams | None = None,
        max_episode_steps: int | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        substeps: int = SUBSTEPS,
        render_mode: str | None = None,
        vehicle: str | Vehicle | Sequence[str | Vehicle] | None = None,
        randomize: str | dict | Randomization | None = None,
        action_history: int = 0,
        error_integral: bool = False,
        integral_zone: float = 0.0,
        num_threads: int | None = None,
        action_rate_penalty: float | None = None,
        effort_penalty: float | None = None,
        reward_weights: dict[str, float] | RewardWeights | None = None,
        frame_skip: int = 1,
    ):
        if render_mode is not None:
            raise ValueError(f"QuadHoverVectorEnv does not render (got render_mode={render_mode!r}); "
                             "render a single env")
        modes = (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP)
        mode = next((m for m in modes if autoreset_mode is m or autoreset_mode == m.value), None)
        if mode is None:
            raise ValueError(f"autoreset_mode must be AutoresetMode.NEXT_STEP or SAME_STEP (or "
                             f"{modes[0].value!r}, {modes[1].value!r}), got {autoreset_mode!r}")
        self.metadata = {**self.metadata, "autoreset_mode": mode}
        self.autoreset_mode = mode
        self.options = EnvOptions.create(
            scenario=scenario, vehicle=vehicle, params=params, randomize=randomize, action_history=action_history,
            error_integral=error_integral, integral_zone=integral_zone, frame_skip=frame_skip,
            reward_weights=reward_weights, substeps=substeps, effort_penalty=effort_penalty,
            action_rate_penalty=action_rate_penalty)
        """Every option of this env (:class:`~quadhover_env.options.EnvOptions`)."""
        self.sim = HoverSimulator(num_envs, self.options, num_threads)
        self.frame_skip = self.sim.frame_skip
        self.scenarios = self.sim.scenarios
        """Each copy's scenario."""
        self.scenario = self.sim.scenario
        """Copy 0's scenario (every copy's unless a list was given)."""
        self.reward_weights = self.sim.reward_weights
        self.vehicle = self.sim.vehicle
        self.params = self.sim.params
        self.num_envs = n = self.sim.num_envs
        if max_episode_steps is None:
            limits = self.sim.max_episode_steps
            self.max_episode_steps = int(limits[0]) if (limits == limits[0]).all() else limits.copy()
        else:
            self.max_episode_steps = check_int("max_episode_steps", max_episode_steps, 1,
                                               meaning="the time limit in steps; None: the scenario's")
        self.render_mode = None
        self.single_action_space = gym_spaces.Box(-1.0, 1.0, (N_ACTION,), np.float32)
        bounds = observation_bounds(self.sim.action_history, self.sim.error_integral)
        self.single_observation_space = gym_spaces.Box(*bounds, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)
        self._rngs = [seeding.np_random(None)[0] for _ in range(n)]
        self._done = np.zeros(n, dtype=bool)
        self._all = np.arange(n)
        self._info = VectorInfo(self.sim)

    @property
    def np_random_list(self) -> list[np.random.Generator]:
        """One generator per copy."""
        return self._rngs

    def reset(self, *, seed: int | Sequence[int | None] | None = None, options: dict[str, Any] | None = None):
        seeds = self._seeds(seed)
        # like gym.Env.reset: a None seed keeps the copy's current stream
        self._rngs = [rng if s is None else seeding.np_random(s)[0] for s, rng in zip(seeds, self._rngs)]
        self.sim.reset(self._all, self._rngs)
        self._done[:] = False
        return self.sim.observation(), self._info.reset()

    def step(self, actions):
        sim = self.sim
        actions = check_action(actions, self.num_envs)
        reset = self._done if self.autoreset_mode is AutoresetMode.NEXT_STEP else None  # copies reset this step
        pending = () if reset is None else np.flatnonzero(reset)
        sim.step(actions)
        code = sim.code.copy()
        reward = sim.reward.copy()
        if len(pending):
            # Gymnasium NEXT_STEP: the copies that ended last step are reset now, ignoring their action.
            sim.reset(pending, [self._rngs[i] for i in pending])
            reward[pending] = 0.0
            code[pending] = 0
        terminated = code != 0
        # the time limit in steps of frame_skip control periods; as gymnasium's TimeLimit: also on a crash at the limit
        truncated = sim.steps >= self.max_episode_steps * sim.frame_skip
        done = terminated | truncated
        obs = sim.observation()
        final = None
        if self.autoreset_mode is AutoresetMode.SAME_STEP and done.any():
            # the finished episodes' last observation and info, masked to the copies that ended
            ended_mask = done.copy()
            ended_mask.flags.writeable = False  # shared by the masks below
            final_info = self._info.step(code)
            final_info.update({"_" + key: ended_mask for key in STEP_KEYS})
            final = {"final_obs": np.where(done[:, None], obs, 0.0).astype(np.float32), "_final_obs": ended_mask,
                     "final_info": final_info, "_final_info": ended_mask}
            ended = np.flatnonzero(done)
            sim.reset(ended, [self._rngs[i] for i in ended])
            obs[ended] = sim.observation(ended)
            code[ended] = 0
            reset = done
        # every key of a copy just reset describes its new episode's start, as its obs does
        info = self._info.step(code, reset)
        if final is not None:
            info.update(final)
        self._done = done
        return obs, reward, terminated, truncated, info

    def _seeds(self, seed) -> list[int | None]:
        """One seed per copy from ``reset(seed=...)``: None, an int (copy i gets seed + i) or a list of N."""
        if seed is None:
            return [None] * self.num_envs
        if isinstance(seed, (list, tuple, np.ndarray)):
            if len(seed) != self.num_envs:
                raise ValueError(f"reset(seed=list) needs {self.num_envs} seeds, one per copy; got {len(seed)}")
            return [check_seed(f"reset: seed[{i}]", s) for i, s in enumerate(seed)]
        first = check_seed("reset: seed", seed, f"or a list of {self.num_envs} such seeds, one per copy")
        assert first is not None  # seed is not None
        return [first + i for i in range(self.num_envs)]

    def close_extras(self, **kwargs):
        pass


def make_vector_env(num_envs: int = 1, **kwargs) -> QuadHoverVectorEnv:
    """Vector entry point of ``QuadHover-v0`` (unknown keyword arguments raise ValueError listing the valid ones)."""
    check_keywords(QuadHoverVectorEnv.__init__, kwargs, "gym.make_vec('QuadHover-v0')")
    return QuadHoverVectorEnv(num_envs=num_envs, **kwargs)

