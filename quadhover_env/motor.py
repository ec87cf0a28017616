r"""The motor lag over a sub-step, for any time constant tau >= 0: exact thrust impulse, fourth order when slow.

Each rotor follows its held command c through tau w' = c - w, so over a sub-step of length h from
w0, w(t) = c + (w0 - c) e^(-t/tau). The rigid body's RK4 samples its inputs at t = 0, h/2 (twice)
and h with weights 1/6, 4/6, 1/6 (Simpson's rule). Sampling w(t) at those points keeps RK4's fourth
order for a lag slower than the step, but integrates a fast one badly: at tau = 0.1 ms and h = 10 ms
the first stage carries the old speed for a sixth of the step (-15.7 % of the first step's velocity
change), and the result jumps to the instant motor's at tau = 0. Taking instead the mean of w and
w^2 over each stage's share of the step -- [0, h/6], [h/6, 5h/6], [5h/6, h], the intervals
Simpson's weights stand for -- makes the weighted sum the exact integral of the thrust b w^2 (and of
the rotor drag, linear in w) for every tau, but only second-order accurate for a slow lag.

So each stage takes a blend: (1 - lam) x the point value + lam x the interval mean, with
lam = 1 - exp(-(h / 0.6 tau)^4). A slow lag (h/tau -> 0) keeps RK4's point values and its fourth
order (the means' second-order error is scaled by lam ~ 8 (h/tau)^4: 1.2 % at the realistic
vehicle's h/tau = 0.2); a fast one (h/tau -> infinity) takes the means, exact, and at tau = 0 the
means are the command: no jump. The thrust impulse's error is (1 - lam) x Simpson's error on the
exponential: at most 1.5e-4 of the step in squared speed, w0^2 - c^2, over every tau
(tests/quadhover_env/test_vehicle_effects.py scans it).

The point values are w(t) = c + delta p with p = 1, e^(-x/2), e^(-x) (x = h / tau,
delta = w0 - c); over an interval [t1, t2] of length L the means are

    mean w   = c + delta E1,            E1 = (tau / L) (e^(-t1/tau) - e^(-t2/tau))
    mean w^2 = c^2 + delta (2 c E1 + delta E2),  E2 = (tau / 2L) (e^(-2 t1/tau) - e^(-2 t2/tau))

(written with expm1, accurate when tau >> h); so every stage value is c + delta F1 and
c^2 + delta (2 c F1 + delta F2) with F1 = (1 - lam) p + lam E1, F2 = (1 - lam) p^2 + lam E2.
The coefficients depend only on h / tau: :func:`lag_coefficients` computes them once per vehicle
(the kernel keeps them for the spin-up and the spin-down constant), :func:`interval_means`
applies them to one rotor. The rotor's acceleration w' (for the rotor-inertia reaction) is
blended the same way: its point value (c - w0) e^(-t/tau) / tau and its interval mean
(w(t2) - w(t1)) / L, whose Simpson sum is the exact change of speed over the sub-step.
"""

from __future__ import annotations

import math

__all__ = ["lag_coefficients", "interval_means"]


def lag_coefficients(tau, h):
    """(F1, F2) of the stages at t = 0, h/2, h, their G (the rotor acceleration is (c - w0) G) and the
    decay e^(-h/tau) over the sub-step: (f1_0, f2_0, f1_m, f2_m, f1_1, f2_1, g_0, g_m, g_1, decay).
    ``tau`` 0: the instant motor (the speeds at the command; the whole change in the first stage's
    share of the step, g_0 = 6 / h)."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 6.0 / h, 0.0, 0.0, 0.0
    x = h / tau
    a1 = math.exp(-x / 6.0)
    a5 = math.exp(-5.0 * x / 6.0)
    e1_0 = -(6.0 / x) * math.expm1(-x / 6.0)  # the interval means
    e2_0 = -(3.0 / x) * math.expm1(-x / 3.0)
    e1_m = -(1.5 / x) * a1 * math.expm1(-2.0 * x / 3.0)
    e2_m = -(0.75 / x) * a1 * a1 * math.expm1(-4.0 * x / 3.0)
    e1_1 = -(6.0 / x) * a5 * math.expm1(-x / 6.0)
    e2_1 = -(3.0 / x) * a5 * a5 * math.expm1(-x / 3.0)
    p_m, p_1 = math.exp(-0.5 * x), math.exp(-x)  # the point values (1 at t = 0)
    blend = (x / 0.6) ** 4
    keep = math.exp(-blend)  # 1 - lam
    mean = -math.expm1(-blend)  # lam
    # the rotor acceleration (c - w0) e^(-t/tau) / tau at the points, its interval means (w(t2) - w(t1)) / L
    g_0 = keep / tau + mean * (6.0 / h) * -math.expm1(-x / 6.0)
    g_m = keep * p_m / tau + mean * (1.5 / h) * a1 * -math.expm1(-2.0 * x / 3.0)
    g_1 = keep * p_1 / tau + mean * (6.0 / h) * a5 * -math.expm1(-x / 6.0)
    return (keep + mean * e1_0, keep + mean * e2_0,
            keep * p_m + mean * e1_m, keep * p_m * p_m + mean * e2_m,
            keep * p_1 + mean * e1_1, keep * p_1 * p_1 + mean * e2_1, g_0, g_m, g_1, p_1)


def interval_means(w0, c, coefficients):
    """One rotor over a sub-step from speed ``w0`` under command ``c``: the stage values (w, w^2, w') at
    t = 0, h/2 and h (blends of the point values and the interval means), and the speed at the end:
    (w_0, s_0, w_m, s_m, w_1, s_1, a_0, a_m, a_1, w_end)."""
    e1_0, e2_0, e1_m, e2_m, e1_1, e2_1, g_0, g_m, g_1, decay = coefficients
    delta = w0 - c
    c2 = c + c
    cc = c * c
    return (c + delta * e1_0, cc + delta * (c2 * e1_0 + delta * e2_0),
            c + delta * e1_m, cc + delta * (c2 * e1_m + delta * e2_m),
            c + delta * e1_1, cc + delta * (c2 * e1_1 + delta * e2_1),
            -delta * g_0, -delta * g_m, -delta * g_1, c + delta * decay)
