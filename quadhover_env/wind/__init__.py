r"""Wind: world-frame air velocity (NED, m/s) acting on the vehicle through linear drag.

A *model* is a frozen, hashable config (it can sit inside a frozen scenario); ``model.process(N, dt)``
builds the stateful runtime for N environment copies:

    proc = (StepGust() + DrydenTurbulence("moderate")).process(num_envs, dt)
    proc.reset(index, rngs)   # re-draw the realisations of envs ``index``; env index[j] uses rngs[j] only
    wind = proc.velocity(t)   # (N, 3) air velocity held over [t, t + dt), once per control step

Models compose by summing (:class:`SumWind`, ``a + b``, :func:`make_wind`).

Randomness: every random quantity is drawn at ``reset`` from the Generator handed in for that env
(the env's ``np_random``), and from nothing else. Env i of a batched process therefore evolves
exactly like a single-env process reset with an identically seeded Generator (bit for bit).
:class:`DrydenTurbulence` needs fresh noise every step; it draws a 64-bit key per env at reset and
derives the step-k noise as a pure function of (key, k) (see :func:`counter_normals`).

Buffers: ``velocity`` returns an internal (N, 3) buffer that the *next* call overwrites. The
environments copy it into their own arrays at once; anyone else must copy it before calling again
and must not write into it.

References:

* MIL-F-8785C, *Flying Qualities of Piloted Airplanes*, 5 Nov 1980: sec. 3.7.2 (Dryden continuous
  random turbulence: spectra, low-altitude scale lengths and intensities) and sec. 3.7.4 (discrete
  "1-cosine" gust). Also MIL-HDBK-1797 (1997).
* MathWorks Aerospace Blockset, "Dryden Wind Turbulence Model (Continuous)" and "Discrete Wind Gust
  Model" reference pages (mathworks.com/help/aeroblks), which implement the above.

Modules, one concept each: :mod:`.base` (the :class:`WindModel` / :class:`WindProcess` interfaces),
:mod:`.steady` (:class:`NoWind`, the paper's :class:`StepGust`), :mod:`.discrete` (the 1-cosine gust),
:mod:`.dryden` (Dryden spectra and discretisation) with :mod:`.dryden_kernel` (its compiled recursion),
:mod:`.compose` (sums), :mod:`.registry` (models by name), :mod:`.checks` (argument checks).
Everything public is importable from here.
"""

from __future__ import annotations

from ..counter_rng import counter_normals
from .base import WindModel, WindProcess
from .compose import SumWind, gust_window, make_wind
from .discrete import OneMinusCosineGust
from .dryden import FT, KNOT, W20_KNOTS, DrydenTurbulence, van_loan
from .registry import WIND_MODELS, wind_from_name
from .steady import NoWind, StepGust

__all__ = [
    "WindModel",
    "WindProcess",
    "NoWind",
    "StepGust",
    "OneMinusCosineGust",
    "DrydenTurbulence",
    "SumWind",
    "make_wind",
    "gust_window",
    "WIND_MODELS",
    "wind_from_name",
    "counter_normals",
    "van_loan",
    "FT",
    "KNOT",
    "W20_KNOTS",
]
