"""The per-step training reward (element-wise; compiled into the kernel, usable on arrays).

    cost   = |e_pos| / 1 m + |e_pos|^2 / (1 m)^2 + 0.5 (phi^2 + theta^2) + 0.05 psi^2
             + 0.05 |v|^2 + 0.02 |omega|^2 + 0.05 sum_i (a_i - a_hover)^2
    reward = exp(-cost)   in (0, 1]

The effort weight 0.05 is the env option ``effort_penalty`` (default ``W_EFFORT``). With
``action_rate_penalty`` w > 0 (an env option, default 0) the cost also has
w sum_i (a_i - a_i,prev)^2, the change of the clipped action since the last step: a smoothness
term that stops a learned policy from chattering (the robust policy is trained with it). At w = 0
the reward is exactly the one above.

The reward is 1 only at the target, level, at rest and at hover throttle, and it is bounded per
step. A crash ends the episode and so forfeits all later reward. The linear position term keeps a
gradient at the target: with the squared term alone PPO policies hovered 4-12 cm off the set point
(a squared error is flat near zero) and never settled; with it, the steady error fell to ~5 mm.
The benchmark comparison does not use this reward but :mod:`quadhover_env.scoring`.
"""

from __future__ import annotations

import numpy as np

W_POSITION_L1 = 1.0
W_POSITION = 1.0
W_TILT = 0.5
W_YAW = 0.05
W_VELOCITY = 0.05
W_RATE = 0.02
W_EFFORT = 0.05


def hover_reward(ex, ey, ez, phi, theta, psi, vx, vy, vz, p, q, r, effort_sq, change_sq=0.0, w_change=0.0,
                 w_effort=W_EFFORT):
    """Reward from observation components; ``effort_sq`` = sum_i (a_i - a_hover)^2, ``change_sq`` =
    sum_i (a_i - a_i,prev)^2 weighted by ``w_change`` (the env's ``action_rate_penalty``)."""
    distance_sq = ex * ex + ey * ey + ez * ez
    cost = (
        W_POSITION_L1 * np.sqrt(distance_sq)
        + W_POSITION * distance_sq
        + W_TILT * (phi * phi + theta * theta)
        + W_YAW * psi * psi
        + W_VELOCITY * (vx * vx + vy * vy + vz * vz)
        + W_RATE * (p * p + q * q + r * r)
        + w_effort * effort_sq
        + w_change * change_sq
    )
    return np.exp(-cost)
