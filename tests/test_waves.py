"""Tests of the wave block against independent references.

References used: the definition ``H_1/3 = 4 sqrt(m0)`` and Fossen's peak
``0.4 sqrt(g / H_1/3)``; numerical quadrature and argmax on fine grids; the
exact discretisation of the linear filter (scipy.signal.cont2discrete) as a
second simulator; Welch's PSD estimate; the closed-form variance of a
second-order filter driven by white noise; a brute-force scan of the
least-squares cost.
"""

from __future__ import annotations

import math

import control as ct
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal
from scipy.linalg import expm

from amsv_blocks import waves
from amsv_blocks.simulate import simulate
from amsv_blocks.waves import (
    DEFAULT_PARAMS,
    fit_wave_filter,
    pierson_moskowitz_spectrum,
    pm_peak_frequency,
    pm_spectral_moment0,
    wave_block,
    wave_filter_response,
    white_noise,
)

G = 9.81
SETTINGS = settings(max_examples=30, deadline=None)


def simulate_filter(omega0, lam, K_w, w, dt, method="zoh"):
    """Exact discretisation of ``K_w s / (s^2 + 2 lam omega0 s + omega0^2)``.

    ``zoh``: input held over each step (a fixed-step simulator's convention);
    ``foh``: input linearly interpolated (``input_output_response``'s).
    """
    num, den = [K_w, 0.0], [1.0, 2.0 * lam * omega0, omega0**2]
    bd, ad, _ = signal.cont2discrete((num, den), dt, method=method)
    return signal.lfilter(np.ravel(bd), ad, w)


# --------------------------------------------------------------------------
# Spectrum
# --------------------------------------------------------------------------


@pytest.mark.parametrize("hs", [0.5, 2.0, 3.8, 9.0])
def test_spectrum_integrates_to_hs_squared_over_16(hs):
    omega0 = 0.4 * math.sqrt(G / hs)
    # S vanishes faster than any power below ~0.4 omega0; the omega^-5 tail
    # beyond 60 omega0 holds < 1e-7 of m0.
    w = np.linspace(0.0, 60.0 * omega0, 400_001)
    m0 = np.trapezoid(pierson_moskowitz_spectrum(w, hs), w)
    assert m0 == pytest.approx(hs**2 / 16.0, rel=0.01)
    # and the closed form agrees with the quadrature
    assert pm_spectral_moment0(hs) == pytest.approx(m0, rel=1e-5)


@pytest.mark.parametrize("hs", [0.5, 2.0, 3.8, 9.0])
def test_peak_frequency(hs):
    w = np.linspace(1e-3, 5.0, 2_000_001)
    w_peak = w[np.argmax(pierson_moskowitz_spectrum(w, hs))]
    assert w_peak == pytest.approx(0.4 * math.sqrt(G / hs), rel=0.01)
    assert pm_peak_frequency(hs) == pytest.approx(w_peak, abs=2 * (w[1] - w[0]))


def test_spectrum_shapes_and_zero_frequency():
    assert pierson_moskowitz_spectrum(0.0, 3.8) == 0.0
    assert isinstance(pierson_moskowitz_spectrum(0.7, 3.8), float)
    S = pierson_moskowitz_spectrum(np.array([[0.0, 0.5], [1.0, 2.0]]), 3.8)
    assert S.shape == (2, 2) and np.all(S >= 0)


@pytest.mark.parametrize("bad", [-0.1, np.nan, np.inf])
def test_spectrum_rejects_bad_omega(bad):
    with pytest.raises(ValueError, match="omega"):
        pierson_moskowitz_spectrum([0.5, bad], 3.8)


@SETTINGS
@given(hs=st.one_of(st.floats(max_value=0.0), st.just(float("nan")), st.just(float("inf"))))
def test_spectrum_rejects_bad_hs(hs):
    with pytest.raises(ValueError, match="hs"):
        pierson_moskowitz_spectrum(0.5, hs)
    with pytest.raises(ValueError, match="hs"):
        pm_peak_frequency(hs)
    with pytest.raises(ValueError, match="hs"):
        wave_block({"hs": hs})


# --------------------------------------------------------------------------
# Filter fit
# --------------------------------------------------------------------------


def test_fit_matches_peak_and_known_lambda():
    hs = DEFAULT_PARAMS["hs"]
    omega0, lam, K_w, sigma = fit_wave_filter(hs)
    S_max = pierson_moskowitz_spectrum(omega0, hs)
    assert sigma == pytest.approx(math.sqrt(S_max), rel=1e-12)
    assert K_w == pytest.approx(2.0 * lam * omega0 * sigma, rel=1e-12)
    # Fossen reports lam ~ 0.1-0.26 for PM depending on the fit band; the
    # (0, 3] omega0 band gives 0.258.
    assert 0.2 < lam < 0.3
    # |H(j omega0)|^2 = max S exactly, and close around the peak.
    assert wave_filter_response(omega0, omega0, lam, K_w) == pytest.approx(S_max, rel=1e-12)
    w = np.linspace(0.8 * omega0, 1.25 * omega0, 200)
    err = np.abs(wave_filter_response(w, omega0, lam, K_w) - pierson_moskowitz_spectrum(w, hs))
    assert err.max() < 0.15 * S_max


def test_fit_is_the_least_squares_minimum():
    # Brute-force scan of the same cost (independent of scipy.optimize).
    hs = 3.8
    omega0, lam, _, sigma = fit_wave_filter(hs)
    w = np.linspace(0.0, 3.0 * omega0, 2000)
    S = pierson_moskowitz_spectrum(w, hs)
    grid = np.linspace(0.05, 0.6, 5501)
    cost = [np.sum((wave_filter_response(w, omega0, g, 2 * g * omega0 * sigma) - S) ** 2) for g in grid]
    assert lam == pytest.approx(grid[int(np.argmin(cost))], abs=2e-4)


def test_fit_lambda_does_not_depend_on_hs():
    lams = [fit_wave_filter(hs)[1] for hs in (1.0, 3.8, 8.0)]
    assert max(lams) - min(lams) < 1e-6


# --------------------------------------------------------------------------
# Noise and the filter simulated from it
# --------------------------------------------------------------------------


def test_welch_spectrum_matches_filter_response():
    omega0, lam, K_w, _ = fit_wave_filter(3.8)
    dt, n = 0.1, 2**19
    T = np.arange(n) * dt
    y = simulate_filter(omega0, lam, K_w, white_noise(T, 1, seed=7)[0], dt)
    f, P = signal.welch(y, fs=1.0 / dt, nperseg=4096)
    # Factors. Unit-intensity white noise w (E[w(t) w(t+tau)] = delta(tau))
    # has the two-sided PSD Phi_ww(omega) = 1 in the convention
    # var = (1/2pi) int_{-inf}^{inf} Phi domega, so the output has
    # Phi_yy(omega) = |H(j omega)|^2 and var y = (1/pi) int_0^inf |H|^2 domega.
    # Welch returns a one-sided density in Hz: var y = int_0^inf P(f) df.
    # With omega = 2 pi f: int_0^inf P(f) df = (1/2pi) int_0^inf P domega,
    # hence P(f) = 2 |H(j 2 pi f)|^2. (The ZOH input adds sinc^2(f dt)
    # = 0.9997 at the peak: negligible.)
    band = (2 * np.pi * f > 0.7 * omega0) & (2 * np.pi * f < 1.4 * omega0)
    ratio = P[band] / (2.0 * wave_filter_response(2 * np.pi * f[band], omega0, lam, K_w))
    assert band.sum() > 20
    assert np.mean(ratio) == pytest.approx(1.0, abs=0.04)
    assert np.all(np.abs(ratio - 1.0) < 0.35)  # each bin: ~250 segments, 4 sigma


def test_same_seed_same_output_and_other_seed_differs():
    omega0, lam, K_w, _ = fit_wave_filter(3.8)
    T = np.arange(0.0, 200.0, 0.1)
    a = white_noise(T, seed=3)
    b = white_noise(T, seed=3)
    c = white_noise(T, seed=4)
    assert a.shape == (6, T.size)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    ya = simulate_filter(omega0, lam, K_w, a[0], 0.1)
    yb = simulate_filter(omega0, lam, K_w, b[0], 0.1)
    np.testing.assert_array_equal(ya, yb)


def test_output_variance_does_not_depend_on_dt():
    omega0, lam, K_w, sigma = fit_wave_filter(3.8)
    # Closed form for K s / (s^2 + a1 s + a0) driven by unit-intensity white
    # noise: var = K^2 / (2 a1) = lam omega0 sigma^2 with K = 2 lam omega0 sigma.
    var_exact = K_w**2 / (4.0 * lam * omega0)
    assert var_exact == pytest.approx(lam * omega0 * sigma**2, rel=1e-12)
    duration = 60_000.0  # ~ 5000 correlation times 1/(lam omega0): ~3 % std
    for dt in (0.05, 0.2, 0.5):
        T = np.arange(0.0, duration, dt)
        y = simulate_filter(omega0, lam, K_w, white_noise(T, 1, seed=11)[0], dt)
        assert np.var(y[int(200 / dt):]) == pytest.approx(var_exact, rel=0.06), dt


def test_white_noise_intensity():
    dt = 0.25
    T = np.arange(0.0, 5000.0, dt)
    w = white_noise(T, 3, seed=1)
    assert np.var(w, axis=1) * dt == pytest.approx(np.ones(3), rel=0.03)


@pytest.mark.parametrize(
    "T, match",
    [
        (np.array([0.0, 0.1, 0.3]), "uniform"),
        (np.array([0.0, 0.2, 0.1]), "increasing"),
        (np.array([0.0, np.nan, 0.2]), "finite"),
        (np.zeros((2, 3)), "1-D"),
        (np.array([1.0]), "1-D"),
    ],
)
def test_white_noise_rejects_bad_grid(T, match):
    with pytest.raises(ValueError, match=match):
        white_noise(T)


@pytest.mark.parametrize("n", [0, -1, 2.5, True])
def test_white_noise_rejects_bad_channels(n):
    with pytest.raises(ValueError, match="n_channels"):
        white_noise(np.arange(10.0), n_channels=n)


def test_white_noise_needs_a_seed():
    with pytest.raises(ValueError, match="seed"):
        white_noise(np.arange(10.0), seed=None)


# --------------------------------------------------------------------------
# The block
# --------------------------------------------------------------------------


def test_block_signals():
    sys = wave_block()
    assert isinstance(sys, ct.NonlinearIOSystem)
    assert sys.name == "waves"
    assert sys.input_labels == [f"w[{i}]" for i in range(6)]
    assert sys.output_labels == [f"tau_w[{i}]" for i in range(3)]
    assert sys.state_labels == (
        [f"xw1[{i}]" for i in range(3)] + [f"xw2[{i}]" for i in range(3)] + [f"b[{i}]" for i in range(3)]
    )
    assert (sys.nstates, sys.ninputs, sys.noutputs) == (9, 6, 3)
    assert set(DEFAULT_PARAMS) <= set(sys.params)
    assert wave_block(name="sea").name == "sea"


def test_block_transfer_functions():
    # The block is linear: its linearisation has, per axis, the shaping
    # filter times the gain, and the drift Gauss-Markov process.
    sys = wave_block()
    p = DEFAULT_PARAMS
    omega0, lam, K_w, _ = fit_wave_filter(p["hs"])
    lin = ct.linearize(sys, np.zeros(9), np.zeros(6))
    w = np.array([0.1, 0.5, omega0, 1.0, 3.0])
    s = 1j * w
    for i, ax in enumerate(waves.AXES):
        H = ct.ss(lin.A, lin.B[:, [i]], lin.C[[i], :], lin.D[[i], [i]])
        expect = p[f"wave_gain_{ax}"] * K_w * s / (s**2 + 2 * lam * omega0 * s + omega0**2)
        np.testing.assert_allclose(H(s).ravel(), expect, rtol=1e-5)
        Hd = ct.ss(lin.A, lin.B[:, [3 + i]], lin.C[[i], :], lin.D[[i], [3 + i]])
        expect_d = p[f"drift_sigma_{ax}"] / (s + 1.0 / p["drift_T"])
        np.testing.assert_allclose(Hd(s).ravel(), expect_d, rtol=1e-5)
        # no cross coupling between axes
        for j in range(6):
            if j not in (i, 3 + i):
                Hx = ct.ss(lin.A, lin.B[:, [j]], lin.C[[i], :], lin.D[[i], [j]])
                assert np.max(np.abs(Hx(s))) < 1e-9 * abs(expect).max()
    # mean drift load at rest
    y0 = sys.output(0.0, np.zeros(9), np.zeros(6))
    np.testing.assert_allclose(y0, [p["drift_mean_surge"], p["drift_mean_sway"], p["drift_mean_yaw"]])


def foh_filter(omega0, lam, K_w, w, dt):
    """Exact response of the filter (state form ``x1' = x2``,
    ``x2' = -omega0^2 x1 - 2 lam omega0 x2 + K_w w``, output ``x2``) to an
    input linearly interpolated between samples, from ``x = 0``.

    Over a step ``w(t) = w_k + (t - t_k) wdot_k``; the exponential of the
    augmented generator ``[[A, B, 0], [0, 0, 1], [0, 0, 0]] dt`` holds
    ``Phi = e^{A dt}``, ``Gamma1 = int e^{A s} B ds`` and the double integral
    ``Gamma2``: ``x_{k+1} = Phi x_k + Gamma1 w_k + Gamma2 wdot_k``.
    """
    A = np.array([[0.0, 1.0], [-omega0**2, -2.0 * lam * omega0]])
    B = np.array([0.0, K_w])
    M = np.zeros((4, 4))
    M[:2, :2], M[:2, 2], M[2, 3] = A, B, 1.0
    E = expm(M * dt)
    Phi, G1, G2 = E[:2, :2], E[:2, 2], E[:2, 3]
    x = np.zeros(2)
    y = np.empty(len(w))
    y[0] = x[1]
    for k in range(len(w) - 1):
        x = Phi @ x + G1 * w[k] + G2 * (w[k + 1] - w[k]) / dt
        y[k + 1] = x[1]
    return y


def test_block_simulation_matches_exact_discretisation():
    # input_output_response interpolates inputs linearly: compare with the
    # exact first-order-hold discretisation of the same filter.
    sys = wave_block({"drift_sigma_sway": 0.0})
    omega0, lam, K_w, _ = fit_wave_filter(DEFAULT_PARAMS["hs"])
    dt = 0.5
    T = np.arange(0.0, 150.0 + dt / 2, dt)
    W = white_noise(T, seed=5)
    resp = ct.input_output_response(
        sys, T, W, X0=np.zeros(9), solve_ivp_method="RK45",
        solve_ivp_kwargs={"rtol": 1e-9, "atol": 1e-9, "max_step": dt},
    )
    y_ref = foh_filter(omega0, lam, K_w, W[1], dt)
    g = DEFAULT_PARAMS["wave_gain_sway"]
    tau = resp.outputs["tau_w[1]"]
    np.testing.assert_allclose(tau, g * y_ref + DEFAULT_PARAMS["drift_mean_sway"], atol=1e-5 * g * np.std(y_ref))


def test_drift_gives_a_few_degrees_of_sideslip():
    # Steady sway speed of the supply vessel under the mean sway drift:
    # v = F / d22 (with r = 0), sideslip atan(v / u) (paper: beta < 5 deg).
    d22 = 2.5455e5
    p = DEFAULT_PARAMS
    beta = math.degrees(math.atan(p["drift_mean_sway"] / d22 / 2.5))
    assert 2.0 <= beta <= 4.0
    # under 5 deg over the cruise band 2-3 m/s, and at 2.5 m/s even with the
    # slowly varying bias at +3 stationary std (sigma_d sqrt(T_d / 2))
    for u in (2.0, 3.0):
        assert 1.0 < math.degrees(math.atan(p["drift_mean_sway"] / d22 / u)) < 5.0
    std_b = p["drift_sigma_sway"] * math.sqrt(p["drift_T"] / 2.0)
    assert math.degrees(math.atan((p["drift_mean_sway"] + 3 * std_b) / d22 / 2.5)) < 5.0


@pytest.mark.parametrize(
    "key, value",
    [
        ("hs", 0.0),
        ("hs", -3.8),
        ("hs", float("nan")),
        ("drift_T", -200.0),
        ("drift_T", 0.0),
        ("drift_sigma_sway", -1.0),
        ("wave_gain_yaw", float("nan")),
        ("drift_mean_surge", float("inf")),
        ("wave_gain_surge", "big"),
    ],
)
def test_block_rejects_bad_params(key, value):
    with pytest.raises(ValueError, match=key):
        wave_block({key: value})


def test_block_rejects_unknown_params():
    with pytest.raises(ValueError, match="hs_typo"):
        wave_block({"hs_typo": 3.0})


def test_block_coefficients_follow_hs_as_the_fit():
    # the closed form inside the block against the least-squares fit, at several sea states
    for hs in (1.0, 2.0, 3.8, 8.0):
        omega0, lam, K_w, _ = fit_wave_filter(hs)
        w0, kw = waves.wave_filter_coefficients(hs)
        assert w0 == pytest.approx(omega0, rel=1e-12)
        assert waves.PM_FILTER_LAMBDA == pytest.approx(lam, rel=1e-9)
        assert kw == pytest.approx(K_w, rel=1e-9)


def test_hs_changed_at_simulation_time_takes_effect():
    # nothing is frozen at build time: the default block run with hs = 2 is the block built with hs = 2
    T = np.arange(0.0, 60.0 + 0.05, 0.1)
    W = white_noise(T, seed=3)
    built = simulate(wave_block({"hs": 2.0}), T, U=W)
    pushed = simulate(wave_block(), T, U=W, params={"hs": 2.0})
    default = simulate(wave_block(), T, U=W)
    np.testing.assert_array_equal(pushed.outputs, built.outputs)
    assert np.max(np.abs(pushed.outputs[1] - default.outputs[1])) > 1e3  # and it is another sea
    # python-control's own call path reads the run-time value too
    dx5 = wave_block().dynamics(0.0, np.zeros(9), np.ones(6), params={"hs": 5.0})
    np.testing.assert_array_equal(dx5, wave_block({"hs": 5.0}).dynamics(0.0, np.zeros(9), np.ones(6)))
    # a bad value at simulation time is refused by the block's validator, named
    with pytest.raises(ValueError, match="drift_T"):
        simulate(wave_block(), T, U=W, params={"drift_T": 0.0})
    y = wave_block().output(0.0, np.zeros(9), np.zeros(6), params={"drift_mean_sway": 1.0})
    assert y[1] == 1.0


def test_wave_elevation_variance():
    t = np.arange(0.0, 20_000.0, 0.5)
    z = waves.wave_elevation(t, 3.8, n_components=400, seed=2)
    # The harmonics over (0.5, 3) omega0 carry 98.5 % of A / (4B), 98.7 % of Hs^2/16.
    assert np.var(z) == pytest.approx(3.8**2 / 16.0, rel=0.05)


def test_documented_motion_numbers_agree_with_frequency_domain():
    # analysis.wave_figure's RMS motion (Lyapunov equation) against the
    # integral of the motion spectrum g^2 |H|^2 / |m j omega + d|^2 (sway
    # velocity), /omega^2 more for the displacement; var = (1/pi) int_0^inf.
    from amsv_blocks.analysis.studies.wave_figure import decoupled_motion_rms

    omega0, lam, K_w, _ = fit_wave_filter(DEFAULT_PARAMS["hs"])
    m, d, g = 1.13412e7, 2.5455e5, DEFAULT_PARAMS["wave_gain_sway"]
    w = np.linspace(1e-6, 40.0, 2_000_001)
    Pv = g**2 * wave_filter_response(w, omega0, lam, K_w) / (m**2 * w**2 + d**2)
    rms = decoupled_motion_rms()["sway"]
    assert rms["velocity_rms"] == pytest.approx(math.sqrt(np.trapezoid(Pv, w) / np.pi), rel=1e-3)
    assert rms["displacement_rms"] == pytest.approx(math.sqrt(np.trapezoid(Pv / w**2, w) / np.pi), rel=1e-3)
    assert rms["load_rms"] == pytest.approx(g * math.sqrt(K_w**2 / (4 * lam * omega0)), rel=1e-9)
