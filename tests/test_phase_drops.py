"""The inverse of Table 2 (flexnet.studies.phase_drops, ``flexnet identify
--phase-drops``): the smallest secondary-mass deviations of the XY stage that
reproduce the phase drops of the paper's Fig. 1(b) (0°, 360° and 720° at
Yms = 0, 1.5 and 3 mm, L = 47.5 mm)."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import flexnet
from flexnet.analysis import zeros
from flexnet.studies.phase_drops import Observation, explain_phase_drops

SECONDARY = [f"dm{c}" for c in "abcdefgh"]
L_MM = 47.5
FIG1B = [
    Observation({"Ymso": 0.0}, 0.0),
    Observation({"Ymso": 1.5 / L_MM}, 360.0),
    Observation({"Ymso": 3.0 / L_MM}, 720.0),
]


@pytest.fixture(scope="module")
def xy():
    return flexnet.load("mechanisms/xy_stage.yaml")


@pytest.fixture(scope="module")
def fit(xy):
    return explain_phase_drops(xy, "Fx", "Xms", SECONDARY, FIG1B, rays=120, refine=2, seed=3)


def _drops(mech, deviations):
    return [
        zeros(mech.with_parameters(**deviations, **o.operating).linearize(), "Fx", "Xms").phase_drop_deg
        for o in FIG1B
    ]


def test_the_smallest_pattern_reproduces_fig_1b(xy, fit):
    best = fit.best
    assert best is not None and best.drops_deg == [0.0, 360.0, 720.0]
    assert _drops(xy, best.deviations) == [0.0, 360.0, 720.0]
    assert best.norm == pytest.approx(np.linalg.norm(list(best.deviations.values())))


def test_it_lies_on_the_boundary_of_the_reproducing_set(xy, fit):
    """t* is the first radius along its ray: 2 % less and the drops are not all there."""
    shrunk = {k: 0.98 * v for k, v in fit.best.deviations.items()}
    assert _drops(xy, shrunk) != [0.0, 360.0, 720.0]


def test_far_smaller_than_the_papers_table_2(fit):
    """Table 2's row for 360° deviates the eight masses by 29 % in norm (the paper,
    Table 2); two percent suffice for all three drops of Fig. 1(b) at once."""
    from flexnet.paper import published

    row = next(r for r in published.TABLE2 if r.phase_drop_deg == 360.0)
    assert fit.best.norm < 0.1 * np.linalg.norm(list(row.deviations.values()))


def test_the_patterns_are_distinct_and_ascending(fit):
    norms = [p.norm for p in fit.patterns]
    assert norms == sorted(norms)
    for i, p in enumerate(fit.patterns):
        for q in fit.patterns[:i]:
            a, b = np.array(list(p.deviations.values())), np.array(list(q.deviations.values()))
            assert np.linalg.norm(a - b) > 0.25 * min(p.norm, q.norm)


def test_the_nominal_design_when_it_already_reproduces(xy):
    result = explain_phase_drops(xy, "Fx", "Xms", SECONDARY, [Observation({"Ymso": 0.0}, 0.0)])
    assert result.best.norm == 0.0 and "already reproduces" in result.notes[0]


def test_only_mass_parameters(xy):
    with pytest.raises(flexnet.ModelError, match="not a mass-only parameter"):
        explain_phase_drops(xy, "Fx", "Xms", ["L"], FIG1B)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flexnet", *args], capture_output=True, text=True)


def test_cli_json():
    run = _cli(
        "identify", "mechanisms/xy_stage.yaml", "--input", "Fx", "--output", "Xms",
        "--phase-drops", "Ymso=0:0,Ymso=0.0631579:720", "--fit", ",".join(SECONDARY),
        "--rays", "60", "--json",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["parameters"] == SECONDARY
    assert data["best"]["drops_deg"] == [0.0, 720.0]
    assert data["distinct_patterns"] == len(data["patterns"]) >= 1


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--phase-drops", "Ymso=0.03:90", "--fit", "dma"], ["--phase-drops", "multiple of 180"]),
        (["--phase-drops", "Ymso=0.03", "--fit", "dma"], ["--phase-drops", "NAME=VALUE:DROP"]),
        (["--phase-drops", "nope=0.03:360", "--fit", "dma"], ["--phase-drops", "`nope`"]),
        (["--phase-drops", "Ymso=0.03:360", "--fit", "L"], ["mass-only"]),
        (["--phase-drops", "Ymso=0.03:360", "--fit", "dma", "--rays", "0"], ["--rays"]),
    ],
)
def test_cli_user_errors(flags, words):
    run = _cli("identify", "mechanisms/xy_stage.yaml", "--input", "Fx", "--output", "Xms", *flags)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    for w in words:
        assert w in run.stderr
