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


@settings(max_examples=40, deadline=None)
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


# --- actuator effort and wear -------------------------------------------------


def _grid(T=100.0, dt=0.01):
    return np.arange(int(round(T / dt))) * dt


def test_square_wave_sign_changes_per_minute():
    # sign(sin(2 pi f t + 0.1)) reverses at t_k = (k pi - 0.1) / (2 pi f), k = 1, 2, ...
    f, t = 0.7, _grid(100.0, 0.01)
    y = 3.0e6 * np.sign(np.sin(2 * math.pi * f * t + 0.1))
    k = math.floor((2 * math.pi * f * t[-1] + 0.1) / math.pi)
    assert metrics.sign_changes_per_minute(t, y) == pytest.approx(60.0 * k / t[-1], rel=1e-12)
    # chatter inside the dead band does not count; the reversals outside it do
    chatter = y + 1.0e3 * np.sign(np.sin(2 * math.pi * 9.0 * t + 0.2))
    z = np.where(np.abs(np.sin(2 * math.pi * f * t + 0.1)) < 0.05, chatter - y, y)
    assert metrics.sign_changes_per_minute(t, z) > metrics.sign_changes_per_minute(t, y)
    assert metrics.sign_changes_per_minute(t, z, deadband=2.0e3) == pytest.approx(60.0 * k / t[-1], rel=1e-12)


def test_clipped_sine_time_at_the_limit():
    # |A sin| >= L for a share 1 - (2/pi) asin(L / A) of the time; L = (1 - rtol) c
    A, c, rtol = 1.0e7, 7.8e6, 0.01
    # 141 whole periods in 200000 samples: a period is no whole number of steps,
    # so the sampling error averages out
    f, n = 0.5 * math.sqrt(2.0), 200000
    t = np.arange(n) * (141.0 / f / n)
    y = np.clip(A * np.sin(2 * math.pi * f * t), -c, c)
    want = 1.0 - 2.0 / math.pi * math.asin((1.0 - rtol) * c / A)
    assert metrics.time_at_limit_fraction(t, y, c, rtol=rtol) == pytest.approx(want, abs=5e-5)
    assert metrics.time_at_limit_fraction(t, y, math.inf) == 0.0
    assert metrics.time_at_limit_fraction(t, y, 2 * A) == 0.0


def test_ramp_and_sine_total_variation_per_second():
    t = _grid(50.0, 0.05)
    assert metrics.mean_abs_rate(t, 4.0e4 * t - 1.0e5) == pytest.approx(4.0e4, rel=1e-12)
    # a sine over whole periods: 4 A per period, i.e. 4 A f per second
    A, f = 2.0e6, 0.2
    t = np.linspace(0.0, 50.0, 100001)
    assert metrics.mean_abs_rate(t, A * np.sin(2 * math.pi * f * t)) == pytest.approx(4 * A * f, rel=1e-6)


def test_two_tone_power_split():
    # whole periods of both tones in the window: the periodogram splits the variance exactly
    t = _grid(100.0, 0.05)
    a1, a2 = 3.0, 1.0
    y = 5.0 + a1 * np.sin(2 * math.pi * 0.1 * t) + a2 * np.sin(2 * math.pi * 3.0 * t + 0.3)
    share_high = a2**2 / (a1**2 + a2**2)
    assert metrics.power_fraction(t, y, 2.0) == pytest.approx(share_high, rel=1e-10)
    assert metrics.power_fraction(t, y, 0.05, 0.3) == pytest.approx(1.0 - share_high, rel=1e-10)
    assert metrics.power_fraction(t, y, 0.0) == pytest.approx(1.0, rel=1e-12)  # the mean is not power
    assert metrics.power_fraction(t, np.full_like(t, 2.0), 0.0) == 0.0
    with pytest.raises(ValueError, match="uniform"):
        metrics.power_fraction(np.r_[t[:-1], t[-1] + 0.3], y, 2.0)


def test_constant_force_times_constant_speed_is_the_work():
    t = _grid(60.0, 0.1)
    tau_u, u = np.full_like(t, 2.0e5), np.full_like(t, 2.5)
    tau_r, r = np.full_like(t, -1.0e6), np.full_like(t, 0.01)
    assert metrics.mechanical_work(t, tau_u, tau_r, u, r) == pytest.approx((2.0e5 * 2.5 + 1.0e6 * 0.01) * t[-1])


def test_actuator_metrics_keys_and_consistency():
    t = _grid(120.0, 0.05)
    tau_u = 1.0e5 + 2.0e4 * np.sin(2 * math.pi * 0.1 * t)
    tau_r = np.clip(9.0e6 * np.sin(2 * math.pi * 0.1 * t), -7.8e6, 7.8e6)
    u, r = np.full_like(t, 2.0), 0.01 * np.cos(2 * math.pi * 0.1 * t)
    m = metrics.actuator_metrics(t, tau_u, tau_r, u, r, tau_u_max=9.0e5, tau_r_max=7.8e6, t_start=20.0)
    keys = {k.format(a=a) for k in metrics.ACTUATOR_METRIC_KEYS for a in ("tau_u", "tau_r")}
    assert set(m) == keys
    w = t >= 20.0
    assert m["tau_r_rms"] == pytest.approx(math.sqrt(np.mean(tau_r[w] ** 2)))
    assert m["tau_r_peak"] == pytest.approx(7.8e6)
    assert m["tau_u_at_limit_frac"] == 0.0
    assert m["tau_r_at_limit_frac"] == pytest.approx(metrics.time_at_limit_fraction(t[w], tau_r[w], 7.8e6))
    assert m["tau_u_sign_changes_per_min"] == 0.0
    assert m["tau_r_sign_changes_per_min"] == pytest.approx(12.0, rel=0.03)  # 0.1 Hz: 2 reversals per 10 s
    assert m["tau_u_power_band_frac"] == pytest.approx(1.0, abs=1e-9)
    assert m["work_J"] == pytest.approx(metrics.mechanical_work(t[w], tau_u[w], tau_r[w], u[w], r[w]))


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"tau_r_max": 0.0}, "limit"),
        ({"tau_u_max": float("nan")}, "limit"),
        ({"limit_rtol": 1.0}, "rtol"),
        ({"f_high": -1.0}, "f_high"),
        ({"band": (0.3, 0.05)}, "f_high"),
        ({"deadband_r": -1.0}, "deadband"),
        ({"t_start": 1e9}, "window"),
    ],
)
def test_actuator_metrics_reject_bad_arguments(kwargs, match):
    t = _grid(10.0, 0.1)
    y = np.sin(t)
    with pytest.raises(ValueError, match=match):
        metrics.actuator_metrics(t, y, y, y, y, **kwargs)


def test_actuator_metrics_reject_a_diverged_run():
    t = _grid(10.0, 0.1)
    y = np.sin(t)
    bad = y.copy()
    bad[5] = np.nan
    with pytest.raises(ValueError, match="finite"):
        metrics.actuator_metrics(t, y, bad, y, y)


@settings(max_examples=50, deadline=None)
@given(
    n=st.integers(4, 400),
    scale=st.floats(1e-3, 1e8),
    seed=st.integers(0, 2**31 - 1),
)
def test_power_shares_partition_the_variance(n, scale, seed):
    t = np.arange(n) * 0.05
    y = scale * np.random.default_rng(seed).standard_normal(n)
    parts = [metrics.power_fraction(t, y, lo, hi) for lo, hi in ((0.0, 0.3), (0.3, 2.0), (2.0, math.inf))]
    assert sum(parts) == pytest.approx(1.0, abs=1e-9)
    assert all(0.0 <= p <= 1.0 for p in parts)


def test_one_at_the_limit_for_metrics_json_the_tables_and_the_campaign():
    # a hand count: a yaw moment held at 99.5 % of 7.8e6 N m for 3 of 10 samples, one at 98.9 %, one at -100 %
    from amsv_blocks.app import results
    from amsv_blocks.systems.metrics import run_metrics

    lim = 7.8e6
    tau_r = np.array([0.995, 0.995, 0.995, 0.989, -1.0, 0.2, 0.0, -0.5, 0.3, 0.1]) * lim
    t = np.arange(10.0) * 10.0  # a 90 s window
    assert metrics.at_limit(tau_r, lim).sum() == 4  # 0.995 x 3 and -1.0: |tau| >= 0.99 tau_max
    tables = metrics.actuator_metrics(t, np.zeros(10), tau_r, np.ones(10), np.zeros(10), tau_r_max=lim)
    run = results.RunData(t, {"y_e": np.zeros(10), "x_e": np.zeros(10), "tau_r": tau_r}, {}, {})
    as_json = run_metrics(run, steady_start_s=0.0)  # a run read back: the supply vessel's 7.8e6 N m
    assert as_json["tau_r_max_Nm"] == lim
    assert tables["tau_r_at_limit_frac"] == as_json["tau_r_at_limit_frac"] == 0.4
