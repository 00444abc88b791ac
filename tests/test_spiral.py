"""Spiral boundary-value solver (Section 3.1, (8)-(9))."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad, solve_ivp
from scipy.optimize import minimize

from amsv_blocks.planning import Segment, SpiralError, solve_spiral, straight_segment

CASES = [
    ([0.0, 0.0, 0.0, 0.0], [245.0, 367.0, 0.98, 0.0]),  # Algorithm 1 S-spiral
    ([0.0, 0.0, 0.0, 0.0], [100.0, 50.0, math.pi / 2, 0.01]),  # end on a curve
    ([0.0, 0.0, 1.0, 0.002], [500.0, 30.0, -0.5, -0.001]),  # both ends curved
    ([10.0, -5.0, 0.0, 0.0], [10.0, 195.0, math.pi, 0.0]),  # half turn
    ([0.0, 0.0, -2.9, 0.0], [-300.0, -40.0, 3.0, 0.0]),  # across the +-pi cut
]


def integrate_ode(seg: Segment, s_end=None):
    """Independent check: integrate x' = cos theta, y' = sin theta, theta' = kappa(s)."""
    s_end = seg.length if s_end is None else s_end

    def rhs(s, z):
        return [math.cos(z[2]), math.sin(z[2]), seg.kappa(s)]

    sol = solve_ivp(rhs, (0.0, s_end), [seg.x0, seg.y0, seg.theta0], method="DOP853", rtol=1e-12, atol=1e-10)
    return sol.y[:, -1]


@pytest.mark.parametrize("start,end", CASES)
def test_cubic_hits_end_state(start, end):
    seg = solve_spiral(start, end)
    x, y, th = integrate_ode(seg)
    assert math.hypot(x - end[0], y - end[1]) < 1e-6
    assert abs(math.remainder(th - end[2], 2 * math.pi)) < 1e-8
    assert abs(seg.kappa(seg.length) - end[3]) < 1e-10
    assert abs(seg.kappa(0.0) - start[3]) < 1e-14
    # The segment's own quadrature agrees with the ODE too.
    ex, ey = seg.xy(seg.length)
    assert math.hypot(ex - x, ey - y) < 1e-6


def generic_slsqp(start, end, order, z0):
    """Minimise J over raw (a_1..a_n, s_f) with SLSQP, quadrature constraints, finite differences.

    Variables scaled by powers of the chord (z_i = a_i chord^(i+1), z_n = s_f / chord)
    so SLSQP sees O(1) numbers. Returns (z, J).
    """
    chord = math.hypot(end[0] - start[0], end[1] - start[1])
    dth = math.remainder(end[2] - start[2], 2 * math.pi)

    def unpack(z):
        return [start[3]] + [z[i] / chord ** (i + 2) for i in range(order)], z[order] * chord

    def theta(a, s):
        return start[2] + sum(ai * s ** (i + 1) / (i + 1) for i, ai in enumerate(a))

    def cons(z):
        a, sf = unpack(z)
        x = quad(lambda s: math.cos(theta(a, s)), 0, sf, epsabs=1e-11, epsrel=1e-12)[0]
        y = quad(lambda s: math.sin(theta(a, s)), 0, sf, epsabs=1e-11, epsrel=1e-12)[0]
        kf = sum(ai * sf**i for i, ai in enumerate(a))
        return [(x - (end[0] - start[0])) / chord, (y - (end[1] - start[1])) / chord,
                theta(a, sf) - start[2] - dth, (kf - end[3]) * chord]

    def cost(z):
        a, sf = unpack(z)
        return chord * quad(lambda s: 0.5 * sum(ai * s**i for i, ai in enumerate(a)) ** 2, 0, sf)[0]

    res = minimize(cost, z0, method="SLSQP", constraints=[{"type": "eq", "fun": cons}],
                   options={"ftol": 1e-14, "maxiter": 500})
    assert res.success, res.message
    return res.x, res.fun / chord


def scaled(seg, order):
    chord = math.hypot(*(seg.end_state()[:2] - seg.start_state()[:2]))
    a = list(seg.a[1:]) + [0.0] * (order + 1 - len(seg.a))
    return np.array([ai * chord ** (i + 2) for i, ai in enumerate(a)] + [seg.length / chord])


@pytest.mark.parametrize("start,end", CASES[:3])
def test_cubic_equals_generic_optimiser(start, end):
    """Newton on the reduced system vs scipy SLSQP on the raw (a1, a2, a3, sf) problem."""
    seg = solve_spiral(start, end)
    z_mine = scaled(seg, 3)
    z, _ = generic_slsqp(start, end, 3, z_mine * 1.05 + 0.01)  # perturbed start; the solution is isolated
    np.testing.assert_allclose(z, z_mine, rtol=1e-4, atol=1e-5)


@pytest.mark.parametrize("start,end", CASES[:4])
def test_higher_order_cost_not_above_cubic(start, end):
    j3 = solve_spiral(start, end, order=3).cost()
    for order in (4, 5):
        seg = solve_spiral(start, end, order=order)
        assert seg.order == order
        assert seg.cost() <= j3 * (1 + 1e-12)
        x, y, th = integrate_ode(seg)
        assert math.hypot(x - end[0], y - end[1]) < 1e-6
        assert abs(math.remainder(th - end[2], 2 * math.pi)) < 1e-8
        assert abs(seg.kappa(seg.length) - end[3]) < 1e-10


def test_quartic_strictly_better_and_optimal():
    """With asymmetric ends the extra freedom is used, and a generic optimiser does not beat it."""
    start, end = CASES[2]
    seg3 = solve_spiral(start, end, order=3)
    seg4 = solve_spiral(start, end, order=4)
    assert seg4.cost() < 0.99 * seg3.cost()
    _, j_generic = generic_slsqp(start, end, 4, scaled(seg3, 4))
    assert seg4.cost() <= j_generic * (1 + 1e-5)


def test_second_derivatives_match_finite_differences():
    """The exact gradients and Hessians behind the KKT Newton of order > 3."""
    from amsv_blocks.planning.spiral import _Problem

    prob = _Problem([0, 0, 1.0, 0.002], [500, 30, -0.5, -0.001], -1.5, 5, 32)
    z = np.array([0.3, -0.2, 0.1, 550.0])
    J, gJ, HJ, F, A, Hx, Hy = prob.second_order(z)
    eps = np.array([1e-6, 1e-6, 1e-6, 1e-4])
    for a in range(4):
        e = np.zeros(4)
        e[a] = eps[a]
        Jp, gp, _, Fp, Ap, _, _ = prob.second_order(z + e)
        Jm, gm, _, Fm, Am, _, _ = prob.second_order(z - e)
        assert (Jp - Jm) / (2 * eps[a]) == pytest.approx(gJ[a], rel=1e-6, abs=1e-12)
        np.testing.assert_allclose((gp - gm) / (2 * eps[a]), HJ[:, a], rtol=1e-5, atol=1e-9 * np.abs(HJ).max())
        np.testing.assert_allclose((Fp - Fm) / (2 * eps[a]), A[:, a], rtol=1e-6, atol=1e-8 * np.abs(A).max())
        np.testing.assert_allclose((Ap[0] - Am[0]) / (2 * eps[a]), Hx[:, a], rtol=1e-5, atol=1e-7 * np.abs(Hx).max())
        np.testing.assert_allclose((Ap[1] - Am[1]) / (2 * eps[a]), Hy[:, a], rtol=1e-5, atol=1e-7 * np.abs(Hy).max())
    # The first-order parts equal the Newton solver's own.
    _, A_newton = prob.residual(z[:-1], z[-1], jac=True)
    np.testing.assert_allclose(A, A_newton, rtol=1e-14, atol=1e-12)


def test_straight_case_is_exact():
    seg = solve_spiral([0, 0, 0.3, 0], [100 * math.cos(0.3), 100 * math.sin(0.3), 0.3, 0])
    assert seg.length == pytest.approx(100.0, abs=1e-9)
    assert max(abs(a) for a in seg.a) < 1e-12
    assert seg.cost() < 1e-20


def test_cost_closed_form_matches_quadrature():
    seg = solve_spiral(*CASES[2])
    j = quad(lambda s: 0.5 * seg.kappa(s) ** 2, 0, seg.length, epsrel=1e-12)[0]
    assert seg.cost() == pytest.approx(j, rel=1e-10)


def test_segment_helpers():
    seg = solve_spiral(*CASES[1])
    s = np.linspace(0, seg.length, 7)
    h = 1e-4
    np.testing.assert_allclose(seg.dkappa(s[1:-1]), (seg.kappa(s[1:-1] + h) - seg.kappa(s[1:-1] - h)) / (2 * h),
                               rtol=1e-6, atol=1e-12)
    sub = seg.shifted(20.0, 80.0, *seg.xy(20.0))
    np.testing.assert_allclose(sub.kappa(np.array([0.0, 30.0, 60.0])), seg.kappa(np.array([20.0, 50.0, 80.0])),
                               rtol=1e-10, atol=1e-14)
    assert sub.theta(60.0) == pytest.approx(seg.theta(80.0), abs=1e-12)
    line = straight_segment(1.0, 2.0, 0.5, 10.0)
    np.testing.assert_allclose(line.end_state(), [1 + 10 * math.cos(0.5), 2 + 10 * math.sin(0.5), 0.5, 0.0])


def test_failure_names_the_states():
    # Straight backwards with the same heading needs a loop: rejected, never a silent bad path.
    with pytest.raises(SpiralError, match=r"spiral from \[0, 0, 0, 0\] to \[-100, 0, 0, 0\]"):
        solve_spiral([0, 0, 0, 0], [-100, 0, 0, 0])
    with pytest.raises(SpiralError, match="coincide"):
        solve_spiral([5, 5, 0, 0], [5, 5, 1, 0])
    with pytest.raises(ValueError, match="leg 7"):
        solve_spiral([0, 0, 0, 0], [-100, 0, 0, 0], label="leg 7")


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"start": [0, 0, math.nan, 0], "end": [1, 1, 0, 0]}, "start must be finite"),
        ({"start": [0, 0, 0, 0], "end": [1, math.inf, 0, 0]}, "end must be finite"),
        ({"start": [0, 0], "end": [1, 1, 0, 0]}, "start must be"),
        ({"start": [0, 0, 0, 0], "end": [1, 1, 0, 0], "order": 2}, "order"),
        ({"start": [0, 0, 0, 0], "end": [1, 1, 0, 0], "order": 3.5}, "order"),
    ],
)
def test_bad_input(kwargs, match):
    with pytest.raises(ValueError, match=match):
        solve_spiral(**kwargs)


@settings(max_examples=50, deadline=None)
@given(
    chord=st.floats(5.0, 3000.0),
    phi=st.floats(-math.pi, math.pi),
    rel0=st.floats(-1.2, 1.2),
    rel1=st.floats(-1.2, 1.2),
    k0=st.floats(-1.0, 1.0),
    k1=st.floats(-1.0, 1.0),
    order=st.sampled_from([3, 3, 4, 5]),
)
def test_random_problems_converge_or_raise(chord, phi, rel0, rel1, k0, k1, order):
    """Headings within ~70 deg of the chord, end curvatures up to 1/chord."""
    start = [0.0, 0.0, phi + rel0, k0 / chord]
    end = [chord * math.cos(phi), chord * math.sin(phi), phi + rel1, k1 / chord]
    try:
        seg = solve_spiral(start, end, order=order)
    except SpiralError as exc:
        assert "spiral from" in str(exc)
        return
    if order > 3:
        assert seg.cost() <= solve_spiral(start, end).cost() * (1 + 1e-12)
    state = seg.end_state()
    assert np.all(np.isfinite(state))
    assert math.hypot(state[0] - end[0], state[1] - end[1]) < 1e-6
    assert abs(math.remainder(state[2] - end[2], 2 * math.pi)) < 1e-8
    assert abs(state[3] - end[3]) < 1e-10
    assert 0 < seg.length < 5 * chord
