"""The README's example runs and does what it says."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_two_commands_and_ci_runs_the_test_one():
    text = (ROOT / "README.md").read_text()
    commands = re.findall(r"```\n(.*?)\n```", text, flags=re.S)
    assert len(commands) == 2
    assert "amsv_blocks.analysis.studies.reproduce" in commands[0]
    assert "pytest" in commands[1]
    assert commands[1] in (ROOT / ".ci" / "run").read_text()


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_readme_example_runs(capsys):
    (block,) = _python_blocks()
    assert len(block.strip().splitlines()) <= 22
    exec(compile(block, "README.md", "exec"), {})
    printed = float(capsys.readouterr().out.split()[-1])
    assert printed == pytest.approx(2.5, abs=0.01)
