"""The segment module's quadrature rule and polynomial helper against exact integrals and numpy."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks.planning.segment import gauss_legendre_01, horner


@settings(max_examples=40, deadline=None)
@given(n=st.integers(1, 12), data=st.data())
def test_gauss_legendre_01_integrates_degree_2n_minus_1_exactly(n, data):
    coeffs = data.draw(st.lists(st.floats(-10.0, 10.0), min_size=2 * n, max_size=2 * n))
    t, w = gauss_legendre_01(n)
    assert np.all((t > 0.0) & (t < 1.0)) and w.sum() == pytest.approx(1.0, abs=1e-14)
    exact = sum(c / (k + 1) for k, c in enumerate(coeffs))  # int_0^1 sum c_k t^k dt
    assert float(w @ np.polynomial.polynomial.polyval(t, coeffs)) == pytest.approx(exact, abs=1e-11)
    assert gauss_legendre_01(n)[0] is t  # cached


@settings(max_examples=40, deadline=None)
@given(coeffs=st.lists(st.floats(-1e3, 1e3), min_size=1, max_size=8), s=st.floats(-5.0, 5.0))
def test_horner_equals_numpy_polyval(coeffs, s):
    assert horner(coeffs, s) == pytest.approx(np.polynomial.polynomial.polyval(s, coeffs), rel=1e-9, abs=1e-6)
    arr = np.linspace(-2.0, 2.0, 7)
    np.testing.assert_allclose(horner(coeffs, arr), np.polynomial.polynomial.polyval(arr, coeffs), rtol=1e-9, atol=1e-6)
