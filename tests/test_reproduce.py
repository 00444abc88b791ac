"""The one-command report: quick mode writes every file it lists."""

import json
import pathlib

import pytest

from amsv_blocks.analysis.studies.reproduce import STAGES, reproduce


#: The quick report's two campaigns (7 and 10 loop structures to compile, 280 s and 150 s of the quick
#: report's 530 s): the slow suite checks them by their own quick tests (``test_faults_study``,
#: ``test_fair_comparison``) and the whole quick report runs with ``-m report``.
CAMPAIGNS = ("fair_comparison", "faults")


def _stages(whole: bool) -> list:
    return [key for key, *_ in STAGES if whole or key not in CAMPAIGNS]


def _check_report(out, rep, stages) -> None:
    assert rep["files"], "the report lists no files"
    for f in rep["files"]:
        p = pathlib.Path(f)
        assert p.is_file() and p.stat().st_size > 0, f
    data = json.loads((out / "report.json").read_text())
    md = (out / "report.md").read_text()
    for key, title, *_ in STAGES:
        if key in stages:
            assert key in data and key in data["timings"] and data["timings"][key]["wall_s"] > 0, key
            assert f"## {title}" in md, title


@pytest.mark.slow
def test_quick_report_writes_every_listed_file_and_stage(tmp_path):
    stages = _stages(whole=False)
    rep = reproduce(tmp_path, quick=True, stages=stages, progress=False)
    _check_report(tmp_path, rep, stages)


@pytest.mark.report
def test_the_whole_quick_report(tmp_path):
    stages = _stages(whole=True)
    rep = reproduce(tmp_path, quick=True, progress=False)
    _check_report(tmp_path, rep, stages)


def test_one_short_stage_writes_its_files_and_the_report(tmp_path):
    rep = reproduce(tmp_path, quick=True, stages=["planning"], progress=False)
    data = json.loads((tmp_path / "report.json").read_text())
    assert "planning" in data and data["timings"]["planning"]["wall_s"] > 0
    assert rep["files"] and all(pathlib.Path(f).is_file() and pathlib.Path(f).stat().st_size > 0 for f in rep["files"])
    assert "## Multi-waypoint spiral path" in (tmp_path / "report.md").read_text()


def test_unknown_stage_rejected(tmp_path):
    with pytest.raises(ValueError, match="unknown stage"):
        reproduce(tmp_path, quick=True, stages=["nope"], progress=False)


def _numbers(data, out):
    """A stage's numbers without its timings (``*_ms``, wall times) and with its paths relative to ``out``."""
    if isinstance(data, dict):
        return {k: _numbers(v, out) for k, v in data.items()
                if not (k.endswith("_ms") or "wall" in k or "time_s" in k or "timing" in k)}
    if isinstance(data, list):
        return [_numbers(v, out) for v in data]
    return data.replace(str(out), "OUT") if isinstance(data, str) else data


def test_stages_on_workers_give_the_same_report(tmp_path):
    """Stages run at once on worker processes: the same numbers, sections and files as one after the other."""
    keys = ["planning", "waves"]
    one = reproduce(tmp_path / "one", quick=True, stages=keys, progress=False, jobs=1)
    two = reproduce(tmp_path / "two", quick=True, stages=keys, progress=False, jobs=2)
    for key in keys:
        assert _numbers(two[key], tmp_path / "two") == _numbers(one[key], tmp_path / "one")
        assert two["timings"][key]["cpu_s"] > 0  # the worker's own CPU time
    assert sorted(pathlib.Path(f).name for f in two["files"]) == sorted(pathlib.Path(f).name for f in one["files"])
    strip = lambda text: [ln for ln in text.splitlines() if "wall time" not in ln.lower() and not ln.startswith("| ")]
    assert strip((tmp_path / "two" / "report.md").read_text()) == strip((tmp_path / "one" / "report.md").read_text())
    with pytest.raises(ValueError, match="jobs must be an integer >= 1"):
        reproduce(tmp_path, quick=True, stages=keys, progress=False, jobs=0)
