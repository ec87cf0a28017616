r"""Quadrotor rigid-body dynamics: the paper's rotor equations (6)-(9) and correct Newton-Euler.

Every equation is written once, as an element-wise function of scalars or equally shaped arrays
(``rotor_wrench``, ``air_drag``, ``rigid_body_rates``). :func:`state_derivative` applies them to
numpy arrays of any batch shape; :mod:`quadhover_env.kernel` compiles the very same functions with
numba for the environments. There is no second copy of the physics.

Frames: NED world (x north, y east, z down; altitude h = -z) and FRD body (x forward, y right,
z down). R = Rz(psi) Ry(theta) Rx(phi) maps body vectors to world (paper eq 2).

Rotor layout implied by eqs (6)-(9), viewed from above (x forward = up the page, y right)::

                 front (+x)
                    (4)  spins CW  seen from above
                     |
    (1) ----------- + ----------- (3)        left (-y)            right (+y)
    spins CCW        |        spins CCW
                    (2)  spins CW
                 rear (-x)

A rotor at body position (rx, ry, 0) with thrust f along -z_b exerts the torque
r x F = (-ry f, rx f, 0). Eq (7) tau_x = d b (w1^2 - w3^2) therefore puts rotor 1 at ry = -d (left)
and rotor 3 at ry = +d (right); eq (8) tau_y = d b (w4^2 - w2^2) puts rotor 4 at rx = +d (front)
and rotor 2 at rx = -d (rear). The body reacts against each rotor's spin, so eq (9)
tau_z = k (w1^2 - w2^2 + w3^2 - w4^2) -- positive yaw is nose-right, clockwise seen from above --
needs rotors 1 and 3 to spin counter-clockwise seen from above (clockwise seen from below, which is
how the paper's "rotors 1 and 3 rotate clockwise" reads consistently) and rotors 2 and 4 the other way.
Corke's model numbers the same plus-frame differently (rotor 1 on +x); only the labels differ.

Corrections to the paper's equations (20)-(30) (see docs/physics.md for the derivations):

* eq (20)-(21), (4): the ZYX Euler-rate map is
  phi' = p + sin(phi) tan(theta) q + cos(phi) tan(theta) r and theta' = cos(phi) q - sin(phi) r;
  the paper has the signs of the r terms flipped.
* eq (22): uses q-dot where q is meant: psi' = (sin(phi) q + cos(phi) r) / cos(theta).
* eqs (23)-(25): thrust must be divided by mass; eq (24) has g where T/m belongs. With world-frame
  velocity as state the correct form is a = g e3 + (R [0, 0, -T] + F_ext) / m, no omega x v term.
* eq (30): rows 7 and 8 (x and y accelerations) are swapped relative to (23)-(24).
* eqs (26)-(28) drop the gyroscopic terms of eq (16); we keep omega' = J^-1 (tau - omega x J omega).
* eq (16) writes p-dot etc. where the products q r, p r, p q belong (its expanded form is right).
"""

from __future__ import annotations

import numpy as np

from .params import QuadParams
from .state import N_ROTORS, N_STATE, S

__all__ = ["rotor_wrench", "rotor_arms", "thrust_wrench", "mixer_matrix", "air_drag", "attitude_trig",
           "rigid_body_rates", "rigid_body_rates_trig", "motor_response", "rotor_aero_wrench", "rotor_aero_wrench_trig",
           "rotor_wrench_squares", "rotation_rows", "body_airspeed", "rotor_aero_body", "rotate",
           "state_derivative", "rk4_step"]


def rotor_wrench(w1, w2, w3, w4, b, d, k):
    """Paper eqs (6)-(9), verbatim: total thrust T (N) and body torques (N.m) from rotor speeds (rad/s)."""
    return rotor_wrench_squares(w1 * w1, w2 * w2, w3 * w3, w4 * w4, b, d, k)


def rotor_wrench_squares(s1, s2, s3, s4, b, d, k):
    """:func:`rotor_wrench` from the squared rotor speeds s_i = w_i^2 (or their mean over an interval)."""
    thrust = b * (s1 + s2 + s3 + s4)  # (6)
    tau_x = d * b * (s1 - s3)  # (7)
    tau_y = d * b * (s4 - s2)  # (8)
    tau_z = k * (s1 - s2 + s3 - s4)  # (9)
    return thrust, tau_x, tau_y, tau_z


def rotor_arms(d, layout_x):
    """Body positions (rx1..rx4, ry1..ry4) of the four rotors, m: the ``+`` layout (``layout_x`` 0)
    1 left (0, -d), 2 rear (-d, 0), 3 right (0, d), 4 front (d, 0); the ``x`` layout (``layout_x`` 1)
    the same turned 45 degrees nose-left, 1 rear-left (-c, -c), 2 rear-right (-c, c), 3 front-right
    (c, c), 4 front-left (c, -c), c = d / sqrt(2). The spin directions stay with the numbers (1 and 3
    counter-clockwise seen from above), so the Crazyflie's motors M1 (front-right, CCW), M2
    (rear-right, CW), M3 (rear-left, CCW), M4 (front-left, CW) are rotors 3, 2, 1, 4."""
    if layout_x:
        c = d * 0.7071067811865476
        return -c, -c, c, c, -c, c, c, -c
    return 0.0, -d, 0.0, d, -d, 0.0, d, 0.0


def thrust_wrench(f1, f2, f3, f4, s1, s2, s3, s4, arms, k):
    """Total thrust and body torques from the rotor thrusts f_i (N, along -z_b) at the body positions
    ``arms`` (:func:`rotor_arms`) and the squared speeds s_i (the yaw reaction k s_i):
    T = sum f_i, tau_x = -sum ry_i f_i, tau_y = sum rx_i f_i, tau_z = k (s1 - s2 + s3 - s4).
    With f_i = b s_i and the ``+`` layout this is eqs (6)-(9) (:func:`rotor_wrench`, which the
    paper's vehicle keeps, for its bit-exact arithmetic)."""
    rx1, rx2, rx3, rx4, ry1, ry2, ry3, ry4 = arms
    thrust = f1 + f2 + f3 + f4
    tau_x = -(ry1 * f1 + ry2 * f2 + ry3 * f3 + ry4 * f4)
    tau_y = rx1 * f1 + rx2 * f2 + rx3 * f3 + rx4 * f4
    tau_z = k * (s1 - s2 + s3 - s4)
    return thrust, tau_x, tau_y, tau_z


def mixer_matrix(params: QuadParams) -> np.ndarray:
    """The 4x4 matrix A with (T, tau_x, tau_y, tau_z) = A @ (w1^2, w2^2, w3^2, w4^2) for the vehicle's
    layout (what a controller inverts to allocate a wrench to its rotors)."""
    rx1, rx2, rx3, rx4, ry1, ry2, ry3, ry4 = rotor_arms(params.d, params.layout == "x")
    b, k = params.b, params.k
    return np.array([
        [b, b, b, b],
        [-b * ry1, -b * ry2, -b * ry3, -b * ry4],
        [b * rx1, b * rx2, b * rx3, b * rx4],
        [k, -k, k, -k],
    ])


def air_drag(vx, vy, vz, wind_x, wind_y, wind_z, cx, cy, cz):
    """Linear aerodynamic drag, world frame: F = diag(cx, cy, cz) (v_wind - v), in N."""
    return cx * (wind_x - vx), cy * (wind_y - vy), cz * (wind_z - vz)


def motor_response(omega0, command, alpha):
    """First-order motor lag, solved exactly: the speed a time t after ``omega0`` under a held ``command``.

    tau omega' = command - omega  gives  omega(t) = command + (omega0 - command) alpha,  alpha = exp(-t / tau)
    (alpha = 0: an instant motor). A convex combination, so it never leaves [0, omega_max].
    """
    return command + (omega0 - command) * alpha


def rotor_aero_wrench(phi, theta, psi, vx, vy, vz, p, q, r, wind_x, wind_y, wind_z, w1, w2, w3, w4,
                      d, hub_height, k_d, k_z, k_flap, layout_x=0):
    r"""Rotor drag (H force) and blade-flapping moment from the air-relative velocity (RotorPy's form).

    Per rotor i at body position r_i = (rx_i, ry_i, -h) (:func:`rotor_arms`; h = ``hub_height`` above
    the centre of mass), with the hub's air-relative velocity v_i = R^T (v - v_wind) + omega x r_i
    and rotor speed w_i:

        H_i = -w_i diag(k_d, k_d, k_z) v_i              rotor drag, at the hub
        M_i = r_i x H_i - k_flap w_i (v_i x e3)         its moment, plus a flapping moment

    RotorPy (``Multirotor.compute_body_wrench``) writes the same terms in its z-up body frame with
    e3 its body z axis (up). Here e3 is the body z axis pointing down, so the k_flap term has the
    opposite sign to RotorPy's code: the physical one (the disc tilts away from the relative wind,
    so air coming from ahead pitches the nose up, M_y > 0 in FRD; RotorPy's sign pitches it down,
    which no measurement supports, and every RotorPy vehicle sets k_flap = 0). With a level vehicle
    in a headwind U (v - v_wind = (U, 0, 0)) and equal rotor speeds w:
    F = (-4 w k_d U, 0, 0), M = (0, 4 w U (h k_d + k_flap), 0).

    Returns the world-frame force (fx, fy, fz), N, and the body moment (mx, my, mz), N.m.
    """
    return rotor_aero_wrench_trig(*attitude_trig(phi, theta, psi), vx, vy, vz, p, q, r, wind_x, wind_y, wind_z,
                                  w1, w2, w3, w4, rotor_arms(d, layout_x), hub_height, k_d, k_z, k_flap)


def rotation_rows(sphi, cphi, sth, cth, spsi, cpsi):
    """The nine entries of R = Rz(psi) Ry(theta) Rx(phi) (body -> world), row by row."""
    return (cth * cpsi, sphi * sth * cpsi - cphi * spsi, cphi * sth * cpsi + sphi * spsi,
            cth * spsi, sphi * sth * spsi + cphi * cpsi, cphi * sth * spsi - sphi * cpsi,
            -sth, sphi * cth, cphi * cth)


def body_airspeed(rot, vx, vy, vz, wind_x, wind_y, wind_z):
    """R^T (v - v_wind): the air-relative velocity in body axes, m/s."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    ax, ay, az = vx - wind_x, vy - wind_y, vz - wind_z
    return (r00 * ax + r10 * ay + r20 * az, r01 * ax + r11 * ay + r21 * az, r02 * ax + r12 * ay + r22 * az)


def rotor_aero_body(ub, vb, wb, p, q, r, w1, w2, w3, w4, arms, hub_height, k_d, k_z, k_flap):
    """:func:`rotor_aero_wrench` in body axes from the body airspeed (ub, vb, wb): the sums over the
    four rotors in closed form (with S = sum w_i, X = sum w_i rx_i, Y = sum w_i ry_i, and the second
    moments XX, YY, XY). Returns the body force and moment (fx, fy, fz, mx, my, mz)."""
    rx1, rx2, rx3, rx4, ry1, ry2, ry3, ry4 = arms
    rz = -hub_height
    total = w1 + w2 + w3 + w4
    xs = w1 * rx1 + w2 * rx2 + w3 * rx3 + w4 * rx4
    ys = w1 * ry1 + w2 * ry2 + w3 * ry3 + w4 * ry4
    xx = w1 * rx1 * rx1 + w2 * rx2 * rx2 + w3 * rx3 * rx3 + w4 * rx4 * rx4
    yy = w1 * ry1 * ry1 + w2 * ry2 * ry2 + w3 * ry3 * ry3 + w4 * ry4 * ry4
    xy = w1 * rx1 * ry1 + w2 * rx2 * ry2 + w3 * rx3 * ry3 + w4 * rx4 * ry4
    ux, uy = ub + q * rz, vb - p * rz  # the hub-plane part of v_body + omega x r_i common to every rotor
    sx = total * ux - r * ys  # sum w_i v_ix, v_i = v_body + omega x r_i
    sy = total * uy + r * xs  # sum w_i v_iy
    sz = total * wb + p * ys - q * xs  # sum w_i v_iz
    fbx, fby, fbz = -k_d * sx, -k_d * sy, -k_z * sz
    # sum r_i x H_i - k_flap w_i (v_i x e3), with sum w_i ry_i v_iz = wb Y + p YY - q XY etc.
    mx = -k_z * (wb * ys + p * yy - q * xy) - rz * fby - k_flap * sy
    my = rz * fbx + k_z * (wb * xs + p * xy - q * xx) + k_flap * sx
    mz = -k_d * (uy * xs + r * xx) + k_d * (ux * ys - r * yy)
    return fbx, fby, fbz, mx, my, mz


def rotate(rot, x, y, z):
    """R (x, y, z): a body vector in world axes."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = rot
    return r00 * x + r01 * y + r02 * z, r10 * x + r11 * y + r12 * z, r20 * x + r21 * y + r22 * z


def rotor_aero_wrench_trig(sphi, cphi, sth, cth, spsi, cpsi, vx, vy, vz, p, q, r, wind_x, wind_y, wind_z,
                           w1, w2, w3, w4, arms, hub_height, k_d, k_z, k_flap):
    """:func:`rotor_aero_wrench` given the attitude's sines and cosines and the rotor positions ``arms``."""
    rot = rotation_rows(sphi, cphi, sth, cth, spsi, cpsi)
    ub, vb, wb = body_airspeed(rot, vx, vy, vz, wind_x, wind_y, wind_z)
    fbx, fby, fbz, mx, my, mz = rotor_aero_body(ub, vb, wb, p, q, r, w1, w2, w3, w4, arms, hub_height, k_d, k_z,
                                                k_flap)
    fx, fy, fz = rotate(rot, fbx, fby, fbz)
    return fx, fy, fz, mx, my, mz


def attitude_trig(phi, theta, psi):
    """(sin phi, cos phi, sin theta, cos theta, sin psi, cos psi): computed once per evaluation, shared by the terms."""
    return np.sin(phi), np.cos(phi), np.sin(theta), np.cos(theta), np.sin(psi), np.cos(psi)


def rigid_body_rates_trig(sphi, cphi, sth, cth, spsi, cpsi, vx, vy, vz, p, q, r, thrust, tau_x, tau_y, tau_z,
                          fx, fy, fz, m, g, ix, iy, iz):
    """:func:`rigid_body_rates` given the attitude's sines and cosines (:func:`attitude_trig`)."""
    # third column of R: the body z axis in world coordinates; thrust acts along -z_b
    a_over_m = thrust / m
    ax = -(cphi * sth * cpsi + sphi * spsi) * a_over_m + fx / m
    ay = -(cphi * sth * spsi - sphi * cpsi) * a_over_m + fy / m
    az = g - cphi * cth * a_over_m + fz / m
    # Euler-angle rates (ZYX)
    tth = sth / cth
    phi_dot = p + (sphi * q + cphi * r) * tth
    theta_dot = cphi * q - sphi * r
    psi_dot = (sphi * q + cphi * r) / cth
    # Euler's rotation equations, J diagonal: J w' = tau - w x J w
    p_dot = (tau_x - (iz - iy) * q * r) / ix
    q_dot = (tau_y - (ix - iz) * p * r) / iy
    r_dot = (tau_z - (iy - ix) * p * q) / iz
    return vx, vy, vz, phi_dot, theta_dot, psi_dot, ax, ay, az, p_dot, q_dot, r_dot


def rigid_body_rates(phi, theta, psi, vx, vy, vz, p, q, r, thrust, tau_x, tau_y, tau_z, fx, fy, fz, m, g, ix, iy, iz):
    """Newton-Euler with ZYX Euler angles; returns the 12 state derivatives in :class:`S` order."""
    return rigid_body_rates_trig(*attitude_trig(phi, theta, psi), vx, vy, vz, p, q, r, thrust, tau_x, tau_y, tau_z,
                                 fx, fy, fz, m, g, ix, iy, iz)


def _as_batch(name: str, value, last: int) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != last:
        raise ValueError(f"{name} must have shape (..., {last}), got {arr.shape}")
    return arr


def state_derivative(state, rotor_speeds, params: QuadParams, force=None) -> np.ndarray:
    """Time derivative of the state, batched over leading axes: the paper's model (rotors, an external force,
    rigid body) for the vehicle's layout; the kernel's further stages (lag, ground effect, rotor drag, ...) are not
    in it.

    Args:
        state: ``(..., 12)`` in :class:`~quadhover_env.state.S` order.
        rotor_speeds: ``(..., 4)`` rotor speeds in rad/s (rotor 1..4 as in the module diagram).
        params: vehicle constants.
        force: optional ``(..., 3)`` world-frame external force in N (e.g. :func:`air_drag`).

    Returns:
        ``(..., 12)`` derivative, broadcast over the leading axes of the inputs.
    """
    x = _as_batch("state", state, N_STATE)
    w = _as_batch("rotor_speeds", rotor_speeds, N_ROTORS)
    f = np.zeros(3) if force is None else _as_batch("force", force, 3)
    if params.layout == "+":
        thrust, tau_x, tau_y, tau_z = rotor_wrench(w[..., 0], w[..., 1], w[..., 2], w[..., 3], params.b, params.d,
                                                   params.k)
    else:
        squares = w * w
        thrusts = params.b * squares
        t, q = thrusts, squares
        thrust, tau_x, tau_y, tau_z = thrust_wrench(t[..., 0], t[..., 1], t[..., 2], t[..., 3], q[..., 0], q[..., 1],
                                                    q[..., 2], q[..., 3], rotor_arms(params.d, True), params.k)
    rates = rigid_body_rates(
        x[..., S.PHI], x[..., S.THETA], x[..., S.PSI],
        x[..., S.VX], x[..., S.VY], x[..., S.VZ],
        x[..., S.P], x[..., S.Q], x[..., S.R],
        thrust, tau_x, tau_y, tau_z, f[..., 0], f[..., 1], f[..., 2],
        params.m, params.g, params.Ix, params.Iy, params.Iz,
    )
    return np.stack(np.broadcast_arrays(*rates), axis=-1)


def rk4_step(state, rotor_speeds, params: QuadParams, dt: float, wind=None, force=None) -> np.ndarray:
    """One classical RK4 step of length ``dt`` with rotor speeds, wind and force held constant.

    Air drag from ``wind`` (world-frame air velocity, m/s) is re-evaluated at each stage. No ground
    contact: that is applied by the environments' kernel after each sub-step.
    """
    x = _as_batch("state", state, N_STATE)
    wind = np.zeros(3) if wind is None else _as_batch("wind", wind, 3)
    extra = np.zeros(3) if force is None else _as_batch("force", force, 3)

    def f(s):
        drag = air_drag(s[..., S.VX], s[..., S.VY], s[..., S.VZ], wind[..., 0], wind[..., 1], wind[..., 2],
                        params.drag_xy, params.drag_xy, params.drag_z)
        return state_derivative(s, rotor_speeds, params, np.stack(drag, axis=-1) + extra)

    k1 = f(x)
    k2 = f(x + 0.5 * dt * k1)
    k3 = f(x + 0.5 * dt * k2)
    k4 = f(x + dt * k3)
    return x + (dt / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
