r"""Wind: world-frame air velocity (NED, m/s) acting on the vehicle through linear drag.

A *model* is a frozen, hashable config (it can sit inside a frozen scenario); ``model.process(N, dt)``
builds the stateful runtime for N environment copies:

    proc = (StepGust() + DrydenTurbulence("moderate")).process(num_envs, dt)
    proc.reset(index, rngs)   # re-draw the realisations of envs ``index``; env index[j] uses rngs[j] only
    wind = proc.velocity(t)   # (N, 3) air velocity held over [t, t + dt), once per control step

Models compose by summing (:class:`SumWind`, ``a + b``, :func:`make_wind`).

Randomness: every random quantity is drawn at ``reset`` from the Generator handed in for that env
(the env's ``np_random``), and from nothing else. Env i of a batched process therefore evolves
exactly like a single-env process reset with an identically seeded Generator (bit for bit).
:class:`DrydenTurbulence` needs fresh noise every step; it draws a 64-bit key per env at reset and
derives the step-k noise as a pure function of (key, k) (see :func:`counter_normals`).

Buffers: ``velocity`` returns an internal (N, 3) buffer that the *next* call overwrites. The
environments copy it into their own arrays at once; anyone else must copy it before calling again
and must not write into it.

References:

* MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, 5 Nov 1980: sec. 3.7.2 (Dryden continuous
  random turbulence: spectra, low-altitude scale lengths and intensities) and sec. 3.7.4 (discrete
  "1-cosine" gust). Also MIL-HDBK-1797 (1997).
* MathWorks Aerospace Blockset, "Dryden Wind Turbulence Model (Continuous)" and "Discrete Wind Gust
  Model" reference pages (mathworks.com/help/aeroblks), which implement the above.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from enum import IntEnum
from typing import Protocol, runtime_checkable

import numba
import numpy as np
import scipy.linalg

from .counter_rng import counter_normals, fill_normals as _fill_normals


__all__ = [
    "WindModel",
    "WindProcess",
    "NoWind",
    "StepGust",
    "OneMinusCosineGust",
    "DrydenTurbulence",
    "SumWind",
    "make_wind",
    "counter_normals",
    "van_loan",
    "FT",
    "KNOT",
    "W20_KNOTS",
]

FT = 0.3048
"""One foot, m."""
KNOT = 1852.0 / 3600.0
"""One knot, m/s."""
W20_KNOTS = {"light": 15.0, "moderate": 30.0, "severe": 45.0}
"""MIL-F-8785C wind speed at 20 ft (6.1 m) by turbulence intensity, knots."""

_DRYDEN_MIN_ALTITUDE_FT = 10.0  # MIL-F-8785C low-altitude model: valid for 10 ft <= h
_DRYDEN_MAX_ALTITUDE_FT = 1000.0  # ... and h < 1000 ft (above it the medium/high-altitude model applies)
_LOW_ALT_A, _LOW_ALT_B = 0.177, 0.000823  # L_u = h / (A + B h)^1.2, sigma_u = sigma_w / (A + B h)^0.4
_SIGMA_W_PER_W20 = 0.1  # sigma_w = 0.1 W20
_NOISE_INTENSITY = math.pi  # see DrydenTurbulence: unit one-sided PSD <=> E[n(t) n(t+s)] = pi delta(s)


# ---- interfaces -------------------------------------------------------------------------------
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
        return SumWind(_components(self) + _components(other))

    def __radd__(self, other):
        if not isinstance(other, WindModel):
            return NotImplemented
        return SumWind(_components(other) + _components(self))


def _components(model) -> tuple:
    return model.models if isinstance(model, SumWind) else (model,)


# ---- validation helpers -----------------------------------------------------------------------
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


# ---- no wind ----------------------------------------------------------------------------------
@dataclass(frozen=True)
class NoWind(_Composable):
    """Still air."""

    @property
    def name(self) -> str:
        return "none"

    def process(self, num_envs: int, dt: float) -> _ZeroProcess:
        n, _ = _check_process_args("NoWind", num_envs, dt)
        return _ZeroProcess(n)


class _ZeroProcess:
    def __init__(self, num_envs: int):
        self._n = num_envs
        self._out = np.zeros((num_envs, 3))
        self._out.flags.writeable = False

    def reset(self, index, rngs) -> None:
        _check_reset_args(self._n, index, rngs)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        return self._out


# ---- step gust (the paper's experiment) -------------------------------------------------------
@numba.njit(cache=True)
def _step_gust(t, start, end, vx, vy, vz, out):
    for i in range(t.shape[0]):
        on = 1.0 if (t[i] >= start and t[i] < end) else 0.0
        out[i, 0] = on * vx
        out[i, 1] = on * vy
        out[i, 2] = on * vz


@dataclass(frozen=True)
class StepGust(_Composable):
    """Constant wind ``speed * direction`` on [start, start + duration), zero elsewhere. Deterministic.

    The default is the paper's experiment: a vertical gust; ``direction`` (0, 0, -1) is upward air in
    NED (z down). ``direction`` is stored normalised.
    """

    speed: float = 2.0
    """Gust speed, m/s (>= 0). The default lifts the paper-literal fuzzy controller from 1 m to 1.40 m,
    as in the paper's Fig 14A (``python benchmarks/calibrate_gust.py``: 1.995 m/s, rounded)."""
    start: float = 15.0
    """Onset, s after episode start (>= 0)."""
    duration: float = 3.0
    """Length of the gust, s (>= 0)."""
    direction: tuple = (0.0, 0.0, -1.0)
    """Direction of the air velocity, world NED (any non-zero length; normalised)."""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for field in ("speed", "start", "duration"):
            object.__setattr__(self, field, _number(owner, field, getattr(self, field), minimum=0.0))
        object.__setattr__(self, "direction", _unit_vector(owner, "direction", self.direction))

    @property
    def name(self) -> str:
        return "step_gust"

    @property
    def window(self) -> tuple[float, float]:
        """(start, end) of the gust, s."""
        return (self.start, self.start + self.duration)

    def process(self, num_envs: int, dt: float) -> _StepGustProcess:
        n, _ = _check_process_args(type(self).__name__, num_envs, dt)
        return _StepGustProcess(self, n)


class _StepGustProcess:
    def __init__(self, cfg: StepGust, num_envs: int):
        self._n = num_envs
        self._start, self._end = cfg.start, cfg.start + cfg.duration
        self._v = tuple(cfg.speed * c for c in cfg.direction)
        self._out = np.zeros((num_envs, 3))

    def reset(self, index, rngs) -> None:
        _check_reset_args(self._n, index, rngs)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        if t.shape != (self._n,):
            raise ValueError(f"velocity: t must have shape ({self._n},), got {t.shape}")
        _step_gust(t, self._start, self._end, *self._v, self._out)
        return self._out


# ---- 1-cosine discrete gust ---------------------------------------------------------------------
@numba.njit(cache=True)
def _one_minus_cosine(t, start, speed, half_amp, k, x_end, dirs, out):
    for i in range(t.shape[0]):
        x = speed * (t[i] - start)
        v = half_amp * (1.0 - np.cos(k * x)) if (x >= 0.0 and x <= x_end) else 0.0
        out[i, 0] = v * dirs[i, 0]
        out[i, 1] = v * dirs[i, 1]
        out[i, 2] = v * dirs[i, 2]


@dataclass(frozen=True)
class OneMinusCosineGust(_Composable):
    r"""MIL-F-8785C discrete "1-cosine" gust, carried past the hovering vehicle by the mean wind.

    MIL-F-8785C sec. 3.7.4 (as implemented by MathWorks' "Discrete Wind Gust Model") gives the gust
    velocity against the distance x travelled into it,

        v = 0                                for x < 0
        v = (V_m / 2) (1 - cos(pi x / d_m))  for 0 <= x <= d_m
        v = V_m                              for x > d_m,

    with amplitude V_m and gust length d_m (the distance over which the gust builds up), and says the
    gust may be used "singly or in multiples". We use the full 1-cosine *pulse*: the spec's ramp up
    over d_m followed at once by its mirror image back to zero, i.e. the same formula on
    0 <= x <= 2 d_m and zero elsewhere (peak V_m at x = d_m; d_m is FAR 25.341's "gust gradient
    distance"). The 0 <= x <= 2 d_m window is closed, so the pulse is continuous (zero at both ends).

    A station-keeping vehicle does not travel through the air, so x is written in time: the gust
    shape is a frozen spatial pattern carried past the vehicle by the mean wind (Taylor's
    hypothesis), x = convection_speed * (t - start). The pulse lasts 2 d_m / convection_speed seconds
    and peaks at t = start + d_m / convection_speed. The mean wind itself is not applied (add a
    constant wind if wanted).

    ``direction`` (stored normalised) is the direction of the gust velocity. With ``random_heading``
    each env draws a heading psi ~ U[0, 2 pi) from its Generator at every reset and uses
    (h cos psi, h sin psi, d_z), where h is the horizontal length of ``direction`` and d_z its vertical
    component; this needs a direction with a horizontal part.
    """

    amplitude: float = 3.0
    """V_m: peak gust speed, m/s (>= 0)."""
    length: float = 10.0
    """d_m: gust length (half the pulse), m (> 0)."""
    start: float = 15.0
    """Time at which the gust front reaches the vehicle, s after episode start (>= 0)."""
    convection_speed: float = 5.0
    """Mean-wind speed carrying the gust past the vehicle, m/s (> 0)."""
    direction: tuple = (1.0, 0.0, 0.0)
    """Gust direction, world NED (normalised)."""
    random_heading: bool = False
    """Draw each env's horizontal heading at reset (uniform), keeping the vertical component."""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "amplitude", _number(owner, "amplitude", self.amplitude, minimum=0.0))
        object.__setattr__(self, "length", _number(owner, "length", self.length, minimum=0.0, strict=True))
        object.__setattr__(self, "start", _number(owner, "start", self.start, minimum=0.0))
        object.__setattr__(
            self, "convection_speed",
            _number(owner, "convection_speed", self.convection_speed, minimum=0.0, strict=True),
        )
        object.__setattr__(self, "direction", _unit_vector(owner, "direction", self.direction))
        if not isinstance(self.random_heading, (bool, np.bool_)):
            raise ValueError(f"{owner}.random_heading must be a bool, got {self.random_heading!r}")
        object.__setattr__(self, "random_heading", bool(self.random_heading))
        if self.random_heading and math.hypot(self.direction[0], self.direction[1]) == 0.0:
            raise ValueError(
                f"{owner}.direction={self.direction!r} is vertical: random_heading=True needs a horizontal part"
            )

    @property
    def name(self) -> str:
        return "one_minus_cosine"

    @property
    def peak_time(self) -> float:
        """Time of the peak, start + d_m / convection_speed, s."""
        return self.start + self.length / self.convection_speed

    @property
    def pulse_duration(self) -> float:
        """Duration of the pulse, 2 d_m / convection_speed, s."""
        return 2.0 * self.length / self.convection_speed

    @property
    def window(self) -> tuple[float, float]:
        """(start, end) of the pulse, s: (start, start + 2 d_m / convection_speed)."""
        return (self.start, self.start + self.pulse_duration)

    def process(self, num_envs: int, dt: float) -> _OneMinusCosineProcess:
        n, _ = _check_process_args(type(self).__name__, num_envs, dt)
        return _OneMinusCosineProcess(self, n)


class _OneMinusCosineProcess(_RandomProcess):
    def __init__(self, cfg: OneMinusCosineGust, num_envs: int):
        super().__init__(num_envs)
        self._n = num_envs
        self._random = cfg.random_heading
        self._ready = not self._random
        self._horizontal = math.hypot(cfg.direction[0], cfg.direction[1])
        self._vertical = cfg.direction[2]
        self._args = (cfg.start, cfg.convection_speed, 0.5 * cfg.amplitude, math.pi / cfg.length, 2.0 * cfg.length)
        self._dirs = np.tile(np.array(cfg.direction), (num_envs, 1))
        self._out = np.zeros((num_envs, 3))

    def reset(self, index, rngs) -> None:
        idx = _check_reset_args(self._n, index, rngs)
        if not self._random:
            return
        for i, rng in zip(idx, rngs):
            psi = rng.uniform(0.0, 2.0 * math.pi)
            self._dirs[i] = (self._horizontal * math.cos(psi), self._horizontal * math.sin(psi), self._vertical)
        self._mark_reset(idx)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        if not self._ready:
            self._raise_not_ready()
        if t.shape != (self._n,):
            raise ValueError(f"velocity: t must have shape ({self._n},), got {t.shape}")
        _one_minus_cosine(t, *self._args, self._dirs, self._out)
        return self._out


# ---- counter-based normal generator: quadhover_env.counter_rng ---------------------------------


# ---- Dryden turbulence ------------------------------------------------------------------------
def van_loan(a: np.ndarray, q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact discretisation of dx = A x dt + dW, E[dW dW^T] = Q dt, over ``dt`` (Van Loan 1978).

    Returns Phi = expm(A dt) and Qd = int_0^dt e^{A s} Q e^{A^T s} ds, from
    expm([[-A, Q], [0, A^T]] dt) = [[., Phi^-1 Qd], [0, Phi^T]].
    """
    n = a.shape[0]
    m = np.zeros((2 * n, 2 * n))
    m[:n, :n], m[:n, n:], m[n:, n:] = -a, q, a.T
    e = scipy.linalg.expm(m * dt)
    phi = e[n:, n:].T
    qd = phi @ e[:n, n:]
    return phi, 0.5 * (qd + qd.T)


def _psd_sqrt(cov: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of ``cov`` (eigen-decomposition fallback if it is numerically singular)."""
    try:
        return scipy.linalg.cholesky(cov, lower=True)
    except np.linalg.LinAlgError:
        w, v = np.linalg.eigh(cov)
        return v * np.sqrt(np.clip(w, 0.0, None))


def _first_order(sigma: float, length: float, speed: float):
    """(A, B, C) of sigma sqrt(2 L / (pi V)) / (1 + (L/V) s): one state."""
    a = speed / length
    gain = sigma * math.sqrt(2.0 * length / (math.pi * speed))
    return np.array([[-a]]), np.array([[1.0]]), np.array([[gain * a]])


def _second_order(sigma: float, length: float, speed: float):
    """(A, B, C) of sigma sqrt(L / (pi V)) (1 + sqrt(3) (L/V) s) / (1 + (L/V) s)^2: two states.

    = K (a^2 + sqrt(3) a s) / (s^2 + 2 a s + a^2) with a = V / L; controllable canonical form.
    """
    a = speed / length
    gain = sigma * math.sqrt(length / (math.pi * speed))
    return (
        np.array([[0.0, 1.0], [-a * a, -2.0 * a]]),
        np.array([[0.0], [1.0]]),
        np.array([[gain * a * a, gain * math.sqrt(3.0) * a]]),
    )


@dataclass(frozen=True)
class DrydenTurbulence(_Composable):
    r"""MIL-F-8785C low-altitude Dryden turbulence: random u, v, w gusts, exact in distribution.

    Low-altitude parameters (MIL-F-8785C sec. 3.7.2; h in ft, 10 ft <= h < 1000 ft):

        L_w = h,  L_u = L_v = h / (0.177 + 0.000823 h)^1.2             (ft)
        sigma_w = 0.1 W20,  sigma_u = sigma_v = sigma_w / (0.177 + 0.000823 h)^0.4
        W20 = 15 kt (light), 30 kt (moderate), 45 kt (severe)  -- wind speed at 20 ft

    ``altitude`` below 10 ft (3.048 m), the spec's lower bound, is clamped to 10 ft. Everything is
    converted to SI (m, m/s) before use.

    Forming filters (V = sweep speed, see below), MIL-F-8785C form:

        H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u/V) s)
        H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v/V) s) / (1 + (L_v/V) s)^2
        H_w(s) = sigma_w sqrt(L_w / (pi V)) (1 + sqrt(3) (L_w/V) s) / (1 + (L_w/V) s)^2

    MIL-F-8785C's lateral spectrum Phi_v(W) = sigma_v^2 (L_v/pi) (1 + 3 (L_v W)^2) / (1 + (L_v W)^2)^2
    has the same form as the vertical one, so H_v is second order (MathWorks' "MIL-F-8785C" column; the
    MIL-HDBK-1797 variant writes it with 2 L_v). The spectra are one-sided, sigma^2 = int_0^inf Phi dw,
    so "unit white noise" into H means E[n(t) n(t+s)] = pi delta(s); with it each channel's
    stationary standard deviation is exactly sigma. The autocorrelations are
    R_u(tau) = sigma_u^2 exp(-V tau / L_u) and R_{v,w}(tau) = sigma^2 (1 - V tau / (2 L)) exp(-V tau / L).

    Hover and the sweep speed V: the Dryden model is a frozen spatial turbulence field that the
    vehicle flies through at airspeed V (Taylor's hypothesis), turning spatial into temporal
    frequency. A hovering vehicle has ~zero airspeed, where that breaks down (the filters' time
    constants L/V diverge). What sweeps the frozen field past a station-keeping vehicle is the mean
    wind, so ``airspeed=None`` (default) uses V = W20, the mean wind at 20 ft of the chosen intensity.
    That mean wind is NOT applied here: this model is the zero-mean turbulence only (add a constant
    wind model to get it). ``airspeed`` overrides V (m/s).

    Frame: the channels are output along fixed world axes, u along x (north), v along y (east),
    w along z (down); they are not rotated to a mean-wind heading.

    Discretisation (exact in distribution, any dt): the three channels form one 5-state linear
    system dx = A x dt + B dW driven by independent white noise of intensity pi. With
    Phi = expm(A dt), Qd = int_0^dt e^{As} pi B B^T e^{A^T s} ds (Van Loan) and Ld = chol(Qd),
    x_{k+1} = Phi x_k + Ld n_k, n_k ~ N(0, I), wind_k = C x_k (strictly proper: no feed-through).
    The u channel is then the Ornstein-Uhlenbeck recursion x_{k+1} = e^{-dt V/L} x_k +
    sigma sqrt(1 - e^{-2 dt V/L}) n_k. At reset each env's state is drawn from the stationary
    covariance P (A P + P A^T + pi B B^T = 0), so the output is stationary from t = 0.

    Randomness: at reset env i draws, from its own Generator and in this order, a 64-bit key and
    5 standard normals (the initial state). The per-step noise n_k of env i is the pure function
    :func:`counter_normals` of (key_i, k): Marsaglia's polar method on the SplitMix64 stream seeded with key_i. So all
    randomness comes from the env's np_random through the key, N envs advance in one compiled loop,
    and env i of a batch is bit-identical to a single env with the same Generator. ``velocity`` ignores
    ``t``: each call returns the current output and advances one dt (each env counts its own steps
    from its last reset).
    """

    intensity: str = "moderate"
    """``"light"``, ``"moderate"`` or ``"severe"`` (W20 = 15, 30, 45 kt)."""
    altitude: float = 1.0
    """Height above ground, m (>= 0, < 304.8 m; below 3.048 m it is treated as 3.048 m)."""
    airspeed: float | None = None
    """Sweep speed V, m/s (> 0); None means V = W20 (the mean wind that carries the field past)."""

    def __post_init__(self) -> None:
        owner = type(self).__name__
        if not isinstance(self.intensity, str) or self.intensity not in W20_KNOTS:
            raise ValueError(f"{owner}.intensity must be one of {sorted(W20_KNOTS)}, got {self.intensity!r}")
        alt = _number(owner, "altitude", self.altitude, minimum=0.0)
        if alt >= _DRYDEN_MAX_ALTITUDE_FT * FT:
            raise ValueError(
                f"{owner}.altitude must be below {_DRYDEN_MAX_ALTITUDE_FT * FT:g} m (the low-altitude "
                f"model's range), got {self.altitude!r}"
            )
        object.__setattr__(self, "altitude", alt)
        if self.airspeed is not None:
            object.__setattr__(self, "airspeed", _number(owner, "airspeed", self.airspeed, minimum=0.0, strict=True))

    @property
    def name(self) -> str:
        return f"dryden_{self.intensity}"

    @property
    def w20(self) -> float:
        """Wind speed at 20 ft for the intensity, m/s."""
        return W20_KNOTS[self.intensity] * KNOT

    @property
    def sweep_speed(self) -> float:
        """V, m/s: ``airspeed`` or W20."""
        return self.w20 if self.airspeed is None else self.airspeed

    @property
    def _h_ft(self) -> float:
        return max(self.altitude / FT, _DRYDEN_MIN_ALTITUDE_FT)

    @property
    def scale_lengths(self) -> tuple[float, float, float]:
        """(L_u, L_v, L_w), m."""
        h = self._h_ft
        l_uv = h / (_LOW_ALT_A + _LOW_ALT_B * h) ** 1.2
        return (l_uv * FT, l_uv * FT, h * FT)

    @property
    def sigmas(self) -> tuple[float, float, float]:
        """(sigma_u, sigma_v, sigma_w), m/s."""
        sigma_w = _SIGMA_W_PER_W20 * self.w20
        sigma_uv = sigma_w / (_LOW_ALT_A + _LOW_ALT_B * self._h_ft) ** 0.4
        return (sigma_uv, sigma_uv, sigma_w)

    def state_space(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Continuous (A (5, 5), B (5, 3), C (3, 5)) of the three forming filters, block-diagonal.

        States: [u], [v, v'], [w, w'] (canonical form); B is for unit-PSD noise, i.e. the noise has
        intensity pi (see the class docstring).
        """
        (su, sv, sw), (lu, lv, lw), v = self.sigmas, self.scale_lengths, self.sweep_speed
        blocks = [_first_order(su, lu, v), _second_order(sv, lv, v), _second_order(sw, lw, v)]
        a = scipy.linalg.block_diag(*(b[0] for b in blocks))
        b = scipy.linalg.block_diag(*(b[1] for b in blocks))
        c = scipy.linalg.block_diag(*(b[2] for b in blocks))
        return a, b, c

    def discretise(self, dt: float) -> dict[str, np.ndarray]:
        """Exact discrete model: ``phi``, ``qd``, ``ld`` (chol of qd), ``c``, stationary ``p`` and ``lp``."""
        a, b, c = self.state_space()
        q = _NOISE_INTENSITY * (b @ b.T)
        phi, qd = van_loan(a, q, dt)
        p = scipy.linalg.solve_continuous_lyapunov(a, -q)
        p = 0.5 * (p + p.T)
        return {"phi": phi, "qd": qd, "ld": _psd_sqrt(qd), "c": c, "p": p, "lp": _psd_sqrt(p)}

    def process(self, num_envs: int, dt: float) -> _DrydenProcess:
        n, dt = _check_process_args(type(self).__name__, num_envs, dt)
        return _DrydenProcess(self.discretise(dt), n)


_DRYDEN_STATES = 5  # [u], [v, v'], [w, w']
_DRYDEN_LANES = 6  # normals drawn per step (three polar pairs); lane i drives state i, the 6th is unused


class DC(IntEnum):
    """Slots of the packed discrete Dryden coefficients (block-diagonal Phi, Ld and C; see ``_pack``)."""

    U_PHI = 0
    U_LD = 1
    U_C = 2
    V_PHI00 = 3
    V_PHI01 = 4
    V_PHI10 = 5
    V_PHI11 = 6
    V_LD00 = 7
    V_LD10 = 8
    V_LD11 = 9
    V_C0 = 10
    V_C1 = 11
    W_PHI00 = 12
    W_PHI01 = 13
    W_PHI10 = 14
    W_PHI11 = 15
    W_LD00 = 16
    W_LD10 = 17
    W_LD11 = 18
    W_C0 = 19
    W_C1 = 20


def _pack(phi: np.ndarray, ld: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Pack the block-diagonal 5-state (Phi, Ld, C) into a vector indexed by :class:`DC`."""
    k = np.zeros(len(DC))
    k[DC.U_PHI], k[DC.U_LD], k[DC.U_C] = phi[0, 0], ld[0, 0], c[0, 0]
    for first, row, name in ((1, 1, "V"), (3, 2, "W")):
        blk = slice(first, first + 2)
        (p00, p01), (p10, p11) = phi[blk, blk]
        (l00, _), (l10, l11) = ld[blk, blk]
        k[DC[name + "_PHI00"]], k[DC[name + "_PHI01"]] = p00, p01
        k[DC[name + "_PHI10"]], k[DC[name + "_PHI11"]] = p10, p11
        k[DC[name + "_LD00"]], k[DC[name + "_LD10"]], k[DC[name + "_LD11"]] = l00, l10, l11
        k[DC[name + "_C0"]], k[DC[name + "_C1"]] = c[row, first], c[row, first + 1]
    return k


@numba.njit(cache=True, inline="always")
def _dryden_range(lo, hi, x, keys, steps, k, out):
    """Envs lo..hi-1: out = C x; x <- Phi x + Ld n(key, step); step += 1.

    n = the 6 normals of (key, step) of :func:`counter_normals` (three polar pairs; lane i drives
    state i, lane 5 is unused).
    """
    n = np.empty(_DRYDEN_LANES)  # scratch (a loop over pairs compiles ~4x faster than 3 unrolled calls)
    for i in range(lo, hi):
        xi = x[i]
        u, v1, v2, w1, w2 = xi[0], xi[1], xi[2], xi[3], xi[4]
        out[i, 0] = k[DC.U_C] * u
        out[i, 1] = k[DC.V_C0] * v1 + k[DC.V_C1] * v2
        out[i, 2] = k[DC.W_C0] * w1 + k[DC.W_C1] * w2
        _fill_normals(keys[i], steps[i], n)
        xi[0] = k[DC.U_PHI] * u + k[DC.U_LD] * n[0]
        xi[1] = k[DC.V_PHI00] * v1 + k[DC.V_PHI01] * v2 + k[DC.V_LD00] * n[1]
        xi[2] = k[DC.V_PHI10] * v1 + k[DC.V_PHI11] * v2 + k[DC.V_LD10] * n[1] + k[DC.V_LD11] * n[2]
        xi[3] = k[DC.W_PHI00] * w1 + k[DC.W_PHI01] * w2 + k[DC.W_LD00] * n[3]
        xi[4] = k[DC.W_PHI10] * w1 + k[DC.W_PHI11] * w2 + k[DC.W_LD10] * n[3] + k[DC.W_LD11] * n[4]
        steps[i] += np.uint64(1)


@numba.njit(cache=True)
def _dryden_step(x, keys, steps, k, out):
    """Advance every env by one step, serially."""
    _dryden_range(0, x.shape[0], x, keys, steps, k, out)


@numba.njit(cache=True, parallel=True)
def _dryden_step_parallel(chunks, x, keys, steps, k, out):
    """:func:`_dryden_step` on ``chunks`` blocks of envs on numba's threads (the same numbers)."""
    n = x.shape[0]
    for c in numba.prange(chunks):
        _dryden_range(c * n // chunks, (c + 1) * n // chunks, x, keys, steps, k, out)


class _DrydenProcess(_RandomProcess):
    def __init__(self, model: dict[str, np.ndarray], num_envs: int):
        super().__init__(num_envs)
        self._n = num_envs
        self._coef = _pack(model["phi"], model["ld"], model["c"])
        self._lp = model["lp"]
        self._x = np.zeros((num_envs, _DRYDEN_STATES))
        self._keys = np.zeros(num_envs, dtype=np.uint64)
        self._steps = np.zeros(num_envs, dtype=np.uint64)
        self._out = np.zeros((num_envs, 3))
        self._chunks = 1

    def set_chunks(self, chunks: int) -> None:
        """Advance the envs in this many blocks on numba's threads (1: serial)."""
        self._chunks = int(chunks)

    def reset(self, index, rngs) -> None:
        idx = _check_reset_args(self._n, index, rngs)
        for i, rng in zip(idx, rngs):
            self._keys[i] = rng.integers(0, 2**64, dtype=np.uint64)
            self._x[i] = self._lp @ rng.standard_normal(_DRYDEN_STATES)
            self._steps[i] = 0
        self._mark_reset(idx)

    def velocity(self, t: np.ndarray) -> np.ndarray:
        if not self._ready:
            self._raise_not_ready()
        if self._chunks > 1:
            _dryden_step_parallel(self._chunks, self._x, self._keys, self._steps, self._coef, self._out)
        else:
            _dryden_step(self._x, self._keys, self._steps, self._coef, self._out)
        return self._out


# ---- composition ------------------------------------------------------------------------------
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
