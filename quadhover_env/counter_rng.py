"""Counter-based standard normals: noise that is a pure function of (key, step), for compiled batched loops.

Each vehicle draws one 64-bit key per episode from its own Generator; the normals it needs at step k
are then computed from (key, k) alone, with no state to carry and no dependence on N, on other
vehicles or on call order. This is what lets the Dryden turbulence and the sensor noise of N
vehicles advance in one compiled loop while copy i of a batch stays bit-identical to a single env
seeded the same way.

Two samplers on the SplitMix64 stream:

* :func:`fill_normals` -- Marsaglia's polar method (two uniforms, a log and a square root per pair).
  The Dryden turbulence uses it; its recorded trajectories depend on these exact values.
* :func:`fill_ziggurat_normals` -- the 256-layer ziggurat of Marsaglia & Tsang (2000) in the 64-bit
  layout numpy's ``standard_normal`` uses (8 bits layer, 1 bit sign, 52 bits abscissa): one hash,
  one table lookup and one multiply for 99.3 % of the draws, cheaper than the polar method
  (docs/benchmarks.md).
  The sensor model uses it (12 normals per vehicle and step).
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np

__all__ = ["counter_normals", "fill_normals", "fill_ziggurat_normals", "ziggurat_normals"]

# Helpers called only from compiled code: no Python / C entry wrappers (a third of a small function's cold
# compile); LLVM inlines them into their callers (``forceinline``) where numba-IR inlining
# (``inline="always"``) made the kernel's cold compile ~3x as long (quadhover_env/kernel.py).
NO_WRAPPERS: dict[str, Any] = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True}
"""numba options for a function only compiled code calls: no Python or C entry wrapper (numba's type
stubs do not list them, hence a dict of Any)."""

_internal = numba.njit(cache=True, forceinline=True, **NO_WRAPPERS)

_GOLDEN_GAMMA = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_SH30, _SH27, _SH31, _SH11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_TWO_POW_M53 = 2.0**-53  # 53-bit integer -> [0, 1)
_POLAR_MAX_TRIES = 64  # rejection tries per pair; all 64 fail with probability (1 - pi/4)^64 ~ 1e-43


@_internal
def _splitmix64(key, counter):
    """Output number ``counter`` (0-based) of the SplitMix64 stream seeded with ``key`` (uint64, wraps)."""
    z = key + (counter + _ONE) * _GOLDEN_GAMMA
    z = (z ^ (z >> _SH30)) * _MIX1
    z = (z ^ (z >> _SH27)) * _MIX2
    return z ^ (z >> _SH31)


@_internal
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


@numba.njit(cache=True, forceinline=True)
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


# --- ziggurat -----------------------------------------------------------------------------------

_ZIG_LAYERS = 256
_ZIG_R = 3.6541528853610088  # right edge of the base layer (Marsaglia & Tsang 2000, n = 256)
_ZIG_V = 0.004928673233974655  # area of every layer under f(x) = exp(-x^2 / 2)


def _ziggurat_tables():
    """Layer edges x[0..256] (x[0] = V / f(R) the base layer's virtual width, x[1] = R, x[256] = 0).

    Layer i (1 <= i <= 255) is the rectangle [0, x[i]] x [f(x[i]), f(x[i+1])]; layer 0 is
    [0, x[0]] x [0, f(R)] (the base strip [0, R] plus, beyond R, the tail). Returns the acceptance
    thresholds k[i] = floor(2^52 x[i+1] / x[i]) (k[0] = floor(2^52 R / x[0])), the scales
    w[i] = x[i] / 2^52, and f[i] = f(x[i]) (f[256] = 1).
    """
    f = lambda x: np.exp(-0.5 * x * x)  # noqa: E731
    x = np.empty(_ZIG_LAYERS + 1)
    x[0], x[1] = _ZIG_V / f(_ZIG_R), _ZIG_R
    for i in range(1, _ZIG_LAYERS - 1):
        x[i + 1] = np.sqrt(-2.0 * np.log(_ZIG_V / x[i] + f(x[i])))
    x[_ZIG_LAYERS] = 0.0
    # the layers close: the top layer's area V reaches f(0) = 1 (to the precision of R and V)
    assert abs(_ZIG_V / x[_ZIG_LAYERS - 1] + f(x[_ZIG_LAYERS - 1]) - 1.0) < 1e-9
    scale = 2.0**52
    k = np.empty(_ZIG_LAYERS, dtype=np.uint64)
    k[0] = np.uint64(np.floor(scale * _ZIG_R / x[0]))
    k[1:] = np.floor(scale * x[2:] / x[1:-1]).astype(np.uint64)
    return k, x[:-1] / scale, f(x)


_ZIG_K, _ZIG_W, _ZIG_F = _ziggurat_tables()
_ZIG_SALT = np.uint64(0x5851F42D4C957F2D)  # a second stream for the rare draws that need more uniforms
_ZIG_EXTRA = 64  # extra uniforms reserved per normal: P(a draw needs more) < 1e-40
_M52, _M8 = np.uint64((1 << 52) - 1), np.uint64(0xFF)
_SH8, _SH9 = np.uint64(8), np.uint64(9)


@_internal
def _uniform(key, counter):
    """A 53-bit uniform in [0, 1) from the stream ``key``."""
    return np.float64(_splitmix64(key, counter) >> _SH11) * _TWO_POW_M53


@numba.njit(cache=True, **NO_WRAPPERS)  # a call: the rare path stays out of line
def _ziggurat_slow(key, index, bits, layer, kt, wt, ft):
    """The 0.7 % of draws outside a layer's inner rectangle: the wedge test, the tail, or a fresh try.

    Extra uniforms come from the salted stream, counters ``index * _ZIG_EXTRA + a``: still a pure
    function of (key, index).
    """
    key2 = key ^ _ZIG_SALT
    c = index * np.uint64(_ZIG_EXTRA)
    end = c + np.uint64(_ZIG_EXTRA - 2)
    while c < end:
        sign = (bits & _ONE) != 0
        mag = (bits >> _ONE) & _M52
        x = np.float64(mag) * wt[layer]
        if mag < kt[layer]:
            return -x if sign else x
        if layer == 0:  # the tail beyond R (Marsaglia 1964)
            while c < end:
                xx = -np.log1p(-_uniform(key2, c)) / _ZIG_R
                yy = -np.log1p(-_uniform(key2, c + _ONE))
                c += np.uint64(2)
                if yy + yy > xx * xx:
                    return -(_ZIG_R + xx) if sign else _ZIG_R + xx
            return 0.0
        if ft[layer] + _uniform(key2, c) * (ft[layer + 1] - ft[layer]) < np.exp(-0.5 * x * x):
            return -x if sign else x
        r = _splitmix64(key2, c + _ONE)  # a fresh try
        c += np.uint64(2)
        layer = np.int64(r & _M8)
        bits = r >> _SH8
    return 0.0


@_internal
def _ziggurat(key, index, kt, wt, ft):
    """Standard normal number ``index`` of the stream ``key`` (counter-based ziggurat)."""
    r = _splitmix64(key, index)
    layer = np.int64(r & _M8)
    bits = r >> _SH8
    mag = (bits >> _ONE) & _M52
    if mag < kt[layer]:  # inside the layer's inner rectangle: 99.3 % of draws
        x = np.float64(mag) * wt[layer]
        return -x if (bits & _ONE) != 0 else x
    return _ziggurat_slow(key, index, bits, layer, kt, wt, ft)


@numba.njit(cache=True, forceinline=True)
def fill_ziggurat_normals(key, step, out):
    """Fill ``out`` (length m) with the m ziggurat normals of (key, step): numbers step m + j, j < m."""
    m = out.shape[0]
    first = step * np.uint64(m)
    for j in range(m):
        out[j] = _ziggurat(key, first + np.uint64(j), _ZIG_K, _ZIG_W, _ZIG_F)


@numba.njit(cache=True)
def _ziggurat_block(key, first_step, out):
    for k in range(out.shape[0]):
        fill_ziggurat_normals(key, first_step + np.uint64(k), out[k])


def ziggurat_normals(key: int, first_step: int, num_steps: int, lanes: int) -> np.ndarray:
    """Row k: the ``lanes`` normals of step first_step + k from :func:`fill_ziggurat_normals` (a pure function)."""
    if lanes < 1:
        raise ValueError(f"lanes must be >= 1, got {lanes!r}")
    out = np.empty((num_steps, lanes))
    _ziggurat_block(np.uint64(key), np.uint64(first_step), out)
    return out
