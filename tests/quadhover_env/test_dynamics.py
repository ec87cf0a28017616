"""Physics invariants of the dynamics and the compiled kernel, against closed forms and scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

from quadhover_env import Vehicle, kernel
from quadhover_env.dynamics import air_drag, rk4_step, rotor_wrench, state_derivative
from quadhover_env.params import QuadParams
from quadhover_env.state import S

PARAMS = QuadParams()
NO_DRAG = QuadParams(drag_xy=0.0, drag_z=0.0)
DT = 0.01


def integrate(state, omega, wind, prm, dt, substeps):
    """The kernel's integrator with instant motors: rotor speeds = ``omega``, ``prm`` a description row
    (:meth:`Vehicle.as_array`) for every vehicle; ``state`` is advanced in place."""
    n = len(state)
    omega = np.asarray(omega, dtype=np.float64)
    fleet = kernel.Fleet(
        vehicle=np.repeat(np.atleast_2d(prm), n, axis=0), hover_action=np.zeros(n), sensing=np.zeros(n, bool),
        target=np.zeros((n, 3)), state=state, motor=omega.copy(), line=np.zeros((n, 1, 4)), command=omega,
        steps=np.zeros(n, np.int64), bias=np.zeros((n, 12)), keys=np.zeros(n, np.uint64), drift=np.zeros((n, 12)),
        derived=np.zeros((n, int(kernel.D.END))),
        last=np.zeros((n, 4)))
    return kernel.integrate(fleet, wind, dt, substeps)


def hover_state(altitude=1.0, yaw=0.0):
    x = np.zeros(12)
    x[S.Z] = -altitude
    x[S.PSI] = yaw
    return x


def euler_to_matrix(phi, theta, psi):
    return Rotation.from_euler("ZYX", [psi, theta, phi]).as_matrix()


def test_hover_equilibrium_zero_acceleration():
    states = np.stack([hover_state(a, y) for a, y in [(1.0, 0.0), (3.0, 1.2), (0.5, -2.5)]])
    omega = np.full((3, 4), PARAMS.hover_omega)
    deriv = state_derivative(states, omega, PARAMS)
    np.testing.assert_allclose(deriv, 0.0, atol=1e-12)


def test_hover_speed_matches_paper_and_corke():
    assert PARAMS.hover_omega == pytest.approx(906.49, abs=0.01)
    assert QuadParams.corke().hover_omega == pytest.approx(860.98, abs=0.01)


@pytest.mark.slow
def test_free_fall_is_half_g_t_squared():
    state = hover_state(altitude=50.0)[None].copy()
    omega = np.zeros((1, 4))
    wind = np.zeros((1, 3))
    prm = Vehicle(params=NO_DRAG).as_array()
    for k in range(1, 201):
        integrate(state, omega, wind, prm, DT, 1)
        t = k * DT
        assert state[0, S.Z] == pytest.approx(-50.0 + 0.5 * NO_DRAG.g * t * t, abs=1e-9)
        assert state[0, S.VZ] == pytest.approx(NO_DRAG.g * t, abs=1e-9)


@pytest.mark.parametrize(
    "rotor, signs",
    [  # (sign of tau_x, tau_y, tau_z) when one rotor speeds up from hover
        (0, (+1, 0, +1)),  # rotor 1, left, spins CCW seen from above
        (1, (0, -1, -1)),  # rotor 2, rear
        (2, (-1, 0, +1)),  # rotor 3, right
        (3, (0, +1, -1)),  # rotor 4, front
    ],
)
def test_torque_sign_of_each_rotor(rotor, signs):
    w = np.full(4, PARAMS.hover_omega)
    w[rotor] += 50.0
    _, tx, ty, tz = rotor_wrench(*w, PARAMS.b, PARAMS.d, PARAMS.k)
    assert tuple(int(np.sign(round(v, 12))) for v in (tx, ty, tz)) == signs
    deriv = state_derivative(hover_state(), w, PARAMS)
    assert tuple(int(np.sign(round(v, 12))) for v in deriv[[S.P, S.Q, S.R]]) == signs
    # more thrust than weight: accelerates up (NED: negative z acceleration)
    assert deriv[S.VZ] < 0


def test_rotor_positions_reproduce_torques_as_r_cross_f():
    """Eqs (7)-(8) equal sum_i r_i x F_i for the documented layout (1 left, 2 rear, 3 right, 4 front)."""
    d = PARAMS.d
    positions = np.array([[0, -d, 0], [-d, 0, 0], [0, d, 0], [d, 0, 0]])
    rng = np.random.default_rng(0)
    for _ in range(20):
        w = rng.uniform(0, 1900, 4)
        forces = np.zeros((4, 3))
        forces[:, 2] = -PARAMS.b * w**2
        torque = np.cross(positions, forces).sum(axis=0)
        _, tx, ty, _ = rotor_wrench(*w, PARAMS.b, PARAMS.d, PARAMS.k)
        np.testing.assert_allclose([tx, ty], torque[:2], rtol=1e-12, atol=1e-12)


def test_translational_acceleration_is_rotated_thrust_over_mass():
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = np.zeros(12)
        x[S.PHI : S.PSI + 1] = rng.uniform([-0.8, -0.8, -3], [0.8, 0.8, 3])
        w = rng.uniform(300, 1500, 4)
        thrust = PARAMS.b * np.sum(w**2)
        force = rng.normal(size=3)
        R = euler_to_matrix(x[S.PHI], x[S.THETA], x[S.PSI])
        expected = np.array([0, 0, PARAMS.g]) + (R @ np.array([0, 0, -thrust]) + force) / PARAMS.m
        deriv = state_derivative(x, w, PARAMS, force)
        np.testing.assert_allclose(deriv[[S.VX, S.VY, S.VZ]], expected, rtol=1e-12, atol=1e-12)


def test_euler_rates_match_rotation_kinematics():
    """dR/dt = R [omega]x: finite-difference the rotation matrix along the Euler-rate map."""
    rng = np.random.default_rng(2)
    for _ in range(20):
        x = np.zeros(12)
        x[S.PHI : S.PSI + 1] = rng.uniform([-1, -1, -3], [1, 1, 3])
        x[S.P : S.R + 1] = rng.normal(size=3)
        deriv = state_derivative(x, np.zeros(4), PARAMS)
        h = 1e-6
        angles = x[S.PHI : S.PSI + 1]
        rates = deriv[S.PHI : S.PSI + 1]
        r_plus = euler_to_matrix(*(angles + h * rates))
        r_minus = euler_to_matrix(*(angles - h * rates))
        r_dot = (r_plus - r_minus) / (2 * h)
        p, q, r = x[S.P : S.R + 1]
        skew = np.array([[0, -r, q], [r, 0, -p], [-q, p, 0]])
        np.testing.assert_allclose(r_dot, euler_to_matrix(*angles) @ skew, atol=1e-7)


def test_torque_free_rotation_conserves_momentum_and_energy():
    J = PARAMS.inertia
    state = hover_state(altitude=1000.0)[None].copy()
    state[0, S.P : S.R + 1] = [0.3, -0.2, 3.0]
    omega = np.zeros((1, 4))  # no rotor torque; gravity only moves the centre of mass
    prm = Vehicle(params=NO_DRAG).as_array()

    def invariants(x):
        w = x[S.P : S.R + 1]
        R = euler_to_matrix(x[S.PHI], x[S.THETA], x[S.PSI])
        return R @ (J @ w), 0.5 * w @ J @ w

    L0, E0 = invariants(state[0])
    for _ in range(1000):  # 10 s
        integrate(state, omega, np.zeros((1, 3)), prm, DT, 1)
    L1, E1 = invariants(state[0])
    np.testing.assert_allclose(L1, L0, rtol=0, atol=1e-7 * np.linalg.norm(L0))
    assert E1 == pytest.approx(E0, rel=1e-7)
    assert abs(state[0, S.THETA]) < 0.5  # stayed clear of the Euler singularity


def _manoeuvre_rotor_speeds(t):
    base = PARAMS.hover_omega
    return base + np.array(
        [40 * np.sin(3 * t), 30 * np.cos(2 * t), -35 * np.sin(2.5 * t), 20 * np.cos(4 * t) + 10]
    )


def test_rk4_converges_at_fourth_order():
    x0 = hover_state(5.0)
    x0[S.P : S.R + 1] = [0.5, -0.4, 0.3]
    x0[S.VX : S.VZ + 1] = [1.0, -0.5, 0.2]
    wind = np.array([2.0, -1.0, -3.0])
    horizon = 1.0

    # inputs are held on a 0.04 s grid common to every resolution, so only RK4's error varies
    hs = [0.04, 0.02, 0.01, 0.005]

    def run_common(h, hold=0.04):
        x = x0.copy()
        steps_per_hold = int(round(hold / h))
        for k in range(int(round(horizon / hold))):
            w = _manoeuvre_rotor_speeds(k * hold)
            for _ in range(steps_per_hold):
                x = rk4_step(x, w, PARAMS, h, wind=wind)
        return x

    reference = run_common(0.04 / 64)
    errs = np.array([np.linalg.norm(run_common(h) - reference) for h in hs])
    orders = np.log2(errs[:-1] / errs[1:])
    assert np.all(orders > 3.7), orders
    assert np.all(orders < 4.3), orders


def test_kernel_matches_numpy_rk4():
    """The compiled kernel and the numpy reference run the same equations."""
    rng = np.random.default_rng(3)
    n = 16
    states = np.zeros((n, 12))
    states[:, S.Z] = -rng.uniform(1, 3, n)
    states[:, S.PHI : S.PSI + 1] = rng.uniform(-0.5, 0.5, (n, 3))
    states[:, S.VX : S.VZ + 1] = rng.normal(size=(n, 3))
    states[:, S.P : S.R + 1] = rng.normal(size=(n, 3))
    omega = rng.uniform(500, 1500, (n, 4))
    wind = rng.normal(scale=3, size=(n, 3))
    expected = rk4_step(states, omega, PARAMS, DT, wind=wind)
    got = states.copy()
    integrate(got, omega, wind, Vehicle(params=PARAMS).as_array(), DT, 1)
    np.testing.assert_allclose(got, expected, rtol=1e-13, atol=1e-13)


def _pd_rotor_speeds(x, params):
    """A small PD hover controller, only used to make a realistic open-loop control sequence."""
    h = params.hover_omega
    u_z = 80.0 * (x[S.Z] + 5.0) + 60.0 * x[S.VZ]
    u_r = -300.0 * x[S.PHI] - 80.0 * x[S.P]
    u_p = -300.0 * x[S.THETA] - 80.0 * x[S.Q]
    u_y = -200.0 * x[S.PSI] - 80.0 * x[S.R]
    return np.array([h + u_z + u_r + u_y, h + u_z - u_p - u_y, h + u_z - u_r + u_y, h + u_z + u_p - u_y])


@pytest.mark.slow
def test_matches_solve_ivp_over_a_30s_gust_episode():
    steps = 3000
    x = hover_state(5.0)
    x[S.PHI], x[S.THETA] = 0.1, -0.05
    state = x[None].copy()
    prm = Vehicle(params=PARAMS).as_array()
    controls, winds = [], []
    for k in range(steps):
        t = k * DT
        gust = np.array([0.0, 0.0, -6.0]) if 15.0 <= t < 18.0 else np.zeros(3)
        wind = gust + np.array([1.5 * np.sin(0.7 * t), 0.8 * np.cos(0.3 * t), 0.0])
        w = _pd_rotor_speeds(state[0], PARAMS) + 15.0 * np.sin(5.0 * t)
        controls.append(w)
        winds.append(wind)
        integrate(state, w[None], wind[None], prm, DT, 1)
    kernel_final = state[0]

    y = x.copy()

    def rhs(_t, s, w, wind):
        drag = np.array(air_drag(s[S.VX], s[S.VY], s[S.VZ], *wind, PARAMS.drag_xy, PARAMS.drag_xy, PARAMS.drag_z))
        return state_derivative(s, w, PARAMS, drag)

    for k in range(steps):
        sol = solve_ivp(rhs, (k * DT, (k + 1) * DT), y, method="DOP853", rtol=1e-10, atol=1e-12,
                        args=(controls[k], winds[k]))
        y = sol.y[:, -1]
    position_error = np.linalg.norm(kernel_final[: S.Z + 1] - y[: S.Z + 1])
    assert position_error <= 1e-3
    assert kernel_final[S.Z] < -1.0  # stayed airborne; the comparison never touched the ground


def test_step_gust_drag_force():
    """An updraft of V m/s on a vehicle at rest gives the drag force c_z V, i.e. acceleration -c_z V / m."""
    for speed in (2.0, 6.0):
        x = hover_state(1.0)
        fx, fy, fz = air_drag(x[S.VX], x[S.VY], x[S.VZ], 0.0, 0.0, -speed,
                              PARAMS.drag_xy, PARAMS.drag_xy, PARAMS.drag_z)
        assert (fx, fy, fz) == (0.0, 0.0, -PARAMS.drag_z * speed)
        deriv = state_derivative(x, np.full(4, PARAMS.hover_omega), PARAMS, np.array([fx, fy, fz]))
        assert deriv[S.VZ] == pytest.approx(-PARAMS.drag_z * speed / PARAMS.m, rel=1e-12)
        # hover thrust cancels weight, so the drag alone drives w: v(t) = -V (1 - exp(-c_z t / m))
        state = x[None].copy()
        for _ in range(100):
            integrate(state, np.full((1, 4), PARAMS.hover_omega), np.array([[0.0, 0.0, -speed]]),
                             Vehicle(params=PARAMS).as_array(), DT, 1)
        expected = -speed * (1.0 - np.exp(-PARAMS.drag_z * 1.0 / PARAMS.m))
        assert state[0, S.VZ] == pytest.approx(expected, rel=1e-9)


def test_resting_on_ground_with_low_thrust_stays_put():
    state = np.zeros((1, 12))
    state[0, S.X] = -1.0
    before = state.copy()
    prm = Vehicle(params=PARAMS).as_array()
    for w in (0.0, 0.5 * PARAMS.hover_omega, 0.99 * PARAMS.hover_omega):
        for _ in range(200):
            impact = integrate(state, np.full((1, 4), w), np.zeros((1, 3)), prm, DT, 1)
            assert impact[0] < 0.1
        np.testing.assert_array_equal(state, before)


def test_ground_blocks_sinking_and_reports_impact_speed():
    state = hover_state(0.5)[None].copy()
    state[0, S.VZ] = 3.0  # falling at 3 m/s
    impact_max = 0.0
    for _ in range(50):
        impact = integrate(state, np.zeros((1, 4)), np.zeros((1, 3)), Vehicle(params=PARAMS).as_array(), DT, 1)
        impact_max = max(impact_max, impact[0])
        assert state[0, S.Z] <= 0.0
    assert impact_max > 3.0
    assert state[0, S.Z] == 0.0 and np.all(state[0, S.VX :] == 0.0)


def test_params_reject_bad_values():
    for field in ("m", "Ix", "Iy", "Iz", "b", "k", "d"):
        for bad in (0.0, -1.0, float("nan"), float("inf")):
            with pytest.raises(ValueError, match=field):
                QuadParams(**{field: bad})
    with pytest.raises(ValueError, match="drag_z"):
        QuadParams(drag_z=-0.1)
    with pytest.raises(ValueError, match="omega_max"):
        QuadParams(omega_max=500.0)


def test_state_derivative_rejects_bad_shapes():
    with pytest.raises(ValueError, match="state"):
        state_derivative(np.zeros(11), np.zeros(4), PARAMS)
    with pytest.raises(ValueError, match="rotor_speeds"):
        state_derivative(np.zeros(12), np.zeros(3), PARAMS)


def test_corke_preset_matches_the_toolbox_formulas():
    ct, rho, r = 0.0048, 1.184, 0.165
    area = np.pi * r**2
    corke = QuadParams.corke()
    assert corke.b == pytest.approx(ct * rho * area * r**2, rel=1e-5)
    assert corke.k == pytest.approx(ct * np.sqrt(ct / 2) * rho * area * r**3, rel=1e-5)
    assert (corke.m, corke.d, corke.Ix, corke.Iy, corke.Iz) == (4.0, 0.315, 0.082, 0.082, 0.149)
