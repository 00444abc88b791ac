"""Stability checks of the ESO (Theorem 1) and the convergence-time formulas."""

import math

import numpy as np
import pytest
from scipy.linalg import solve_continuous_lyapunov

from amsv_blocks.analysis import common_lyapunov as cl
from amsv_blocks.analysis import error_dynamics as ed
from amsv_blocks.analysis import stability as st
from amsv_blocks.analysis.error_dynamics import block_gains
from amsv_blocks.utils import sig

PAPER = dict(lambda1=20.0, lambda2=400.0, rho1=0.9)


def test_a0_hurwitz_matches_characteristic_polynomial():
    # s^2 + rho1 mu1 lambda1 s + rho1 mu1 mu2 lambda2: Hurwitz iff both coefficients > 0.
    for mu1, mu2 in [(0.7, 3.0), (4.0, 2.2), (1.0, 0.01)]:
        A0 = st.eso_A0(20.0, 400.0, 0.9, mu1, mu2)
        ev = np.sort_complex(np.linalg.eigvals(A0))
        ref = np.sort_complex(np.roots([1.0, 0.9 * mu1 * 20.0, 0.9 * mu1 * mu2 * 400.0]))
        np.testing.assert_allclose(ev, ref, rtol=1e-12)
    ok = st.a0_hurwitz_check(20.0, 400.0, 0.9, (0.7, 4.0), (2.0, 3.1), n=9)
    assert ok["hurwitz"] and ok["max_real_eig"] < 0
    # Ship heading backwards along the path (mu2 < 0): no longer Hurwitz.
    assert not st.a0_hurwitz_check(20.0, 400.0, 0.9, (0.7, 4.0), (-0.5, 3.1), n=9)["hurwitz"]
    # Negative lambda1: trace > 0.
    assert not st.a0_hurwitz_check(-1.0, 400.0, 0.9, (0.7, 4.0), (2.0, 3.1), n=5)["hurwitz"]


def test_lyap_18_residual_and_independent_solver():
    A0 = st.eso_A0(20.0, 400.0, 0.9, 1 / 0.9, 3.0)
    Pd = np.diag([1.0, 2.0])
    res = st.solve_lyapunov_18(A0, Pd)
    assert res["residual"] < 1e-12 and res["positive_definite"]
    # scipy solves A X + X A^H = Q: (18) is A = A0^T, Q = -Pd.
    np.testing.assert_allclose(res["E0"], solve_continuous_lyapunov(A0.T, -Pd), rtol=1e-10)


def test_cqlf_test_agrees_with_numerical_search():
    l1, l2, r = PAPER.values()
    ratio = cl.max_mu1_ratio(l1, l2, r, 3.0)
    assert 2.0 < ratio < 20.0
    inside = [st.eso_A0(l1, l2, r, m, 3.0) for m in (1.0, 0.8 * ratio)]
    outside = [st.eso_A0(l1, l2, r, m, 3.0) for m in (1.0, 1.5 * ratio)]
    assert cl.cqlf_exists(*inside) and not cl.cqlf_exists(*outside)
    E, worst = cl.find_common_lyapunov(inside, n_starts=6)
    assert worst < 0 and np.all(np.linalg.eigvalsh(E) > 0)
    _E, worst_out = cl.find_common_lyapunov(outside, n_starts=6)
    assert worst_out > 0


def test_bound_27_is_an_upper_bound_of_the_simulated_error():
    b = st.finite_time_bound_27(20.0, 400.0, 0.9, 2.5, 0.0, 5.0, math.radians(2.0))
    assert b["lyap_residual"] < 1e-12
    assert b["e1_star"] == pytest.approx(0.9**10)
    t, e1, e2 = st.simulate_eso_error(20.0, 400.0, 0.9, 2.5, 5.0, math.radians(2.0), t_final=1.0, dt=2e-4)
    th = np.hypot(sig(e1, 0.9), e2)
    t1_meas = t[np.argmax(th < b["theta_star"])]
    assert 0 < t1_meas <= b["t1_bound"]


def test_convergence_time_formulas_against_integration():
    # TSM reaching time on s_psi = 0: psi' = -a psi - b psi^(7/9).
    a, b = 5.0, 0.5
    psi, t, dt = math.radians(10.0), 0.0, 1e-5
    while psi > 0.0 and t < 10.0:  # finite time: it crosses 0
        psi -= dt * (a * psi + b * sig(psi, 7 / 9))
        t += dt
    assert t == pytest.approx(ed.tsm_reaching_time(math.radians(10.0), a, b, 7, 9), rel=2e-3)
    # Surge: u' = -k2 sig^rho5(u).
    u, t = 0.5, 0.0
    while u > 0.0 and t < 10.0:
        u -= dt * 20.0 * sig(u, 0.9)
        t += dt
    assert t == pytest.approx(ed.surge_convergence_time(0.5, 20.0, 0.9), rel=2e-3)


def test_error_dynamics_eigenvalues_stable_and_eso_matches_a0():
    eig = ed.error_dynamics_eigenvalues(block_gains(), speed=3.0)
    for name, ev in eig.items():
        assert all(z.real < 0 for z in ev), name
    ref = np.linalg.eigvals(st.eso_A0(20.0, 400.0, 0.9, 1.0, 3.0))
    np.testing.assert_allclose(np.sort_complex(eig["eso"]), np.sort_complex(ref))
    # Gains come from the caller: a doubled k2 doubles the surge pole, a new omega_f moves the filter's.
    g = block_gains({"k2": 40.0, "omega_f": 2.0, "zeta_f": 1.0})
    eig2 = ed.error_dynamics_eigenvalues(g, speed=3.0)
    assert eig2["surge"][0] == pytest.approx(2 * eig["surge"][0])
    np.testing.assert_allclose(eig2["command_filter"], [-2.0, -2.0], atol=1e-6)


def test_mu_range_rejects_all_zero_errors():
    with pytest.raises(ValueError, match="e1_abs"):
        st.mu_range(0.9, [0.0, 0.0], [3.0], [0.0])


def test_decrease_profile_of_a_decaying_and_a_noisy_function():
    from amsv_blocks.analysis.lyapunov import decrease_profile

    t = np.linspace(0.0, 10.0, 2001)
    rng = np.random.default_rng(0)
    L = np.exp(-t) + 1e-4 * (1.0 + rng.random(t.size))  # decays onto a noise floor near 1e-4
    prof = decrease_profile(t, L)
    assert prof["bins"]["1e-1"]["share"] == 1.0
    assert prof["level"] <= 1e-2  # decreases reliably above the floor
    assert prof["bins"]["1e-4"]["share"] < 0.9  # not inside it


def test_cqlf_ratio_depends_on_kappa_only():
    r = [cl.max_mu1_ratio(l1, l2, 0.9, m2) for l1, l2, m2 in ((20, 400, 3.0), (40, 1600, 3.0), (10, 200, 1.5))]
    assert r[0] == pytest.approx(r[1], rel=1e-9) and r[0] == pytest.approx(r[2], rel=1e-9)
    k = cl.cqlf_kappa_threshold(0.9, 400.0, 3.0)
    assert cl.cqlf_kappa_threshold(0.9, 100.0, 3.0) == pytest.approx(k, rel=1e-6)  # kappa only
    assert math.isinf(cl.max_mu1_ratio(math.sqrt(1.01 * k * 1200.0), 400.0, 0.9, 3.0))
    assert math.isfinite(cl.max_mu1_ratio(math.sqrt(0.9 * k * 1200.0), 400.0, 0.9, 3.0))
