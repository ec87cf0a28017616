"""Argument checks shared by the wind models (ValueError naming the field and the valid range)
and the reset bookkeeping of processes that draw at reset."""

from __future__ import annotations

import math

import numpy as np


def _number(owner: str, field: str, value, *, minimum: float | None = None, strict: bool = False) -> float:
    """Check ``value`` is a finite real number (not bool) >= or > ``minimum``; return it as float."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    ok = ok and math.isfinite(float(value))
    if ok and minimum is not None:
        ok = float(value) > minimum if strict else float(value) >= minimum
    if not ok:
        bound = "" if minimum is None else f" {'>' if strict else '>='} {minimum:g}"
        raise ValueError(f"{owner}.{field} must be a finite number{bound}, got {value!r}")
    return float(value)


def _unit_vector(owner: str, field: str, value) -> tuple[float, float, float]:
    """Check ``value`` is 3 finite numbers of non-zero length; return it normalised, as a tuple."""
    try:
        vec = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        vec = None
    if vec is None or vec.shape != (3,) or not np.all(np.isfinite(vec)) or not np.linalg.norm(vec) > 0.0:
        raise ValueError(f"{owner}.{field} must be 3 finite numbers of non-zero length, got {value!r}")
    vec = vec / np.linalg.norm(vec)
    return (float(vec[0]), float(vec[1]), float(vec[2]))


def _check_process_args(owner: str, num_envs, dt) -> tuple[int, float]:
    if isinstance(num_envs, (bool, np.bool_)) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
        raise ValueError(f"{owner}.process: num_envs must be an int >= 1, got {num_envs!r}")
    return int(num_envs), _number(owner + ".process", "dt", dt, minimum=0.0, strict=True)


def _check_reset_args(num_envs: int, index, rngs) -> np.ndarray:
    idx = np.asarray(index)
    if idx.ndim != 1 or (idx.size and not np.issubdtype(idx.dtype, np.integer)):
        raise ValueError(f"reset: index must be a 1-d int array, got {index!r}")
    if idx.size and (idx.min() < 0 or idx.max() >= num_envs):
        raise ValueError(f"reset: index {idx!r} out of range for {num_envs} envs")
    if len(rngs) != idx.size:
        raise ValueError(f"reset: need one Generator per index entry, got {len(rngs)} for {idx.size}")
    return idx.astype(np.intp)


class _RandomProcess:
    """Bookkeeping for processes that draw at reset: velocity() before every env was reset is an error."""

    def __init__(self, num_envs: int):
        self._never_reset = np.ones(num_envs, dtype=bool)
        self._ready = False

    def _mark_reset(self, idx: np.ndarray) -> None:
        if not self._ready:
            self._never_reset[idx] = False
            self._ready = not self._never_reset.any()

    def _raise_not_ready(self) -> None:
        raise RuntimeError(
            f"{type(self).__name__}.velocity called before envs {np.flatnonzero(self._never_reset)} were reset"
        )
