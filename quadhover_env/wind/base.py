"""The two interfaces every wind model implements, and ``a + b`` composition.

A *model* (:class:`WindModel`) is frozen, hashable config; ``model.process(N, dt)`` builds its
stateful runtime (:class:`WindProcess`) for N environment copies.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class WindProcess(Protocol):
    """Stateful runtime of a wind model for N environment copies."""

    def reset(self, index: np.ndarray, rngs: Sequence[np.random.Generator]) -> None:
        """Re-draw the realisation of the envs in ``index`` (int array); env index[j] uses only rngs[j]."""
        ...

    def velocity(self, t: np.ndarray) -> np.ndarray:
        """Air velocity (N, 3), m/s, world NED, held over [t, t + dt).

        ``t`` (N,) float64 is each env's time since its episode start, s, at the start of the control
        step. Called exactly once per control step for all N envs, in step order; stateful models
        advance by one dt per call, and the first call after ``reset(index)`` returns the t = 0 value
        for those envs. The result is an internal buffer overwritten by the next call (read-only use).
        """
        ...


@runtime_checkable
class WindModel(Protocol):
    """Frozen, hashable wind config."""

    @property
    def name(self) -> str:
        """Short identifier, e.g. ``"step_gust"``, ``"dryden_moderate"``; sums join names with ``+``."""
        ...

    def process(self, num_envs: int, dt: float) -> WindProcess:
        """Build the runtime for ``num_envs`` copies stepped every ``dt`` seconds."""
        ...


class _Composable:
    """Mixin: ``a + b`` gives the :class:`SumWind` of two models (nested sums are flattened)."""

    def __add__(self, other):
        if not isinstance(other, WindModel):
            return NotImplemented
        from .compose import SumWind

        return SumWind(_components(self) + _components(other))

    def __radd__(self, other):
        if not isinstance(other, WindModel):
            return NotImplemented
        from .compose import SumWind

        return SumWind(_components(other) + _components(self))


def _components(model) -> tuple:
    """The components of a sum, or ``(model,)``."""
    from .compose import SumWind

    return model.models if isinstance(model, SumWind) else (model,)
