r"""The motor lag, integrated exactly over a sub-step for any time constant tau >= 0.

Each rotor follows its held command c through tau w' = c - w, so over a sub-step of length h from
w0, w(t) = c + (w0 - c) e^(-t/tau). The rigid body's RK4 samples the rotors at t = 0, h/2 (twice)
and h with weights 1/6, 4/6, 1/6 (Simpson's rule); sampling w(t) at those points integrates a lag
much faster than h badly (at tau = 0.1 ms and h = 10 ms the k1 stage carries the old speed for a
sixth of the step: -15.7 % of the first step's velocity change, and a jump to the instant motor at
tau = 0). Instead each stage takes the mean of w and of w^2 over its share of the step -- [0, h/6],
[h/6, 5h/6] and [5h/6, h], the intervals Simpson's weights stand for -- so the weighted sum of the
stages is the exact integral of the thrust b w^2 (and of the rotor-drag terms, linear in w) over the
sub-step, for every tau: at tau = 0 the means are c and c^2 (the instant motor), at tau -> infinity
w0 and w0^2 (a motor that does not move).

With delta = w0 - c and the interval [t1, t2] of length L,

    mean w   = c + delta E1,            E1 = (tau / L) (e^(-t1/tau) - e^(-t2/tau))
    mean w^2 = c^2 + delta (2 c E1 + delta E2),  E2 = (tau / 2L) (e^(-2 t1/tau) - e^(-2 t2/tau))

written with expm1 so they stay accurate when tau >> h. The coefficients depend only on h / tau:
:func:`lag_coefficients` computes them once per control period (for the spin-up and the spin-down
constant), :func:`interval_means` applies them to one rotor.
"""

from __future__ import annotations

import math

__all__ = ["lag_coefficients", "interval_means", "ZERO_LAG"]

ZERO_LAG = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
"""The coefficients of an instant motor (tau = 0): every mean is the command."""


def lag_coefficients(tau, h):
    """(E1, E2) of the intervals [0, h/6], [h/6, 5h/6], [5h/6, h] and the decay e^(-h/tau) over the
    sub-step: (e1_0, e2_0, e1_m, e2_m, e1_1, e2_1, decay). ``tau`` 0 gives :data:`ZERO_LAG`."""
    if tau <= 0.0:
        return ZERO_LAG
    x = h / tau
    a1 = math.exp(-x / 6.0)
    a5 = math.exp(-5.0 * x / 6.0)
    e1_0 = -(6.0 / x) * math.expm1(-x / 6.0)
    e2_0 = -(3.0 / x) * math.expm1(-x / 3.0)
    e1_m = -(1.5 / x) * a1 * math.expm1(-2.0 * x / 3.0)
    e2_m = -(0.75 / x) * a1 * a1 * math.expm1(-4.0 * x / 3.0)
    e1_1 = -(6.0 / x) * a5 * math.expm1(-x / 6.0)
    e2_1 = -(3.0 / x) * a5 * a5 * math.expm1(-x / 3.0)
    return e1_0, e2_0, e1_m, e2_m, e1_1, e2_1, math.exp(-x)


def interval_means(w0, c, coefficients):
    """One rotor over a sub-step from speed ``w0`` under command ``c``: the means (w, w^2) over the three
    intervals, and the speed at the end: (w_0, s_0, w_m, s_m, w_1, s_1, w_end)."""
    e1_0, e2_0, e1_m, e2_m, e1_1, e2_1, decay = coefficients
    delta = w0 - c
    c2 = c + c
    cc = c * c
    return (c + delta * e1_0, cc + delta * (c2 * e1_0 + delta * e2_0),
            c + delta * e1_m, cc + delta * (c2 * e1_m + delta * e2_m),
            c + delta * e1_1, cc + delta * (c2 * e1_1 + delta * e2_1),
            c + delta * decay)
