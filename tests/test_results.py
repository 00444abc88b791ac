"""Results files: a run written and read back equals the run; metrics against hand computations."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from amsv_blocks.app import results
from amsv_blocks.avoidance import CircleObstacle, ObstacleSet


@pytest.fixture(scope="module")
def short_run():
    from amsv_blocks.systems.run import run_scenario
    from amsv_blocks.systems.scenario import quick_scenario

    return run_scenario("ft-eso-los", quick_scenario(120.0))


@pytest.mark.parametrize("fmt", ["parquet", "csv"])
def test_run_reads_back_equal(short_run, tmp_path, fmt):
    files = results.write_run(short_run, tmp_path, fmt=fmt)
    assert files["timeseries"].suffix == "." + fmt
    back = results.read_run(tmp_path)
    np.testing.assert_array_equal(back.t, short_run.t)
    assert set(back.signals) == set(short_run.signals)
    for name, values in short_run.signals.items():
        np.testing.assert_array_equal(back[name], values)  # bit for bit
    assert back.description["guidance"] == "ft-eso-los" and back.description["seed"] == 1
    assert back.metrics == json.loads((tmp_path / "metrics.json").read_text())["metrics"]
    assert back.metrics["ye_max_all_m"] == pytest.approx(float(np.max(np.abs(short_run["y_e"]))))
    # and a RunData writes back to the same table
    results.write_run(back, tmp_path / "again", fmt=fmt)
    again = results.read_run(tmp_path / "again")
    assert again.metrics == back.metrics
    np.testing.assert_array_equal(again["tau_r"], short_run["tau_r"])


def test_writing_a_run_does_not_import_pandas_and_keeps_every_bit(tmp_path):
    """A run's columns go to pyarrow from their buffers: pandas is not imported (it was most of a write)."""
    pytest.importorskip("pyarrow")
    import subprocess
    import sys

    code = (
        "import sys, numpy as np\n"
        "from amsv_blocks.app import results\n"
        "rec = np.random.default_rng(7).normal(size=(1001, 3))\n"
        "rec[5, 1] = np.nan\n"
        "t = np.arange(1001) * 0.05\n"
        "run = results.RunData(t, {'y_e': rec[:, 1], 'tau_r': rec[:, 2]}, {}, {'seed': 7})\n"  # strided columns
        f"results.write_run(run, {str(tmp_path / 'run')!r}, metrics={{'ye_rms_m': 1.0}})\n"
        "assert 'pandas' not in sys.modules, 'writing a run imported pandas'\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
    back = results.read_run(tmp_path / "run")
    rec = np.random.default_rng(7).normal(size=(1001, 3))
    rec[5, 1] = np.nan
    np.testing.assert_array_equal(back["y_e"], rec[:, 1])  # NaN where it was, every other value bit for bit
    np.testing.assert_array_equal(back["tau_r"], rec[:, 2])
    np.testing.assert_array_equal(back.t, np.arange(1001) * 0.05)


def test_frame_has_time_then_signals(short_run):
    frame = results.run_frame(short_run)
    assert list(frame.columns)[0] == "t" and "tau_w[0]" in frame.columns
    assert len(frame) == len(short_run.t)


def _synthetic(t, ye, **extra):
    n = len(t)
    sig = {"y_e": ye, "x_e": np.zeros(n), "x": t * 3.0, "y": np.full(n, 5.0), "tau_u": np.sin(t),
           "tau_r": 2.0 * np.ones(n), **extra}
    return results.RunData(t, sig, {}, {})


def test_metrics_against_hand_computation():
    t = np.linspace(0.0, 200.0, 2001)
    ye = 10.0 * np.exp(-t / 5.0)  # no overshoot, crosses the 0.5 m band at 5 ln 20
    m = results.run_metrics(_synthetic(t, ye), steady_start_s=100.0, tau_u_max=0.5, tau_r_max=math.inf)
    assert m["settling_time_s"] == pytest.approx(5.0 * math.log(20.0), abs=1e-3)
    assert m["overshoot_pct"] == 0.0
    tail = ye[t >= 100.0]
    assert m["ye_max_m"] == pytest.approx(np.max(np.abs(tail)))
    assert m["ye_rms_m"] == pytest.approx(np.sqrt(np.mean(tail**2)))
    assert m["tau_u_peak_N"] == pytest.approx(1.0, abs=1e-4)
    assert m["tau_u_rms_N"] == pytest.approx(np.sqrt(np.mean(np.sin(t) ** 2)))
    # at the limit: |sin t| >= 99 % of 0.5 for 1 - (2/pi) asin(0.495) of the time
    assert m["tau_u_at_limit_fraction"] == pytest.approx(1.0 - 2.0 / math.pi * math.asin(0.495), abs=0.01)
    assert "tau_r_at_limit_fraction" not in m


def test_a_thruster_held_just_below_its_rating_is_at_the_limit():
    # a lagged thruster sits a hair under its rating, never on it: 99 % or more counts (metrics.at_limit)
    t = np.arange(0.0, 200.0 + 1e-9, 0.5)
    tau_r = np.where((t >= 100.0) & (t < 140.0), 0.995 * 7.8e6, 1.0e6)  # 40 of the 100 s window
    run = _synthetic(t, np.exp(-t), tau_r=tau_r)
    m = results.run_metrics(run, steady_start_s=100.0, tau_r_max=7.8e6, tau_u_max=math.inf)
    hand = 80 / 201  # samples t = 100, 100.5, ..., 139.5 of the 201 in [100, 200]
    assert m["tau_r_at_limit_fraction"] == pytest.approx(hand, abs=1e-12)
    from amsv_blocks import metrics

    assert metrics.AT_LIMIT_RTOL == 0.01
    assert metrics.at_limit([0.99 * 7.8e6, 0.9899 * 7.8e6, -7.8e6], 7.8e6).tolist() == [True, False, True]
    assert not metrics.at_limit([1e9], math.inf).any()


@pytest.mark.parametrize("start", [150.0, 200.0, 250.0])
def test_a_steady_window_under_a_minute_is_refused_by_name(start):
    t = np.linspace(0.0, 200.0, 401)
    with pytest.raises(ValueError, match=r"steady_start = .* fewer than 60 s"):
        results.run_metrics(_synthetic(t, np.exp(-t)), steady_start_s=start)


def test_clearance_metric_is_the_track_distance():
    t = np.linspace(0.0, 200.0, 401)
    field = ObstacleSet([CircleObstacle(150.0, 45.0, 10.0)])
    m = results.run_metrics(_synthetic(t, np.exp(-t)), field=field, steady_start_s=100.0)
    # the track y = 5 passes 40 m below the centre, 30 m from the rim, at x = 150 (t = 50 s)
    assert m["min_clearance_m"] == pytest.approx(30.0)
    assert m["min_clearance_t_s"] == pytest.approx(50.0)


def test_tables_round_trip_with_metadata(tmp_path):
    import pandas as pd

    frame = pd.DataFrame({"seed": [1, 2, 3], "ye_rms_m": [0.1, 0.2, 1 / 3], "diverged": [False, True, False]})
    for fmt in ("parquet", "csv"):
        p = results.write_table(frame, tmp_path / f"table_{fmt}", fmt=fmt, metadata={"seeds": [1, 2, 3]})
        back, meta = results.read_table(p, with_metadata=True)
        pd.testing.assert_frame_equal(back, frame)
        assert meta == {"seeds": [1, 2, 3]}
    with pytest.raises(FileNotFoundError, match="no table"):
        results.read_table(tmp_path / "missing")
    with pytest.raises(ValueError, match="fmt must be"):
        results.write_run(_synthetic(np.arange(3.0), np.ones(3)), tmp_path, fmt="xlsx")
