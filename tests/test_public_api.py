"""The public API: what users import keeps working.

* Every public name of the flat layout (``tests/data/public_api_flat_layout.json``:
  the ``__all__`` of every module before the regrouping into families) still
  imports from its old path, with a DeprecationWarning, and is the very object
  of its new home (docs/architecture.md, "Old module paths").
* Every ``from flexnet… import …`` line of the README and the docs runs, with no
  DeprecationWarning: the docs use the new paths.
* Every name in an ``__all__`` of the package exists and has a docstring.
"""

from __future__ import annotations

import importlib
import inspect
import json
import pkgutil
import re
import warnings
from pathlib import Path

import pytest

import flexnet

ROOT = Path(__file__).resolve().parents[1]
FLAT = json.loads((ROOT / "tests" / "data" / "public_api_flat_layout.json").read_text())
#: Modules whose path is unchanged (names re-exported by the new package).
UNCHANGED = {"flexnet", "flexnet.errors", "flexnet.analysis", "flexnet.paper"}
#: Names that moved out of a package which kept its path.
MOVED_OUT = {
    "flexnet.studies": {"Table2Result", "table2_phase_drops"},
    "flexnet.cli": set(FLAT["flexnet.cli"]) - {"main"},
}


def _old_names():
    for module, names in sorted(FLAT.items()):
        for name in names:
            yield module, name


@pytest.mark.parametrize("module, name", list(_old_names()))
def test_every_name_of_the_flat_layout_still_imports(module, name):
    import sys

    from flexnet import _compat

    deprecated = module not in UNCHANGED and not (module in MOVED_OUT and name not in MOVED_OUT[module])
    if module in _compat.MOVED_MODULES:
        sys.modules.pop(module, None)  # an old module warns when it is first imported
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        old = getattr(importlib.import_module(module), name)
    said = [str(w.message) for w in caught if issubclass(w.category, DeprecationWarning)]
    if deprecated:
        assert said and all("is deprecated; use flexnet." in s for s in said), (module, name, said)
    else:
        assert not said, said
    # the object is the one of the new home the warning names (or of the same module)
    location = _compat.MOVED_NAMES.get(module, {}).get(name) or _compat.MOVED_ATTRIBUTES.get(module, {}).get(
        name
    )
    if location is None and _compat.MOVED_MODULES.get(module):
        location = f"{_compat.MOVED_MODULES[module]}:{name}"
    if location is not None:
        home, _, attribute = location.partition(":")
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            new = getattr(importlib.import_module(home), attribute)
        # the same object, or for a table now derived from the element registry the same content
        assert old is new or (isinstance(old, (dict, tuple)) and old == new)


def test_an_old_module_path_warns_once_and_names_the_new_one():
    import sys

    sys.modules.pop("flexnet.linear", None)
    with pytest.warns(DeprecationWarning, match=r"flexnet\.linear is deprecated; use flexnet\.model\.linear"):
        import flexnet.linear  # noqa: F401
    from flexnet.model.linear import LinearModel

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        from flexnet.linear import LinearModel as again  # cached: no second warning
    assert again is LinearModel


def test_an_unknown_name_of_an_old_module_is_an_attribute_error():
    import sys

    sys.modules.pop("flexnet.sweep", None)
    with pytest.warns(DeprecationWarning):
        old = importlib.import_module("flexnet.sweep")
    with pytest.raises(AttributeError, match="no attribute 'nothing'"):
        old.nothing  # noqa: B018


def _doc_imports() -> list[str]:
    lines = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for block in re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), flags=re.S):
            for line in block.splitlines():
                text = line.strip().removeprefix(">>> ")
                if re.match(r"(from flexnet[\w.]* import |import flexnet)", text):
                    lines.append(text.split("#")[0].strip())
    return sorted(set(lines))


@pytest.mark.parametrize("line", _doc_imports())
def test_the_imports_the_docs_show_work_without_a_warning(line):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        exec(line, {})


def test_the_docs_show_imports():
    assert len(_doc_imports()) >= 5


def _modules() -> list[str]:
    names = ["flexnet"]
    for info in pkgutil.walk_packages(flexnet.__path__, "flexnet."):
        if info.name.startswith("flexnet.mechanisms") or info.name.endswith("__main__"):
            continue
        if info.name == "flexnet.checks.symbolic":
            pytest.importorskip("sympy")
        names.append(info.name)
    return names


def test_every_public_name_exists_and_says_what_it_is():
    missing, undocumented = [], []
    for module_name in _modules():
        module = importlib.import_module(module_name)
        assert module.__doc__, f"{module_name} has no docstring"
        for name in getattr(module, "__all__", []):
            if not hasattr(module, name):
                missing.append(f"{module_name}.{name}")
                continue
            value = getattr(module, name)
            own = inspect.isfunction(value) or inspect.isclass(value)
            if own and not (value.__doc__ or "").strip():
                undocumented.append(f"{module_name}.{name}")
    assert not missing, missing
    assert not undocumented, undocumented


def test_the_family_packages_name_what_most_scripts_need():
    from flexnet import analysis, studies
    from flexnet.studies import sweep

    assert {"modes", "zeros", "frequency_response", "discriminant", "ChannelZeros", "Modes"} <= set(
        analysis.__all__
    )
    assert {"cnmp_map", "veering", "tolerance", "ToleranceOptions", "design_asymmetry"} <= set(
        studies.__all__
    )
    assert {"sweep", "SweepResult"} <= set(sweep.__all__)
    assert {"load", "loads", "Mechanism", "LinearModel"} <= set(flexnet.__all__)
