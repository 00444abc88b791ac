"""``kill -9`` and SIGINT of a running ``amsv run`` and ``amsv campaign``.

Afterwards a run folder is the old complete run or the new complete one (a killed run's own temporary
folder, beside it, is marked ``interrupted`` and removed by the next run), and a campaign resumed after a
kill finishes with the same table as one never interrupted.
"""

from __future__ import annotations

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from amsv_blocks.app import results
from amsv_blocks.app.cli import main
from amsv_blocks.app import campaign as cp
from test_cli import SMALL


def _start(args, tmp_path) -> subprocess.Popen:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    log = open(tmp_path / f"log-{time.monotonic_ns()}.txt", "w")
    return subprocess.Popen([sys.executable, "-m", "amsv_blocks.app.cli", *args], stdout=log, stderr=subprocess.STDOUT,
                            env=env, cwd=tmp_path, start_new_session=True)


def _wait_for(predicate, proc, timeout=120.0, what="") -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        if proc.poll() is not None:
            pytest.fail(f"the command ended (status {proc.returncode}) before {what}")
        time.sleep(0.02)
    proc.kill()
    pytest.fail(f"no {what} within {timeout} s")


def _partials(tmp_path, name="out"):
    return sorted(tmp_path.glob(f".{name}.partial-*"))


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return f


def _old_or_new(out: pathlib.Path, old: dict, new_seed: int) -> str:
    manifest = results.check_folder(out)  # complete, every file as listed
    if manifest["files"] == old["files"]:
        return "old"
    assert manifest["seed"] == new_seed and manifest["status"] == "ok"
    return "new"


def _kill_run_at(small, tmp_path, old, delay: float, sig) -> tuple[str, int]:
    out = tmp_path / "out"
    proc = _start(["run", str(small), "--out", str(out), "--quiet", "--seed", "7"], tmp_path)
    own = tmp_path / f".out.partial-{proc.pid}"
    _wait_for(own.exists, proc, what="its temporary folder")
    time.sleep(delay)
    os.killpg(proc.pid, sig) if sig == signal.SIGKILL else proc.send_signal(sig)
    code = proc.wait(timeout=60)
    return _old_or_new(out, old, 7), code


def test_kill_9_and_ctrl_c_of_a_run_leave_the_old_or_the_new_run(small, tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 0
    old = results.read_manifest(out)
    # kill -9 while the new run is being written: the old run stays whole, the partial folder says why
    state, code = _kill_run_at(small, tmp_path, old, 0.3, signal.SIGKILL)
    assert code == -signal.SIGKILL
    left = _partials(tmp_path)
    if state == "old":
        assert len(left) == 1 and results.read_manifest(left[0])["status"] == "interrupted"
    # Ctrl-C: exit 130, its own temporary folder removed, the folder as it was
    state, code = _kill_run_at(small, tmp_path, results.read_manifest(out), 0.3, signal.SIGINT)
    if state == "old":
        assert code == 130
    assert [p for p in _partials(tmp_path) if p not in left] == []
    # (the next run into the folder removes what the killed one left: test_run_folder)


@pytest.mark.slow
@pytest.mark.parametrize("delay", [0.0, 0.5, 1.0, 1.5, 2.0, 3.0, 5.0])
def test_kill_9_at_any_moment_of_a_run(small, tmp_path, delay):
    out = tmp_path / "out"
    assert main(["run", str(small), "--out", str(out), "--quiet"]) == 0
    old = results.read_manifest(out)
    state, code = _kill_run_at(small, tmp_path, old, delay, signal.SIGKILL)
    assert state in ("old", "new")
    for p in _partials(tmp_path):
        assert results.read_manifest(p)["status"] == "interrupted"


CAMPAIGN = SMALL.replace("[[obstacles]]\ncircle = [300, 40, 30]\n", "")


def _campaign_args(f, out, extra=()):
    return ["campaign", str(f), "--seeds", "1-4", "--out", str(out), "--quiet", *extra]


def _kill_and_resume(tmp_path, sig, extra=()):
    f = tmp_path / "camp.toml"
    f.write_text(CAMPAIGN)
    out = tmp_path / "killed"
    table = out / "campaign.parquet"
    proc = _start(_campaign_args(f, out, extra), tmp_path)
    _wait_for(lambda: table.exists() and len(cp.read_table(table)) >= 1, proc, timeout=300, what="a first row")
    os.killpg(proc.pid, sig) if sig == signal.SIGKILL else proc.send_signal(sig)
    code = proc.wait(timeout=120)
    partial = cp.read_table(table)
    meta = cp.read_metadata(table)
    assert 1 <= len(partial) <= 4
    if len(partial) < 4:
        assert meta["status"] == "interrupted"
    assert main(_campaign_args(f, out, ("--in-process",))) == 0
    resumed = cp.read_table(table)
    assert main(_campaign_args(f, tmp_path / "whole", ("--in-process",))) == 0
    whole = cp.read_table(tmp_path / "whole" / "campaign.parquet")
    assert cp.compare_tables(resumed, whole)  # the same table as an uninterrupted campaign
    assert cp.read_metadata(table)["status"] == "ok"
    return code, len(partial)


def test_a_campaign_killed_with_9_resumes_to_the_uninterrupted_table(tmp_path):
    code, done = _kill_and_resume(tmp_path, signal.SIGKILL, ("--in-process",))
    assert code == -signal.SIGKILL or done == 4


def test_a_campaign_stopped_with_ctrl_c_exits_130_and_resumes(tmp_path):
    code, done = _kill_and_resume(tmp_path, signal.SIGINT, ("--in-process",))
    assert code == 130 or done == 4


@pytest.mark.slow
def test_a_campaign_on_dask_killed_with_9_resumes_to_the_uninterrupted_table(tmp_path):
    pytest.importorskip("distributed")
    _kill_and_resume(tmp_path, signal.SIGKILL)
