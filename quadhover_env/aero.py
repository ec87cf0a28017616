r"""Airframe effects beyond the rotor drag: ground effect, translational lift and frame (parasitic) drag.

Element-wise functions of scalars or equal-shaped arrays, compiled into the kernel as they are
(like :mod:`quadhover_env.dynamics`). Each is a stage of the full vehicle model, off in the paper's
vehicle; docs/physics.md has their sources and the hand calculations the tests check.

Ground effect (Cheeseman & Bennett 1955, "The effect of the ground on a helicopter rotor in forward
flight", ARC R&M 3021; the form RotorPy-style simulators and gym-pybullet-drones approximate): a
rotor of radius R whose disc is a height z above the ground gives

    T_ground / T = 1 / (1 - (R / 4z)^2)

at the same rotor speed. The height is clipped at R / 2 (gain 4/3), where the potential-flow image
model stops holding and measured gains level off (Cheeseman-Bennett's own data end near z / R = 0.5;
gym-pybullet-drones clips its form at +27 %). At z = R the gain is 1.067, at 3R 1.007, at 10R 1.0006.

Translational lift (RotorPy, ``k_h``): a rotor moving through the air edgewise meets more air per
second than in hover: T_i += k_h (v_ix^2 + v_iy^2), with v_i the hub's air-relative velocity in the
rotor plane (body x and y).

Frame drag (RotorPy's parasitic drag): D = -|v| diag(c_xy, c_xy, c_z) v at the centre of mass, v the
body-frame air-relative velocity; quadratic, where the paper's linear drag (and the rotor drag) are
linear in airspeed.
"""

from __future__ import annotations

import numpy as np

__all__ = ["ground_effect_gain", "ground_effect_gains", "translational_lift", "frame_drag"]


def ground_effect_gain(height, rotor_radius):
    """Cheeseman-Bennett thrust gain 1 / (1 - (R / 4z)^2) of a rotor whose disc is ``height`` (m) above
    the ground, the height clipped at R / 2 (gain 4/3); written 16 z^2 / (16 z^2 - R^2), one division."""
    z = np.maximum(height, 0.5 * rotor_radius)
    z16 = 16.0 * z * z
    return z16 / (z16 - rotor_radius * rotor_radius)


def ground_effect_gains(h1, h2, h3, h4, rotor_radius):
    """:func:`ground_effect_gain` of four rotors at once, with one division (z16_i / d_i from the product
    of the four denominators d_i = 16 z_i^2 - R^2, each >= 3 R^2 > 0)."""
    r2 = rotor_radius * rotor_radius
    half = 0.5 * rotor_radius
    z1, z2, z3, z4 = max(h1, half), max(h2, half), max(h3, half), max(h4, half)
    n1, n2, n3, n4 = 16.0 * z1 * z1, 16.0 * z2 * z2, 16.0 * z3 * z3, 16.0 * z4 * z4
    d1, d2, d3, d4 = n1 - r2, n2 - r2, n3 - r2, n4 - r2
    d12, d34 = d1 * d2, d3 * d4
    inv = 1.0 / (d12 * d34)
    return n1 * d2 * d34 * inv, n2 * d1 * d34 * inv, n3 * d4 * d12 * inv, n4 * d3 * d12 * inv


def translational_lift(k_h, hub_vx, hub_vy):
    """Extra thrust of one rotor, N: k_h (v_x^2 + v_y^2) of its hub's in-plane airspeed (body axes)."""
    return k_h * (hub_vx * hub_vx + hub_vy * hub_vy)


def frame_drag(ub, vb, wb, c_xy, c_z):
    """Quadratic frame drag in body axes, N: -|v| (c_xy ub, c_xy vb, c_z wb) of the body airspeed (ub, vb, wb)."""
    speed = np.sqrt(ub * ub + vb * vb + wb * wb)
    return -speed * c_xy * ub, -speed * c_xy * vb, -speed * c_z * wb
