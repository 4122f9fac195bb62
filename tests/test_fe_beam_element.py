"""flexnet's beam element (flexnet.model.elements.beam) against beam finite elements
(issue 11), and the SR4DOF built of real beams against its FE.

The stage on two beams is tests/data/beam_stage.yaml (tests/beam_stage.py
solves it at any orientation); the independent reference case and every
figure marked "measured" are recorded in docs/validation-fe.md ("The beam
element against beam finite elements", "The SR4DOF of real beams"), printed
by benchmarks/fe_tables.py (sections beam and sr4dof-beams).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import flexnet

from . import beam_stage
from .conftest import MECHANISMS
from .test_fe_crosscheck import OPENSEES_PROBLEM, REGRESSION_TOLERANCE, needs_opensees
from .test_fe_rotating import REFERENCE

pytestmark = pytest.mark.fe

PUSHES = (0.0, 0.05, 0.10)
#: Issue 11's targets up to a transverse deflection of 10 % L, against the FE:
#: transverse mode, axial and rotation modes, parasitic x, parasitic rotation.
TARGETS = {"f1": 0.005, "f2": 0.02, "f3": 0.02, "x": 0.01, "theta": 0.05}
#: ... and its goal, all within 0.1 % (missed by the rotation at 10 %: -0.140 %).
GOAL = 0.001
#: Measured flexnet (8 segments) / FE limit - 1, the limit extrapolated as 1/n²
#: from 64 and 128 elements per beam: f1, f2, f3, x, θ.
MEASURED = {
    0.05: (2.7280e-06, 2.7308e-04, 2.6385e-04, 6.9402e-07, -5.3609e-04),
    0.10: (1.1811e-05, 7.3232e-04, 6.7116e-04, 2.7865e-06, -1.3969e-03),
}
SR4DOF_BEAMS = MECHANISMS / "sr4dof_beams.yaml"


def _errors(model: beam_stage.Solution, reference: beam_stage.Solution) -> dict[str, float]:
    return {
        "f1": model.hz[0] / reference.hz[0] - 1,
        "f2": model.hz[1] / reference.hz[1] - 1,
        "f3": model.hz[2] / reference.hz[2] - 1,
        "x": model.x / reference.x - 1 if reference.x else model.x,
        "theta": model.theta / reference.theta - 1 if reference.theta else model.theta,
    }


def _limit(coarse: beam_stage.Solution, fine: beam_stage.Solution) -> beam_stage.Solution:
    """The FE's mesh limit from n and 2n elements: its error falls as 1/n² (4/3 f_2n - 1/3 f_n)."""

    def blend(a, b):
        return (4 * np.asarray(b) - np.asarray(a)) / 3

    return beam_stage.Solution(
        blend(coarse.hz, fine.hz), blend(coarse.x, fine.x), fine.y, blend(coarse.theta, fine.theta)
    )


@pytest.fixture(scope="module")
def solved():
    """push → (flexnet 8 segments, flexnet 32 segments, FE limit) (≈ 2 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    out = {}
    for push in PUSHES:
        fe = [beam_stage.finite_elements(push, elements=n) for n in (64, 128)]
        out[push] = (beam_stage.lumped(push), beam_stage.lumped(push, segments=32), _limit(*fe))
    return out


@needs_opensees
@pytest.mark.parametrize("push", PUSHES)
def test_the_beam_element_meets_the_targets_against_the_fe(solved, push):
    model, _, fe = solved[push]
    assert model.y == pytest.approx(push * beam_stage.L, abs=1e-15)
    errors = _errors(model, fe)
    for name, bound in TARGETS.items():
        assert abs(errors[name]) < bound, (name, errors[name])
    goal = {name: abs(e) < GOAL for name, e in errors.items()}
    assert all(goal.values()) or (push == 0.10 and [n for n, ok in goal.items() if not ok] == ["theta"])
    if push:
        np.testing.assert_allclose(list(errors.values()), MEASURED[push], atol=REGRESSION_TOLERANCE)
    else:  # straight beams: both are exact to roundoff (measured 6.8e-9 on f1: the beams'
        # 4e3 N/m transverse stiffness next to the FE elements' axial 3e9 N/m)
        np.testing.assert_allclose(list(errors.values()), 0.0, atol=5e-8)


@needs_opensees
@pytest.mark.parametrize("push", PUSHES[1:])
def test_the_beam_element_converges_to_the_fe_limit(solved, push):
    # Two independent discretizations of the same beam: 32 corotational
    # shallow-arch sub-elements and the FE's mesh limit agree to 7.1e-5 at
    # worst (f2 at 10 %); 1e-4.  At 8 segments the error of the rotation falls
    # as 1/n² (measured -0.140 %, -0.014 %, -0.007 % at 8, 16, 32 segments
    # at 10 %).
    _, fine, fe = solved[push]
    for name, error in _errors(fine, fe).items():
        assert abs(error) < 1e-4, (name, error)


@needs_opensees
@pytest.mark.parametrize("push", PUSHES[1:])
def test_the_beam_element_meets_the_targets_against_the_independent_fe(push):
    # The independent corotational FE (docs/validation-fe.md; its s.x carries
    # the 0.33 % shortening error of a 16-element mesh): within the targets.
    frequencies, x, theta = REFERENCE[push]
    model = beam_stage.lumped(push)
    errors = _errors(model, beam_stage.Solution(np.array(frequencies), x, push * beam_stage.L, theta))
    for name, bound in TARGETS.items():
        assert abs(errors[name]) < bound, (name, errors[name])


@needs_opensees
@pytest.mark.parametrize("degrees", beam_stage.ORIENTATIONS[1:])
@pytest.mark.parametrize("model", ["flexnet", "fe"])
def test_turning_the_whole_mechanism_changes_nothing(model, degrees):
    # The frequencies and the stage's motion in the beams' frame stay those
    # at 0° to roundoff (measured 1.5e-11 at worst) in both models; 1e-9.
    solve = beam_stage.lumped if model == "flexnet" else beam_stage.finite_elements
    base = solve(0.10)
    turned = solve(0.10, degrees, base)
    np.testing.assert_allclose(turned.hz, base.hz, rtol=1e-9)
    np.testing.assert_allclose([turned.x, turned.y, turned.theta], [base.x, base.y, base.theta], rtol=1e-9)


@needs_opensees
def test_fe_check_runs_on_the_beam_stage(run_cli):
    code, out, err = run_cli(
        "fe-check", beam_stage.FILE, "--set", "push=0.1", "--input", "F", "--output", "Y", "--json"
    )
    assert code == 0, err
    data = json.loads(out)
    assert data["fe_rank"] == [1, 2, 3] and data["rotation_difference_rad"] > 0
    # the lumped s.θ is 0.14 % below the FE's 393.75 µrad at 32 elements (above)
    assert data["rotation_difference_rad"] == pytest.approx(0.53e-6, abs=0.02e-6)
    assert data["lumped_cnmp"] == data["fe_cnmp"] == 0  # collocated: no CNMP


# --- the SR4DOF of real beams ----------------------------------------------------------

#: Measured FE / lumped - 1 of the 11 modes of mechanisms/sr4dof_beams.yaml
#: (32 elements per beam; the lumped beams 8 segments), by (rho, Y1o), dm23 = 0.
SR4DOF_BEAMS_MEASURED = {
    (0.0, 0.0): (0.0,) * 11,
    (0.0, 0.05): (1.4517e-07, -1.2649e-06, 1.0343e-05, 2.7549e-05, -7.4382e-05, -1.0550e-04,
                  -8.9326e-05, -7.6224e-05, -7.6220e-05, -7.6444e-05, -7.6430e-05),
    (0.0, 0.10): (5.7852e-07, -5.0700e-06, 9.8903e-05, 3.9323e-05, -2.5292e-04, -3.6589e-04,
                  -3.1031e-04, -2.6012e-04, -2.6011e-04, -2.6101e-04, -2.6095e-04),
    (2700.0, 0.0): (1.0231e-10, -1.9470e-06, -3.1998e-04, -3.0065e-04, -2.3582e-04, -6.3845e-06,
                    -7.3517e-06, -1.6367e-03, -1.5391e-03, 1.4469e-02, 1.5103e-02),
    (2700.0, 0.05): (1.4441e-07, -3.2136e-06, -3.0191e-04, -2.5691e-04, -3.0848e-04, 4.0162e-03,
                     -4.6856e-03, 2.1303e-01, 2.1915e-01, 2.4278e-01, 2.4555e-01),
    (2700.0, 0.10): (5.7943e-07, -7.0242e-06, -1.4496e-04, -2.5185e-04, -4.6470e-04, 1.7474e-02,
                     -6.1635e-03, 6.3120e-01, 6.4493e-01, 6.7835e-01, 6.8365e-01),
}  # fmt: skip
#: Measured CNMP quartets of P → X1 at dm23 = 5 %, (|Re|, Im) s/2π [Hz]: (lumped, FE).
SR4DOF_BEAMS_QUARTETS = {
    (0.0, 0.05): ((1.281195, 155.320469), (1.277666, 155.322424)),
    (0.0, 0.10): ((1.280520, 151.905540), (1.293572, 151.912098)),
    (2700.0, 0.05): ((0.851256, 144.601732), (0.842679, 144.561731)),
    (2700.0, 0.10): ((1.856056, 141.834946), (1.862540, 141.802929)),
}


@pytest.fixture(scope="module")
def sr4dof_beams():
    """(rho, Y1o) → frequency comparison, and zero comparisons at dm23 = 5 % (≈ 15 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe.compare import compare_frequencies, compare_zeros

    frequencies = {
        key: compare_frequencies(flexnet.load(SR4DOF_BEAMS, Y1o=key[1], rho=key[0]))
        for key in SR4DOF_BEAMS_MEASURED
    }
    zeros = {
        key: compare_zeros(flexnet.load(SR4DOF_BEAMS, Y1o=key[1], dm23=0.05, rho=key[0]), "P", "X1")
        for key in SR4DOF_BEAMS_QUARTETS
    }
    return frequencies, zeros


@needs_opensees
@pytest.mark.parametrize("key", sorted(SR4DOF_BEAMS_MEASURED))
def test_sr4dof_beams_frequencies_against_the_fe(sr4dof_beams, key):
    result = sr4dof_beams[0][key]
    rho, _ = key
    assert result.lumped_hz.size == 11 and result.fe_hz.size == 11
    np.testing.assert_allclose(
        result.relative_difference, SR4DOF_BEAMS_MEASURED[key], atol=REGRESSION_TOLERANCE
    )
    if rho == 0.0:
        # Massless beams: all 11 modes within 0.037 % (mode 6 at 10 %), paired by rank.
        assert np.all(np.abs(result.relative_difference) < 5e-4)
        assert list(result.fe_rank) == list(range(1, 12)) and np.all(result.mac > 0.99999)
        return
    # With beam mass the FE has the beams' own modes from 1525 Hz (the first
    # clamped-clamped bending mode, 6 of them near 1525 Hz), among which lumped
    # modes 6-11 fall: paired by shape (MAC > 0.99, measured 0.9903 at worst),
    # they are the FE's modes 14, 15 and 32-35.  Below half the first of them
    # (the band edge, 762 Hz) modes 1-5 agree within 0.047 %; above it the
    # lumped beams' static-shape (Guyan) mass is not valid: the axial modes
    # 8-11 are 0.2-1.5 % off at rest and 21-68 % low when the beams are bent.
    assert list(result.fe_rank) == [1, 2, 3, 4, 5, 14, 15, 32, 33, 34, 35]
    assert np.all(result.mac > 0.99)
    assert result.band_edge_hz == pytest.approx(result.next_fe_hz / 2) and 1520 < result.next_fe_hz < 1530
    inside = result.lumped_hz < result.band_edge_hz
    assert inside.tolist() == [True] * 5 + [False] * 6
    assert np.all(np.abs(result.relative_difference[inside]) < 5e-4)


@needs_opensees
@pytest.mark.parametrize("key", sorted(SR4DOF_BEAMS_QUARTETS))
def test_sr4dof_beams_cnmp_quartet_against_the_fe(sr4dof_beams, key):
    # One CNMP quartet in both models, with and without beam density; the FE's
    # is within 0.03 % in Im and 1.1 % in Re of the lumped one (measured), and
    # both are recorded to 1e-6 Hz (tolerance 1e-5 Hz: the FE pencil's roundoff,
    # 1e-7 Hz between OpenBLAS kernels once scaled, docs/validation-fe.md).
    z = sr4dof_beams[1][key]
    assert z.lumped_classes["CNMP"] == z.fe.cnmp == 2
    for zeros, expected in zip((z.lumped_zeros_hz, z.fe.zeros_hz), SR4DOF_BEAMS_QUARTETS[key]):
        (quartet,) = [s for s in zeros if s.real > 1e-6 and s.imag > 0]
        assert (quartet.real, quartet.imag) == pytest.approx(expected, abs=1e-5)
    lumped, fe = SR4DOF_BEAMS_QUARTETS[key]
    assert abs(fe[1] / lumped[1] - 1) < 3e-4 and abs(fe[0] / lumped[0] - 1) < 0.011
