"""A run folder is one unit: written beside its place and moved in whole, with a manifest read_run checks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from amsv_blocks.app import results
from amsv_blocks.app.cli import main

from test_cli import SMALL


def _run(seed: int = 0, n: int = 1201) -> results.RunData:
    """A synthetic 120 s run (different signals per seed)."""
    t = np.linspace(0.0, 120.0, n)
    rng = np.random.default_rng(seed)
    sig = {"y_e": 5.0 * np.exp(-t / 10.0) + 0.01 * rng.normal(size=n), "x_e": 0.1 * rng.normal(size=n),
           "x": 2.0 * t, "y": np.zeros(n), "tau_u": rng.normal(size=n), "tau_r": rng.normal(size=n)}
    return results.RunData(t, sig, {}, {"guidance": "test", "seed": seed})


def test_a_csv_run_over_a_parquet_run_leaves_no_parquet(tmp_path):
    out = tmp_path / "run"
    results.write_run(_run(1), out, fmt="parquet")
    results.write_run(_run(2), out, fmt="csv")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["manifest.json", "metrics.json", "timeseries.csv", "timeseries.json"]
    back = results.read_run(out)
    np.testing.assert_array_equal(back["y_e"], _run(2)["y_e"])  # the new signals with the new metrics
    assert back.description["seed"] == 2 and back.manifest["status"] == "ok"
    assert not list(tmp_path.glob(".run.*"))  # no temporary folder left beside it


def test_read_run_refuses_files_that_disagree_with_the_manifest(tmp_path):
    out = tmp_path / "run"
    results.write_run(_run(1), out)
    (out / "metrics.json").write_text(json.dumps({"metrics": {"ye_rms_m": 0.0}}))
    with pytest.raises(results.RunFolderError, match="metrics.json differs from the file manifest.json lists"):
        results.read_run(out)
    results.write_run(_run(1), out)
    (out / "timeseries.csv").write_text("t,y_e\n0,1\n")  # a stray series from another run
    with pytest.raises(results.RunFolderError, match="timeseries.csv not listed"):
        results.read_run(out)
    results.write_run(_run(1), out)
    (out / "timeseries.parquet").unlink()
    with pytest.raises(results.RunFolderError, match="listed in manifest.json but missing"):
        results.read_run(out)


def test_a_folder_with_other_files_is_refused_and_kept(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    (out / "data").mkdir()
    with pytest.raises(results.RunFolderError, match=r"holds 2 file\(s\) that are not an amsv run's"):
        results.write_run(_run(1), out)
    assert sorted(p.name for p in out.iterdir()) == ["data", "notes.txt"]
    assert (out / "notes.txt").read_text() == "mine"
    # a file or a path under a file
    with pytest.raises(results.RunFolderError, match="is not a folder"):
        results.write_run(_run(1), out / "notes.txt")
    with pytest.raises(results.RunFolderError, match="is a file, not a folder"):
        results.write_run(_run(1), out / "notes.txt" / "run")


def test_an_interrupted_write_leaves_the_old_run_and_is_cleaned_later(tmp_path, monkeypatch):
    out = tmp_path / "run"
    results.write_run(_run(1), out)
    old = results.read_manifest(out)

    def boom(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(results, "run_columns", boom)
    with pytest.raises(KeyboardInterrupt):
        results.write_run(_run(2), out)
    monkeypatch.undo()
    assert results.read_manifest(out)["files"] == old["files"]  # the old complete run
    assert not list(tmp_path.glob(".run.partial-*"))  # its own temporary folder removed
    # a killed run's partial folder (its process gone) is marked interrupted, and the next run removes it
    stale = tmp_path / ".run.partial-999999999"
    stale.mkdir()
    results.write_manifest(stale, status="interrupted", reason="the run (process 999999999) did not finish")
    (stale / "timeseries.parquet").write_bytes(b"half a file")
    results.write_run(_run(3), out)
    assert not stale.exists()
    assert results.read_run(out).description["seed"] == 3


def test_manifest_statuses_need_a_reason():
    with pytest.raises(ValueError, match="status must be one of"):
        results.write_manifest(".", status="fine")
    with pytest.raises(ValueError, match="needs its reason"):
        results.write_manifest(".", status="diverged")


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return f


def test_cli_runs_replace_the_folder_whole(small, tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--quiet", "--animate", "--frames", "2"]) == 0
    assert (out / "animation.gif").exists()
    # no stale animation, no stale parquet beside the csv of the next run
    assert main(["run", str(small), "--out", str(out), "--quiet", "--format", "csv"]) == 0
    names = {p.name for p in out.iterdir()}
    assert "animation.gif" not in names and "timeseries.parquet" not in names
    assert set(results.check_folder(out)["files"]) == names - {"manifest.json"}


def test_a_run_that_diverges_into_an_old_folder_replaces_it_and_says_so(small, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 0
    small.write_text(SMALL.replace("[run]", "[guidance]\nDelta = 0.1\n[run]"))
    capsys.readouterr()
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("amsv run: the run diverged: simulation diverged at t =")
    names = {p.name for p in out.iterdir()}
    assert names == {"manifest.json", "path.json", "path.png", "scenario.toml"}  # no old metrics or signals
    manifest = results.check_folder(out, require_ok=False)
    assert manifest["status"] == "diverged" and "|y_e| exceeded 300" in manifest["reason"]
    with pytest.raises(results.RunFolderError, match="status is 'diverged'"):
        results.read_run(out)
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".out.")]


def test_a_run_past_its_routes_end_is_invalid_not_a_success(small, tmp_path, capsys):
    # a following current carries the ship to the end of the 1.3 km route before the 500 s are up
    small.write_text(SMALL.replace("duration = 120", "duration = 500").replace("current_speed = 0.3", "current_speed = 2.0")
                     .replace("current_dir_deg = 90", "current_dir_deg = 20"))
    assert main(["validate", str(small)]) == 0  # 500 s at 2.5 m/s through the water fits the route
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert "the run is invalid: the ship reached the route's end at t =" in err
    manifest = results.check_folder(out, require_ok=False)
    assert manifest["status"] == "invalid" and "route's end" in manifest["reason"]
    with pytest.raises(results.RunFolderError, match="status is 'invalid'"):
        results.read_run(out)
