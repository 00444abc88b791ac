"""The defaults the docs quote are the code's: a changed default fails here until its page is updated."""

from __future__ import annotations

import importlib
import math
import pathlib
import re
import tomllib

import pytest

DOCS = pathlib.Path(__file__).resolve().parents[1] / "docs"


def _table_rows(text: str, heading: str) -> list[list[str]]:
    """The body rows of the first Markdown table after ``heading`` (cells stripped)."""
    start = text.index(heading)
    rows, seen = [], False
    for line in text[start:].splitlines()[1:]:
        if line.startswith("|"):
            seen = True
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not set("".join(cells)) <= set("-: "):
                rows.append(cells)
        elif seen:
            break
    return rows[1:]  # less the header


def _number(cell: str):
    """The first number of a cell (``inf`` included), or None."""
    m = re.match(r"`?(-?(?:\d+(?:\.\d*)?(?:e-?\d+)?|inf))\b", cell.strip())
    return None if m is None else float(m.group(1))


#: Keys a file leaves automatic when it does not set them (the written file omits them):
#: the value the page quotes is the bound of the rule.
AUTOMATIC = {
    # the steady-state window starts at min(600 s, half the run)
    ("run", "steady_start"): lambda: __import__("amsv_blocks.systems", fromlist=["x"]).PAPER_SCENARIO.steady_start_s,
}


def _file_defaults() -> dict:
    """Every setting of a file that gives only a route, as ``scenario_to_toml`` writes it."""
    from amsv_blocks.app.scenario_file import parse_scenario, scenario_to_toml

    case = parse_scenario("[route]\nwaypoints = [[0, 0], [1000, 0]]\n", source="minimal.toml")
    return tomllib.loads(scenario_to_toml(case))


def test_scenario_file_defaults_are_the_code_s():
    """docs/scenario_files.md's key table: every default it gives as a number or word is the parsed default."""
    rows = _table_rows((DOCS / "scenario_files.md").read_text(), "## Tables and keys")
    defaults = _file_defaults()
    from amsv_blocks.planning import DEFAULT_K
    from amsv_blocks.planning.planner import plan_path
    import inspect

    planner = {k: v.default for k, v in inspect.signature(plan_path).parameters.items()
               if v.default is not inspect.Parameter.empty}
    planner["K"] = DEFAULT_K
    table, checked, wrong = "", 0, []
    for cells in rows:
        if cells[0]:
            table = cells[0].strip("`[]")
        keys = re.findall(r"`([A-Za-z_0-9]+)`", cells[1])
        if len(keys) != 1 or "," in cells[1]:
            continue
        key, cell = keys[0], cells[-1]
        words = {"false": False, "true": True}
        if cell in words or (cell.startswith('`"') and cell.endswith('"`')):
            doc = words.get(cell, cell.strip('`"'))
        else:
            doc = _number(cell)
        if doc is None:
            continue  # "none", "to end_margin before the end ...": not a value
        if table == "route" and key in planner:
            code = defaults.get("route", {}).get(key, planner[key])
        elif (table, key) in AUTOMATIC and key not in defaults.get(table, {}):
            code = AUTOMATIC[table, key]()
        else:
            assert table in defaults and key in defaults[table], f"[{table}] {key}: not a setting the code writes"
            code = defaults[table][key]
        checked += 1
        same = doc == code if isinstance(doc, (bool, str)) else math.isclose(float(code), doc, rel_tol=1e-9)
        if not same:
            wrong.append(f"[{table}] {key}: the page says {cell}, the code {code!r}")
    assert checked >= 20
    assert not wrong, "docs/scenario_files.md is stale:\n" + "\n".join(wrong)


def _block_defaults() -> dict[str, dict]:
    """Block name -> its module's ``DEFAULT_PARAMS``, for every block the loops can contain."""
    from amsv_blocks.systems import wiring

    from amsv_blocks.guidance import guidance_law

    registry = dict(wiring.COMMON_BLOCKS)
    registry.update({"nav": wiring.NAV_BLOCK} if isinstance(wiring.NAV_BLOCK, tuple) else {})
    out = {name: importlib.import_module(module).DEFAULT_PARAMS for name, (module, _) in registry.items()}
    for law in wiring.GUIDANCE_LAWS:
        out.update({name: block.defaults for name, block in guidance_law(law).blocks.items()})
    return out


def test_block_default_gains_are_the_code_s():
    """docs/blocks.md's "Default gains": each key is in the block named, with the value given."""
    rows = _table_rows((DOCS / "blocks.md").read_text(), "## Default gains")
    blocks = _block_defaults()
    checked, wrong = 0, []
    for cells in rows:
        keys = re.findall(r"`([A-Za-z_0-9]+)`", cells[0])
        values = [_number(v) for v in cells[2].split(",")]
        if not keys or None in values:
            continue  # nominal_params(): a function, not a number
        if len(values) == 1:
            values = values * len(keys)
        names = [b.strip() for b in cells[1].split(",")]
        # "`k_alos`, `k_ilos` | alos, ilos": one key per block, in order; else every key in every block
        pairs = [[b] for b in names] if len(names) == len(keys) > 1 else [names] * len(keys)
        for key, value, owners in zip(keys, values, pairs):
            for block in owners:
                params = blocks.get(block)
                if params is None or key not in params:
                    wrong.append(f"{key}: the page names block {block!r}, which has no such key")
                    continue
                checked += 1
                if not math.isclose(float(params[key]), value, rel_tol=1e-9):
                    wrong.append(f"{key} ({block}): the page says {value:g}, the code {params[key]!r}")
    assert checked >= 25
    assert not wrong, "docs/blocks.md is stale:\n" + "\n".join(wrong)


@pytest.mark.parametrize(
    "page, pattern, value",
    [
        # the step every run uses
        ("wear.md", r"`dt_s = ([\d.]+) s`", lambda: __import__("amsv_blocks.systems", fromlist=["x"]).PAPER_SCENARIO.dt_s),
        # the avoidance's safe distance
        ("tutorial.md", r"\(([\d.]+) m by default,\s*`\[avoidance\] D_safe`\)",
         lambda: __import__("amsv_blocks.avoidance", fromlist=["x"]).DEFAULT_PARAMS["D_safe"]),
        # the supply vessel's thrusters
        ("tutorial.md", r"yaw moment clipped at the supply vessel's [\d.]+ MN and ([\d.]+) MN m",
         lambda: __import__("amsv_blocks.actuator", fromlist=["x"]).SUPPLY_TAU_R_MAX / 1e6),
        ("tutorial.md", r"clipped at the supply vessel's ([\d.]+) MN and",
         lambda: round(__import__("amsv_blocks.actuator", fromlist=["x"]).SUPPLY_TAU_U_MAX / 1e6, 1)),
    ],
)
def test_quoted_numbers_are_the_code_s(page, pattern, value):
    """A number a page quotes from the code (its default step, D_safe, the thruster limits) is the code's."""
    text = (DOCS / page).read_text()
    found = re.findall(pattern, text, flags=re.S)
    assert found, f"{page}: {pattern!r} no longer matches; update this test with the page"
    for number in found:
        assert math.isclose(float(number), float(value()), rel_tol=1e-9), f"{page} says {number}, the code {value()}"
