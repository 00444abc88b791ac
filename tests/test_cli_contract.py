"""One error contract for every command: 0 ok, 1 failed run, 2 bad input (named), 130 interrupted; no traceback.

And ``amsv validate`` checks everything ``amsv run`` will, so a file that validates runs.
"""

from __future__ import annotations

import pytest
from PIL import Image

from amsv_blocks.app import cli
from amsv_blocks.app.cli import main
from amsv_blocks.app.scenario_file import ScenarioFileError, parse_scenario
from test_cli import SMALL

COMMANDS = {  # each command's arguments after the file (None: the command takes no file)
    "run": ["--quiet"],
    "plan": [],
    "campaign": ["--seeds", "1", "--quiet", "--in-process"],
    "report": None,
}


@pytest.fixture
def small(tmp_path):
    f = tmp_path / "small.toml"
    f.write_text(SMALL)
    return f


def _one_line_error(capsys, *named):
    err = capsys.readouterr().err.strip()
    assert "Traceback" not in err and len(err.splitlines()) == 1, err
    for n in named:
        assert n in err, err
    return err


@pytest.mark.parametrize("command", sorted(COMMANDS))
@pytest.mark.parametrize("where", ["a file", "under a file"])
def test_out_naming_a_file_is_bad_input_for_every_command(small, tmp_path, capsys, command, where):
    # was: a traceback and exit 1 (FileExistsError / NotADirectoryError)
    blocker = tmp_path / "taken"
    blocker.write_text("a user's file")
    out = blocker if where == "a file" else blocker / "run"
    extra = COMMANDS[command]
    argv = [command] + ([] if extra is None else [str(small)]) + ["--out", str(out)] + (extra or [])
    assert main(argv) == 2
    _one_line_error(capsys, f"amsv {command}: error: --out", str(blocker))
    assert blocker.read_text() == "a user's file"


def _case(tmp_path, change=None, extra=""):
    text = SMALL if change is None else SMALL.replace(*change)
    f = tmp_path / "case.toml"
    f.write_text(text + extra)
    return f


# each was "ok" from validate and then an error (or a traceback) from run
REFUSED = {
    "obstacle on the start": (("circle = [300, 40, 30]", "circle = [0, 0, 30]"), "", "start_blocked"),
    "obstacle on a waypoint": (("circle = [300, 40, 30]", "circle = [600, 100, 30]"), "", "target_blocked"),
    "missing image": (("circle = [300, 40, 30]", 'image = "none.png"\nresolution = 2.0'), "",
                      '[[obstacles]] #1 image = "none.png": no such file'),
    "text file named .png": (("circle = [300, 40, 30]", 'image = "fake.png"\nresolution = 2.0'), "",
                             '[[obstacles]] #1 image = "fake.png": cannot be read as an image'),
    "s0 past the route": (("duration = 120", "duration = 120\ns0 = 5000"), "",
                          "[run] s0 = 5000.0: lies at or past the end of the route"),
    "end_margin past the route": (("duration = 120", "end_margin = 5000"), "",
                                  "[run] end_margin = 5000.0: the route (1294 m) is too short"),
    "start beyond the divergence guard": (("y_e0 = 10", "y_e0 = 1000"), "",
                                          "[run] y_e0 = 1000.0: starts at or beyond the divergence guard of 300 m"),
    "start on the divergence guard": (("y_e0 = 10", "y_e0 = -300"), "", "[run] y_e0 = -300.0: starts at or beyond"),
    "current faster than the ship": (("current_speed = 0.3", "current_speed = 5"), "",
                                     "[sea] current_speed = 5.0: Scenario.current_speed = 5.0 m/s is not below "
                                     "the ship's speed"),
    "waves beyond the model": (("hs = 2.0", "hs = 20.0"), "", "[sea] hs = 20.0: out of range, must lie in (0, 14] "
                                                              "m (the top of the WMO sea-state code"),
    "duration past the route": (("duration = 120", "duration = 3000"), "",
                                "[run] duration = 3000.0: longer than the route: its 1294 m from s0 = 0 m take "
                                "518 s at [run] speed = 2.5 m/s"),
    "steady_start past the duration": (("duration = 120", "duration = 120\nsteady_start = 200"), "",
                                       "[run] steady_start = 200.0: the steady-state metrics window [200, 120] s "
                                       "spans 0 s, fewer than 60 s"),
    "a window under a minute": (("duration = 120", "duration = 100"), "", "[run] steady_start = 50.0"),
}


@pytest.mark.parametrize("name", sorted(REFUSED))
def test_validate_refuses_what_run_would_refuse(tmp_path, capsys, name):
    change, extra, named = REFUSED[name]
    (tmp_path / "fake.png").write_text("this is text, not a PNG")
    f = _case(tmp_path, change, extra)
    assert main(["validate", str(f)]) == 2
    _one_line_error(capsys, str(f), named)
    out = tmp_path / "out"
    assert main(["run", str(f), "--out", str(out), "--quiet"]) == 2  # the same refusal, nothing written
    _one_line_error(capsys, named)
    assert not out.exists()


def test_validate_opens_a_real_image(tmp_path, capsys):
    img = Image.new("L", (300, 160), 255)  # 1500 x 800 m of water at 5 m per pixel from (-200, -200)
    img.paste(0, (80, 50, 90, 60))  # a 50 m island at x 200-250 m, y 300-350 m, off the route
    img.save(tmp_path / "chart.png")
    f = _case(tmp_path, ("circle = [300, 40, 30]", 'image = "chart.png"\nresolution = 5.0\norigin = [-200, -200]'))
    assert main(["validate", str(f)]) == 0
    assert "1 obstacle(s)" in capsys.readouterr().out


def test_a_run_too_big_for_memory_is_refused_with_what_would_fit():
    # was a MemoryError after planning: the run would keep every signal of every sample
    from amsv_blocks.app.scenario_file import check_case

    sf = parse_scenario(SMALL.replace("duration = 120", "duration = 500"), source="big.toml")
    chk = check_case(sf)
    assert chk.n_samples == 40001 and chk.memory_bytes == pytest.approx(40001 * chk.n_signals * 8 * 3.0)
    with pytest.raises(ScenarioFileError) as err:
        check_case(sf, available_bytes=chk.memory_bytes)
    text = str(err.value)
    assert text.startswith("big.toml: [run] duration = 500.0: the run would keep")
    assert "give at most 375 s" in text and "keep = ['y_e', 'x_e'," in text and "which would fit" in text


def test_a_file_that_validates_runs(small, tmp_path, capsys):
    assert main(["validate", str(small)]) == 0
    out = capsys.readouterr().out
    assert "120 s, steady window from 60 s" in out and "samples, about" in out
    assert main(["run", str(small), "--out", str(tmp_path / "o"), "--quiet"]) == 0


def test_campaign_exits_1_when_any_seed_diverged_with_a_count(small, tmp_path, capsys):
    # was exit 0 with every seed diverged
    small.write_text(SMALL.replace("[run]", "[guidance]\nDelta = 0.1\n[run]"))
    assert main(["campaign", str(small), "--seeds", "1-2", "--out", str(tmp_path / "c"), "--quiet",
                 "--in-process"]) == 1
    captured = capsys.readouterr()
    assert captured.out.strip().splitlines()[-1].endswith("(2 runs, 2 diverged)")
    assert captured.err.strip().splitlines()[-1] == "amsv campaign: 2 of 2 seed(s) failed (2 diverged)"
    assert "Traceback" not in captured.err


@pytest.mark.parametrize("command", ["run", "plan", "validate", "campaign", "report"])
def test_interrupts_and_internal_errors_keep_the_contract(monkeypatch, small, tmp_path, capsys, command):
    def interrupted(args):
        raise KeyboardInterrupt

    def bug(args):
        raise TypeError("unsupported operand")

    args = {"run": [str(small), "--out", str(tmp_path / "o")], "plan": [str(small), "--out", str(tmp_path / "o")],
            "validate": [str(small)], "campaign": [str(small), "--seeds", "1", "--out", str(tmp_path / "o")],
            "report": ["--out", str(tmp_path / "o")]}[command]
    parser = cli.build_parser

    def patched(fn):
        def build():
            ap = parser()
            sub = next(a for a in ap._actions if a.dest == "command")
            sub.choices[command].set_defaults(func=fn)
            return ap
        return build

    monkeypatch.setattr(cli, "build_parser", patched(interrupted))
    assert main([command, *args]) == 130
    assert _one_line_error(capsys) == f"amsv {command}: interrupted"
    monkeypatch.setattr(cli, "build_parser", patched(bug))
    assert main([command, *args]) == 3
    assert "internal error: TypeError: unsupported operand" in _one_line_error(capsys)
    assert main(["--debug", command, *args]) == 3
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "TypeError: unsupported operand" in err
    assert main([command, *args, "--debug"]) == 3
    assert "Traceback" in capsys.readouterr().err


def test_exit_codes_are_documented_once():
    assert cli.EXIT_CODES == {0: cli.EXIT_CODES[0], 1: cli.EXIT_CODES[1], 2: cli.EXIT_CODES[2],
                              3: cli.EXIT_CODES[3], 130: cli.EXIT_CODES[130]}
    import pathlib

    page = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    for code in cli.EXIT_CODES:
        assert f"| {code} |" in page
