"""Held-out statistics: summaries, the paired Wilcoxon test against scipy, Holm."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as sps

from amsv_blocks.analysis import stats

# Darwin's Zea mays pairs (Fisher, The Design of Experiments): differences in
# eighths of an inch; the example of scipy.stats.wilcoxon's documentation.
DARWIN = [6, 8, 14, 16, 23, 24, 28, 29, 41, -48, 49, 56, 60, -67, 75]


def test_known_sample():
    res = stats.wilcoxon_signed_rank(DARWIN)
    assert res.method == "exact" and res.n == 15
    assert res.statistic == 24.0 and res.r_plus + res.r_minus == 15 * 16 / 2
    assert res.pvalue == pytest.approx(0.041259765625, abs=1e-12)
    ref = sps.wilcoxon(DARWIN)
    assert res.statistic == ref.statistic and res.pvalue == pytest.approx(ref.pvalue, rel=1e-12)


def test_exact_null_distribution_by_enumeration():
    """P(W+ <= t) over all 2^n sign patterns, counted directly for n = 10."""
    n = 10
    sums = np.array([sum(k + 1 for k in range(n) if mask >> k & 1) for mask in range(2**n)])
    for t in (0, 5, 11, 20, 27.5):
        assert stats._exact_cdf(n, t) == pytest.approx(np.mean(sums <= t), abs=1e-15)


@settings(max_examples=80, deadline=None)
@given(st.lists(st.floats(-5, 5, allow_nan=False).filter(lambda v: abs(v) > 1e-6), min_size=5, max_size=40, unique=True))
def test_matches_scipy_exact_without_ties(d):
    d = np.array(d)
    if np.unique(np.abs(d)).size < d.size:  # |d| ties: not the exact regime
        return
    res = stats.wilcoxon_signed_rank(d)
    ref = sps.wilcoxon(d)
    assert res.method == "exact"
    assert res.statistic == ref.statistic
    assert res.pvalue == pytest.approx(ref.pvalue, rel=1e-9, abs=1e-15)


def test_matches_scipy_approx_with_ties_and_zeros():
    rng = np.random.default_rng(5)
    for _ in range(20):
        x = rng.integers(0, 6, size=24).astype(float)
        y = rng.integers(0, 6, size=24).astype(float)
        res = stats.wilcoxon_signed_rank(x, y)
        ref = sps.wilcoxon(x, y, method="approx")
        assert res.method == "approx"
        assert res.statistic == ref.statistic
        assert res.pvalue == pytest.approx(ref.pvalue, rel=1e-9)


def test_large_sample_uses_the_normal_approximation():
    rng = np.random.default_rng(9)
    d = rng.normal(0.2, 1.0, size=80)
    res = stats.wilcoxon_signed_rank(d)
    ref = sps.wilcoxon(d, method="approx")
    assert res.method == "approx" and res.pvalue == pytest.approx(ref.pvalue, rel=1e-9)


def test_summary_against_t_interval():
    x = np.array([2.0, 3.5, 1.0, 4.0, 2.5, 3.0])
    s = stats.summarize(x)
    lo, hi = sps.t.interval(0.95, len(x) - 1, loc=x.mean(), scale=sps.sem(x))
    assert s["mean"] == pytest.approx(x.mean()) and s["std"] == pytest.approx(x.std(ddof=1))
    assert s["ci95"] == pytest.approx([lo, hi], rel=1e-12)
    one = stats.summarize([3.0])
    assert one["std"] == 0.0 and one["ci95"] == [3.0, 3.0]


def test_ci_covers_the_mean_about_95_percent():
    rng = np.random.default_rng(11)
    hits = 0
    for _ in range(2000):
        lo, hi = stats.summarize(rng.normal(1.0, 2.0, size=16))["ci95"]
        hits += lo <= 1.0 <= hi
    assert 0.93 < hits / 2000 < 0.97


def test_holm_against_hand_computation():
    p = [0.01, 0.04, 0.03, 0.2]
    # sorted 0.01, 0.03, 0.04, 0.2 -> 4*0.01, 3*0.03, max(0.09, 2*0.04), max(.., 0.2)
    assert stats.holm(p).tolist() == pytest.approx([0.04, 0.09, 0.09, 0.2])


def test_pairwise_names_the_better_law():
    rng = np.random.default_rng(2)
    base = rng.normal(5.0, 1.0, size=16)
    samples = {"a": base, "b": base + 1.0 + 0.1 * rng.normal(size=16), "c": base.copy()}
    rows = {(r["a"], r["b"]): r for r in stats.pairwise_wilcoxon(samples)}
    ab = rows[("a", "b")]
    assert ab["better"] == "a" and ab["pvalue"] < 1e-3 and ab["pvalue_holm"] <= 3 * ab["pvalue"] + 1e-15
    assert rows[("a", "c")]["pvalue"] == 1.0 and rows[("a", "c")]["better"] is None


def test_bad_input_raises():
    with pytest.raises(ValueError, match="paired"):
        stats.wilcoxon_signed_rank([1, 2, 3], [1, 2])
    with pytest.raises(ValueError, match="zero"):
        stats.wilcoxon_signed_rank([1.0, 2.0], [1.0, 2.0])
    with pytest.raises(ValueError, match="non-finite"):
        stats.summarize([1.0, float("nan")])
    with pytest.raises(ValueError, match="empty"):
        stats.summarize([])
