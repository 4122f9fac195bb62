"""docs/measurement-to-design.md runs: every ``flexnet`` command of its ``bash``
blocks exits 0 in a scratch folder, the fit it shows recovers the hidden values
of the synthetic data, the redesign it shows is feasible, and the data files are
exactly what benchmarks/tutorial_measurement.py writes."""

from __future__ import annotations

import importlib.util
import json
import re
import shlex
import shutil

import numpy as np
import pytest

from flexnet.format.frf import read_frf

from .conftest import MECHANISMS, ROOT
from .test_docs import tutorial_commands

PAGE = ROOT / "docs" / "measurement-to-design.md"
DATA = ROOT / "docs" / "data"
SCRIPT = ROOT / "benchmarks" / "tutorial_measurement.py"


def _script():
    """benchmarks/tutorial_measurement.py as a module (it is not a package)."""
    spec = importlib.util.spec_from_file_location("tutorial_measurement", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _run(main, capsys, line: str) -> tuple[int, str, str]:
    """Run one ``flexnet ...`` line in-process: (exit status, stdout, stderr)."""
    try:
        code = main(shlex.split(line, comments=True)[1:])
    except SystemExit as exc:  # argparse rejected the flags
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def commands() -> list[str]:
    return tutorial_commands(PAGE.read_text(encoding="utf-8"))


def test_the_page_shows_the_whole_story(commands):
    used = [shlex.split(c)[1] for c in commands]
    for sub in ("sensitivity", "identify", "zeros", "tolerance", "optimize", "design-asymmetry"):
        assert sub in used, sub
    assert any("--frf" in c and "--plot" in c for c in commands)
    assert (ROOT / "docs" / "measurement-to-design-fit.png").stat().st_size > 10_000


def test_the_data_are_what_their_script_writes(tmp_path):
    script = _script()
    written = script.write(tmp_path)
    assert [p.name for p in written] == [name for name, _, _ in script.FILES]
    for path in written:
        fresh, shipped = read_frf(path), read_frf(DATA / path.name)
        np.testing.assert_array_equal(fresh.frequency_hz, shipped.frequency_hz)
        np.testing.assert_allclose(fresh.response, shipped.response, rtol=1e-12, atol=0)
        assert shipped.unit == "m/N" and len(shipped) == 240


def test_every_command_runs_and_the_results_hold(commands, tmp_path, monkeypatch, capsys):
    from flexnet.cli.app import main

    shutil.copytree(MECHANISMS, tmp_path / "mechanisms")
    shutil.copytree(DATA, tmp_path / "docs" / "data")
    monkeypatch.chdir(tmp_path)
    fit = next(c for c in commands if " identify " in c and "--frf" in c and "--fit m_secondary,dm23" in c)
    printed = {}
    for line in commands:
        code, out, err = _run(main, capsys, line)
        assert code == 0, f"`{line}` exited {code}:\n{err}"
        printed[line] = out
    assert (tmp_path / "fit.png").stat().st_size > 10_000

    code, out, err = _run(main, capsys, fit + " --json")  # the page's fit once more, as JSON
    assert code == 0, err
    identified = json.loads(out)
    assert identified["converged"] and identified["rank"] == identified["unknowns"] == 3
    for name, truth in _script().HIDDEN.items():
        # 3 reported standard deviations: exceeded with probability 0.3 % if the std is honest
        assert abs(identified["parameters"][name] - truth) <= 3 * identified["std"][name], name
        assert identified["determined"][name]

    optimized = printed[next(c for c in commands if " optimize " in c)]
    assert "(feasible)" in optimized.splitlines()[0], optimized
    assert re.search(r"p-cnmp <= 0\.01: met", optimized), optimized
    # the fresh plain Monte Carlo agrees: its 95 % upper bound is below the target too
    upper = float(re.search(r"95 % upper bound ([0-9.e-]+)\)", optimized).group(1))
    assert upper < 0.01, optimized
