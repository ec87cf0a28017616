"""Counter-based standard normals: noise that is a pure function of (key, step), for compiled batched loops.

Each vehicle draws one 64-bit key per episode from its own Generator; the normals it needs at step k
are then computed from (key, k) alone (Marsaglia's polar method on the SplitMix64 stream), with no
state to carry and no dependence on N, on other vehicles or on call order. This is what lets the
Dryden turbulence and the sensor noise of N vehicles advance in one compiled loop while copy i of
a batch stays bit-identical to a single env seeded the same way.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["counter_normals", "fill_normals"]

_GOLDEN_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_SH30, _SH27, _SH31, _SH11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_TWO_POW_M53 = 2.0**-53  # 53-bit integer -> [0, 1)
_POLAR_MAX_TRIES = 64  # rejection tries per pair; all 64 fail with probability (1 - pi/4)^64 ~ 1e-43


@numba.njit(cache=True, inline="always")
def _splitmix64(key, counter):
    """Output number ``counter`` (0-based) of the SplitMix64 stream seeded with ``key`` (uint64, wraps)."""
    z = key + (counter + _ONE) * _GOLDEN_GAMMA
    z = (z ^ (z >> _SH30)) * _MIX1
    z = (z ^ (z >> _SH27)) * _MIX2
    return z ^ (z >> _SH31)


@numba.njit(cache=True, inline="always")
def _polar_pair(key, pair):
    """Normal pair number ``pair`` of the stream ``key``: Marsaglia's polar method on SplitMix64.

    Try a = 0, 1, ... uses stream outputs c = 2 (pair T + a) and c + 1, T = ``_POLAR_MAX_TRIES``; each
    gives a 53-bit uniform U in [0, 1), x = 2 U - 1, y likewise; the first try with
    0 < s = x^2 + y^2 < 1 returns (x f, y f), f = sqrt(-2 ln(s) / s): exactly two independent
    standard normals, without trigonometry. (If all T tries fail the pair is (0, 0); probability ~1e-43.)
    """
    base = np.uint64(2) * (pair * np.uint64(_POLAR_MAX_TRIES))
    for a in range(_POLAR_MAX_TRIES):
        c = base + np.uint64(2 * a)
        x = 2.0 * (np.float64(_splitmix64(key, c) >> _SH11) * _TWO_POW_M53) - 1.0
        y = 2.0 * (np.float64(_splitmix64(key, c + _ONE) >> _SH11) * _TWO_POW_M53) - 1.0
        r2 = x * x + y * y
        if 0.0 < r2 < 1.0:
            f = np.sqrt(-2.0 * np.log(r2) / r2)
            return x * f, y * f
    return 0.0, 0.0


@numba.njit(cache=True, inline="always")
def fill_normals(key, step, out):
    """Fill ``out`` (even length m) with the m normals of (key, step): pairs step m/2 + p, p < m/2."""
    pairs = out.shape[0] // 2
    first = step * np.uint64(pairs)
    for p in range(pairs):
        out[2 * p], out[2 * p + 1] = _polar_pair(key, first + np.uint64(p))


@numba.njit(cache=True)
def _normals_block(key, first_step, out):
    for k in range(out.shape[0]):
        fill_normals(key, first_step + np.uint64(k), out[k])


def counter_normals(key: int, first_step: int, num_steps: int, lanes: int) -> np.ndarray:
    """Counter-based standard normals: row k holds the ``lanes`` (even) normals of step first_step + k.

    A pure function of (key, step, lane, lanes) (see :func:`fill_normals`): independent of N, of other
    envs and of call order. A Dryden process uses ``lanes`` = 6, lane i driving state i; the sensor
    model uses 12, one per observation.
    """
    if lanes < 2 or lanes % 2:
        raise ValueError(f"lanes must be an even number >= 2, got {lanes!r}")
    out = np.empty((num_steps, lanes))
    _normals_block(np.uint64(key), np.uint64(first_step), out)
    return out
