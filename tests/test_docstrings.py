"""numpydoc's validator over the public API: every name in each public module's ``__all__``.

As python-control's ``docstrings_test.py`` does, only the errors that matter
for a reader fail the test (:data:`CHECKED`): no docstring, no summary,
unknown or misordered sections, parameters undocumented, documented but not
in the signature, out of order or without a type, and no Returns / Yields
section on a function that returns / yields a value. Style codes (summary
wording, full stops, See Also, Examples) are not checked.

Conventions of this project the validator does not know:

* block factories document their signals in ``States`` / ``Inputs`` /
  ``Outputs`` sections (DESIGN.md): those section names are allowed;
* a dataclass documents its fields under ``Attributes``: a field documented
  there counts as a documented constructor parameter;
* a property's value is described in its summary, not a Returns section.

:data:`PENDING` is the stated allow-list: modules still being reworked on
other branches, checked (so the report below lists their errors) but not
failing. Remove a module from it once its docstrings pass.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

numpydoc_validate = pytest.importorskip("numpydoc.validate")
from numpydoc.docscrape import ClassDoc  # noqa: E402

CHECKED = {"GL06", "GL07", "GL08", "SS01", "PR01", "PR02", "PR03", "PR04", "PR10", "RT01", "YD01"}
EXTRA_SECTIONS = {"States", "Inputs", "Outputs"}

#: Modules whose docstrings are not yet clean; owned elsewhere (see the module docstring).
PENDING: set[str] = set()  # every public module passes now


def public_modules() -> list[str]:
    """Every importable module of the package whose dotted name has no ``_`` part."""
    import amsv_blocks

    names = []
    roots = [("amsv_blocks", amsv_blocks.__path__)]
    for sub in ("systems", "analysis", "app"):
        roots.append((f"amsv_blocks.{sub}", importlib.import_module(f"amsv_blocks.{sub}").__path__))
    for prefix, path in roots:
        names.append(prefix)
        for info in pkgutil.walk_packages(path, prefix + "."):
            if not any(part.startswith("_") for part in info.name.split(".")[1:]):
                names.append(info.name)
    return sorted(set(names))


def _targets(module_name: str) -> list[str]:
    mod = importlib.import_module(module_name)
    out = []
    for name in getattr(mod, "__all__", ()):
        obj = getattr(mod, name)
        if not (inspect.isfunction(obj) or inspect.isclass(obj)) or obj.__module__ != module_name:
            continue  # data, or a name re-exported from where it is checked
        out.append(f"{module_name}.{name}")
        if inspect.isclass(obj):
            for attr, value in vars(obj).items():
                if not attr.startswith("_") and (inspect.isfunction(value) or isinstance(
                        value, (classmethod, staticmethod, property))):
                    out.append(f"{module_name}.{name}.{attr}")
    return out


def _resolve(path: str):
    module, _, rest = path.partition(".")
    parts = path.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        for p in parts[i:]:
            obj = inspect.getattr_static(obj, p) if isinstance(obj, type) else getattr(obj, p)
        return obj
    raise ImportError(path)


def errors_of(path: str) -> list[str]:
    """The checked numpydoc errors of one object, after this project's conventions."""
    res = numpydoc_validate.validate(path)
    obj = _resolve(path)
    sections = set(re.findall(r"^\s*([A-Z][A-Za-z ]+)\n\s*-{3,}\s*$", inspect.getdoc(obj) or "", flags=re.M))
    errs = []
    for code, msg in res["errors"]:
        if code not in CHECKED:
            continue
        if code == "GL06" and any(f'"{s}"' in msg for s in EXTRA_SECTIONS):
            continue
        if code == "GL07" and sections & EXTRA_SECTIONS:
            continue
        if code == "RT01" and isinstance(obj, property):
            continue
        if code == "PR01" and inspect.isclass(obj):
            documented = {n.strip() for item in ClassDoc(obj)["Attributes"] for n in item.name.split(",")}
            missing = set(re.findall(r"'\*{0,2}(\w+)'", msg)) - documented
            if not missing:
                continue
            msg = f"Parameters {sorted(missing)} not documented"
        errs.append(f"{code} {msg}")
    return errs


MODULES = public_modules()


@pytest.mark.parametrize("module", MODULES)
def test_public_docstrings(module):
    failures = {p: e for p in _targets(module) if (e := errors_of(p))}
    if module in PENDING:
        if failures:
            pytest.xfail(f"allow-listed ({len(failures)} object(s) to fix): " + "; ".join(sorted(failures)))
        return
    assert not failures, "\n".join(f"{p}: {e}" for p, e in sorted(failures.items()))


def test_allow_list_names_real_modules():
    assert PENDING <= set(MODULES), sorted(PENDING - set(MODULES))


def test_every_public_module_is_in_the_api_reference():
    """A new module gets an API page: the site's hook makes one for every public module."""
    import importlib.util
    import pathlib

    hook = pathlib.Path(__file__).resolve().parents[1] / "docs" / "hooks" / "api_pages.py"
    spec = importlib.util.spec_from_file_location("docs_hook_api_pages", hook)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    listed = set(module.public_modules())
    missing = [m for m in MODULES if m not in listed]
    assert not missing, f"no API page for: {missing}"
