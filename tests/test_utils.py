"""The shared helpers against independent references: sig, the angle wrap, the checks."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.utils import check_finite, check_in_interval, check_limit, check_positive, sig, sig_s, wrap_angle, wrap_s

finite = st.floats(-1e6, 1e6, allow_nan=False)


@settings(max_examples=200, deadline=None)
@given(x=finite, a=st.floats(0.0, 2.0))
def test_sig_is_the_signed_power(x, a):
    expected = 0.0 if x == 0.0 else math.copysign(abs(x) ** a, x)
    assert sig_s(x, a, 0.0) == expected
    assert sig(np.array([x]), a)[0] == pytest.approx(expected, rel=1e-15, abs=0.0)


@settings(max_examples=200, deadline=None)
@given(x=st.floats(-100.0, 100.0), a=st.floats(0.0, 1.0), w=st.floats(1e-3, 1.0))
def test_smoothed_sig_is_odd_bounded_by_the_exact_one_and_converges(x, a, w):
    s = sig_s(x, a, w)
    assert sig_s(-x, a, w) == -s  # odd
    assert abs(s) <= abs(sig_s(x, a, 0.0)) + 1e-12  # (x^2 + w^2)^((a-1)/2) <= |x|^(a-1) for a <= 1
    if abs(x) > 1e3 * w:  # far from the kink it is the exact term
        assert s == pytest.approx(sig_s(x, a, 0.0), rel=1e-5)


def test_smoothed_sig_slope_at_zero_is_w_to_a_minus_one():
    w, a, h = 0.05, 0.45, 1e-9
    assert (sig_s(h, a, w) - sig_s(-h, a, w)) / (2 * h) == pytest.approx(w ** (a - 1.0), rel=1e-6)


@settings(max_examples=300, deadline=None)
@given(angle=st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_equals_the_ieee_remainder_in_the_half_open_interval(angle):
    w = wrap_s(angle)
    assert -math.pi < w <= math.pi
    ref = math.remainder(angle, 2.0 * math.pi)  # an independent formulation
    ref = math.pi if ref == -math.pi else ref
    assert w == pytest.approx(ref, abs=1e-11) or abs(abs(w) - math.pi) < 1e-11
    assert wrap_angle(np.array([angle]))[0] == pytest.approx(w, abs=1e-11) or abs(abs(w) - math.pi) < 1e-11


def test_wrap_keeps_small_angles_exactly_and_maps_minus_pi_to_pi():
    for a in (0.0, 1e-3, -2.5, math.pi):
        assert wrap_s(a) == a
    assert wrap_s(-math.pi) == math.pi
    assert wrap_angle(3 * math.pi) == pytest.approx(math.pi)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "x", None])
def test_checks_name_the_parameter(bad):
    with pytest.raises(ValueError, match="'k4'"):
        check_finite("k4", bad)
    with pytest.raises(ValueError, match="'k4'"):
        check_positive("k4", bad)


def test_check_bounds():
    assert check_positive("a", 0.0, allow_zero=True) == 0.0
    with pytest.raises(ValueError, match="> 0"):
        check_positive("a", 0.0)
    with pytest.raises(ValueError, match=r"\(0.5, 1.0\)"):
        check_in_interval("rho1", 1.0, 0.5, 1.0)
    assert check_limit("tau_r_max", math.inf) == math.inf
    with pytest.raises(ValueError, match="inf = no limit"):
        check_limit("tau_r_max", -1.0)


@pytest.mark.parametrize("bad", ["1", b"1", True])
def test_strings_and_booleans_are_not_numbers(bad):
    with pytest.raises(ValueError, match="'gamma_alos'.*must be a real number"):
        check_positive("gamma_alos", bad)
