"""Start-up (issue 13): commands load only what they use, the library never
imports the CLI, figures leave matplotlib's backend alone, and a missing
optional package is a user error naming the extra.  Wall times are measured
by benchmarks/bench_startup.py, not asserted here."""

from __future__ import annotations

import json
import re
import subprocess
import sys

import pytest

from .conftest import ROOT, SR4DOF

PACKAGE = ROOT / "flexnet"

_PROBE = """
import json, sys
{code}
print(json.dumps(sorted(sys.modules)), file=sys.stderr)
"""


def loaded_modules(code: str, env: dict | None = None) -> set[str]:
    """Every module a fresh interpreter has imported after running ``code``."""
    done = subprocess.run(
        [sys.executable, "-c", _PROBE.format(code=code)], capture_output=True, text=True, cwd=ROOT, env=env
    )
    assert done.returncode == 0, done.stderr
    return set(json.loads(done.stderr.strip().splitlines()[-1]))


def _cli(*argv: str) -> str:
    return f"from flexnet.cli import main\ntry:\n    main({list(argv)!r})\nexcept SystemExit:\n    pass"


NUMERICAL = {"numpy", "scipy", "networkx", "pydantic", "pint", "matplotlib", "sympy", "xarray", "dask"}
#: What no structure command needs (plots, statistics, optimisation, optional extras).
PRESENTATION_AND_EXTRAS = {
    "matplotlib",
    "scipy.stats",
    "scipy.signal",
    "sympy",
    "xarray",
    "control",
    "openseespy",
    "tqdm",
}


def test_help_and_import_load_nothing_numerical():
    for code in (_cli("--help"), "import flexnet", _cli("new", "dpfm")):
        assert not NUMERICAL & loaded_modules(code), code


def test_info_loads_no_plotting_statistics_or_extras():
    loaded = loaded_modules(_cli("info", str(SR4DOF)))
    assert "flexnet.model.mechanism" in loaded  # the probe really ran the command
    assert not PRESENTATION_AND_EXTRAS & loaded


def test_the_library_never_imports_the_cli():
    importers = [
        path.relative_to(ROOT).as_posix()
        for path in PACKAGE.glob("*.py")
        if path.name not in ("cli.py", "__main__.py")
        and re.search(
            r"^\s*(from \.cli import|from \. import cli|import flexnet\.cli|from flexnet\.cli)",
            path.read_text(),
            re.M,
        )
    ]
    assert not importers
    loaded = loaded_modules(
        "import flexnet.viz.report, flexnet.studies, flexnet.viz.figures, flexnet.viz.drawing, flexnet.studies.sweep"
    )
    assert "flexnet.cli" not in loaded and "flexnet.cli" not in loaded


def test_figures_do_not_switch_the_matplotlib_backend(tmp_path):
    code = (
        "import matplotlib\n"
        "from flexnet.viz.figures import new_figure, save\n"
        "import flexnet.viz.drawing\n"
        f"save(new_figure((2, 2)), {str(tmp_path / 'f.png')!r})\n"
        "assert matplotlib.get_backend() == 'svg', matplotlib.get_backend()\n"
    )
    import os

    loaded_modules(code, env={**os.environ, "MPLBACKEND": "svg"})
    assert (tmp_path / "f.png").stat().st_size > 0


@pytest.mark.parametrize(
    ("module", "argv", "extra"),
    [
        (
            "xarray",
            ["sweep", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0:0.1:3", "--out", "r.nc"],
            "netcdf",
        ),
        (
            "dask",
            ["sweep", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0:0.1:3", "--backend", "dask"],
            "dask",
        ),
        ("sympy", ["symbolic", SR4DOF], "symbolic"),
    ],
    ids=["netcdf", "dask", "symbolic"],
)
def test_a_missing_extra_is_a_user_error_naming_it(run_cli, monkeypatch, tmp_path, module, argv, extra):
    monkeypatch.chdir(tmp_path)
    for name in [m for m in sys.modules if m == module or m.startswith(f"{module}.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, module, None)  # `import module` now raises ImportError
    code, out, err = run_cli(*argv)
    assert code == 2
    assert f"pip install 'flexnet[{extra}]'" in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1
    assert not (tmp_path / "r.nc").exists()
