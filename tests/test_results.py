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
