"""``QuadHoverSB3VecEnv``: the batched QuadHover env as a stable-baselines3 ``VecEnv``.

SB3 algorithms want a ``stable_baselines3.common.vec_env.VecEnv``. Wrapping N single envs in
``DummyVecEnv`` steps them one by one in Python; this adapter steps all N in one call of
:class:`~quadhover_env.vector_env.QuadHoverVectorEnv` (one compiled kernel call) per scenario, and
gives exactly what ``DummyVecEnv([lambda: gym.make("QuadHover-v0", scenario=s)] * ...)`` gives on the
same seeds and actions (``tests/test_vec_adapter.py`` checks it):

* ``step`` returns ``(obs, rewards, dones, infos)`` with ``dones = terminated | truncated``; for an
  env that just ended, ``obs[i]`` is already the first observation of its next episode,
  ``infos[i]["terminal_observation"]`` is the last observation of the finished one and
  ``infos[i]["TimeLimit.truncated"] = truncated and not terminated``;
* ``seed(s)`` makes env i reset with seed ``s + i`` at the next ``reset()``; envs without a
  pending seed continue their random stream (as ``gym.Env.reset(seed=None)`` does);
* ``rewards`` float32, ``obs`` float32 ``(N, 12)``, ``dones`` bool.

Several scenarios: ``QuadHoverSB3VecEnv(["hover", "gust"], n_envs=8)`` holds one vector env per
scenario (envs 0-3 fly hover, 4-7 gust; N split as evenly as possible, the first scenarios get the
remainder), each stepped once per ``step``.

``infos[i]`` holds the single env's keys (``time``, ``wind``, ``wind_model``, ``rotor_speeds``,
``altitude``, ``termination``) as Python scalars / per-env arrays like the single env's, built by
:mod:`quadhover_env.info` (docs/info.md); ``reset_infos[i]`` the single env's reset info. They are
dicts filled on first read (:class:`~quadhover_env.info.LazyRow`): most are never read.

The adapter uses only the vector env's public interface (``reset(seed=...)``, ``step``, its spaces
and attributes): each vector env runs in ``SAME_STEP`` autoreset mode, which gives the finished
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
from quadhover_env.vector_env import QuadHoverVectorEnv

from .config import ALL_SCENARIOS, parse_scenarios, split_evenly

_GOES_ON = {"TimeLimit.truncated": False}
"""DummyVecEnv's key in the info of every env whose episode goes on."""

__all__ = ["ALL_SCENARIOS", "QuadHoverSB3VecEnv", "parse_scenarios", "split_evenly"]


class QuadHoverSB3VecEnv(VecEnv):
    """N QuadHover envs as one SB3 ``VecEnv``, stepped by one ``QuadHoverVectorEnv`` call per scenario.

    Args:
        scenarios: a scenario name, a comma-separated list, ``"all"``, a :class:`Scenario`, or a
            sequence of names / scenarios (see :func:`parse_scenarios`).
        n_envs: total number of envs, split evenly over the scenarios (at least one each).
        **vector_kwargs: passed to every ``QuadHoverVectorEnv`` (``vehicle``, ``randomize``,
            ``action_history``, ``params``, ``substeps``, ``max_episode_steps``).

    ``get_attr`` / ``set_attr`` / ``env_method`` act on the vector env that holds env i, so their
    values are shared by all envs of one scenario: ``set_attr`` on only some of them raises.
    """

    def __init__(self, scenarios: str | Scenario | Sequence[str | Scenario] = "hover", n_envs: int = 1,
                 **vector_kwargs: Any):
        self.scenarios = parse_scenarios(scenarios)
        n_envs = int(n_envs)
        if n_envs < len(self.scenarios):
            raise ValueError(f"n_envs={n_envs} is fewer than the {len(self.scenarios)} scenarios "
                             f"({', '.join(s.name for s in self.scenarios)}); use at least one env per scenario")
        sizes = split_evenly(n_envs, len(self.scenarios))
        self.vector_envs = [
            QuadHoverVectorEnv(size, scenario=s, autoreset_mode=AutoresetMode.SAME_STEP, **vector_kwargs)
            for s, size in zip(self.scenarios, sizes)
        ]
        bounds = np.cumsum([0, *sizes])
        self.slices = [slice(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
        """``slices[k]``: the env indices flying ``scenarios[k]``."""
        self._owner = np.repeat(np.arange(len(sizes)), sizes)  # env index -> vector env index
        self.scenario_names = [self.scenarios[k].name for k in self._owner]
        """Scenario name of each env."""
        first = self.vector_envs[0]
        super().__init__(n_envs, first.single_observation_space, first.single_action_space)
        self._actions = np.zeros((n_envs, *first.single_action_space.shape), dtype=np.float32)

    # ---- the VecEnv protocol ------------------------------------------------------------------
    def reset(self) -> VecEnvObs:
        obs = np.empty((self.num_envs, *self.observation_space.shape), dtype=np.float32)
        for venv, sl in zip(self.vector_envs, self.slices):
            # a None seed continues that copy's stream, as gym.Env.reset(seed=None) (so DummyVecEnv) does
            obs[sl], info = venv.reset(seed=list(self._seeds[sl]))
            self.reset_infos[sl] = [info_row(info, j) for j in range(sl.stop - sl.start)]
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions)

    def step_wait(self) -> VecEnvStepReturn:
        if len(self.vector_envs) == 1:  # one scenario: the vector env's arrays as they come
            obs, rewards, terminated, truncated, info = self.vector_envs[0].step(self._actions)
            dones = terminated | truncated
            return obs, rewards.astype(np.float32), dones, self._infos(info, dones, terminated, 0)
        n = self.num_envs
        obs = np.empty((n, *self.observation_space.shape), dtype=np.float32)
        rewards = np.empty(n, dtype=np.float32)
        dones = np.empty(n, dtype=bool)
        infos: list[dict[str, Any]] = []
        for venv, sl in zip(self.vector_envs, self.slices):
            o, r, terminated, truncated, info = venv.step(self._actions[sl])
            obs[sl], rewards[sl] = o, r
            done = dones[sl] = terminated | truncated
            infos += self._infos(info, done, terminated, sl.start)
        return obs, rewards, dones, infos

    def _infos(self, info: dict[str, Any], done: np.ndarray, terminated: np.ndarray, start: int) -> list[dict]:
        """The per-env infos of one vector env's SAME_STEP step (its envs start at index ``start``).

        An env that just ended gets its finished episode's last info (``final_info``), as the single
        env reports it on its last step, with DummyVecEnv's ``terminal_observation`` and
        ``TimeLimit.truncated``; its next episode's start goes to ``reset_infos``, as DummyVecEnv does.
        """
        infos = info_rows(info, _GOES_ON)
        if not done.any():
            return infos
        for j in np.flatnonzero(done):
            self.reset_infos[start + j] = LazyRow((info, None), j)  # read by few: filled only if read
            infos[j] = info_row(info["final_info"], j)
            infos[j]["terminal_observation"] = info["final_obs"][j]
            infos[j]["TimeLimit.truncated"] = not terminated[j]
        return infos

    def close(self) -> None:
        for venv in self.vector_envs:
            venv.close()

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
    def _groups(self, indices: VecEnvIndices) -> list[tuple[QuadHoverVectorEnv, list[int]]]:
        """(vector env, target env indices inside it) for the targeted envs, in index order."""
        groups: dict[int, list[int]] = {}
        for i in self._get_indices(indices):
            groups.setdefault(int(self._owner[i]), []).append(int(i))
        return [(self.vector_envs[k], idx) for k, idx in groups.items()]

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """Attribute ``attr_name`` of the vector env holding each targeted env (``render_mode`` is None)."""
        if attr_name == "render_mode":
            return [None for _ in self._get_indices(indices)]
        out = []
        for venv, idx in self._groups(indices):
            if attr_name == "np_random":
                rngs = venv.np_random_list
                out += [rngs[i - self.slices[self._owner[i]].start] for i in idx]
            else:
                value = getattr(venv, attr_name)  # AttributeError, as DummyVecEnv raises
                out += [value] * len(idx)
        return out

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set ``attr_name`` on the vector envs holding the targeted envs (all envs of a scenario at once)."""
        for venv, idx in self._groups(indices):
            k = self.vector_envs.index(venv)
            if len(idx) != venv.num_envs:
                raise ValueError(f"set_attr({attr_name!r}) must target all {venv.num_envs} envs of scenario "
                                 f"{venv.scenario.name!r} (indices {self.slices[k].start}..{self.slices[k].stop - 1}); "
                                 "they share one batched simulator")
            setattr(venv, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices: VecEnvIndices = None, **method_kwargs) -> list[Any]:
        """Call ``method_name`` once on each vector env holding targeted envs; its result is repeated per env."""
        out = []
        for venv, idx in self._groups(indices):
            result = getattr(venv, method_name)(*method_args, **method_kwargs)
            out += [result] * len(idx)
        return out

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

