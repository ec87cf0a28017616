"""The MIL-F-8785C discrete "1-cosine" gust (sec. 3.7.4)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .base import _Composable
from .checks import _RandomProcess, _check_process_args, _check_reset_args, _number, _unit_vector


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
