"""The cross-track wave filter against its model's transfer function and the kinematics (4)."""

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from amsv_blocks import track_wave_filter as twf
from amsv_blocks.simulate import simulate
from amsv_blocks.waves import pm_peak_frequency

P = twf.DEFAULT_PARAMS
U0 = 3.0


def _lin(params=None):
    block = twf.track_wave_filter_block(params)
    # straight path, on course: g = U cos(N) = U
    return ct.linearize(block, np.zeros(4), [0.0, 0.0, U0, 0.0, 0.0, 0.0], copy_names=True)


def _analytic(s, p=P, g=U0):
    """``ye_lf / y_e = P(s) (k3 s + g k4) / (Q(s) (s + omega_y)^2)``."""
    w0 = pm_peak_frequency(p["hs"]) if p["wf_omega0"] <= 0 else p["wf_omega0"]
    lam, zeta, wy = p["wf_lambda"], p["wf_zeta"], p["twf_omega_y"]
    _k1, _k2, k3, k4 = twf.track_gains(w0, lam, zeta, wy, g)
    Ps = s * s + 2 * lam * w0 * s + w0 * w0
    Qs = s * s + 2 * zeta * w0 * s + w0 * w0
    return Ps * (k3 * s + g * k4) / (Qs * (s + wy) ** 2)


def test_poles_and_transfer_function():
    lin = _lin()
    w0 = pm_peak_frequency(P["hs"])
    want = np.polymul([1, 2 * P["wf_zeta"] * w0, w0 * w0], np.poly([-P["twf_omega_y"]] * 2))
    np.testing.assert_allclose(np.poly(np.linalg.eigvals(lin.A)).real, want, rtol=1e-6, atol=1e-12)
    omega = np.logspace(-3, 1, 50)
    got = np.asarray(ct.frequency_response(lin[["ye_lf"], ["y_e"]], omega).complex).ravel()
    np.testing.assert_allclose(got, _analytic(1j * omega), rtol=1e-6)
    assert abs(_analytic(1j * w0)) < 0.3  # the notch at the sea's peak (0.27 with the defaults)
    assert abs(_analytic(1e-6j)) == pytest.approx(1.0, abs=1e-5)


def test_wave_free_input_returns_the_cross_track_error_and_the_crab_angle():
    # y_e' = U sin(psi) + U cos(psi) c on a straight path (gamma_p = 0), psi slowly varying.
    c = 0.05
    psi = lambda t: 0.1 * math.sin(0.05 * t)
    T = np.linspace(0.0, 400.0, 40001)  # the input is held over each 0.01 s step
    sol = solve_ivp(lambda t, y: [U0 * math.sin(psi(t)) + U0 * math.cos(psi(t)) * c], (0, T[-1]), [2.0],
                    t_eval=T, rtol=1e-11, atol=1e-12)
    ye = sol.y[0]
    U = np.vstack([ye, np.zeros_like(T), np.full_like(T, U0), [psi(t) for t in T], np.zeros_like(T), np.zeros_like(T)])
    res = simulate(twf.track_wave_filter_block(), T, U=U, X0=np.zeros(4))
    late = T > 250.0
    assert np.max(np.abs(res.outputs[0][late] - ye[late])) < 1e-3 * np.max(np.abs(ye))
    assert res.outputs[2][-1] == pytest.approx(c, rel=1e-3)


@settings(max_examples=30, deadline=None)
@given(
    hs=st.floats(0.5, 10.0),
    lam=st.floats(0.02, 0.9),
    extra=st.floats(0.05, 2.0),
    wy=st.floats(0.01, 2.0),
    g=st.floats(0.2, 10.0),
)
def test_poles_placed_for_any_valid_parameters(hs, lam, extra, wy, g):
    w0 = pm_peak_frequency(hs)
    A = np.array([[0, 1, 0, 0], [-w0 * w0, -2 * lam * w0, 0, 0], [0, 0, 0, g], [0, 0, 0, 0.0]])
    C = np.array([[0, 1, 1, 0.0]])
    K = np.array(twf.track_gains(w0, lam, lam + extra, wy, g))
    want = np.polymul([1, 2 * (lam + extra) * w0, w0 * w0], np.poly([-wy] * 2))
    np.testing.assert_allclose(np.poly(np.linalg.eigvals(A - np.outer(K, C))).real, want, rtol=1e-6,
                               atol=1e-9 * max(1.0, np.max(np.abs(want))))


def test_gain_stays_finite_at_rest():
    block = twf.track_wave_filter_block()
    d = block.dynamics(0.0, np.zeros(4), [1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    assert np.all(np.isfinite(d))


@pytest.mark.parametrize("key, value", [("hs", -1.0), ("wf_lambda", 1.5), ("wf_zeta", 0.1), ("twf_omega_y", 0.0), ("twf_u_min", 0.0)])
def test_bad_parameters_raise_naming_them(key, value):
    with pytest.raises(ValueError, match=key):
        twf.track_wave_filter_block({key: value})


def test_update_compiles_and_agrees_with_python():
    numba = pytest.importorskip("numba")
    from amsv_blocks._factory import param_keys

    args = [P[k] for k in param_keys(twf.track_filter_update)]
    x, u = np.array([0.1, 0.2, 1.0, 0.03]), np.array([1.3, 2.0, 3.0, 0.1, 0.05, 0.001])
    np.testing.assert_allclose(numba.njit(twf.track_filter_update)(0.0, x, u, *args), twf.track_filter_update(0.0, x, u, *args), rtol=1e-13)
