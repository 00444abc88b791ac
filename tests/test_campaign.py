"""Dask campaign: one row per run, same seeds -> same table, resume after a kill, 1 vs 2 workers."""

from __future__ import annotations

import functools
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from amsv_blocks.app import campaign as cp  # noqa: E402

LAWS = ("ft-eso-los", "alos")
GAINS = {"ft-eso-los": {"k": 0.5, "w": 0.1}, "alos": {"k": 0.2, "w": 0.1}}


@pytest.fixture(scope="module")
def scheduler():
    """One running cluster for the tests that do not test the default LocalCluster."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=40) as cluster:
        yield cluster.scheduler_address


def _tasks(seeds=range(1, 5)):
    return cp.make_tasks(LAWS, ("paper",), seeds, GAINS)


def test_task_rows_are_tidy_and_divergence_is_a_row():
    t = cp.Task.of("ilos", "feasible", 3, {"k": -1.0})
    row = cp.run_task(cp.toy_run, t)
    assert row["diverged"] and "k = -1.0" in row["diverged_reason"]
    assert row["law"] == "ilos" and row["seed"] == 3 and row["gain_k"] == -1.0
    ok = cp.run_task(cp.toy_run, cp.Task.of("ilos", "feasible", 3, {"k": 1.0}))
    assert not ok["diverged"] and ok["diverged_reason"] == "" and ok["cost"] > 0
    # the stand-in's rms for y' = -k y + white noise: sqrt(1 / (2k)) (Ornstein-Uhlenbeck)
    rms = [cp.run_task(cp.toy_run, cp.Task.of("a", "b", s, {"k": 1.0}))["ye_rms_m"] for s in range(40)]
    assert np.mean(rms) == pytest.approx(np.sqrt(0.5), rel=0.05)


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_same_seeds_give_the_same_table(tmp_path, suffix, scheduler):
    if suffix == ".parquet":  # the default path: a LocalCluster of its own
        a = cp.run_campaign(cp.toy_run, _tasks(), tmp_path / f"a{suffix}", n_workers=2, progress=False)
    else:
        a = cp.run_campaign(cp.toy_run, _tasks(), tmp_path / f"a{suffix}", scheduler=scheduler, progress=False)
    b = cp.run_campaign(cp.toy_run, _tasks(), tmp_path / f"b{suffix}", scheduler=scheduler, progress=False)
    assert len(a) == 8 and list(a["law"]) == ["ft-eso-los"] * 4 + ["alos"] * 4
    assert list(a["seed"]) == [1, 2, 3, 4] * 2
    assert cp.compare_tables(a, b)
    assert cp.compare_tables(a, cp.read_table(tmp_path / f"a{suffix}"))
    # a different seed set gives a different table
    c = cp.run_campaign(cp.toy_run, _tasks(range(2, 6)), tmp_path / f"c{suffix}", scheduler=scheduler,
                        progress=False)
    assert not cp.compare_tables(a, c)
    # a rerun finds everything done and runs nothing
    again = cp.run_campaign(cp.toy_run, _tasks(), tmp_path / f"a{suffix}", scheduler=scheduler, progress=False)
    assert np.array_equal(again["wall_time_s"], a["wall_time_s"])


_SCRIPT = textwrap.dedent(
    """
    import functools, sys
    from amsv_blocks.app import campaign as cp

    if __name__ == "__main__":  # worker processes re-import this file
        tasks = cp.make_tasks({laws!r}, ("paper",), range(1, 9), {gains!r})
        run = functools.partial(cp.toy_run, delay_s=0.4)
        cp.run_campaign(run, tasks, sys.argv[1], n_workers=1, progress=False)
    """
)


def test_resume_after_a_kill(tmp_path, scheduler):
    path = tmp_path / "runs.parquet"
    script = tmp_path / "camp.py"
    script.write_text(_SCRIPT.format(laws=LAWS, gains=GAINS))
    log = open(tmp_path / "camp.log", "w")
    proc = subprocess.Popen([sys.executable, str(script), str(path)], start_new_session=True,
                            stdout=log, stderr=subprocess.STDOUT)
    k = 3
    try:
        deadline = time.time() + 120
        while time.time() < deadline:
            if path.exists() and len(cp.read_table(path)) >= k:
                break
            time.sleep(0.1)
        else:
            pytest.fail("the campaign wrote no rows in 120 s: " + (tmp_path / "camp.log").read_text()[-2000:])
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the campaign and its worker processes, by group id
        proc.wait()
        log.close()
    partial = cp.read_table(path)
    assert k <= len(partial) < 16
    tasks = cp.make_tasks(LAWS, ("paper",), range(1, 9), GAINS)
    full = cp.run_campaign(cp.toy_run, tasks, path, scheduler=scheduler, progress=False)
    assert len(full) == 16
    # the rows done before the kill were kept, not run again (their wall time is the old one)
    kept = full.set_index("key").loc[partial["key"], "wall_time_s"]
    assert np.array_equal(kept.to_numpy(), partial["wall_time_s"].to_numpy())
    fresh = cp.run_campaign(cp.toy_run, tasks, tmp_path / "fresh.parquet", scheduler=scheduler, progress=False)
    assert cp.compare_tables(full, fresh)


def test_one_and_two_workers_and_a_running_scheduler(tmp_path):
    from distributed import LocalCluster

    run = functools.partial(cp.toy_run, delay_s=0.5)
    tasks = cp.make_tasks(LAWS, ("feasible",), range(1, 5), GAINS)
    times = {}
    for n in (1, 2):
        with LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=":0",
                          silence_logs=40) as cluster:
            # warm the workers (imports) so the timing sees the runs only
            cp.run_campaign(cp.toy_run, tasks[:n], tmp_path / f"warm{n}.csv", scheduler=cluster.scheduler_address,
                            progress=False)
            start = time.perf_counter()
            df = cp.run_campaign(run, tasks, tmp_path / f"w{n}.csv", scheduler=cluster.scheduler_address,
                                 progress=False)
            times[n] = time.perf_counter() - start
        assert len(df) == 8 and not df["diverged"].any()
    ratio = times[1] / times[2]
    print(f"\ncampaign throughput, 2 workers over 1 worker: {ratio:.2f}x "
          f"({8 / times[1]:.2f} vs {8 / times[2]:.2f} runs/s; 0.5 s CPU per run)")
    assert cp.compare_tables(cp.read_table(tmp_path / "w1.csv"), cp.read_table(tmp_path / "w2.csv"))


def test_client_map_keeps_the_order(scheduler):
    from distributed import Client

    with Client(scheduler) as client:
        fmap = cp.client_map(client)
        run = functools.partial(cp.run_task, cp.toy_run)
        tasks = _tasks()
        rows = fmap(run, tasks)
    assert [r["key"] for r in rows] == [t.key for t in tasks]
    assert [r["cost"] for r in rows] == [cp.run_task(cp.toy_run, t)["cost"] for t in tasks]


def test_bad_input_raises(tmp_path):
    with pytest.raises(ValueError, match="parquet or .csv"):
        cp.run_campaign(cp.toy_run, _tasks(), tmp_path / "x.json")
    with pytest.raises(ValueError, match="duplicate"):
        cp.run_campaign(cp.toy_run, _tasks() + _tasks()[:1], tmp_path / "x.csv")
    with pytest.raises(ValueError, match="duplicate seeds"):
        cp.make_tasks(LAWS, ("paper",), [1, 1])
    with pytest.raises(ValueError, match="finite"):
        cp.Task.of("a", "b", 1, {"k": float("nan")})


def test_content_keys_name_the_case_not_the_file():
    a = cp.Task.of("alos", "/old/place/E.toml", 3, {"k": 1.0}, scenario="ab" * 32, step=0.0125, version="0.1.0")
    moved = cp.Task.of("alos", "/new/place/E.toml", 3, {"k": 1.0}, scenario="ab" * 32, step=0.0125, version="0.1.0")
    assert a.key == moved.key  # the same content wherever the file lies
    for other in (dict(scenario="cd" * 32), dict(step=0.025), dict(version="0.2.0")):
        changed = cp.Task.of("alos", "/old/place/E.toml", 3, {"k": 1.0}, **{**dict(scenario="ab" * 32, step=0.0125,
                                                                                   version="0.1.0"), **other})
        assert changed.key != a.key, other
    row = cp.run_task(cp.toy_run, a)
    assert (row["scenario"], row["step"], row["package_version"], row["status"]) == ("ab" * 32, 0.0125, "0.1.0", "ok")
    # without content the key is the old one: law, regime, seed, gains
    assert cp.Task.of("alos", "paper", 3).key == 'alos|paper|3|{}'
    with pytest.raises(ValueError, match="step must be a positive number"):
        cp.Task.of("alos", "paper", 3, step=0.0)


def test_in_process_equals_dask_and_resumes(tmp_path, scheduler):
    tasks = _tasks()
    a = cp.run_campaign(cp.toy_run, tasks[:5], tmp_path / "a.parquet", in_process=True, progress=False,
                        metadata={"what": "toy"})
    assert a.attrs["reused"] == 0 and cp.read_metadata(tmp_path / "a.parquet") == {"what": "toy", "status": "ok",
                                                                                    "rows": 5}
    full = cp.run_campaign(cp.toy_run, tasks, tmp_path / "a.parquet", in_process=True, progress=False)
    assert full.attrs["reused"] == 5
    dask = cp.run_campaign(cp.toy_run, tasks, tmp_path / "b.parquet", scheduler=scheduler, progress=False)
    assert cp.compare_tables(full, dask)
    # keep_other_rows=False: a table of exactly these tasks
    fewer = cp.run_campaign(cp.toy_run, tasks[:2], tmp_path / "a.parquet", in_process=True, progress=False,
                            keep_other_rows=False)
    assert len(fewer) == 2 and fewer.attrs == {"reused": 2, "discarded": 6}


E_TOML = """\
[route]
waypoints = [[0, 0], [700, 0], [1200, 300]]
[sea]
hs = 2.0
[run]
speed = 2.5
duration = 120
"""


def test_an_edited_scenario_does_not_reuse_stale_rows(tmp_path, capsys):
    # was: seeds 1-2 kept their old results after the edit, silently (rows keyed by file path)
    from amsv_blocks.app import results
    from amsv_blocks.app.cli import main

    f = tmp_path / "E.toml"
    f.write_text(E_TOML)
    out = tmp_path / "R"
    argv = ["campaign", str(f), "--out", str(out), "--quiet", "--in-process", "--seeds"]
    assert main(argv + ["1-2"]) == 0
    first = results.read_table(out / "campaign")
    f.write_text(E_TOML.replace("hs = 2.0", "hs = 8.0").replace("speed = 2.5", "speed = 2.0"))
    capsys.readouterr()
    assert main(argv + ["1-3"]) == 0
    printed = capsys.readouterr().out
    assert "reused 0 of 3 row(s)" in printed and "2 row(s) of another scenario, step or version dropped" in printed
    table, meta = results.read_table(out / "campaign", with_metadata=True)
    assert list(table["seed"]) == [1, 2, 3]
    assert not set(table["ye_rms_m"]) & set(first["ye_rms_m"])  # every row is of the edited scenario
    from amsv_blocks.app.scenario_file import load_scenario, scenario_hash

    assert set(table["scenario"]) == {meta["scenario_sha256"]} == {scenario_hash(load_scenario(f), ignore_seed=True)}
    assert "hs = 8.0" in meta["scenario_toml"] and meta["status"] == "ok"
    # the same content again (even re-spelt, with another name) reuses every row
    f.write_text('name = "renamed"\n' + E_TOML.replace("hs = 2.0", "hs = 8.00").replace("speed = 2.5", "speed = 2.0"))
    assert main(argv + ["1-3"]) == 0
    assert "reused 3 of 3 row(s)" in capsys.readouterr().out
