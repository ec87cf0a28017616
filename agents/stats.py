"""Interquartile mean with a 95 % stratified percentile-bootstrap interval (rliable's recipe, by scipy).

IQM: the mean of the middle 50 % of the values, exactly ``scipy.stats.trim_mean(x, 0.25)`` (rliable's
definition: ``int(n / 4)`` values cut from each end), robust to a few outlying episodes. The interval is
``scipy.stats.bootstrap`` with ``method="percentile"``: with several samples (strata: scenarios) scipy
resamples each one independently, with replacement and at its own size, which is rliable's stratified
bootstrap; with one stratum it is the plain percentile bootstrap. ``n_boot`` resamples, the 2.5 and 97.5
percentiles of the resampled IQMs. NaN values (undefined metric) are dropped; inf values (never settled,
never recovered) are kept and make the IQM inf only if they reach the middle half (then the interval's
ends are order statistics of the resampled IQMs, which may be inf).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def iqm(values: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean along ``axis``: ``scipy.stats.trim_mean(values, 0.25, axis)``, rliable's definition.

    The sorted values lose ``int(0.25 n)`` from each end (whole values, no fractional weights) and the rest
    are averaged; with inf values the result is inf only if one survives the cut.
    """
    from scipy import stats

    return stats.trim_mean(np.asarray(values, dtype=np.float64), 0.25, axis=axis)


def stratified_iqm_ci(strata: Sequence[np.ndarray], n_boot: int = 2000, seed: int = 0, level: float = 0.95):
    """(IQM, low, high) of the pooled finite-or-inf values of ``strata`` (one array per scenario)."""
    from scipy import stats

    clean = [np.asarray(s, dtype=np.float64).ravel() for s in strata]
    clean = [s[~np.isnan(s)] for s in clean]
    clean = [s for s in clean if s.size]
    if not clean:
        return np.nan, np.nan, np.nan
    pooled = np.concatenate(clean)
    point = float(iqm(pooled))
    if np.all(pooled == pooled[0]):  # every resample is the same: scipy would warn of a degenerate distribution
        return point, point, point
    # a stratum of one value is the same in every resample (scipy needs two or more to resample)
    varying = tuple(s for s in clean if s.size > 1)
    fixed = [s for s in clean if s.size == 1]
    if not varying:
        return point, point, point

    def pooled_iqm(*samples, axis=-1):
        parts = list(samples) + [np.broadcast_to(f, (*samples[0].shape[:-1], 1)) for f in fixed]
        return iqm(np.concatenate(parts, axis=-1), axis=-1)

    with np.errstate(invalid="ignore"):
        res = stats.bootstrap(varying, pooled_iqm, n_resamples=n_boot, confidence_level=level, method="percentile",
                              vectorized=True, axis=-1, rng=np.random.default_rng(seed))
    boot = res.bootstrap_distribution
    if np.isfinite(boot).all():
        return point, float(res.confidence_interval.low), float(res.confidence_interval.high)
    alpha = (1.0 - level) / 2.0  # some resamples put inf in the middle half: order statistics, no interpolation
    return point, float(np.quantile(boot, alpha, method="lower")), float(np.quantile(boot, 1 - alpha, method="higher"))
