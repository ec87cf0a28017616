r"""The paper's two fuzzy controllers (Setiawan et al., sections 3.1 and 3.2), as data.

Universes (sections 3.1, 3.2)
-----------------------------
| controller | error input          | rate input            | output                |
|------------|----------------------|-----------------------|-----------------------|
| altitude   | [-1, 1] m            | [-1, 1] m/s           | [-1000, 1000] rad/s   |
| attitude   | [-0.3, 0.3] rad      | [-1, 1] rad/s         | [-1000, 1000] rad/s   |

One attitude controller serves roll, pitch and yaw alike (section 3.2 gives them the same
universes and the same table).

Membership functions
--------------------
The paper's Figs 5, 7, 10 and 11 (not reproduced in the text) show three terms NS, Z, PS on each
universe. We read them as three evenly spaced triangles with shoulders at the universe ends:
``NS = (lo, lo, mid)``, ``Z = (lo, mid, hi)``, ``PS = (mid, hi, hi)``, a partition of unity.

Rule tables
-----------
Written below exactly as printed, columns = error term, rows = rate term from top (P) to bottom
(N). Fig 8 labels the terms N, Z, P, Fig 12 NS, Z, PS on the axes and P, O, N in the cells; the
aliases map them onto the term names: N -> NS, P -> PS and the paper's O (zero) -> Z.

Sign reading (which way round the tables stabilise)
---------------------------------------------------
Both tables have the pattern ``output ~ rate - error`` (large positive error -> N, large positive
rate -> P), and both are odd: ``f(-e, -r) = -f(e, r)``. We keep the paper's errors literally,
``e = z - (-Sp_z)`` (eq 32, NED: positive when the vehicle is *below* the target; this is the
observation ``O.EZ``) and ``e = angle - 0`` (eqs 33-35), and read

* **rate = minus the time derivative of the measured coordinate**: the altitude rate
  ``h_dot = -z_dot`` for the altitude controller, ``-phi_dot``, ``-theta_dot``, ``-psi_dot`` for
  the attitude controller (Euler-angle rates, the paper's "change rate of roll");
* **output = generalised force along the positive axis of that coordinate**: for altitude, along
  NED +z (down), i.e. a rotor-speed *decrease* -- the collective rotor-speed change is
  ``u_z = -output``; for roll, pitch and yaw, a torque about body +x, +y, +z, mixed with the signs
  of eqs (7)-(9) on the paper's + layout (on another layout, with that layout's signs: :mod:`baselines.mixer`).

The closed loop is then ``u = f(x - x_target, -x_dot) ~ -(x - x_target) - x_dot``, a PD-like
restoring law. Because the tables are odd, the reading "error = setpoint - measured, rate =
d/dt measured, output = force along the *negative* axis" (for altitude: the literal ``z_dot`` of
Fig 8 and the output as a throttle *increase*) is the same closed loop. The other two readings
(rate entering with the opposite sign: positive rate feedback; or the output with the opposite
sign: positive error feedback) are unstable. ``tests/baselines/test_fuzzy_policy.py`` flies all four readings
of each loop in ``QuadHover-v0``: ours takes off and holds 1 m (``hover``) and levels the vehicle
from up to 0.3 rad (``tilted``); with the altitude rate flipped the vehicle leaves the 5 m box
within 1.3 s, with the altitude output flipped it never leaves the ground, and every flipped
attitude reading tips over (|roll| or |pitch| > 1 rad) within 1 s.

Two properties of these surfaces worth knowing: the slope is zero at the origin (near (0, 0) the
output grows like ``e |e|``, a soft dead zone that slows the final approach), and the surface is
not monotone in the rate near saturation (``F(-1, 0.5) = 611 < F(-1, 0) = 667``: a term clipped
below 1 has a centroid nearer the centre). See :mod:`baselines.fuzzy.tuning`.
"""

from __future__ import annotations

from .model import FuzzyVariable, MamdaniController, RuleTable

__all__ = [
    "FIG8_ALTITUDE_RULES",
    "FIG12_ATTITUDE_RULES",
    "three_terms",
    "paper_altitude_controller",
    "paper_attitude_controller",
]

# Figure 8. Rule base 3x3 fuzzy Mamdani altitude control
FIG8_ALTITUDE_RULES = RuleTable.from_text(
    r"""
    zdot\e   N   Z   P
    P        P   P   Z
    Z        P   Z   N
    N        Z   N   N
    """,
    aliases={"N": "NS", "Z": "Z", "P": "PS"},
)

# Figure 12. Mamdani attitude control with fuzzy rule base 3x3 (O is the paper's zero term)
FIG12_ATTITUDE_RULES = RuleTable.from_text(
    r"""
    rate\e   NS  Z   PS
    PS       P   P   O
    Z        P   O   N
    NS       O   N   N
    """,
    aliases={"N": "NS", "O": "Z", "P": "PS"},
)


def three_terms(name: str, half_width: float) -> FuzzyVariable:
    """Universe ``[-half_width, half_width]`` with the evenly spaced triangles NS, Z, PS."""
    lo, hi, mid = -float(half_width), float(half_width), 0.0
    if not hi > 0:
        raise ValueError(f"{name}: half_width must be > 0, got {half_width!r}")
    return FuzzyVariable(name, (lo, hi), {"NS": (lo, lo, mid), "Z": (lo, mid, hi), "PS": (mid, hi, hi)})


def paper_altitude_controller(error_scale: float = 1.0, rate_scale: float = 1.0,
                              output_scale: float = 1.0) -> MamdaniController:
    """Section 3.1: error [-1, 1] m, rate [-1, 1] m/s, output [-1000, 1000] rad/s, Fig 8 rules.

    The scale factors multiply each universe's width (1 = the paper); terms and rules are unchanged.
    """
    return MamdaniController(
        error=three_terms("altitude_error", 1.0 * error_scale),
        rate=three_terms("altitude_rate", 1.0 * rate_scale),
        output=three_terms("collective_speed", 1000.0 * output_scale),
        rules=FIG8_ALTITUDE_RULES,
    )


def paper_attitude_controller(error_scale: float = 1.0, rate_scale: float = 1.0,
                              output_scale: float = 1.0) -> MamdaniController:
    """Section 3.2: error [-0.3, 0.3] rad, rate [-1, 1] rad/s, output [-1000, 1000] rad/s, Fig 12 rules."""
    return MamdaniController(
        error=three_terms("angle_error", 0.3 * error_scale),
        rate=three_terms("angle_rate", 1.0 * rate_scale),
        output=three_terms("differential_speed", 1000.0 * output_scale),
        rules=FIG12_ATTITUDE_RULES,
    )
