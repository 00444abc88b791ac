"""The amsv command line end to end in a temporary folder, on a small case."""

from __future__ import annotations

import json
import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from amsv_blocks.app import results
from amsv_blocks.app.cli import build_parser, main, parse_seeds
from amsv_blocks.app.scenario_file import load_scenario
from amsv_blocks.systems.metrics import run_metrics

SMALL = """\
name = "small"
[route]
waypoints = [[0, 0], [600, 100], [1100, 500]]
[sea]
hs = 2.0
current_speed = 0.3
current_dir_deg = 90
[run]
speed = 2.5
duration = 120
y_e0 = 10
[[obstacles]]
circle = [300, 40, 30]
"""


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return f


def test_run_writes_everything(small, tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--animate", "--frames", "6", "--quiet", "--timings"]) == 0
    names = {p.name for p in out.iterdir()}
    assert names == {"track.png", "timeseries.png", "timeseries.parquet", "metrics.json", "path.json", "path.png",
                     "scenario.toml", "animation.gif", "manifest.json"}
    manifest = results.check_folder(out)  # every file listed, checksums agree, status ok
    assert set(manifest["files"]) == names - {"manifest.json"} and manifest["status"] == "ok"
    from amsv_blocks.app.scenario_file import scenario_hash

    assert manifest["scenario_sha256"] == scenario_hash(load_scenario(small))
    with Image.open(out / "animation.gif") as im:
        assert im.n_frames == 6
    stored = json.loads((out / "metrics.json").read_text())
    run = results.read_run(out)
    assert run.t[-1] == pytest.approx(120.0) and run.description["current_speed"] == 0.3
    # the metrics stored are those of the time series stored
    again = run_metrics(run, steady_start_s=60.0)
    assert stored["metrics"]["ye_rms_m"] == pytest.approx(again["ye_rms_m"], rel=1e-12)
    assert stored["metrics"]["min_clearance_m"] > 0
    path = json.loads((out / "path.json").read_text())
    assert path["length_m"] > path["length_before_avoidance_m"]  # a detour around the rock
    assert len(path["avoidance"]) == 1
    # the written scenario is the case, every default spelt out
    assert load_scenario(out / "scenario.toml") == load_scenario(small)
    printed = capsys.readouterr().out
    assert "least clearance" in printed
    # the manifest times each phase; the phases lie within the command's wall time
    phases = manifest["phases"]
    assert {"imports", "plan", "plan files", "simulate", "metrics", "write", "figures", "animation",
            "total"} <= set(phases)
    inside = sum(v["wall_s"] for k, v in phases.items() if k not in ("startup", "total"))
    assert 0.0 < phases["simulate"]["wall_s"] <= inside <= phases["total"]["wall_s"]
    assert all(v["cpu_s"] >= 0.0 for v in phases.values())
    assert "simulate" in printed and "share" in printed  # --timings prints the table


def test_plan_and_validate(small, tmp_path, capsys):
    assert main(["validate", str(small)]) == 0
    assert "ok (ft-eso-los, 3 poses" in capsys.readouterr().out
    assert main(["plan", str(small), "--out", str(tmp_path / "plan")]) == 0
    data = json.loads((tmp_path / "plan" / "path.json").read_text())
    s = np.array(data["samples"]["s_m"])
    assert s[0] == 0.0 and s[-1] == pytest.approx(data["length_m"])
    assert [t["x_m"] for t in data["targets"]] == pytest.approx([0.0, 600.0, 1100.0])


@pytest.mark.parametrize(
    ("change", "named"),
    [
        (("speed = 2.5", "speed = -2.5"), "[run] speed = -2.5"),
        (("hs = 2.0", "hz = 2.0"), "[sea] hz"),
        (("[run]", "[runn]"), "runn"),
        (("circle = [300, 40, 30]", "circle = [300, 40]"), "circle"),
        (("[run]", "[guidance]\nDelta = -3\n[run]"), "Delta"),  # the block's own validator
        (("[run]", "[guidance]\nlaw = \"pid\"\n[run]"), "[guidance] law"),
    ],
)
def test_validate_refuses_a_broken_file_naming_the_key(small, capsys, change, named):
    small.write_text(SMALL.replace(*change))
    assert main(["validate", str(small)]) == 2
    err = capsys.readouterr().err.strip()
    assert named in err and str(small) in err
    assert len(err.splitlines()) == 1 and "Traceback" not in err


def test_unavoidable_obstacle_and_missing_file(small, tmp_path, capsys):
    small.write_text(SMALL.replace("circle = [300, 40, 30]", "circle = [0, 0, 30]"))
    assert main(["plan", str(small), "--out", str(tmp_path / "p")]) == 2
    err = capsys.readouterr().err
    assert "cannot be avoided" in err and "start_blocked" in err
    assert main(["run", str(tmp_path / "none.toml"), "--out", str(tmp_path / "o")]) == 2
    assert "cannot read" in capsys.readouterr().err


def test_campaign_in_process(small, tmp_path, capsys):
    out = tmp_path / "camp"
    assert main(["campaign", str(small), "--seeds", "1-2", "5", "--out", str(out), "--quiet", "--in-process"]) == 0
    table, meta = results.read_table(out / "campaign", with_metadata=True)
    assert list(table["seed"]) == [1, 2, 5] and meta["seeds"] == [1, 2, 5] and meta["status"] == "ok"
    assert not table["diverged"].any()
    assert table["ye_rms_m"].nunique() == 3  # different seas, different errors
    # the columns docs/cli.md names are the table's
    page = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    named = ("key", "law", "regime", "seed", "gains", "scenario", "step", "package_version", "diverged", "status",
             "diverged_reason", "wall_time_s")
    assert all(f"`{c}`" in page for c in named) and set(named) <= set(table.columns)
    # a row is the run of that seed
    from amsv_blocks.app.scenario_file import plan_route, run_case

    sf = load_scenario(small)
    route = plan_route(sf)
    again = run_metrics(run_case(sf, route, seed=2), path=route.path, field=route.field)
    assert table.loc[table["seed"] == 2, "ye_rms_m"].item() == again["ye_rms_m"]
    assert "3 runs, 0 diverged" in capsys.readouterr().out


@pytest.mark.slow  # a local Dask cluster and two 120 s runs: about 30 s (the toy campaign checks Dask = in-process)
def test_campaign_on_dask_equals_in_process(small, tmp_path):
    campaign = pytest.importorskip("amsv_blocks.app.campaign")
    pytest.importorskip("distributed")
    assert main(["campaign", str(small), "--seeds", "3", "4", "--out", str(tmp_path / "a"), "--quiet"]) == 0
    dask_table = campaign.read_table(tmp_path / "a" / "campaign.parquet")
    assert main(["campaign", str(small), "--seeds", "3", "4", "--out", str(tmp_path / "b"), "--quiet",
                 "--in-process"]) == 0
    local = results.read_table(tmp_path / "b" / "campaign")
    assert list(dask_table["seed"]) == [3, 4]
    assert list(dask_table["ye_rms_m"]) == list(local["ye_rms_m"])


@pytest.mark.parametrize("bad", [["--frames", "0"], ["--stride", "-2"], ["--fps", "x"],
                                 ["--frames", "3", "--stride", "2"]])
def test_bad_options_stop_before_any_work(small, tmp_path, bad, capsys):
    with pytest.raises(SystemExit) as ex:
        main(["run", str(small), "--out", str(tmp_path / "o"), "--animate", *bad])
    assert ex.value.code == 2 and not (tmp_path / "o").exists()
    assert "error:" in capsys.readouterr().err


def test_parse_seeds():
    assert parse_seeds(["1", "3-5", "4", "7,8"]) == [1, 3, 4, 5, 7, 8]
    for bad in (["x"], ["5-3"], ["-1"], []):
        with pytest.raises(ValueError, match="--seeds"):
            parse_seeds(bad)


def test_help_of_every_command(capsys):
    parser = build_parser()
    for cmd in ("run", "plan", "validate", "report", "campaign"):
        with pytest.raises(SystemExit) as ex:
            parser.parse_args([cmd, "--help"])
        assert ex.value.code == 0
        assert "usage: amsv " + cmd in capsys.readouterr().out


def test_console_script_exit_codes(small, tmp_path):
    exe = shutil.which("amsv", path=os.pathsep.join([str(pathlib.Path(sys.executable).parent),
                                                     os.environ.get("PATH", "")]))
    cmd = [exe] if exe else [sys.executable, "-m", "amsv_blocks.app.cli"]
    ok = subprocess.run(cmd + ["validate", str(small)], capture_output=True, text=True, cwd=tmp_path)
    assert ok.returncode == 0, ok.stderr
    small.write_text(SMALL.replace("hs = 2.0", "hs = \"high\""))
    bad = subprocess.run(cmd + ["validate", str(small)], capture_output=True, text=True, cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert bad.stderr.strip().endswith('[sea] hs = "high": must be a number (m)')
    usage = subprocess.run(cmd + ["run", str(small)], capture_output=True, text=True, cwd=tmp_path)
    assert usage.returncode == 2 and "--out" in usage.stderr


def test_report_calls_the_report_module(monkeypatch, tmp_path):
    import types

    seen = {}
    fake = types.ModuleType("amsv_blocks.analysis.studies.reproduce")
    fake.main = lambda argv: seen.setdefault("argv", argv)
    monkeypatch.setitem(sys.modules, "amsv_blocks.analysis.studies.reproduce", fake)
    out = str(tmp_path / "rep")
    assert main(["report", "--quick", "--out", out, "--stage", "tables"]) == 0
    assert seen["argv"] == ["--out", out, "--quick", "--stage", "tables"]


def test_docs_example_is_a_short_valid_route(capsys):
    example = pathlib.Path(__file__).resolve().parents[1] / "docs" / "examples" / "route.toml"
    lines = [ln for ln in example.read_text().splitlines() if ln.strip()]
    assert len(lines) <= 15
    assert main(["validate", str(example)]) == 0
    assert "1 obstacle(s)" in capsys.readouterr().out
    sc = load_scenario(example).scenario
    assert sc.current_speed > 0 and len(sc.poses) == 3


def test_a_route_tighter_than_the_thrusters_hold_is_warned_about(tmp_path, capsys):
    """With the limits on, a file's own kappa_max may ask for turns the ship cannot hold at its speed: validate
    (and run) still go ahead, but say so on stderr, with the radius steady_turn gives (458 m at 3 m/s)."""
    from importlib.resources import files

    from amsv_blocks.steady_turn import route_kappa_max

    shipped = files("amsv_blocks") / "data" / "scenarios" / "feasible.toml"
    assert main(["validate", str(shipped)]) == 0
    assert "warning" not in capsys.readouterr().err  # 300 m turns at 2.25 m/s: held (281 m)
    fast = tmp_path / "fast.toml"
    fast.write_text(shipped.read_text().replace("speed = 2.25", "speed = 3.0"))
    assert main(["validate", str(fast)]) == 0
    err = capsys.readouterr().err
    held = 1.0 / route_kappa_max(3.0, 3.8)
    assert "warning" in err and "radius of 300 m" in err and f"({held:.0f} m" in err and 400.0 < held < 500.0
