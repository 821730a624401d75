"""Summary statistics of Monte Carlo samples and the consistency checks of a covariance.

``describe`` gives the figures the studies report for one sample: count, mean, standard deviation
(``ddof = 1``), the 5th, 50th and 95th percentiles (linear interpolation between order
statistics, numpy's default, Hyndman and Fan type 7) and the extremes. Non-finite entries (a
method that failed in a trial) are counted separately and left out of the figures.

Covariance consistency (Bar-Shalom, Li and Kirubarajan, *Estimation with Applications to Tracking
and Navigation*, 2001, section 5.4): for an estimate error ``e_k`` with predicted covariance
``P_k`` the normalised estimation error squared ``NEES_k = e_k^T P_k^-1 e_k`` is chi-square with
``dim e`` degrees of freedom when the prediction is right. Over ``K`` trials the mean NEES times
``K`` is chi-square with ``K dim e`` degrees of freedom, which gives the two-sided 95 percent
acceptance band of :func:`nees_summary`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats as sps

from scenarios.errors import ScenarioInputError

__all__ = ["PERCENTILES", "bootstrap_median_ci", "describe", "nees", "nees_summary", "spread_ratio"]

#: The percentiles every distribution is summarised by.
PERCENTILES: tuple[float, ...] = (5.0, 50.0, 95.0)


def describe(values: ArrayLike) -> dict[str, float | int]:
    """Count, mean, std, 5/50/95 percentiles, min and max of the finite values.

    Args:
        values: any shape; flattened.

    Returns:
        ``{"n", "n_failed", "mean", "std", "p5", "p50", "p95", "min", "max"}``; the figures are
        NaN when no value is finite, ``std`` is NaN for a single value.
    """
    a = np.asarray(values, dtype=np.float64).ravel()
    finite = a[np.isfinite(a)]
    out: dict[str, float | int] = {"n": int(finite.size), "n_failed": int(a.size - finite.size)}
    if finite.size == 0:
        out.update({k: float("nan") for k in ("mean", "std", "p5", "p50", "p95", "min", "max")})
        return out
    pct = np.percentile(finite, PERCENTILES)
    out.update(
        {
            "mean": float(finite.mean()),
            "std": float(finite.std(ddof=1)) if finite.size > 1 else float("nan"),
            "p5": float(pct[0]),
            "p50": float(pct[1]),
            "p95": float(pct[2]),
            "min": float(finite.min()),
            "max": float(finite.max()),
        }
    )
    return out


def nees(errors: ArrayLike, covariances: ArrayLike) -> np.ndarray:
    """``e_k^T P_k^-1 e_k`` for ``(K, d)`` errors and ``(K, d, d)`` covariances."""
    e = np.asarray(errors, dtype=np.float64)
    p = np.asarray(covariances, dtype=np.float64)
    if e.ndim != 2 or p.shape != e.shape + (e.shape[1],):
        raise ScenarioInputError(
            f"errors must be (K, d) and covariances (K, d, d), got {e.shape} and {p.shape}"
        )
    sol = np.linalg.solve(p, e[..., None])[..., 0]
    return np.einsum("ki,ki->k", e, sol)


def nees_summary(values: ArrayLike, dof: int) -> dict[str, float | int | bool]:
    """Mean NEES against its chi-square expectation, and the share inside the 95 % band.

    Args:
        values: ``(K,)`` NEES values of ``K`` independent trials.
        dof: dimension of the error vector.

    Returns:
        ``mean`` (expected ``dof``), ``band_low``/``band_high`` (two-sided 95 % band of the mean
        of ``K`` chi-square(``dof``) values), ``consistent`` (mean inside the band),
        ``fraction_within_95`` (share of single NEES values below the 95 % chi-square quantile,
        expected 0.95) and ``n``.
    """
    v = np.asarray(values, dtype=np.float64).ravel()
    v = v[np.isfinite(v)]
    k = int(v.size)
    if k == 0:
        return {
            "n": 0,
            "dof": dof,
            "mean": float("nan"),
            "band_low": float("nan"),
            "band_high": float("nan"),
            "consistent": False,
            "fraction_within_95": float("nan"),
        }
    lo, hi = sps.chi2.ppf([0.025, 0.975], k * dof) / k
    q95 = sps.chi2.ppf(0.95, dof)
    mean = float(v.mean())
    return {
        "n": k,
        "dof": int(dof),
        "mean": mean,
        "band_low": float(lo),
        "band_high": float(hi),
        "consistent": bool(lo <= mean <= hi),
        "fraction_within_95": float(np.mean(v <= q95)),
    }


def spread_ratio(
    errors: ArrayLike, covariances: ArrayLike, names: Sequence[str] | None = None
) -> dict[str, dict[str, float]]:
    """Empirical spread of each error component beside the predicted one.

    ``empirical_std`` is the RMS of the component over the trials (the errors are against the
    truth, so their mean belongs in the spread); ``predicted_std`` is the RMS over the trials of
    the predicted standard deviation ``sqrt(P_k[i, i])``; ``ratio = empirical / predicted``
    (1 for a correct prediction).
    """
    e = np.asarray(errors, dtype=np.float64)
    p = np.asarray(covariances, dtype=np.float64)
    if e.ndim != 2 or p.shape != e.shape + (e.shape[1],):
        raise ScenarioInputError(
            f"errors must be (K, d) and covariances (K, d, d), got {e.shape} and {p.shape}"
        )
    names = list(names) if names is not None else [str(i) for i in range(e.shape[1])]
    diag = np.diagonal(p, axis1=1, axis2=2)
    out = {}
    for i, name in enumerate(names):
        emp = float(np.sqrt(np.mean(e[:, i] ** 2)))
        pred = float(np.sqrt(np.mean(diag[:, i])))
        out[name] = {
            "empirical_std": emp,
            "predicted_std": pred,
            "ratio": emp / pred if pred > 0 else float("nan"),
        }
    return out


def bootstrap_median_ci(
    values: ArrayLike,
    rng: np.random.Generator,
    *,
    n_resamples: int = 2000,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile-bootstrap interval of the median of the finite values.

    Efron and Tibshirani, *An Introduction to the Bootstrap*, 1993, section 13.3: resample the
    ``n`` values with replacement ``n_resamples`` times, take each resample's median, and
    report the ``(1 - level) / 2`` and ``(1 + level) / 2`` percentiles of those medians.

    Args:
        values: the sample (any shape; flattened; non-finite entries left out).
        rng: the seeded generator of the resampling.
        n_resamples: bootstrap resamples (>= 100).
        level: the interval's nominal coverage, in (0, 1).

    Returns:
        ``(low, high)``; ``(nan, nan)`` without finite values.

    Raises:
        ValueError: ``n_resamples`` or ``level`` out of range.
    """
    if int(n_resamples) != n_resamples or n_resamples < 100:
        raise ScenarioInputError(f"n_resamples must be a whole number >= 100, got {n_resamples!r}")
    if not 0.0 < level < 1.0:
        raise ScenarioInputError(f"level must be in (0, 1), got {level!r}")
    a = np.asarray(values, dtype=np.float64).ravel()
    a = a[np.isfinite(a)]
    if a.size == 0:
        return float("nan"), float("nan")
    idx = rng.integers(0, a.size, size=(int(n_resamples), a.size))
    medians = np.median(a[idx], axis=1)
    lo, hi = np.percentile(medians, [50.0 * (1.0 - level), 50.0 * (1.0 + level)])
    return float(lo), float(hi)
