"""The README's example runs and does what it says."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _python_blocks():
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def _fences(text):
    """``(language, body)`` of every fenced block, fences paired in order."""
    out, lang, body = [], None, []
    for line in text.splitlines():
        if line.startswith("```"):
            if lang is None:
                lang, body = line[3:].strip(), []
            else:
                out.append((lang, "\n".join(body)))
                lang = None
        elif lang is not None:
            body.append(line)
    return out


def test_readme_has_two_commands_and_ci_runs_the_test_one():
    text = (ROOT / "README.md").read_text()
    commands = [body for lang, body in _fences(text) if lang == ""]
    assert len(commands) == 2
    # the main command writes the report (the console script or its module)
    assert "amsv report" in commands[0] or "amsv_blocks.analysis.studies.reproduce" in commands[0]
    assert "pytest" in commands[1]
    assert commands[1] in (ROOT / ".ci" / "run").read_text()


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_readme_example_runs(capsys):
    blocks = _python_blocks()
    for block in blocks:  # every python block runs (the imports block names the public API)
        exec(compile(block, "README.md", "exec"), {})
    (example,) = [b for b in blocks if "print(" in b]
    assert len(example.strip().splitlines()) <= 22
    printed = float(capsys.readouterr().out.split()[-1])
    assert printed == pytest.approx(2.5, abs=0.01)
