"""Fuzzing scenario files through ``amsv validate`` and a short ``amsv run``: the command line's contract holds.

Hypothesis mutates a small valid case (keys, types, ranges, geometry: waypoints, obstacles, start, speeds,
sea, windows) and asserts the contract of ``docs/cli.md``: ``validate`` exits 0 or 2, ``run`` 0, 1 or 2, a
refusal is one line naming the file, no traceback, and ``run`` leaves either no folder or a complete one
whose manifest agrees with its files; **a file that validates runs** (``run`` never refuses what ``validate``
passed). The default suite runs a bounded, derandomised set of examples; ``-m slow`` a longer random profile.
"""

from __future__ import annotations

import collections
import contextlib
import io
import pathlib
import tempfile

import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from amsv_blocks.app import results
from amsv_blocks.app.cli import main
from amsv_blocks.app.scenario_toml import _toml_value

BASE = {
    "route": {"waypoints": [[0, 0], [600, 100], [1100, 500]]},
    "sea": {"hs": 2.0, "current_speed": 0.3, "current_dir_deg": 90.0},
    "run": {"speed": 2.5, "duration": 120.0, "y_e0": 10.0},
    "obstacles": [{"circle": [300, 40, 30]}],
}

junk = st.one_of(st.text(max_size=4), st.booleans(), st.lists(st.integers(-5, 5), max_size=3),
                 st.just(float("nan")), st.just(float("inf")))
point = st.lists(st.integers(-1500, 1500), min_size=2, max_size=2)

#: (table, key) -> values to try: mostly sensible, some out of range, some of the wrong type.
VALUES = {
    ("route", "waypoints"): st.one_of(st.lists(point, min_size=2, max_size=4), st.lists(point, max_size=1), junk),
    ("route", "poses"): st.lists(st.tuples(st.integers(-1500, 1500), st.integers(-1500, 1500),
                                           st.integers(-200, 200)).map(list), min_size=2, max_size=3),
    ("route", "planner"): st.sampled_from(["algorithm1", "direct", "astar"]),
    ("route", "K"): st.one_of(st.floats(-100, 2000), junk),
    ("sea", "hs"): st.one_of(st.floats(-1.0, 25.0), junk),
    ("sea", "seed"): st.one_of(st.integers(-3, 2**33), junk),
    ("sea", "current_speed"): st.one_of(st.floats(-0.5, 6.0), junk),
    ("sea", "current_dir_deg"): st.floats(-400.0, 400.0),
    ("run", "speed"): st.one_of(st.floats(-1.0, 16.0), junk),
    ("run", "duration"): st.one_of(st.sampled_from([60.0, 90.0, 120.0, 150.0, 3000.0, 1e6, 0.0, -5.0]), junk),
    ("run", "dt"): st.sampled_from([0.0125, 0.025, 0.05, 0.03, 0.2, 0.0, "x"]),
    ("run", "y_e0"): st.one_of(st.floats(-1200.0, 1200.0), st.just(0.0), junk),
    ("run", "s0"): st.one_of(st.floats(-10.0, 3000.0), junk),
    ("run", "steady_start"): st.one_of(st.floats(-1.0, 300.0), junk),
    ("run", "end_margin"): st.floats(-10.0, 3000.0),
    ("ship", "actuator_limits"): st.one_of(st.booleans(), junk),
    ("ship", "mass_scale"): st.floats(-1.0, 12.0),
    ("guidance", "law"): st.sampled_from(["ft-eso-los", "alos", "ilos", "pid"]),
    ("guidance", "Delta"): st.one_of(st.floats(-5.0, 50.0), junk),
    ("sensors", "noise"): st.one_of(st.booleans(), junk),
    ("run", "speeed"): st.floats(0.0, 5.0),  # a misspelt key
    ("sea", "hz"): st.floats(0.0, 5.0),
}

obstacle = st.one_of(
    st.tuples(st.integers(-200, 1300), st.integers(-300, 700), st.integers(-5, 150)).map(lambda c: {"circle": list(c)}),
    st.lists(point, min_size=3, max_size=4).map(lambda p: {"polygon": p}),
    st.sampled_from([{"map": "coast"}, {"map": "atlantis"}, {"image": "none.png", "resolution": 2.0},
                     {"image": "fake.png", "resolution": 2.0}, {"circle": [1, 2]}, {"rectangle": [0, 0, 1, 1]}]),
)

mutation = st.one_of(
    st.sampled_from(sorted(VALUES)).flatmap(lambda k: VALUES[k].map(lambda v, k=k: ("set", k, v))),
    st.sampled_from(sorted(VALUES)).map(lambda k: ("drop", k, None)),
    st.lists(obstacle, max_size=2).map(lambda obs: ("obstacles", None, obs)),
    st.sampled_from(["[runn]", "[sea]\nhs = 1.0", "x = ", "[[obstacles]]\ncircle = 'round'"]).map(
        lambda t: ("raw", None, t)),
)


def _doc_text(mutations) -> str:
    doc = {k: (dict(v) if isinstance(v, dict) else list(v)) for k, v in BASE.items()}
    raw = []
    for kind, key, value in mutations:
        if kind == "set":
            table, name = key
            doc.setdefault(table, {})[name] = value
            if name == "poses":
                doc["route"].pop("waypoints", None)
            if name == "waypoints":
                doc["route"].pop("poses", None)
        elif kind == "drop":
            doc.get(key[0], {}).pop(key[1], None)
        elif kind == "obstacles":
            doc["obstacles"] = value
        else:
            raw.append(value)
    lines = []
    for table, body in doc.items():
        if table == "obstacles":
            for ob in body:
                lines += ["[[obstacles]]"] + [f"{k} = {_toml(v)}" for k, v in ob.items()]
        else:
            lines += [f"[{table}]"] + [f"{k} = {_toml(v)}" for k, v in body.items()]
    return "\n".join(lines + raw) + "\n"


def _toml(v) -> str:
    try:
        return _toml_value(v)
    except TypeError:
        return '"?"'


COUNTS: collections.Counter = collections.Counter()


def _call(argv) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return code, out.getvalue(), err.getvalue()


def _check_refusal(err: str, command: str, file: pathlib.Path) -> None:
    text = err.strip()
    assert "Traceback" not in text, text
    lines = [ln for ln in text.splitlines() if not ln.startswith("first failure")]
    assert len(lines) == 1, text
    assert lines[0].startswith(f"amsv {command}: "), text


def _fuzz_one(mutations, *, run: bool) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        (tmp / "fake.png").write_text("text, not a PNG")
        f = tmp / "case.toml"
        f.write_text(_doc_text(mutations))
        code, out, err = _call(["validate", str(f)])
        COUNTS[f"validate exit {code}"] += 1
        event(f"validate exit {code}")
        assert code in (0, 2), err
        if code == 2:
            _check_refusal(err, "validate", f)
            assert str(f) in err, err  # the file is named (and with it the key and value)
            return
        assert out.startswith(f"{f}: ok (")
        if not run:
            return
        seconds = float(out.split("; ")[1].split(" s,")[0])
        if seconds > 200.0:  # keep the default suite short: long runs are validated only
            COUNTS["run skipped (over 200 s)"] += 1
            return
        dest = tmp / "out"
        code, out, err = _call(["run", str(f), "--out", str(dest), "--quiet"])
        COUNTS[f"run exit {code}"] += 1
        event(f"run exit {code}")
        assert code in (0, 1), f"a file that validated was refused by run: {err}"
        assert not [p.name for p in tmp.iterdir() if p.name.startswith(".out.")]  # no temporary folder left
        manifest = results.check_folder(dest, require_ok=False)  # complete, and its files agree with it
        if code == 0:
            assert manifest["status"] == "ok" and "timeseries.parquet" in manifest["files"]
            assert results.read_run(dest).t[-1] == pytest.approx(seconds)
        else:
            _check_refusal(err, "run", f)
            assert manifest["status"] in ("diverged", "invalid") and manifest["reason"]


_FAST = settings(max_examples=100, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow])
_RUNS = settings(max_examples=4, deadline=None, derandomize=True, database=None,
                 suppress_health_check=[HealthCheck.too_slow])

# runs keep to values a sane case might have (so that most validate and every run is short); the small
# look-aheads and the larger starts make some diverge
RUN_VALUES = {
    ("sea", "hs"): st.floats(0.5, 8.0), ("sea", "current_speed"): st.floats(0.0, 2.0),
    ("sea", "current_dir_deg"): st.floats(-180.0, 180.0), ("sea", "seed"): st.integers(0, 2**32 - 1),
    ("run", "y_e0"): st.floats(-250.0, 250.0).filter(bool), ("run", "speed"): st.floats(1.5, 3.5),
    ("guidance", "Delta"): st.floats(0.05, 40.0), ("ship", "mass_scale"): st.floats(0.5, 2.0),
    ("run", "steady_start"): st.floats(1.0, 90.0), ("ship", "actuator_limits"): st.booleans(),
}
run_mutation = st.sampled_from(sorted(RUN_VALUES)).flatmap(lambda k: RUN_VALUES[k].map(lambda v, k=k: ("set", k, v)))


@_FAST
@given(st.lists(mutation, max_size=3))
def test_validate_keeps_the_contract(mutations):
    _fuzz_one(mutations, run=False)


@_RUNS
@given(st.lists(run_mutation, min_size=1, max_size=2))
def test_a_file_that_validates_runs_and_leaves_a_complete_folder(mutations):
    _fuzz_one(mutations, run=True)


@pytest.mark.slow
@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(mutation, max_size=4))
def test_validate_keeps_the_contract_long(mutations):
    _fuzz_one(mutations, run=False)


@pytest.mark.slow
@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.one_of(run_mutation, mutation), min_size=1, max_size=3))
def test_a_file_that_validates_runs_long(mutations):
    _fuzz_one(mutations, run=True)


def test_zz_print_the_counts():
    """The fuzz counts of this session (``pytest -s`` shows them)."""
    print("\nfuzz counts:", dict(sorted(COUNTS.items())))
