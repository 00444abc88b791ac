"""A user's guidance law reaches the command line and the workers: ``--law-module``, ``LAW_MODULES_ENV``,
installed entry points (``amsv_blocks.guidance.load_plugins``)."""

from __future__ import annotations

import importlib.metadata
import os
import pathlib
import sys
from importlib.resources import files

import pandas as pd
import pytest

from amsv_blocks import guidance
from amsv_blocks.app.cli import main

from test_own_law import PAGE, code_blocks

SHIPPED = files("amsv_blocks") / "data" / "scenarios" / "feasible.toml"


@pytest.fixture
def law_file(tmp_path, monkeypatch):
    """docs/own_law.md's my_law.py, registering its law at import; the registry and environment restored after."""
    source = code_blocks(PAGE.read_text())[0] + "\nfrom amsv_blocks.guidance import register_law\n\nregister_law(CRAB_LOS)\n"
    path = tmp_path / "my_law.py"
    path.write_text(source)
    # setenv records the variable's state for the teardown (delenv of an unset variable records nothing, and
    # the command line sets it directly)
    monkeypatch.setenv(guidance.LAW_MODULES_ENV, "")
    loaded, seen = set(guidance._LOADED), dict(guidance._SEEN)
    yield path
    os.environ.pop(guidance.LAW_MODULES_ENV, None)
    guidance._SEEN.update(seen)
    if "crab-los" in guidance._USER:
        guidance.unregister_law("crab-los")
    guidance._LOADED.clear()
    guidance._LOADED.update(loaded)
    for name in [n for n in sys.modules if n.startswith("amsv_law_")]:
        del sys.modules[name]


def _case(tmp_path, law="crab-los") -> pathlib.Path:
    text = SHIPPED.read_text().replace('law = "alos"', f'law = "{law}"')
    text = text.replace("steady_start = 666.6666666666666", "steady_start = 100.0\nduration = 300.0")
    case = tmp_path / "case.toml"
    case.write_text(text)
    return case


def test_law_module_on_the_command_line(law_file, tmp_path, capsys):
    case = _case(tmp_path)
    assert main(["validate", str(case)]) == 2  # unknown without it, named
    assert "crab-los" in capsys.readouterr().err
    assert main(["validate", "--law-module", str(law_file), str(case)]) == 0
    assert main(["run", "--law-module", str(law_file), str(case), "--out", str(tmp_path / "out"), "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "300 s simulated" in out
    assert os.environ[guidance.LAW_MODULES_ENV] == str(law_file)  # for the workers started later
    table = pd.read_parquet(tmp_path / "out" / "timeseries.parquet", columns=["t", "y_e", "crab_los_c"])
    assert abs(table["y_e"].iloc[-1]) < abs(table["y_e"].iloc[0])  # the law steered: the 30 m start closed in


def test_bad_law_modules_are_named(law_file, tmp_path, capsys):
    case = _case(tmp_path)
    empty = tmp_path / "empty.py"
    empty.write_text("x = 1\n")
    broken = tmp_path / "broken.py"
    broken.write_text("raise RuntimeError('boom')\n")
    for spec, words in ((str(tmp_path / "missing.py"), "no such file"), ("no_such_module_xyz", "cannot be imported"),
                        (str(empty), "registered no guidance law"), (str(broken), "RuntimeError: boom")):
        assert main(["validate", "--law-module", spec, str(case)]) == 2
        err = capsys.readouterr().err
        assert f"--law-module {spec}" in err and words in err
    assert os.environ[guidance.LAW_MODULES_ENV] == ""  # nothing that failed is handed on


def test_the_environment_variable_loads_laws_in_a_new_process(law_file, monkeypatch):
    """What a worker process does first (systems.executor): load_plugins with the caller's variable."""
    monkeypatch.setenv(guidance.LAW_MODULES_ENV, str(law_file))
    assert "crab-los" not in guidance._USER
    assert guidance.guidance_law("crab-los").name == "crab-los"  # found on first use
    assert guidance.guidance_laws()[-1] == "crab-los"


def test_an_installed_entry_point_is_registered_on_first_use(law_file, monkeypatch):
    module = law_file.parent / "crab_plugin.py"
    module.write_text(law_file.read_text().replace("\nregister_law(CRAB_LOS)\n", "\n"))  # the package only declares
    monkeypatch.syspath_prepend(str(law_file.parent))
    point = importlib.metadata.EntryPoint(name="crab-los", value="crab_plugin:CRAB_LOS", group=guidance.PLUGIN_GROUP)
    real = importlib.metadata.entry_points

    def entry_points(**selection):
        return [point] if selection.get("group") == guidance.PLUGIN_GROUP else real(**selection)

    monkeypatch.setattr(importlib.metadata, "entry_points", entry_points)
    monkeypatch.setitem(guidance._SEEN, "scanned", False)  # as in a new process
    try:
        assert "crab-los" in guidance.guidance_laws()
        assert guidance.guidance_law("crab-los").blocks["crab_los"].defaults["Delta_fx"] == 76.2
        # an entry point whose name is not its record's is refused by name
        wrong = importlib.metadata.EntryPoint(name="other-name", value="crab_plugin:CRAB_LOS",
                                              group=guidance.PLUGIN_GROUP)
        monkeypatch.setattr(importlib.metadata, "entry_points",
                            lambda **sel: [wrong] if sel.get("group") == guidance.PLUGIN_GROUP else real(**sel))
        assert "other-name" not in guidance.guidance_laws()  # scanned once per process: not seen yet
        with pytest.raises(ValueError, match="must name a GuidanceLaw called 'other-name'"):
            guidance.load_plugins()  # an explicit scan sees it
    finally:
        sys.modules.pop("crab_plugin", None)


@pytest.mark.slow
def test_a_campaign_on_dask_workers_runs_the_users_law(law_file, tmp_path):
    case = _case(tmp_path)
    assert main(["campaign", "--law-module", str(law_file), str(case), "--seeds", "1-2", "--out",
                 str(tmp_path / "camp"), "--quiet"]) == 0
    rows = pd.read_parquet(tmp_path / "camp" / "campaign.parquet")
    assert len(rows) == 2 and set(rows["law"]) == {"crab-los"} and rows["ye_rms_m"].notna().all()
