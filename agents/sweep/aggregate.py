"""Aggregate a sweep the way rliable (Agarwal et al., 2021) does, with numpy and scipy.

Samples. A *policy* is a group of trials that differ only in their seed (its *runs*), or a baseline
(one run: fuzzy and PID are deterministic). Its samples for a metric are the runs x episodes of each
evaluation scenario, on the same seeded episodes for every policy. The strata of the bootstrap are
the scenarios. In every lower-is-better metric but ``crashed``, a crashed episode counts as +inf
(worst), so a crash never looks good (e.g. a short IAE); ``crashed`` itself is 0/1.

- IQM: ``scipy.stats.trim_mean(x, 0.25)`` of all the samples (the mean of the middle half); for
  ``crashed`` (0/1) the mean, the crash fraction, instead.
- Stratified bootstrap: each resample draws, in every scenario independently, as many samples as
  it has, with replacement (so every resample keeps each scenario's share); the interval is the
  percentile interval of the resampled statistic (rliable's ``StratifiedBootstrap``, percentile).
- Performance profile: for a threshold tau, the fraction of the samples that reach it (for a
  lower-is-better metric: value <= tau), with a stratified bootstrap band.
- Probability of improvement P(X better than Y): in each scenario, the Mann-Whitney statistic
  mean over all pairs (x, y) of [x better than y] + 0.5 [x == y]; then the mean over scenarios
  (rliable's ``probability_of_improvement`` with scenarios as tasks). Its interval resamples X
  and Y independently, stratified by scenario.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.stats import trim_mean


def iqm(x: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """Interquartile mean: ``scipy.stats.trim_mean(x, 0.25)`` (of all of ``x`` if ``axis`` is None)."""
    x = np.asarray(x, dtype=float)
    with np.errstate(invalid="ignore"):
        if axis is None:
            return float(trim_mean(x.ravel(), 0.25))
        return trim_mean(x, 0.25, axis=axis)


def stratified_resamples(strata: Sequence[np.ndarray], n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot, N) resamples: each stratum (1-D) resampled with replacement at its own size, concatenated."""
    parts = []
    for s in strata:
        s = np.asarray(s, dtype=float).ravel()
        parts.append(s[rng.integers(0, s.size, size=(n_boot, s.size))])
    return np.concatenate(parts, axis=1)


def _interval(boot: np.ndarray, level: float) -> tuple[float, float]:
    alpha = (1.0 - level) / 2.0
    boot = np.asarray(boot, dtype=float)
    if np.isfinite(boot).all():
        return float(np.quantile(boot, alpha)), float(np.quantile(boot, 1 - alpha))
    # inf resamples: order statistics, no interpolation between inf and a number
    return float(np.quantile(boot, alpha, method="lower")), float(np.quantile(boot, 1 - alpha, method="higher"))


def mean(x: np.ndarray, axis: int | None = None) -> np.ndarray | float:
    """The plain mean (for 0/1 samples such as ``crashed``: the fraction; an IQM of 0/1 is 0 or 1)."""
    x = np.asarray(x, dtype=float)
    return float(x.mean()) if axis is None else x.mean(axis=axis)


def iqm_ci(strata: Sequence[np.ndarray], n_boot: int = 2000, seed: int = 0, level: float = 0.95,
           statistic=iqm) -> tuple[float, float, float]:
    """(IQM, low, high) of the pooled samples of ``strata``, stratified percentile bootstrap
    (``statistic(x, axis)``: another aggregate, e.g. :func:`mean`)."""
    strata = [np.asarray(s, dtype=float).ravel() for s in strata]
    strata = [s[~np.isnan(s)] for s in strata]
    strata = [s for s in strata if s.size]
    if not strata:
        return float("nan"), float("nan"), float("nan")
    point = statistic(np.concatenate(strata))
    boot = statistic(stratified_resamples(strata, n_boot, np.random.default_rng(seed)), axis=1)
    return (point, *_interval(boot, level))


def fraction_reaching(samples: np.ndarray, taus: np.ndarray, lower_is_better: bool) -> np.ndarray:
    """Fraction of ``samples`` (..., N) reaching each threshold: value <= tau (lower is better) or > tau."""
    x = np.asarray(samples, dtype=float)[..., :, None]
    taus = np.asarray(taus, dtype=float)
    return (x <= taus).mean(axis=-2) if lower_is_better else (x > taus).mean(axis=-2)


def performance_profile(strata: Sequence[np.ndarray], taus: np.ndarray, lower_is_better: bool, n_boot: int = 2000,
                        seed: int = 0, level: float = 0.95) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(fraction, low, high) at each tau; NaN samples dropped."""
    strata = [np.asarray(s, dtype=float).ravel() for s in strata]
    strata = [s[~np.isnan(s)] for s in strata if np.any(~np.isnan(s))]
    taus = np.asarray(taus, dtype=float)
    if not strata:
        nan = np.full(taus.shape, np.nan)
        return nan, nan, nan
    point = fraction_reaching(np.concatenate(strata), taus, lower_is_better)
    boot = fraction_reaching(stratified_resamples(strata, n_boot, np.random.default_rng(seed)), taus, lower_is_better)
    alpha = (1.0 - level) / 2.0
    return point, np.quantile(boot, alpha, axis=0), np.quantile(boot, 1 - alpha, axis=0)


def _pairwise_better(x: np.ndarray, y: np.ndarray, lower_is_better: bool) -> np.ndarray:
    """Mann-Whitney P(x better than y) (ties 1/2) along the last axis of x (..., n) and y (..., m)."""
    a, b = (-x, -y) if lower_is_better else (x, y)
    a = a[..., :, None]
    b = b[..., None, :]
    with np.errstate(invalid="ignore"):
        return ((a > b) + 0.5 * (a == b)).mean(axis=(-2, -1))


def probability_of_improvement(x_strata: Sequence[np.ndarray], y_strata: Sequence[np.ndarray], lower_is_better: bool,
                               n_boot: int = 2000, seed: int = 0, level: float = 0.95) -> tuple[float, float, float]:
    """(P(X better than Y), low, high): mean over strata of the Mann-Whitney probability; strata pair up."""
    if len(x_strata) != len(y_strata):
        raise ValueError(f"x and y need the same strata, got {len(x_strata)} and {len(y_strata)}")
    pairs = [(np.asarray(x, float).ravel(), np.asarray(y, float).ravel()) for x, y in zip(x_strata, y_strata)]
    pairs = [(x[~np.isnan(x)], y[~np.isnan(y)]) for x, y in pairs]
    pairs = [(x, y) for x, y in pairs if x.size and y.size]
    if not pairs:
        return float("nan"), float("nan"), float("nan")
    point = float(np.mean([_pairwise_better(x, y, lower_is_better) for x, y in pairs]))
    rng = np.random.default_rng(seed)
    boot = np.zeros(n_boot)
    for x, y in pairs:
        bx = stratified_resamples([x], n_boot, rng)
        by = stratified_resamples([y], n_boot, rng)
        boot += _pairwise_better(bx, by, lower_is_better)
    boot /= len(pairs)
    return (point, *_interval(boot, level))
