r"""Our extension of the paper's fuzzy controllers: a 3x3 Mamdani position controller per horizontal axis.

Not the paper's. The paper (Setiawan et al.) controls altitude and attitude only, so horizontal
wind blows its vehicle out of any box. The cascade the paper's attitude controllers invite puts a
position loop on top of them: per horizontal axis, a Mamdani controller of the same form as the
paper's (three evenly spaced triangles NS, Z, PS per universe, a 3x3 table, centroid
defuzzification; :mod:`baselines.fuzzy.engine`) maps (position error, minus velocity) to a
horizontal acceleration, which the thrust tilt delivers as roll and pitch set points for the
paper's attitude controllers (:mod:`baselines.fuzzy_cascade`).

Universes (ours; a 2 x 3 x 2 grid over error 1-2 m, rate 0.5-2 m/s, output 2-3 m/s^2, scored on
a 3 m/s steady wind, 10 ``turbulence`` and 5 ``cosine_gust`` episodes; wider rate universes
limit-cycle around the set point in steady wind, a 2 m error universe drifts further in turbulence):

| controller | error input   | rate input (minus velocity) | output (acceleration) |
|------------|---------------|-----------------------------|-----------------------|
| position   | [-1, 1] m     | [-0.5, 0.5] m/s             | [-3, 3] m/s^2         |

The rule table has the paper's restoring pattern (``output ~ rate - error``; the same layout as
its Fig 8): ahead of the target and not moving back -> accelerate back, and so on.
"""

from __future__ import annotations

from .model import MamdaniController, RuleTable
from .paper import three_terms

__all__ = ["POSITION_RULES", "POSITION_UNIVERSES", "position_controller"]

POSITION_RULES = RuleTable.from_text(
    r"""
    rate\e   NS  Z   PS
    PS       P   P   Z
    Z        P   Z   N
    NS       Z   N   N
    """,
    aliases={"N": "NS", "Z": "Z", "P": "PS"},
)
"""Ours (not the paper's): columns = position error term, rows = minus-velocity term (top PS)."""

POSITION_UNIVERSES = (1.0, 0.5, 3.0)
"""Half-widths of the (error m, rate m/s, output m/s^2) universes."""


def position_controller(error: float = POSITION_UNIVERSES[0], rate: float = POSITION_UNIVERSES[1],
                        output: float = POSITION_UNIVERSES[2]) -> MamdaniController:
    """The horizontal position controller: (x - x_target, -x_dot) -> acceleration along +x, m/s^2."""
    return MamdaniController(
        error=three_terms("position_error", error),
        rate=three_terms("position_rate", rate),
        output=three_terms("acceleration", output),
        rules=POSITION_RULES,
    )
