r"""``FuzzyHoverPolicy``: the paper's fuzzy altitude and attitude controllers as an SB3-style policy.

Control law (one observation; all of it is vectorised over a batch)::

    u_T     = -F_alt(O.EZ, -z_dot)                  collective rotor-speed change, rad/s
    u_roll  =  F_att(phi,   -phi_dot)                differential commands, rad/s
    u_pitch =  F_att(theta, -theta_dot)
    u_yaw   =  F_att(psi,   -psi_dot)
    action  = omega_to_action(mix(u_T, u_roll, u_pitch, u_yaw))

``F_alt`` and ``F_att`` are the Mamdani controllers of :mod:`baselines.fuzzy.paper` (Figs 8 and 12);
the signs are the paper-consistent reading explained there: the errors are the paper's eqs (32)-(35)
literally (``O.EZ`` = z - z_target in NED, positive below the target; the Euler angles), the rate
input is minus the coordinate's time derivative (altitude rate ``h_dot = -z_dot``; ``-phi_dot``...),
and the output is a generalised force along the coordinate's positive axis (NED +z is down, so the
altitude output is a rotor-speed *decrease*: ``u_T = -F_alt``).

The attitude rate input uses the Euler-angle rates (the paper's "change rate of roll"), computed
from the observed angles and body rates with the exact ZYX map of
:func:`quadhover_env.dynamics.rigid_body_rates` (not the small-angle approximation rate = body rate).
Horizontal position is not controlled, as in the paper.

Implementation: :meth:`FuzzyHoverPolicy.predict` checks the observation
(:func:`baselines.policy.check_observation`) and then makes one compiled (numba) call,
:func:`_hover_law`, that runs the whole law for every sample: the Euler-rate map
(``rigid_body_rates`` compiled, as :mod:`quadhover_env.kernel` does), the four Mamdani inferences
(:func:`baselines.fuzzy.inference.infer_one`, the engine's only inference code), the mixer
(:func:`baselines.mixer.allocation` of the vehicle's layout) and :func:`quadhover_env.spaces.omega_to_action`,
single-threaded
(the same instructions per sample at any batch size); its speed: ``benchmarks/bench_fuzzy.py``.

Variants: ``"paper"`` uses the universes of sections 3.1-3.2 verbatim; ``"tuned"`` keeps the terms
and the rule tables and only rescales the universes (:data:`baselines.fuzzy.tuning.TUNED_SCALES`,
found by :func:`baselines.fuzzy.tuning.tune`). Their hover and gust scorecards, beside the paper's
reported figures, are in docs/reproduce.md (``quadhover reproduce``).

Neither variant controls horizontal position (the paper has no such loop), so horizontal wind
(``cosine_gust``, ``turbulence``) blows both out of the 5 m box.
"""

from __future__ import annotations

import numba
import numpy as np

from quadhover_env.dynamics import attitude_trig, rigid_body_rates, rigid_body_rates_trig
from quadhover_env.params import QuadParams
from quadhover_env.spaces import N_ACTION, O, omega_to_action
from quadhover_env.state import S

from .fuzzy.inference import infer_one, workspace
from .fuzzy.model import MamdaniController
from .fuzzy.paper import paper_altitude_controller, paper_attitude_controller
from .fuzzy.scales import PAPER_SCALES, TUNED_SCALES, FuzzyScales
from .mixer import allocation
from .policy import check_observation

__all__ = ["FuzzyHoverPolicy", "VARIANTS", "euler_rates"]

VARIANTS: dict[str, FuzzyScales] = {"paper": PAPER_SCALES, "tuned": TUNED_SCALES}
"""Universe scalings of each variant (all 1 for ``paper``)."""

SCALE_FIELDS = ("altitude_error", "altitude_rate", "altitude_output", "attitude_error", "attitude_rate",
                "attitude_output")
"""Column order of the packed scales passed to :func:`_hover_law`."""


def euler_rates(phi, theta, p, q, r):
    """ZYX Euler-angle rates (phi_dot, theta_dot, psi_dot) from angles and body rates.

    Reuses the kinematics rows of :func:`quadhover_env.dynamics.rigid_body_rates` (the other
    arguments are dummies that do not enter those rows), so there is one copy of the map.
    """
    zero = 0.0
    rates = rigid_body_rates(phi, theta, zero, zero, zero, zero, p, q, r,
                             zero, zero, zero, zero, zero, zero, zero, 1.0, zero, 1.0, 1.0, 1.0)
    return rates[S.PHI], rates[S.THETA], rates[S.PSI]


_attitude_trig = numba.njit(cache=True, inline="always")(attitude_trig)
_rigid_body_rates_trig = numba.njit(cache=True, inline="always")(rigid_body_rates_trig)


@numba.njit(cache=True, inline="always")
def _rigid_body_rates(phi, theta, psi, vx, vy, vz, p, q, r, thrust, tx, ty, tz, fx, fy, fz, m, g, ix, iy, iz):
    """:func:`quadhover_env.dynamics.rigid_body_rates`, compiled (it composes two element-wise functions)."""
    sphi, cphi, sth, cth, spsi, cpsi = _attitude_trig(phi, theta, psi)
    return _rigid_body_rates_trig(sphi, cphi, sth, cth, spsi, cpsi, vx, vy, vz, p, q, r, thrust, tx, ty, tz,
                                  fx, fy, fz, m, g, ix, iy, iz)
_omega_to_action = numba.njit(cache=True)(omega_to_action)


@numba.njit(cache=True)
def _hover_law(obs, scales, alt_terms, alt_rules, alt_universes, alt_fixed,
               att_terms, att_rules, att_universes, att_fixed, mix, hover_omega, omega_max, commands, actions):
    """The control law of the module docstring for ``len(commands)`` samples, in one compiled loop.

    ``obs`` (1 or N, 12) and ``scales`` (1 or N, 6, :data:`SCALE_FIELDS`) broadcast over the N rows of
    the outputs ``commands`` (N, 4) float64 (u_T, u_roll, u_pitch, u_yaw, rad/s) and ``actions``
    (N, 4) float32. The controllers are the packed base (unscaled) controllers
    (:attr:`MamdaniController.packed`); a controller with universes scaled by ``(s_e, s_r, s_o)`` is
    exactly ``s_o * F(e / s_e, r / s_r)``.
    """
    n = commands.shape[0]
    alt_work = workspace(alt_terms, alt_rules, alt_fixed)
    att_work = workspace(att_terms, att_rules, att_fixed)
    omega = np.empty((n, 4))
    for i in range(n):
        o = obs[i if obs.shape[0] > 1 else 0]
        s = scales[i if scales.shape[0] > 1 else 0]
        zero = 0.0
        rates = _rigid_body_rates(o[O.PHI], o[O.THETA], zero, zero, zero, zero, o[O.P], o[O.Q], o[O.R],
                                  zero, zero, zero, zero, zero, zero, zero, 1.0, zero, 1.0, 1.0, 1.0)
        commands[i, 0] = -s[2] * infer_one(o[O.EZ] / s[0], -o[O.VZ] / s[1],
                                           alt_terms, alt_rules, alt_universes, alt_fixed, alt_work)
        for axis in range(3):  # roll, pitch, yaw: angle O.PHI + axis, Euler rate S.PHI + axis
            commands[i, 1 + axis] = s[5] * infer_one(o[O.PHI + axis] / s[3], -rates[S.PHI + axis] / s[4],
                                                     att_terms, att_rules, att_universes, att_fixed, att_work)
        for rotor in range(4):  # baselines.mixer.mix: hover + commands @ allocation.T
            speed = 0.0
            for c in range(4):
                speed += commands[i, c] * mix[rotor, c]
            omega[i, rotor] = hover_omega + speed
    result = _omega_to_action(omega, omega_max)
    for i in range(n):
        for rotor in range(4):
            actions[i, rotor] = result[i, rotor]


class FuzzyHoverPolicy:
    """The paper's Mamdani hover controller with the ``predict`` interface of stable-baselines3.

    Args:
        variant: ``"paper"`` (the universes of the paper) or ``"tuned"`` (rescaled universes).
        params: vehicle constants (hover speed, motor limit and rotor layout of the mixer); the fuzzy
            gains stay the paper's whatever the vehicle.
    """

    def __init__(self, variant: str = "paper", params: QuadParams = QuadParams()):
        if variant not in VARIANTS:
            raise ValueError(f"unknown FuzzyHoverPolicy variant {variant!r}; valid variants: {', '.join(VARIANTS)}")
        self.variant = variant
        self.env_kwargs: dict = {}
        """``gym.make`` keywords it must be flown with (none: the plain 12-number observation)."""
        self._base_altitude = paper_altitude_controller()
        self._base_attitude = paper_attitude_controller()
        self.params = params
        self.scales = VARIANTS[variant]

    @classmethod
    def with_scales(cls, scales: FuzzyScales, params: QuadParams = QuadParams()) -> FuzzyHoverPolicy:
        """A policy with arbitrary universe scalings. Scales may be (N,) arrays: N differently scaled
        controllers acting on a batch of N observations (used by the tuning search)."""
        policy = cls("paper", params)
        policy.variant, policy.scales = "custom", scales
        return policy

    @property
    def params(self) -> QuadParams:
        """Vehicle constants (hover speed, motor limit and rotor layout of the mixer)."""
        return self._params

    @params.setter
    def params(self, params: QuadParams) -> None:
        if not isinstance(params, QuadParams):
            raise ValueError(f"params must be a QuadParams, got {type(params).__name__}")
        self._params = params
        # everything the compiled law needs besides the observations and the scales
        self._constants = (*self._base_altitude.packed, *self._base_attitude.packed,
                           np.ascontiguousarray(allocation(params)),
                           float(params.hover_omega), float(params.max_omega))

    @property
    def scales(self) -> FuzzyScales:
        """The universe scalings (scalars, or (N,) arrays for N differently scaled controllers)."""
        return self._scales

    @scales.setter
    def scales(self, scales: FuzzyScales) -> None:
        try:
            values = [np.asarray(getattr(scales, name), dtype=np.float64) for name in SCALE_FIELDS]
        except AttributeError:
            raise ValueError(f"scales must be a FuzzyScales, got {type(scales).__name__}") from None
        try:
            arrays = np.broadcast_arrays(*values)
        except ValueError:
            raise ValueError(f"FuzzyScales fields must be scalars or (N,) arrays of one length N, got shapes "
                             f"{[v.shape for v in values]}") from None
        if arrays[0].ndim > 1:
            raise ValueError(f"FuzzyScales fields must be scalars or (N,) arrays, got shape {arrays[0].shape}")
        self._scales = scales
        self._scale_shape = arrays[0].shape
        self._packed_scales = np.ascontiguousarray(np.stack(arrays, axis=-1).reshape(-1, len(SCALE_FIELDS)))

    @property
    def altitude(self) -> MamdaniController:
        """The altitude controller as data (the paper's, universes scaled by ``scales.altitude``)."""
        return paper_altitude_controller(*self.scales.altitude)

    @property
    def attitude(self) -> MamdaniController:
        """The attitude controller as data (the paper's, universes scaled by ``scales.attitude``)."""
        return paper_attitude_controller(*self.scales.attitude)

    def __repr__(self) -> str:
        return f"FuzzyHoverPolicy(variant={self.variant!r})"

    def _run(self, observation) -> tuple[np.ndarray, np.ndarray]:
        """(commands (..., 4) float64, actions (..., 4) float32) for observations (12,) or (N, 12)."""
        obs = check_observation(observation)
        shape = obs.shape[:-1]  # () or (N,)
        if self._scale_shape:  # (N,) scales: broadcast against the observation batch
            try:
                shape = np.broadcast_shapes(shape, self._scale_shape)
            except ValueError:
                raise ValueError(f"observation batch {obs.shape[:-1]} does not match the (N,) scales of this policy, "
                                 f"N = {self._scale_shape[0]}") from None
        n = shape[0] if shape else 1
        commands = np.empty((n, 4))
        actions = np.empty((n, N_ACTION), dtype=np.float32)
        _hover_law(np.ascontiguousarray(obs).reshape(-1, obs.shape[-1]), self._packed_scales, *self._constants,
                   commands, actions)
        return commands.reshape(shape + (4,)), actions.reshape(shape + (N_ACTION,))

    def commands(self, observation) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(u_T, u_roll, u_pitch, u_yaw) in rad/s for observations of shape (12,) or (N, 12)."""
        commands, _ = self._run(observation)
        return commands[..., 0], commands[..., 1], commands[..., 2], commands[..., 3]

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style: ``(actions, None)``; actions (4,) or (N, 4) float32 in [-1, 1]."""
        return self._run(observation)[1], None
