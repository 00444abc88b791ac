"""Metrics against hand-made signals whose answers are known in closed form."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from amsv_blocks import metrics


def _exp_decay(y0=30.0, tau=100.0, dt=0.01, t_end=1000.0):
    t = np.arange(0.0, t_end + dt / 2, dt)
    return t, y0 * np.exp(-t / tau)


def test_settling_time_exponential_matches_tau_ln():
    # 30 e^{-t/tau} enters the 5 % band at t = tau ln(20).
    t, y = _exp_decay()
    band = metrics.settling_band(y[0], fraction=0.05)
    assert band == pytest.approx(1.5)
    assert metrics.settling_time(t, y, band) == pytest.approx(100.0 * math.log(20.0), abs=1e-4)


def test_settling_time_uses_last_exit_and_interpolates():
    # Leaves the band again at t = 5 and comes back linearly: crossing at 5.5.
    t = np.arange(0.0, 10.01, 1.0)
    y = np.array([3, 0.5, 0.5, 0.5, 0.5, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    assert metrics.settling_time(t, y, band=1.5) == pytest.approx(5.5)
    # Negative excursions count through |y|.
    assert metrics.settling_time(t, -y, band=1.5) == pytest.approx(5.5)


def test_settling_time_not_settled_and_already_inside():
    t = np.linspace(0, 10, 11)
    assert math.isnan(metrics.settling_time(t, np.full(11, 2.0), band=1.0))
    assert metrics.settling_time(t, np.full(11, 0.5), band=1.0) == 0.0
    # Window: inside over [5, 10] gives the window start.
    y = np.where(t < 3, 5.0, 0.1)
    assert metrics.settling_time(t, y, band=1.0, t_start=5.0) == 5.0
    assert metrics.settling_time(t, y, band=1.0) == pytest.approx(2.0 + 4.0 / 4.9)


def test_overshoot_damped_oscillator_matches_analytic():
    # y = y0 e^{-zeta wn t} (cos wd t + zeta/sqrt(1-zeta^2) sin wd t): first
    # undershoot past zero is y0 exp(-pi zeta / sqrt(1 - zeta^2)).
    zeta, wn, y0 = 0.3, 0.5, -30.0
    wd = wn * math.sqrt(1 - zeta**2)
    t = np.arange(0.0, 100.0, 1e-3)
    y = y0 * np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t))
    expected = 100.0 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2))
    assert metrics.overshoot_pct(t, y) == pytest.approx(expected, rel=1e-5)


def test_overshoot_zero_without_crossing_and_error_on_zero_start():
    t, y = _exp_decay()
    assert metrics.overshoot_pct(t, y) == 0.0
    with pytest.raises(ValueError, match="y0"):
        metrics.overshoot_pct(t, np.zeros_like(t))


def test_window_max_rms_sine():
    # A sine over whole periods: max = A, RMS = A / sqrt(2).
    t = np.arange(0.0, 200.0, 0.001)
    y = 0.4 * np.sin(2 * math.pi * t / 10.0) + np.where(t < 100, 50.0, 0.0)
    mx, rms = metrics.window_max_rms(t, y, t_start=100.0, t_end=200.0 - 0.001)
    assert mx == pytest.approx(0.4, rel=1e-6)
    assert rms == pytest.approx(0.4 / math.sqrt(2), rel=1e-4)


def test_first_entry_and_sideslip_time():
    t = np.arange(0.0, 5.0, 0.01)
    beta = np.full_like(t, math.radians(2.0))
    beta_hat = beta - math.radians(2.0) * np.exp(-t / 0.1)
    # |err| = 2 deg e^{-t/0.1} <= 0.1 deg at t = 0.1 ln 20, rounded up to a sample.
    expected = 0.1 * math.log(20.0)
    got = metrics.sideslip_convergence_time(t, beta_hat, beta, tol_deg=0.1)
    assert expected <= got + 1e-12 < expected + 0.01 + 1e-12
    assert math.isnan(metrics.first_entry_time(t, np.ones_like(t), tol=0.5))
    # Wrapping: an estimate 360 deg away is the same angle.
    assert metrics.sideslip_convergence_time(t, beta + 2 * math.pi, beta) == 0.0


@pytest.mark.parametrize(
    "call",
    [
        lambda: metrics.settling_time([0, 1], [1, 2, 3], 1.0),
        lambda: metrics.settling_time([0, 1], [1, np.nan], 1.0),
        lambda: metrics.settling_time([1, 0], [1, 2], 1.0),
        lambda: metrics.settling_time([0, 1], [1, 2], -1.0),
        lambda: metrics.window_max_rms([0, 1], [1, 2], t_start=5.0),
        lambda: metrics.window_max_rms([0, 1], [1, 2], t_start=1.0, t_end=0.5),
        lambda: metrics.settling_band(30.0, fraction=0.0),
    ],
)
def test_bad_input_raises(call):
    with pytest.raises(ValueError):
        call()


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    y0=st.floats(1.0, 100.0) | st.floats(-100.0, -1.0),
    tau=st.floats(1.0, 50.0),
    frac=st.floats(0.01, 0.5),
)
def test_settling_time_of_exponential_property(y0, tau, frac):
    dt = tau / 1000.0
    t = np.arange(0.0, 12 * tau, dt)
    y = y0 * np.exp(-t / tau)
    band = metrics.settling_band(y0, fraction=frac)
    # Linear interpolation on a convex curve: error below dt.
    assert metrics.settling_time(t, y, band) == pytest.approx(-tau * math.log(frac), abs=dt)
