"""A user's own script, run from outside the clone, plans, builds, starts, simulates, trims and linearises."""

import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_user_script_runs_from_outside_the_clone(tmp_path):
    out = subprocess.run(
        [sys.executable, str(ROOT / "examples" / "user_script.py")],
        cwd=tmp_path, capture_output=True, text=True, timeout=600, env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"},
    )
    assert out.returncode == 0, out.stderr
    lines = out.stdout.splitlines()
    # converged from 20 m, feedback modes stable, both bad parameters refused by name
    assert abs(float(lines[0].split(",")[1].split()[0])) < 0.05
    assert float(lines[1].split("max real part")[1].split()[0]) < 0.0
    assert "unknown parameter(s) ['Delat']" in lines[2]
    assert "'Delta' must be > 0, got -3.0" in lines[3]
