"""Statistics of the held-out comparison: summaries, the paired Wilcoxon test, Holm.

Every law is scored on the same held-out wave seeds, so the runs are paired
by seed: the comparison of two laws is a paired test on the per-seed
differences. The Wilcoxon signed-rank test assumes no distribution of the
differences (only symmetry about the median under the null), which suits
metrics such as RMS errors whose distributions over seas are skewed.

* ``summarize``: mean, standard deviation (``ddof = 1``) and the 95 %
  confidence interval of the mean, ``mean +- t_{0.975, n-1} std / sqrt(n)``.
* ``wilcoxon_signed_rank``: the two-sided paired test, written out so
  that it can be checked against ``scipy.stats.wilcoxon``: zeros dropped
  (Wilcoxon's convention), average ranks for ties; the exact null
  distribution (all ``2^n`` sign patterns, counted by dynamic programming)
  when ``n <= 50`` and no ranks are tied, else the normal approximation
  with the tie correction of the variance.
* ``pairwise_wilcoxon``: every pair of laws, with Holm's step-down
  adjustment of the p-values for the number of pairs.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence

import numpy as np
from scipy import stats as _sps

__all__ = ["summarize", "WilcoxonResult", "wilcoxon_signed_rank", "holm", "pairwise_wilcoxon", "EXACT_MAX_N"]

#: Largest sample for the exact null distribution (as scipy's ``method="auto"``).
EXACT_MAX_N = 50


def _as_sample(values, name: str = "values") -> np.ndarray:
    x = np.asarray(values, dtype=float).ravel()
    if x.size == 0:
        raise ValueError(f"{name}: empty sample")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"{name}: non-finite value(s) at {np.flatnonzero(~np.isfinite(x)).tolist()}")
    return x


def summarize(values) -> dict:
    """Mean, standard deviation and 95 % confidence interval of the mean.

    Parameters
    ----------
    values : array_like
        Finite sample (one value per held-out seed).

    Returns
    -------
    dict
        ``n``, ``mean``, ``std`` (``ddof = 1``; 0 for one value), ``ci95``
        (``[low, high]``, Student's t; ``[mean, mean]`` for one value) and
        ``ci95_half`` (the half-width).

    Raises
    ------
    ValueError
        An empty sample or a non-finite value.
    """
    x = _as_sample(values)
    n = x.size
    mean = float(x.mean())
    std = float(x.std(ddof=1)) if n > 1 else 0.0
    half = float(_sps.t.ppf(0.975, n - 1) * std / math.sqrt(n)) if n > 1 else 0.0
    return {"n": int(n), "mean": mean, "std": std, "ci95": [mean - half, mean + half], "ci95_half": half}


@dataclasses.dataclass(frozen=True)
class WilcoxonResult:
    """Result of a two-sided Wilcoxon signed-rank test.

    Parameters
    ----------
    statistic : float
        ``min(r_plus, r_minus)`` (scipy's two-sided statistic).
    pvalue : float
        Two-sided p-value.
    n : int
        Nonzero differences used.
    r_plus, r_minus : float
        Rank sums of the positive and negative differences.
    method : str
        ``"exact"`` or ``"approx"``.
    median_difference : float
        Median of ``x - y`` (zeros included).
    """

    statistic: float
    pvalue: float
    n: int
    r_plus: float
    r_minus: float
    method: str
    median_difference: float


def _exact_cdf(n: int, t: float) -> float:
    """P(W+ <= t) under the null for n untied ranks 1..n (all 2^n sign patterns)."""
    top = n * (n + 1) // 2
    counts = np.zeros(top + 1)
    counts[0] = 1.0
    for k in range(1, n + 1):  # add rank k to every subset or not
        counts[k:] = counts[k:] + counts[:-k].copy()
    return float(counts[: int(math.floor(t + 1e-9)) + 1].sum() / 2.0**n)


def wilcoxon_signed_rank(x, y=None) -> WilcoxonResult:
    """Two-sided paired Wilcoxon signed-rank test of ``x - y``.

    Parameters
    ----------
    x : array_like
        First sample, or the differences when ``y`` is None.
    y : array_like, optional
        Second sample, paired with ``x`` (same length, same seeds).

    Returns
    -------
    WilcoxonResult

    Raises
    ------
    ValueError
        Unequal lengths, a non-finite value, or no nonzero difference.
    """
    d = _as_sample(x, "x")
    if y is not None:
        yy = _as_sample(y, "y")
        if yy.shape != d.shape:
            raise ValueError(f"x and y must be paired (same length), got {d.size} and {yy.size}")
        d = d - yy
    med = float(np.median(d))
    d = d[d != 0.0]
    n = d.size
    if n == 0:
        raise ValueError("wilcoxon_signed_rank: every difference is zero; the test is undefined")
    ranks = _sps.rankdata(np.abs(d))  # average ranks for ties
    r_plus = float(ranks[d > 0].sum())
    r_minus = float(ranks[d < 0].sum())
    stat = min(r_plus, r_minus)
    _vals, tie_counts = np.unique(ranks, return_counts=True)
    ties = bool(np.any(tie_counts > 1))
    if n <= EXACT_MAX_N and not ties:
        p = min(1.0, 2.0 * _exact_cdf(n, stat))
        method = "exact"
    else:
        mean = n * (n + 1) / 4.0
        var = n * (n + 1) * (2 * n + 1) / 24.0 - float(np.sum(tie_counts**3 - tie_counts)) / 48.0
        z = (stat - mean) / math.sqrt(var)
        p = float(min(1.0, 2.0 * _sps.norm.sf(abs(z))))
        method = "approx"
    return WilcoxonResult(stat, float(p), int(n), r_plus, r_minus, method, med)


def holm(pvalues: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values (family-wise error control).

    Parameters
    ----------
    pvalues : sequence of float
        Raw p-values.

    Returns
    -------
    ndarray
        Adjusted p-values, in the input order, capped at 1.
    """
    p = np.asarray(pvalues, dtype=float)
    m = p.size
    order = np.argsort(p, kind="stable")
    adj = np.empty(m)
    running = 0.0
    for i, j in enumerate(order):
        running = max(running, (m - i) * p[j])
        adj[j] = min(1.0, running)
    return adj


def pairwise_wilcoxon(samples: Mapping[str, Sequence[float]]) -> list[dict]:
    """Paired Wilcoxon test for every pair of laws, Holm-adjusted.

    Parameters
    ----------
    samples : Mapping
        Law -> its metric on the held-out seeds, all in the same seed order.

    Returns
    -------
    list of dict
        One per pair ``(a, b)`` (in the mapping's order): ``a``, ``b``,
        ``n``, ``statistic``, ``pvalue``, ``pvalue_holm``, ``method``,
        ``median_difference`` (of ``a - b``), ``better`` (the law with the
        smaller median, or None on a tie).
    """
    laws = list(samples)
    rows = []
    for a, b in itertools.combinations(laws, 2):
        if np.array_equal(np.asarray(samples[a], dtype=float), np.asarray(samples[b], dtype=float)):
            # identical results on every seed: no evidence either way
            rows.append({"a": a, "b": b, "n": 0, "statistic": 0.0, "pvalue": 1.0,
                         "method": "identical", "median_difference": 0.0, "better": None})
            continue
        res = wilcoxon_signed_rank(samples[a], samples[b])
        better = None if res.median_difference == 0 else (a if res.median_difference < 0 else b)
        rows.append({"a": a, "b": b, "n": res.n, "statistic": res.statistic, "pvalue": res.pvalue,
                     "method": res.method, "median_difference": res.median_difference, "better": better})
    for row, adj in zip(rows, holm([r["pvalue"] for r in rows])):
        row["pvalue_holm"] = float(adj)
    return rows
