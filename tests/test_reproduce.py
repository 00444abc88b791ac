"""The one-command report: quick mode writes every file it lists."""

import json
import pathlib

import pytest

from amsv_blocks.analysis.studies.reproduce import STAGES, reproduce


@pytest.fixture(scope="module")
def quick_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return out, reproduce(out, quick=True, progress=False)


@pytest.mark.slow
def test_quick_report_writes_every_listed_file(quick_report):
    out, rep = quick_report
    assert rep["files"], "the report lists no files"
    for f in rep["files"]:
        p = pathlib.Path(f)
        assert p.is_file() and p.stat().st_size > 0, f
    assert (out / "report.md").is_file() and (out / "report.json").is_file()


@pytest.mark.slow
def test_report_json_has_every_stage_and_timing(quick_report):
    out, _ = quick_report
    data = json.loads((out / "report.json").read_text())
    for key, *_ in STAGES:
        assert key in data and key in data["timings"]
        assert data["timings"][key]["wall_s"] > 0
    md = (out / "report.md").read_text()
    for _, title, *_ in STAGES:
        assert f"## {title}" in md


def test_one_short_stage_writes_its_files_and_the_report(tmp_path):
    rep = reproduce(tmp_path, quick=True, stages=["planning"], progress=False)
    data = json.loads((tmp_path / "report.json").read_text())
    assert "planning" in data and data["timings"]["planning"]["wall_s"] > 0
    assert rep["files"] and all(pathlib.Path(f).is_file() and pathlib.Path(f).stat().st_size > 0 for f in rep["files"])
    assert "## Multi-waypoint spiral path" in (tmp_path / "report.md").read_text()


def test_unknown_stage_rejected(tmp_path):
    with pytest.raises(ValueError, match="unknown stage"):
        reproduce(tmp_path, quick=True, stages=["nope"], progress=False)
