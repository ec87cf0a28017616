"""Sums of wind models (:class:`SumWind`, ``a + b``, :func:`make_wind`)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import WindModel, _Composable, _components
from .checks import _check_process_args
from .steady import NoWind


@dataclass(frozen=True)
class SumWind(_Composable):
    """Sum of wind models. ``reset`` forwards each env's Generator to the components in order."""

    models: tuple = ()
    """Component models (a non-empty tuple; nested sums are flattened)."""

    def __post_init__(self) -> None:
        models = self.models
        if not isinstance(models, (tuple, list)) or len(models) == 0:
            raise ValueError(f"SumWind.models must be a non-empty tuple of wind models, got {models!r}")
        for m in models:
            if not isinstance(m, WindModel):
                raise ValueError(f"SumWind.models entries must be wind models, got {m!r}")
        flat = tuple(c for m in models for c in _components(m))
        object.__setattr__(self, "models", flat)

    @property
    def name(self) -> str:
        return "+".join(m.name for m in self.models)

    def process(self, num_envs: int, dt: float) -> _SumProcess:
        n, dt = _check_process_args("SumWind", num_envs, dt)
        return _SumProcess(tuple(m.process(n, dt) for m in self.models), n)


class _SumProcess:
    def __init__(self, parts: tuple, num_envs: int):
        self._parts = parts
        self._first, self._rest = parts[0], parts[1:]
        self._out = np.zeros((num_envs, 3))

    def set_chunks(self, chunks: int) -> None:
        for part in self._parts:
            if hasattr(part, "set_chunks"):
                part.set_chunks(chunks)

    def reset(self, index, rngs) -> None:
        for part in self._parts:  # fixed order: env j's Generator is used by part 0, then part 1, ...
            part.reset(index, rngs)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        out, rest = self._out, self._rest
        if not rest:
            np.copyto(out, self._first.velocity(t))
            return out
        np.add(self._first.velocity(t), rest[0].velocity(t), out=out)  # ((w0 + w1) + w2) + ...
        for part in rest[1:]:
            np.add(out, part.velocity(t), out=out)
        return out


def make_wind(*models) -> WindModel:
    """``NoWind()`` for no arguments, the model itself for one, else their :class:`SumWind`."""
    if not models:
        return NoWind()
    if len(models) == 1:
        if not isinstance(models[0], WindModel):
            raise ValueError(f"make_wind: not a wind model: {models[0]!r}")
        return models[0]
    return SumWind(tuple(models))


def gust_window(model: WindModel) -> tuple[float, float] | None:
    """(start, end), s, of the discrete gusts in ``model``: a gust's own ``window`` (:class:`StepGust`,
    :class:`OneMinusCosineGust`), the hull of its components' windows for a sum, None if it has none."""
    windows = [m.window for m in _components(model) if getattr(m, "window", None) is not None]
    if not windows:
        return None
    return (min(w[0] for w in windows), max(w[1] for w in windows))
