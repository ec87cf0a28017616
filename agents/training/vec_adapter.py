"""``QuadHoverSB3VecEnv``: the batched QuadHover env as a stable-baselines3 ``VecEnv``.

SB3 algorithms want a ``stable_baselines3.common.vec_env.VecEnv``. Wrapping N single envs in
``DummyVecEnv`` steps them one by one in Python; this adapter steps all N in one call of
:class:`~quadhover_env.vector_env.QuadHoverVectorEnv` (one compiled kernel call), and
gives exactly what ``DummyVecEnv([lambda: gym.make("QuadHover-v0", scenario=s)] * ...)`` gives on the
same seeds and actions (``tests/agents/training/test_vec_adapter.py`` checks it):

* ``step`` returns ``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated``; for an
  env that just ended, ``obs[i]`` is already the first observation of its next episode,
  ``infos[i]["terminal_observation"]`` is the last observation of the finished one and
  ``infos[i]["TimeLimit.truncated"] = truncated and not terminated``;
* ``seed(s)`` makes env i reset with seed ``s + i`` at the next ``reset()``; envs without a
  pending seed continue their random stream (as ``gym.Env.reset(seed=None)`` does);
* ``rewards`` float32, ``obs`` float32 ``(N, 12)``, ``dones`` bool.

Several scenarios: ``QuadHoverSB3VecEnv(["hover", "gust"], n_envs=8)`` holds one vector env whose
copies fly a mix (envs 0-3 fly hover, 4-7 gust; N split as evenly as possible, the first scenarios
get the remainder), stepped once per ``step``.

``infos[i]`` holds the single env's keys (``time``, ``wind``, ``wind_model``, ``rotor_speeds``,
``altitude``, ``termination``) as Python scalars / per-env arrays like the single env's, built by
:mod:`quadhover_env.info` (docs/info.md); ``reset_infos[i]`` the single env's reset info. They are
dicts filled on first read (:class:`~quadhover_env.info.LazyRow`): most are never read.

The adapter uses only the vector env's public interface (``reset(seed=...)``, ``step``, its spaces
and attributes): the vector env runs in ``SAME_STEP`` autoreset mode, which gives the finished
episode's last observation and info (``final_obs``, ``final_info``) and the new episode's start in
one step, as DummyVecEnv does.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices, VecEnvObs, VecEnvStepReturn

from quadhover_env import Scenario
from quadhover_env.info import LazyRow, row as info_row, rows as info_rows
from quadhover_env.spaces import N_ACTION
from quadhover_env.vector_env import QuadHoverVectorEnv

from .config import ALL_SCENARIOS, parse_scenarios, split_evenly

_GOES_ON = {"TimeLimit.truncated": False}
"""DummyVecEnv's key in the info of every env whose episode goes on."""

__all__ = ["ALL_SCENARIOS", "QuadHoverSB3VecEnv", "parse_scenarios", "split_evenly"]


class QuadHoverSB3VecEnv(VecEnv):
    """N QuadHover envs as one SB3 ``VecEnv``, stepped by one ``QuadHoverVectorEnv`` call (one kernel call).

    Args:
        scenarios: a scenario name, a comma-separated list, ``"all"``, a :class:`Scenario`, or a
            sequence of names / scenarios (see :func:`parse_scenarios`).
        n_envs: total number of envs, split evenly over the scenarios (at least one each).
        **vector_kwargs: passed to the ``QuadHoverVectorEnv`` (``vehicle``, ``randomize``,
            ``action_history``, ``error_integral``, ``params``, ``substeps``, ``max_episode_steps``).

    ``get_attr`` / ``env_method`` act on the one vector env that holds all envs, so their values are
    shared by all envs, except the per-env ``np_random``, ``scenario`` and ``max_episode_steps``;
    ``set_attr`` on only some envs is allowed for ``max_episode_steps`` (a per-env time limit) and
    raises for any other attribute.
    """

    PER_ENV = ("np_random", "scenario", "max_episode_steps")
    """Attributes with one value per env (the others belong to the one vector env)."""

    def __init__(self, scenarios: str | Scenario | Sequence[str | Scenario] = "hover", n_envs: int = 1,
                 **vector_kwargs: Any):
        self.scenarios = parse_scenarios(scenarios)
        n_envs = int(n_envs)
        if n_envs < len(self.scenarios):
            raise ValueError(f"n_envs={n_envs} is fewer than the {len(self.scenarios)} scenarios "
                             f"({', '.join(s.name for s in self.scenarios)}); use at least one env per scenario")
        sizes = split_evenly(n_envs, len(self.scenarios))
        bounds = np.cumsum([0, *sizes])
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        """``slices[k]``: the env indices flying ``scenarios[k]``."""
        owner = np.repeat(np.arange(len(sizes)), sizes)  # env index -> scenario index
        self.scenario_names = [self.scenarios[k].name for k in owner]
        """Scenario name of each env."""
        self.vector_env = QuadHoverVectorEnv(n_envs, scenario=[self.scenarios[k] for k in owner],
                                             autoreset_mode=AutoresetMode.SAME_STEP, **vector_kwargs)
        """The one vector env holding all envs (env i is its copy i)."""
        venv = self.vector_env
        super().__init__(n_envs, venv.single_observation_space, venv.single_action_space)
        self._actions = np.zeros((n_envs, N_ACTION), dtype=np.float32)  # the env's action space: Box (N_ACTION,)

    # ---- the VecEnv protocol ------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        # a None seed continues that copy's stream, as gym.Env.reset(seed=None) (so DummyVecEnv) does
        obs, info = self.vector_env.reset(seed=list(self._seeds))
        self.reset_infos = [info_row(info, j) for j in range(self.num_envs)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        obs, rewards, terminated, truncated, info = self.vector_env.step(self._actions)
        dones = terminated | truncated
        return obs, rewards.astype(np.float32), dones, self._infos(info, dones, terminated)

    def _infos(self, info: dict[str, Any], done: np.ndarray, terminated: np.ndarray) -> list[dict]:
        """The per-env infos of the vector env's SAME_STEP step.

        An env that just ended gets its finished episode's last info (``final_info``), as the single
        env reports it on its last step, with DummyVecEnv's ``terminal_observation`` and
        ``TimeLimit.truncated``; its next episode's start goes to ``reset_infos``, as DummyVecEnv does.
        """
        infos = info_rows(info, _GOES_ON)
        if not done.any():
            return infos
        for j in np.flatnonzero(done).tolist():
            self.reset_infos[j] = LazyRow((info, None), j)  # read by few: filled only if read
            infos[j] = info_row(info["final_info"], j)
            infos[j]["terminal_observation"] = info["final_obs"][j]
            infos[j]["TimeLimit.truncated"] = not terminated[j]
        return infos

    def close(self) -> None:
        self.vector_env.close()

    # ---- seeds ---------------------------------------------------------------------------------
    def set_reset_seeds(self, seeds: Sequence[int | None]) -> None:
        """Seeds for the next ``reset()``, one per env (None: continue that env's random stream)."""
        seeds = list(seeds)
        if len(seeds) != self.num_envs:
            raise ValueError(f"need {self.num_envs} seeds, one per env; got {len(seeds)}")
        self._seeds = seeds

    def seed_per_scenario(self, seed: int) -> None:
        """Env j of every scenario resets with ``seed + j`` at the next ``reset()`` (fixed evaluation seeds)."""
        self.set_reset_seeds([seed + j for sl in self.slices for j in range(sl.stop - sl.start)])

    # ---- attributes and methods --------------------------------------------------------------
    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute ``attr_name`` of each targeted env: its own for :attr:`PER_ENV`, else the vector env's
        (``render_mode`` is None)."""
        idx = self._get_indices(indices)
        venv = self.vector_env
        if attr_name == "render_mode":
            return [None for _ in idx]
        if attr_name == "np_random":
            return [venv.np_random_list[i] for i in idx]
        if attr_name == "scenario":
            return [venv.scenarios[i] for i in idx]
        if attr_name == "max_episode_steps":
            limits = np.broadcast_to(venv.max_episode_steps, (self.num_envs,))
            return [int(limits[i]) for i in idx]
        value = getattr(venv, attr_name)  # AttributeError, as DummyVecEnv raises
        return [value for _ in idx]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set ``attr_name`` on the vector env: for all envs, or (``max_episode_steps`` only) for some."""
        idx = sorted(set(int(i) for i in self._get_indices(indices)))
        venv = self.vector_env
        if len(idx) == self.num_envs:
            setattr(venv, attr_name, value)
        elif attr_name == "max_episode_steps":
            limits = np.broadcast_to(venv.max_episode_steps, (self.num_envs,)).astype(np.int64)
            limits[idx] = value
            venv.max_episode_steps = limits
        else:
            raise ValueError(f"set_attr({attr_name!r}) must target all {self.num_envs} envs (indices None); "
                             "they share one batched simulator (only max_episode_steps may differ per env)")

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        """Call ``method_name`` once on the vector env; its result is repeated per targeted env."""
        idx = self._get_indices(indices)
        result = getattr(self.vector_env, method_name)(*method_args, **method_kwargs)
        return [result for _ in idx]

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        """Always False: the copies are not ``gym.Wrapper`` instances (use ``VecMonitor``, not ``Monitor``)."""
        return [False for _ in self._get_indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        """No rendering in the batched env; render a single ``gym.make("QuadHover-v0", render_mode=...)``."""
        return [None for _ in range(self.num_envs)]

    def _get_indices(self, indices: VecEnvIndices) -> Iterable[int]:
        if indices is None:
            return range(self.num_envs)
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return list(indices)

