"""The wave filter against its model's transfer functions, the ship's own response, and the sea's fit."""

import math
import pickle

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks import wave_filter as wf
from amsv_blocks.simulate import simulate
from amsv_blocks.vessel import vessel_block
from amsv_blocks.waves import fit_wave_filter, pierson_moskowitz_spectrum, pm_peak_frequency

P = wf.DEFAULT_PARAMS


def _model(p):
    """``A, B, C`` of the filter's model (module docstring), built independently of the block."""
    w0 = wf.peak_frequency(p["hs"], p["wf_omega0"])
    lam, m33, d33 = p["wf_lambda"], p["m33_nom"], p["d33_nom"]
    A = np.array(
        [
            [0.0, 1.0, 0.0, 0.0, 0.0],
            [-w0 * w0, -2.0 * lam * w0, 0.0, 0.0, 0.0],
            [0.0, 0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, -d33 / m33, 1.0 / m33],
            [0.0, 0.0, 0.0, 0.0, 0.0],
        ]
    )
    B = np.array([[0.0], [0.0], [0.0], [1.0 / m33], [0.0]])
    C = np.array([[0.0, 1.0, 1.0, 0.0, 0.0]])
    return w0, A, B, C


def _linearised(params=None):
    block = wf.wave_filter_block(params)
    # about a straight course at zero sideslip: the Munk term's slope in beta_hat stays apart
    return ct.linearize(block, np.zeros(5), [0.0, 0.0, 2.0, 0.0], copy_names=True)


def _analytic_heading(s, p):
    """``psi_hat / psi_m`` = P(s) (k3 s^2 + (k3 a + k4) s + k5 / m33) / (Q(s) (s + omega_c)^3)."""
    w0 = wf.peak_frequency(p["hs"], p["wf_omega0"])
    lam, zeta, wc, m33, d33 = p["wf_lambda"], p["wf_zeta"], p["wf_omega_c"], p["m33_nom"], p["d33_nom"]
    _k1, _k2, k3, k4, k5 = wf.observer_gains(w0, lam, zeta, wc, m33, d33)
    a = d33 / m33
    Ps = s * s + 2 * lam * w0 * s + w0 * w0
    Qs = s * s + 2 * zeta * w0 * s + w0 * w0
    return Ps * (k3 * s * s + (k3 * a + k4) * s + k5 / m33) / (Qs * (s + wc) ** 3)


def test_default_lambda_is_the_sea_fit_and_omega0_the_pm_peak():
    assert P["wf_lambda"] == pytest.approx(fit_wave_filter(P["hs"])[1], abs=5e-5)
    for hs in (1.0, 3.8, 7.0):
        assert wf.peak_frequency(hs, 0.0) == pytest.approx(pm_peak_frequency(hs), rel=1e-14)
    assert wf.peak_frequency(3.8, 0.5) == 0.5


def test_error_poles_are_the_notch_and_the_triple_low_frequency_pole():
    lin = _linearised()
    w0 = pm_peak_frequency(P["hs"])
    got = np.sort_complex(np.linalg.eigvals(lin.A))
    want = np.sort_complex(np.concatenate([np.roots([1, 2 * P["wf_zeta"] * w0, w0 * w0]), [-P["wf_omega_c"]] * 3]))
    # a triple root moves by eps^(1/3) under rounding: compare the polynomials instead
    np.testing.assert_allclose(np.poly(got).real, np.poly(want).real, rtol=1e-6, atol=1e-12)
    assert np.all(got.real < 0)


def test_heading_response_matches_the_model_transfer_function():
    lin = _linearised()
    w0 = pm_peak_frequency(P["hs"])
    omega = np.sort(np.concatenate([np.logspace(-3, 1, 60), [w0]]))  # frequency_response sorts
    fr = ct.frequency_response(lin[["psi_hat"], ["psi_m"]], omega)
    got = np.asarray(fr.complex).ravel()
    want = _analytic_heading(1j * omega, P)
    np.testing.assert_allclose(got, want, rtol=1e-6)
    # the same transfer from the model matrices: C_psi (sI - A + K C)^-1 K
    _w0, A, _B, C = _model(P)
    K = np.array(wf.observer_gains(w0, P["wf_lambda"], P["wf_zeta"], P["wf_omega_c"], P["m33_nom"], P["d33_nom"]))
    ss = ct.ss(A - np.outer(K, C), K[:, None], [[0, 0, 1, 0, 0]], 0)
    np.testing.assert_allclose(np.asarray(ct.frequency_response(ss, omega).complex).ravel(), want, rtol=1e-6)


def test_attenuation_at_the_peak_and_unity_pass_band():
    lin = _linearised()
    w0 = pm_peak_frequency(P["hs"])
    g = lambda w: abs(complex(np.asarray(ct.frequency_response(lin[["psi_hat"], ["psi_m"]], [w]).complex).ravel()[0]))
    # at omega0 the notch (depth lambda / zeta) times the low-frequency roll-off
    assert g(w0) == pytest.approx(abs(_analytic_heading(1j * w0, P)), rel=1e-6)
    assert 20 * math.log10(g(w0)) < -20.0
    # from the peak to 3 omega0 (where the PM spectrum holds most of its energy) under 12 %,
    # and 11 % of the wave heading's RMS passes, weighted by the spectrum itself
    assert max(g(w) for w in np.linspace(w0, 3 * w0, 60)) < 0.12
    w = np.linspace(0.01, 6 * w0, 3000)
    S = pierson_moskowitz_spectrum(w, P["hs"])
    H = np.abs(_analytic_heading(1j * w, P))
    assert math.sqrt(np.trapezoid(H**2 * S, w) / np.trapezoid(S, w)) < 0.12
    # DC: a constant heading passes unchanged
    assert g(1e-5) == pytest.approx(1.0, abs=1e-4)


def test_moment_to_heading_is_the_ships_own_response():
    # Exact model => the estimation error does not see tau_r: with the compass reading
    # the ship, psi_m = G tau_r, G = 1 / (s (m33 s + d33)), the estimate is G tau_r too:
    # H_psi_m(s) G(s) + H_tau_r(s) = G(s).
    lin = _linearised()
    omega = np.logspace(-3, 1, 40)
    fr = lambda inp: np.asarray(ct.frequency_response(lin[["psi_hat"], [inp]], omega).complex).ravel()
    s = 1j * omega
    G = 1.0 / (s * (P["m33_nom"] * s + P["d33_nom"]))
    np.testing.assert_allclose(fr("psi_m") * G + fr("tau_r"), G, rtol=1e-5)
    # ... and not trivially: with the compass held the filter's moment path differs from G
    assert np.max(np.abs(fr("tau_r") / G - 1.0)) > 0.5


def test_wave_free_noise_free_input_returns_the_ship_heading_and_rate():
    # The true vessel (nominal = true) under a slow yaw moment, a constant unknown
    # moment and a sway force: after the transient the filter returns psi and r.
    ship = vessel_block()
    filt = wf.wave_filter_block()
    loop = ct.interconnect(
        [ship, filt],
        connections=[
            ["wave_filter.psi_m", "vessel.psi"],
            ["wave_filter.U", "vessel.U"],
            ["wave_filter.beta_hat", "vessel.beta"],
        ],
        inplist=["vessel.tau_u", ["vessel.tau_r", "wave_filter.tau_r"], "vessel.tau_d[0]", "vessel.tau_d[1]", "vessel.tau_d[2]"],
        inputs=["tau_u", "tau_r", "d0", "d1", "d2"],
        outlist=["vessel.psi", "vessel.r", "wave_filter.psi_hat", "wave_filter.r_hat", "wave_filter.b_hat"],
        outputs=["psi", "r", "psi_hat", "r_hat", "b_hat"],
        check_unused=False,  # the pose and psi_w_hat are not read here
    )
    T = np.linspace(0.0, 400.0, 4001)
    d11 = ship.params["d11"]
    U = np.vstack(
        [
            np.full_like(T, d11 * 2.0),  # holds u = 2 m/s
            2.0e6 * np.sin(2 * math.pi * T / 120.0),  # a slow manoeuvre
            np.zeros_like(T),
            np.full_like(T, 3.0e4),  # sway drift: v and the Munk moment
            np.full_like(T, 1.5e5),  # unknown yaw moment: the bias state learns it
        ]
    )
    X0 = np.zeros(loop.nstates)
    X0[3] = 2.0  # vessel u: the filter's states follow the vessel's
    res = ct.input_output_response(loop, T, U, X0, solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-11})
    late = T > 250.0
    y = res.outputs
    assert np.max(np.abs(y[2][late] - y[0][late])) < 1e-5 * np.max(np.abs(y[0][late]))
    assert np.max(np.abs(y[3][late] - y[1][late])) < 1e-4 * np.max(np.abs(y[1][late]))
    assert y[4][-1] == pytest.approx(1.5e5, rel=1e-3)


def test_a_pure_wave_heading_is_removed_at_the_peak():
    # psi_m = A sin(omega0 t) with the ship still: psi_hat's amplitude is |H(j omega0)| A.
    filt = wf.wave_filter_block()
    w0 = pm_peak_frequency(P["hs"])
    T = np.linspace(0.0, 600.0, 12001)
    amp = math.radians(2.0)
    U = np.vstack([amp * np.sin(w0 * T), np.zeros_like(T), np.zeros_like(T), np.zeros_like(T)])
    # fixed-step RK4, input held over 0.05 s: amplitude error sinc(omega0 dt / 2) - 1 ~ 4e-5
    res = simulate(filt, T, U=U, X0=np.zeros(5))
    late = T > 300.0
    got = np.max(np.abs(res.outputs[0][late]))
    assert got == pytest.approx(abs(_analytic_heading(1j * w0, P)) * amp, rel=2e-3)


def test_compass_wrap_is_followed_the_short_way():
    filt = wf.wave_filter_block()
    x = np.array([0.0, 0.0, math.pi - 0.01, 0.0, 0.0])
    d_near = filt.dynamics(0.0, x, [-math.pi + 0.01, 0.0, 0.0, 0.0])
    d_same = filt.dynamics(0.0, x, [math.pi + 0.01, 0.0, 0.0, 0.0])
    np.testing.assert_allclose(d_near, d_same, rtol=1e-9, atol=1e-15)
    assert d_near[2] > 0.0


def test_parameters_are_read_at_simulation_time():
    filt = wf.wave_filter_block()
    x, u = np.array([0.0, 0.0, 0.0, 0.0, 0.0]), [0.1, 0.0, 0.0, 0.0]
    faster = dict(filt.params, wf_omega_c=0.3)
    assert not np.allclose(filt.dynamics(0.0, x, u), filt.dynamics(0.0, x, u, params=faster))
    rebuilt = wf.wave_filter_block({"wf_omega_c": 0.3})
    np.testing.assert_allclose(filt.dynamics(0.0, x, u, params=faster), rebuilt.dynamics(0.0, x, u))
    assert pickle.loads(pickle.dumps(filt)).dynamics(0.0, x, u) == pytest.approx(filt.dynamics(0.0, x, u))


@settings(max_examples=40, deadline=None)
@given(
    hs=st.floats(0.5, 10.0),
    lam=st.floats(0.02, 0.9),
    zeta_extra=st.floats(0.05, 2.0),
    wc=st.floats(0.01, 1.0),
    m33=st.floats(1e8, 1e11),
    a=st.floats(1e-3, 1.0),
)
def test_poles_placed_for_any_valid_parameters(hs, lam, zeta_extra, wc, m33, a):
    p = dict(P, hs=hs, wf_lambda=lam, wf_zeta=lam + zeta_extra, wf_omega_c=wc, m33_nom=m33, d33_nom=a * m33)
    w0, A, _B, C = _model(p)
    K = np.array(wf.observer_gains(w0, lam, lam + zeta_extra, wc, m33, a * m33))
    got = np.poly(np.linalg.eigvals(A - np.outer(K, C))).real
    want = np.polymul([1, 2 * (lam + zeta_extra) * w0, w0 * w0], np.poly([-wc] * 3))
    np.testing.assert_allclose(got, want, rtol=1e-6, atol=1e-9 * max(1.0, np.max(np.abs(want))))


@pytest.mark.parametrize(
    "key, value",
    [
        ("hs", 0.0),
        ("wf_omega0", -1.0),
        ("wf_lambda", 1.0),
        ("wf_lambda", 0.0),
        ("wf_zeta", 0.2),
        ("wf_omega_c", 0.0),
        ("m33_nom", 0.0),
        ("d33_nom", -1.0),
        ("wf_omega_c", float("nan")),
    ],
)
def test_bad_parameters_raise_naming_them(key, value):
    with pytest.raises(ValueError, match=key):
        wf.wave_filter_block({key: value})


def test_unknown_key_is_rejected():
    with pytest.raises(ValueError, match="unknown"):
        wf.wave_filter_block({"omega0": 1.0})


def test_update_compiles_and_agrees_with_python():
    numba = pytest.importorskip("numba")
    from amsv_blocks._factory import param_keys

    args = [P[k] for k in param_keys(wf.wave_filter_update)]
    x, u = np.array([0.01, 0.02, 0.3, 0.01, 1e5]), np.array([0.35, 1e6, 3.0, 0.05])
    np.testing.assert_allclose(numba.njit(wf.wave_filter_update)(0.0, x, u, *args), wf.wave_filter_update(0.0, x, u, *args), rtol=1e-13)


def test_feedback_through_the_filter_keeps_the_separation_of_poles():
    # A PD heading law on the filter's estimates: the closed loop's poles are the law's
    # (m33 s^2 + (d33 + Kd) s + Kp) and the filter's own, placed ones (separation principle).
    m33, d33, kp, kd = P["m33_nom"], P["d33_nom"], 2.0e9, 6.0e9
    ship = ct.ss([[0.0, 1.0], [0.0, -d33 / m33]], [[0.0], [1.0 / m33]], np.eye(2), 0.0,
                 inputs=["tau_r"], outputs=["psi", "r"], name="ship")
    law = ct.ss(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)), [[-kp, -kd]],
                inputs=["psi_hat", "r_hat"], outputs=["tau_r"], name="law")
    loop = ct.interconnect(
        [ship, law, wf.wave_filter_block()],
        connections=[
            ["ship.tau_r", "law.tau_r"],
            ["wave_filter.tau_r", "law.tau_r"],
            ["wave_filter.psi_m", "ship.psi"],
            ["law.psi_hat", "wave_filter.psi_hat"],
            ["law.r_hat", "wave_filter.r_hat"],
        ],
        inplist=["wave_filter.U", "wave_filter.beta_hat"],
        inputs=["U", "beta_hat"],
        outlist=["ship.psi"],
        outputs=["psi"],
        check_unused=False,  # ship.r, psi_w_hat and b_hat are not read
    )
    lin = ct.linearize(loop, np.zeros(loop.nstates), [0.0, 0.0])
    eigs = np.linalg.eigvals(lin.A)
    assert np.all(eigs.real < 0)
    w0 = pm_peak_frequency(P["hs"])
    want = np.polymul(
        np.polymul([m33, d33 + kd, kp], [1, 2 * P["wf_zeta"] * w0, w0 * w0]), np.poly([-P["wf_omega_c"]] * 3)
    )
    np.testing.assert_allclose(np.poly(eigs).real, want / m33, rtol=1e-6, atol=1e-12)
