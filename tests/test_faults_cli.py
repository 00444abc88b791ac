"""A scenario file with [sensors] and [[faults]] under ``amsv run``, and ``amsv campaign --faults``."""

from __future__ import annotations

import numpy as np
import pytest

from amsv_blocks.app import results
from amsv_blocks.app.cli import main

FAULTY = """\
name = "faulty"
[route]
waypoints = [[0, 0], [1500, 0]]
[ship]
actuator_limits = true
[sea]
hs = 2.0
[guidance]
law = "alos"
[sensors]
position = "gnss"
gnss_sigma_m = 1.0
[run]
speed = 2.25
dt = 0.05
duration = 80
steady_start = 10
y_e0 = 2
[[faults]]
kind = "gnss_outage"
start = 10
duration = 20
[[faults]]
kind = "thruster_lost"
start = 30
duration = 20
arm_m = 22
"""


def test_run_of_a_file_with_sensors_and_faults_marks_the_windows(tmp_path, monkeypatch):
    from amsv_blocks.app import plotting

    drawn = {}
    original = plotting.plot_track

    def recording(result, *args, **kwargs):
        fig = original(result, *args, **kwargs)
        drawn["labels"] = [line.get_label() for ax in fig.axes for line in ax.get_lines()]
        drawn["thick"] = [line for ax in fig.axes for line in ax.get_lines() if line.get_linewidth() == 4.0]
        return fig

    monkeypatch.setattr(plotting, "plot_track", recording)
    f = tmp_path / "faulty.toml"
    f.write_text(FAULTY)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out), "--quiet"]) == 0
    assert (out / "track.png").is_file()
    # each fault's window is drawn over the track, labelled with its kind and times
    assert "gnss_outage 10-30 s" in drawn["labels"] and "thruster_lost 30-50 s" in drawn["labels"]
    assert len(drawn["thick"]) == 2
    run = results.read_run(out)
    t = np.asarray(run.t)
    # the run's record says when each fault acted: no fix in the outage, the 22 m thruster's moment missing after
    ok = np.asarray(run["gnss_ok"])
    assert np.all(ok[(t >= 10.5) & (t < 29.5)] == 0) and np.all(ok[(t < 9.5) | (t > 30.5)] == 1)
    avail = np.asarray(run["tau_r_avail"])
    assert avail[(t >= 31) & (t < 49)] == pytest.approx(1.5e5 * 30.0)
    assert avail[t < 29] == pytest.approx(1.5e5 * 52.0)


@pytest.mark.parametrize("argv, needle", [
    (["campaign", "--faults", "some.toml", "--out", "o"], "drop the file"),
    (["campaign", "--out", "o"], "give a scenario file"),
    (["campaign", "x.toml", "--out", "o"], "--seeds"),
    (["campaign", "--faults", "--seeds", "20x1", "--out", "o"], "20x1"),
])
def test_campaign_faults_usage_errors(argv, needle, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    assert needle in capsys.readouterr().err


def test_campaign_faults_runs_the_study(tmp_path, monkeypatch, capsys):
    from amsv_blocks.analysis.studies import faults as study

    calls = {}

    def fake(out_dir, quick=False, *, seeds=None, progress=None, **kw):
        calls.update(out=out_dir, quick=quick, seeds=seeds)
        return {"files": [], "data": {}, "markdown": "# Faults and sensing\n", "timings": {"fault_runs_s": 1.0}}

    monkeypatch.setattr(study, "make_faults", fake)
    out = tmp_path / "faults"
    assert main(["campaign", "--faults", "--seeds", "2001-2003", "--out", str(out), "--quick", "--quiet"]) == 0
    assert calls == {"out": out, "quick": True, "seeds": [2001, 2002, 2003]}
    assert "# Faults and sensing" in capsys.readouterr().out
