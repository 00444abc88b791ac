"""Scenario files: every key with good and bad values, whole-file validation, round trips."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from amsv_blocks.app.scenario_file import (
    ScenarioFileError,
    builtin_scenario,
    load_scenario,
    parse_scenario,
    scenario_files,
    scenario_to_toml,
)
from amsv_blocks.systems.scenario import PAPER_SCENARIO

BASE = {"route": {"waypoints": [[0, 0], [800, 900], [900, 1900]]}}


def doc(**tables):
    """BASE with tables merged in (a table given as None is removed)."""
    d = {k: dict(v) for k, v in BASE.items()}
    for name, table in tables.items():
        if table is None:
            d.pop(name, None)
        elif isinstance(table, dict):
            d.setdefault(name, {}).update(table)
        else:
            d[name] = table
    return d


# (table, key, good values, bad values): the documented format, written out independently of SCHEMA
KEYS = [
    ("route", "planner", ["algorithm1", "direct"], ["spline", 1, ""]),
    ("route", "K", [800.0, 300, 1e4], [0, -5.0, "800", True, math.inf]),
    ("route", "order", [3, 4], [2, 3.5, "3", 8]),
    ("route", "min_shrink", [0.25, 1.0], [0.0, 1.5, "x"]),
    ("route", "straight_margin", [0.0, 0.5], [1.0, -0.1]),
    ("ship", "model", ["supply"], ["titanic", 3]),
    ("ship", "mass_scale", [1.0, 5 / 6, 7 / 6], [0.0, -1.0, 11.0, "1"]),
    ("ship", "actuator_limits", [True, False], [1, "yes", 0]),
    ("sea", "hs", [3.8, 0.5, 12], [0.0, -1.0, 25.0, "3.8"]),
    ("sea", "seed", [0, 1, 123456], [-1, 1.5, "1", True]),
    ("sea", "current_speed", [0.0, 0.5, 2], [-0.1, 6.0, "0"]),
    ("sea", "current_dir_deg", [0.0, -90.0, 270], [400.0, "north", math.nan]),
    ("sea", "drift_scale", [0.0, 1.0, 2.5], [-1.0, "1"]),
    ("guidance", "law", ["ft-eso-los", "alos", "ilos"], ["pid", 1]),
    ("guidance", "rate_feedforward", [True, False], [1, "on"]),
    ("run", "speed", [3.0, 2, 0.5], [0.0, -3.0, 20.0, "3"]),
    ("run", "duration", [600.0, 10], [0.0, -1.0, "600"]),
    ("run", "dt", [0.05, 0.1, 0.025], [0.0, 0.2, -0.05]),
    ("run", "y_e0", [30.0, -20.0, 5], [2000.0, "30"]),
    ("run", "s0", [0.0, 100.0], [-1.0, "0"]),
    ("run", "steady_start", [300.0], [0.0, -10.0]),
    ("run", "end_margin", [250.0, 100], [0.0, "x"]),
    ("sensors", "navigation", [True, False], [1, "no"]),
    ("sensors", "noise", [True, False], [0]),
    ("sensors", "gyro_bias_degps", [0.0, 0.01], [20.0, "0"]),
    ("avoidance", "D_safe", [50.0, 20], [-5.0, "50"]),
    ("avoidance", "delta_max_deg", [40.0, 10], [0.0, 95.0]),
    ("avoidance", "edge_samples", [4, 8], [2.5, "4"]),
]


@pytest.mark.parametrize(("table", "key", "good", "bad"), KEYS, ids=[f"{t}.{k}" for t, k, _, _ in KEYS])
def test_every_key_good_and_bad(table, key, good, bad):
    for value in good:
        extra = {"duration": 100.0} if table == "run" and key == "steady_start" else {}
        sf = parse_scenario(doc(**{table: {key: value, **extra}}), source="case.toml")
        assert sf.source == "case.toml"
    for value in bad:
        with pytest.raises(ScenarioFileError) as err:
            parse_scenario(doc(**{table: {key: value}}), source="case.toml")
        msg = str(err.value)
        assert msg.startswith("case.toml: ") and f"{key}" in msg, msg
        assert "\n" not in msg


def test_values_arrive_in_internal_units():
    sf = parse_scenario(doc(sea={"current_dir_deg": 90.0, "current_speed": 0.4, "hs": 2.0, "seed": 7},
                            run={"speed": 2.5, "dt": 0.025, "y_e0": -12.0, "duration": 300.0},
                            ship={"mass_scale": 1.1, "actuator_limits": True},
                            guidance={"law": "alos", "Delta_alos": 200.0},
                            avoidance={"delta_max_deg": 30.0}))
    sc = sf.scenario
    assert sc.current_dir == pytest.approx(math.pi / 2, abs=1e-15)
    assert (sc.current_speed, sc.hs_m, sc.seed, sc.u_cruise, sc.dt_s, sc.y_e0_m, sc.t_final_s) == (
        0.4, 2.0, 7, 2.5, 0.025, -12.0, 300.0)
    assert sf.mass_scale == 1.1 and sf.actuator_limits and sf.guidance == "alos"
    assert sf.loop_params()["Delta_alos"] == 200.0
    assert sf.avoidance["delta_max"] == pytest.approx(math.radians(30.0))
    # the steady window defaults to half a short run
    assert sc.steady_start_s == 150.0


def test_poses_headings_in_degrees_and_optional_curvature():
    sf = parse_scenario({"route": {"poses": [[0, 0, 45], [1000, 1000, 90, 0.001]]}})
    assert np.allclose(np.array(sf.scenario.poses), [[0, 0, math.pi / 4, 0], [1000, 1000, math.pi / 2, 0.001]])


def test_waypoint_headings_bisect_the_legs():
    pts = np.array([[0.0, 0.0], [800.0, 900.0], [900.0, 1900.0], [2000.0, 1500.0]])
    sf = parse_scenario({"route": {"waypoints": pts.tolist()}})
    h = np.array(sf.scenario.poses)[:, 2]
    legs = [math.atan2(b[1] - a[1], b[0] - a[0]) for a, b in zip(pts[:-1], pts[1:])]
    assert h[0] == pytest.approx(legs[0]) and h[-1] == pytest.approx(legs[-1])
    for k in (1, 2):  # the unit vectors of the two legs add up along the bisector
        bis = math.atan2(math.sin(legs[k - 1]) + math.sin(legs[k]), math.cos(legs[k - 1]) + math.cos(legs[k]))
        assert math.remainder(h[k] - bis, 2 * math.pi) == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize(
    ("data", "named"),
    [
        ({"route": {"waypoints": [[0, 0], [1, 1]]}, "rout": {}}, "rout"),
        (doc(ship={"mass": 1.0}), "[ship] mass"),
        (doc(run={"speeed": 3.0}), "[run] speeed"),
        (doc(guidance={"Deltaa": 3.0}), "[guidance] Deltaa"),
        (doc(guidance={"Delta": "15"}), "[guidance] Delta"),
        ({"route": {}}, "[route]"),
        ({"route": {"waypoints": [[0, 0]]}}, "[route] waypoints"),
        ({"route": {"waypoints": [[0, 0], [0, 0]]}}, "[route] waypoints"),
        ({"route": {"waypoints": [[0, 0], [1, "a"]]}}, "[route] waypoints[1]"),
        ({"route": {"waypoints": [[0, 0], [1, 1]], "poses": [[0, 0, 0], [1, 1, 0]]}}, "[route]"),
        ({"route": {"poses": [[0, 0], [1, 1]]}}, "[route] poses[0]"),
        (doc(ship=5), "ship"),
        (doc(obstacles={"circle": [1, 2, 3]}), "obstacles"),
        (doc(obstacles=[{"circle": [1, 2]}]), "circle"),
        (doc(obstacles=[{"circle": [1, 2, -3]}]), "circle"),
        (doc(obstacles=[{"polygon": [[0, 0], [1, 1]]}]), "polygon"),
        (doc(obstacles=[{"polygon": [[0, 0], [10, 10], [10, 0], [0, 10]]}]), "polygon"),
        (doc(obstacles=[{"map": "atlantis"}]), "map"),
        (doc(obstacles=[{"map": "coast"}, {"circle": [1, 2, 3]}]), "obstacles"),
        (doc(obstacles=[{"circle": [1, 2, 3], "polygon": [[0, 0], [1, 0], [0, 1]]}]), "#1"),
        (doc(obstacles=[{"circle": [1, 2, 3], "colour": "red"}]), "colour"),
        (doc(obstacles=[{"circle": [1, 2, 3], "resolution": 10.0}]), "resolution"),
        (doc(obstacles=[{"image": "land.png"}]), "image"),
        (doc(run={"y_e0": 0.0}), "[run] y_e0"),
        (doc(run={"dt": 0.03}), "[run] dt"),
    ],
)
def test_whole_file_errors_name_the_key(data, named):
    with pytest.raises(ScenarioFileError) as err:
        parse_scenario(data, source="bad.toml")
    msg = str(err.value)
    assert msg.startswith("bad.toml:") and named in msg, msg


def test_unknown_key_lists_the_valid_ones():
    with pytest.raises(ScenarioFileError, match=r"\[sea\] keys are hs, seed, current_speed"):
        parse_scenario(doc(sea={"wind": 3}))
    with pytest.raises(ScenarioFileError, match="must be one of 'algorithm1', 'direct'"):
        parse_scenario(doc(route={"planner": "rrt"}))
    with pytest.raises(ScenarioFileError, match="did you mean Delta"):
        parse_scenario(doc(guidance={"delta": 15.0}))


def test_bad_toml_and_missing_file(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("[route\nwaypoints = 1\n")
    with pytest.raises(ScenarioFileError, match="broken.toml: not valid TOML"):
        load_scenario(bad)
    with pytest.raises(ScenarioFileError, match="nowhere.toml: cannot read"):
        load_scenario(tmp_path / "nowhere.toml")


def test_paper_file_is_the_paper_scenario():
    sf = builtin_scenario("paper")
    assert sf.guidance == "ft-eso-los" and sf.mass_scale == 1.0 and not sf.obstacles
    np.testing.assert_allclose(np.array(sf.scenario.poses), np.array(PAPER_SCENARIO.poses), atol=1e-15)
    fields = {f.name for f in dataclasses.fields(PAPER_SCENARIO)} - {"poses"}
    assert {f: getattr(sf.scenario, f) for f in fields} == {f: getattr(PAPER_SCENARIO, f) for f in fields}


def test_shipped_files_validate_and_round_trip(tmp_path):
    files = scenario_files()
    assert {"paper", "avoidance", "coast", "island", "reef"} <= set(files)
    for name in files:
        sf = builtin_scenario(name)
        again = parse_scenario(scenario_to_toml(sf))
        assert again == sf, name
        assert scenario_to_toml(again) == scenario_to_toml(sf)
    with pytest.raises(ValueError, match="shipped scenarios: avoidance"):
        builtin_scenario("nope")


def test_map_and_polygon_obstacles_make_fields():
    sf = builtin_scenario("coast")
    field = sf.obstacle_field()
    x, y = sf.scenario.poses[0][:2]
    assert float(np.asarray(field.clearance(np.array([x]), np.array([y])))[0]) > 50.0
    sf = parse_scenario(doc(obstacles=[{"polygon": [[300, 300], [400, 300], [400, 400]], "name": "rock"},
                                       {"circle": [100, 500, 20]}]))
    field = sf.obstacle_field()
    assert len(field) == 2
    c = np.asarray(field.clearance(np.array([100.0, 400.0]), np.array([500.0, 350.0])))
    assert c[0] == pytest.approx(-20.0) and c[1] == pytest.approx(0.0, abs=1e-9)


def test_image_obstacle_relative_to_the_file(tmp_path):
    import matplotlib.image as mpimg

    img = np.ones((20, 30))
    img[8:12, 10:20] = 0.0  # a black bar of land
    mpimg.imsave(tmp_path / "bar.png", img, cmap="gray")
    f = tmp_path / "case.toml"
    f.write_text('[route]\nwaypoints = [[0, 0], [100, 100]]\n[[obstacles]]\nimage = "bar.png"\nresolution = 10.0\n'
                 "origin = [-50.0, -50.0]\n")
    sf = load_scenario(f)
    occ = sf.obstacle_field()
    assert occ.extent == (-50.0, 250.0, -50.0, 150.0)
    # the bar covers x in [50, 150), y in [30, 70): its centre is land, the corner water
    c = np.asarray(occ.clearance(np.array([100.0, -40.0]), np.array([50.0, 140.0])))
    assert c[0] < 0 < c[1]


# ------------------------------------------------------------------------- property tests
RANGES = {  # documented ranges: (low, high, low open, high open)
    ("sea", "hs"): (0.0, 14.0, True, False),
    ("sea", "current_speed"): (0.0, 3.0, False, True),  # below the default 3 m/s speed
    ("run", "speed"): (0.0, 15.0, True, False),
    ("ship", "mass_scale"): (0.0, 10.0, True, False),
    ("route", "min_shrink"): (0.0, 1.0, True, False),
    ("route", "straight_margin"): (0.0, 1.0, False, True),
}


@settings(max_examples=60, deadline=None)
@given(which=st.sampled_from(sorted(RANGES)), value=st.floats(-30.0, 30.0, allow_nan=False))
def test_float_ranges_accept_exactly_the_documented_interval(which, value):
    lo, hi, lo_open, hi_open = RANGES[which]
    inside = (value > lo if lo_open else value >= lo) and (value < hi if hi_open else value <= hi)
    table, key = which
    try:
        parse_scenario(doc(**{table: {key: value}}))
        accepted = True
    except ScenarioFileError as exc:
        accepted = False
        assert key in str(exc) and repr(value) in str(exc)
    assert accepted == inside


@settings(max_examples=40, deadline=None)
@given(which=st.sampled_from([k for k in KEYS if k[0] != "avoidance"]),
       junk=st.one_of(st.text(max_size=5), st.lists(st.integers(), max_size=2), st.dictionaries(st.text(max_size=2),
                                                                                                 st.integers(),
                                                                                                 max_size=1)))
def test_wrong_types_are_refused_with_the_key(which, junk):
    table, key, good, _bad = which
    if junk in good or (isinstance(junk, str) and key in ("planner", "law", "model") and junk in good):
        return
    with pytest.raises(ScenarioFileError) as err:
        parse_scenario(doc(**{table: {key: junk}}), source="prop.toml")
    assert key in str(err.value)


@settings(max_examples=25, deadline=None)
@given(
    pts=st.lists(st.tuples(st.integers(-3000, 3000), st.integers(-3000, 3000)), min_size=2, max_size=5,
                 unique=True),
    hs=st.floats(0.1, 10.0),
    seed=st.integers(0, 2**31),
    cur=st.floats(0.0, 2.0),
    cur_dir=st.floats(-180.0, 180.0),
    speed=st.floats(0.5, 4.0),
    law=st.sampled_from(["ft-eso-los", "alos", "ilos"]),
    circles=st.lists(st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(1.0, 100.0)), max_size=2),
)
def test_round_trip_through_toml(pts, hs, seed, cur, cur_dir, speed, law, circles):
    assume(cur < speed)  # a current at or above the ship's speed is refused
    data = {"name": "prop", "route": {"waypoints": [list(p) for p in pts]},
            "sea": {"hs": hs, "seed": seed, "current_speed": cur, "current_dir_deg": cur_dir},
            "guidance": {"law": law}, "run": {"speed": speed},
            "obstacles": [{"circle": list(c)} for c in circles]}
    sf = parse_scenario(data)
    again = parse_scenario(scenario_to_toml(sf))
    assert again == dataclasses.replace(sf, scenario=again.scenario)
    assert again.scenario.current_dir == pytest.approx(sf.scenario.current_dir, abs=1e-15)
    a, b = dataclasses.asdict(again.scenario), dataclasses.asdict(sf.scenario)
    a.pop("current_dir"), b.pop("current_dir")
    assert a == b


@pytest.mark.parametrize(
    "tables",
    [
        {"run": {"duration": 120.0}, "guidance": {"law": "ilos", "sigma_ilos": 0.2}},
        # a compass noise density without the navigation filter: it shapes the noise in both
        {"run": {"duration": 120.0}, "sensors": {"noise": True}, "guidance": {"nav_sigma_psi": 0.05}},
    ],
    ids=["ilos-gain", "nav-noise-density"],
)
def test_run_case_equals_run_scenario_on_the_route_without_obstacles(tables):
    from amsv_blocks.app.scenario_file import run_case
    from amsv_blocks.systems.run import run_scenario

    sf = parse_scenario(doc(**tables))
    a = run_case(sf)
    b = run_scenario(None, sf.scenario)
    assert a.guidance == b.guidance == sf.guidance
    np.testing.assert_array_equal(a.t, b.t)
    for name in ("x", "y", "psi", "y_e", "tau_r"):
        np.testing.assert_array_equal(a[name], b[name])


def test_guidance_refuses_keys_with_their_own_place():
    with pytest.raises(ScenarioFileError, match=r"\[guidance\] hs = 2.0: is set by \[sea\] hs"):
        parse_scenario(doc(guidance={"hs": 2.0}))


def test_progress_run_in_pieces_is_the_same_run():
    from amsv_blocks.app.scenario_file import run_case

    sf = parse_scenario(doc(run={"duration": 120.0}, obstacles=[{"circle": [300, 340, 20]}]))
    a = run_case(sf)
    b = run_case(sf, progress=True)
    np.testing.assert_array_equal(a.t, b.t)
    assert set(a.signals) == set(b.signals)
    for name in a.signals:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)


# --- one description: the field table ------------------------------------------------------


def test_the_docs_key_table_is_the_field_table():
    import pathlib

    from amsv_blocks.app.scenario_file import docs_table

    page = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "scenario_files.md").read_text()
    start, end = page.index("<!-- scenario-keys:start -->\n"), page.index("\n<!-- scenario-keys:end -->")
    shown = page[start + len("<!-- scenario-keys:start -->\n"):end]
    assert shown == docs_table(), "docs/scenario_files.md: paste amsv_blocks.app.scenario_file.docs_table() there"


def test_shipped_files_hold_only_keys_of_the_table_within_their_ranges():
    import tomllib

    from amsv_blocks.app.scenario_schema import SCHEMA, avoidance_keys
    from amsv_blocks.systems.loops import library_param_keys
    from amsv_blocks.systems.scenario_fields import FIELDS_BY_NAME

    gains = set(library_param_keys())
    for name, path in scenario_files().items():
        doc_ = tomllib.loads(path.read_text())
        for table, values in doc_.items():
            if not isinstance(values, dict):  # top-level free text, arrays of tables
                assert table in SCHEMA[""] or table in ("obstacles", "faults"), (name, table)
                continue
            keys = avoidance_keys() if table == "avoidance" else SCHEMA[table]
            for key, value in values.items():
                if table == "guidance" and key not in keys:
                    assert key in gains, (name, key)
                    continue
                assert key in keys, (name, table, key)
                assert keys[key].problem(value) is None, (name, table, key, value)
    # paper.toml states the table's defaults and nothing else
    paper = tomllib.loads(scenario_files()["paper"].read_text())
    for f in FIELDS_BY_NAME.values():
        if f.key and f.table in paper and f.key in paper[f.table] and f.kind != "poses":
            assert f.from_file(paper[f.table][f.key]) == f.default, f.name
    assert set(paper.get("guidance", {})) <= set(SCHEMA["guidance"])  # no gain overrides


def test_a_new_field_is_one_row_of_the_table():
    """A throwaway field added to the table alone: the dataclass, the checks, the reader, the writer and the
    docs table all have it (in a fresh interpreter, so the package's own table stays as it is)."""
    import subprocess
    import sys
    import textwrap

    script = textwrap.dedent('''
        import dataclasses
        from amsv_blocks.systems import scenario_fields as F
        new = F.Field("tide_m", "float", 0.0, "tide above chart datum", "m", table="sea", key="tide",
                      low=-5.0, high=5.0)
        F.SCENARIO_FIELDS = F.SCENARIO_FIELDS + (new,)  # the one change
        F.FIELDS_BY_NAME["tide_m"] = new
        import importlib
        import amsv_blocks.systems.scenario
        importlib.reload(amsv_blocks.systems.scenario)  # the package imported it before the change
        from amsv_blocks.systems.scenario import PAPER_SCENARIO, Scenario
        from amsv_blocks.app.scenario_file import ScenarioFileError, docs_table, parse_scenario, scenario_to_toml
        assert PAPER_SCENARIO.tide_m == 0.0 and "tide_m : float" in Scenario.__doc__
        try:
            Scenario(tide_m=9.0)
            raise SystemExit("no range check")
        except ValueError as exc:
            assert "Scenario.tide_m = 9.0 m: out of range, must lie in [-5, 5] m" in str(exc), exc
        sf = parse_scenario({"route": {"waypoints": [[0, 0], [1000, 0]]}, "sea": {"tide": 1.5}})
        assert sf.scenario.tide_m == 1.5
        text = scenario_to_toml(sf)
        assert "tide = 1.5" in text and parse_scenario(text) == sf
        try:
            parse_scenario({"route": {"waypoints": [[0, 0], [1000, 0]]}, "sea": {"tide": 9}}, source="t.toml")
            raise SystemExit("no file check")
        except ScenarioFileError as exc:
            assert str(exc).startswith("t.toml: [sea] tide = 9: out of range"), exc
        assert "| `tide` | tide above chart datum | [-5, 5] m | 0 |" in docs_table()
        print("ok")
    ''')
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]
