"""Results files: a run written and read back equals the run, its metrics with it."""

from __future__ import annotations

import json

import numpy as np
import pytest

from amsv_blocks.app import results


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
        results.write_run(results.RunData(np.arange(3.0), {"y_e": np.ones(3)}, {}, {}), tmp_path, fmt="xlsx")
