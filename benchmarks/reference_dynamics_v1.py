"""The equations the reference kernels (``reference_kernel_v0.py``, ``reference_kernel_v1.py``) compiled, frozen
as ``quadhover_env/dynamics.py`` had them at commit 2a5fc44 (``rotor_wrench``, ``motor_response``, the plus-layout
``rotor_aero_wrench_trig``), so the same-process A/B keeps timing the kernel it names while the package moves on."""

from __future__ import annotations


def rotor_wrench(w1, w2, w3, w4, b, d, k):
    """Paper eqs (6)-(9), verbatim: total thrust T (N) and body torques (N.m) from rotor speeds (rad/s)."""
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    thrust = b * (s1 + s2 + s3 + s4)  # (6)
    tau_x = d * b * (s1 - s3)  # (7)
    tau_y = d * b * (s4 - s2)  # (8)
    tau_z = k * (s1 - s2 + s3 - s4)  # (9)
    return thrust, tau_x, tau_y, tau_z


def motor_response(omega0, command, alpha):
    """First-order motor lag, solved exactly: the speed a time t after ``omega0`` under a held ``command``.

    tau omega' = command - omega  gives  omega(t) = command + (omega0 - command) alpha,  alpha = exp(-t / tau)
    (alpha = 0: an instant motor). A convex combination, so it never leaves [0, omega_max].
    """
    return command + (omega0 - command) * alpha


def rotor_aero_wrench_trig(sphi, cphi, sth, cth, spsi, cpsi, vx, vy, vz, p, q, r, wind_x, wind_y, wind_z,
                           w1, w2, w3, w4, d, hub_height, k_d, k_z, k_flap):
    """:func:`rotor_aero_wrench` given the attitude's sines and cosines; the sums over the four rotors in closed
    form."""
    # rows of R (body -> world), R = Rz(psi) Ry(theta) Rx(phi)
    r00, r01, r02 = cth * cpsi, sphi * sth * cpsi - cphi * spsi, cphi * sth * cpsi + sphi * spsi
    r10, r11, r12 = cth * spsi, sphi * sth * spsi + cphi * cpsi, cphi * sth * spsi - sphi * cpsi
    r20, r21, r22 = -sth, sphi * cth, cphi * cth
    ax, ay, az = vx - wind_x, vy - wind_y, vz - wind_z
    ub = r00 * ax + r10 * ay + r20 * az  # R^T (v - v_wind)
    vb = r01 * ax + r11 * ay + r21 * az
    wb = r02 * ax + r12 * ay + r22 * az
    rz = -hub_height
    # rotor i at (rx_i, ry_i, rz): 1 (0, -d), 2 (-d, 0), 3 (0, d), 4 (d, 0). With S = sum w_i,
    # X = sum w_i rx_i, Y = sum w_i ry_i and rx_i ry_i = 0 the sums of H_i and M_i are:
    total = w1 + w2 + w3 + w4
    xs, ys = d * (w4 - w2), d * (w3 - w1)
    d2_13, d2_24 = d * d * (w1 + w3), d * d * (w2 + w4)  # sum w_i ry_i^2, sum w_i rx_i^2
    sx = total * (ub + q * rz) - r * ys  # sum w_i v_ix, v_i = v_body + omega x r_i
    sy = total * (vb - p * rz) + r * xs  # sum w_i v_iy
    sz = total * wb + p * ys - q * xs  # sum w_i v_iz
    fbx, fby, fbz = -k_d * sx, -k_d * sy, -k_z * sz
    mx = -k_z * (wb * ys + p * d2_13) - rz * fby - k_flap * sy  # sum r_i x H_i - k_flap w_i (v_i x e3)
    my = rz * fbx + k_z * (wb * xs - q * d2_24) + k_flap * sx
    mz = -k_d * (xs * (vb - p * rz) + r * d2_24) + k_d * (ys * (ub + q * rz) - r * d2_13)
    fx = r00 * fbx + r01 * fby + r02 * fbz
    fy = r10 * fbx + r11 * fby + r12 * fbz
    fz = r20 * fbx + r21 * fby + r22 * fbz
    return fx, fy, fz, mx, my, mz
