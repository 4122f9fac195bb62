"""Smoke runs of the benchmark scripts: they run to the end at tiny sizes and
print every figure.  No timing is asserted (CI machines vary)."""

from __future__ import annotations

import subprocess
import sys

import pytest

from .conftest import ROOT

BENCHMARKS = ROOT / "benchmarks"


def _smoke(script: str) -> str:
    path = BENCHMARKS / script
    if not path.exists():
        pytest.skip(f"{script} is not in benchmarks/")
    if "--smoke" not in path.read_text():
        pytest.skip(f"{script} has no --smoke mode")
    done = subprocess.run(
        [sys.executable, str(path), "--smoke"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,  # a guard against a hang, not a speed check
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_sweep_benchmark_smoke_run_prints_all_figures():
    out = _smoke("bench_sweep.py")
    for figure in (
        "nproc",
        "numpy",
        "OPENBLAS_CORETYPE",
        "OPENBLAS_L2_SIZE",
        "(1) SR4DOF CNMP map",
        "(2) per-point loop",
        "extrapolated to",
        "(3) floor",
        "(4) XY stage",
        "(5) XY stage",
        "peak RSS",
        "sweep vs per-point loop",
        "sweep vs floor",
        "the map of sr4dof_3d",
        "3-D map vs beams map",
    ):
        assert figure in out, figure
    ratios = out.split("Ratios and targets", 1)[1]
    assert ratios.count(" target ") == 7  # one row per target (diagnostic rows have none)


def test_scale_benchmark_smoke_run():
    out = _smoke("bench_scale.py")
    assert out.strip()


def test_startup_benchmark_smoke_run_prints_every_figure_with_its_ratio():
    out = _smoke("bench_startup.py")
    rows = {
        line.split()[0]: line for line in out.splitlines() if line.startswith(("baseline", "--help", "info "))
    }
    assert set(rows) == {"baseline", "--help", "info"}
    assert rows["baseline"].split()[2] == "1.00x"  # ratios are to the baseline measured in the same run
    assert "<= 2x" in rows["--help"] and "<= 6x" in rows["info"]
    assert "flexnet --help: none" in out  # --help imports no heavy module


def test_statics_benchmark_smoke_run_prints_both_solvers_and_the_targets():
    out = _smoke("bench_statics.py")
    for figure in (
        "minpack  evaluations",
        "newton   evaluations",
        "target <= 15 evaluations",
        "60-point sweep",
    ):
        assert figure in out, figure
    # the evaluation counts are deterministic (no timing): Newton needs at most 15 per case
    newton = next(line for line in out.splitlines() if line.strip().startswith("newton"))
    worst = int(newton.split("evaluations")[1].split("time")[0].split("/")[-1])
    assert worst <= 15
