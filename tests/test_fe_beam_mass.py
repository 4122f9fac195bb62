"""Distributed beam mass in the beam FE model (flexnet.fe).

Reference figures come from an independent beam FE with distributed mass
(20 elements per beam), recorded in docs/validation-fe.md ("Beam mass"):
the SR4DOF with aluminium beams, ρ = 2700 kg/m³, L × H × T = 47.5 × 25 ×
0.625 mm, beam_mass = 2 ρ H T L per parallelogram.
"""

from __future__ import annotations

import numpy as np
import pytest

import flexnet

from .conftest import SR4DOF
from .test_fe_crosscheck import OPENSEES_PROBLEM, needs_opensees

pytestmark = pytest.mark.fe

RHO, L, H, T = 2700.0, 0.0475, 0.025, 0.000625
BEAM_MASS = 2 * RHO * H * T * L  # 4.0078 g per parallelogram
#: Independent FE with beam mass (docs/validation-fe.md), Y1o → f1…f4 [Hz], dm23 = 0.
REFERENCE = {0.05: (17.97, 27.37, 145.12, 146.77), 0.10: (17.97, 27.45, 140.86, 142.75)}
#: The figures are rounded to 4-5 digits (≤ 0.03 %); ours agree to 0.015 % at
#: Y1o = 5 % and to 0.039 % (f3) at 10 % with the reference's 20 elements, a
#: gap the reference's stated 0.01 % mesh convergence does not explain
#: (docs/validation-fe.md).  0.05 % bounds both.
REFERENCE_TOLERANCE = 5e-4


def _sr4dof(**params) -> flexnet.Mechanism:
    from flexnet.fe import with_beam_mass

    return with_beam_mass(flexnet.load(SR4DOF, **params), BEAM_MASS)


def _opensees_mass(ops) -> np.ndarray:
    """OpenSees's own mass matrix (``-cMass`` and the nodal masses) by the
    GimmeMCK integrator; the analysis step it takes moves nothing (A = M)."""
    from flexnet.fe import _quiet

    ops.wipeAnalysis()
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("GimmeMCK", 1.0, 0.0, 0.0)
    ops.analysis("Transient")
    with _quiet():
        ops.analyze(1, 0.0)
    size = ops.systemSize()
    return np.array(ops.printA("-ret"), float).reshape(size, size)


@pytest.fixture(scope="module")
def mass_matrices():
    """Y1o → (own M, OpenSees's M, K, coordinate rows, parts) of the SR4DOF with beam mass."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.fe import build_fe_model, fe_parts, linearize, opensees, solve_operating_point

    out = {}
    for y1o in (0.0, 0.05):
        parts = fe_parts(_sr4dof(Y1o=y1o))
        fe = build_fe_model(parts)
        try:
            solve_operating_point(fe)
            lin = linearize(fe)
            out[y1o] = (lin.M, _opensees_mass(opensees()), lin.K, lin.index, parts)
        finally:
            opensees().wipe()
    return out


@needs_opensees
def test_own_mass_matrix_is_opensees_consistent_mass_at_rest(mass_matrices):
    # Undeformed, and with the stages' rotation held (their offsets only
    # translate), the assembly here and OpenSees's -cMass are the same
    # matrix: measured to 9e-19 of its largest entry.
    own, theirs, *_ = mass_matrices[0.0]
    assert own.shape == theirs.shape == (380, 380)
    np.testing.assert_allclose(own, theirs, rtol=0, atol=1e-12 * np.abs(own).max())


@needs_opensees
def test_the_deformed_chord_frame_changes_the_mass_matrix_only_slightly(mass_matrices):
    # At Y1o = 5 % OpenSees keeps the rest frame, the assembly here turns each
    # element to its chord (measured 1.3e-6 of the largest entry); the four
    # lowest frequencies move by less than 1e-6 (measured 2e-8).
    import scipy.linalg

    own, theirs, K, *_ = mass_matrices[0.05]
    difference = np.abs(own - theirs).max() / np.abs(own).max()
    assert 1e-8 < difference < 1e-5
    n = K.shape[0]
    lowest = [
        scipy.linalg.eigh(M, K, eigvals_only=True, subset_by_index=[n - 4, n - 1]) for M in (own, theirs)
    ]
    np.testing.assert_allclose(lowest[0], lowest[1], rtol=1e-6)


@needs_opensees
def test_a_rigid_translation_carries_the_stages_and_the_whole_beam_mass(mass_matrices):
    # Every free X DOF moved by 1 m: kinetic-energy mass = the five stage
    # masses + the four parallelograms' beams (no beam ends on ground).
    from flexnet.fe import opensees  # noqa: F401  (module fixture ran the model)

    own, _, _, rows, parts = mass_matrices[0.0]
    x_rows = np.zeros(own.shape[0], bool)
    x_rows[rows[[parts.coordinates.index(c) for c in parts.coordinates if c.endswith(".x")]]] = True
    # interior beam nodes: every DOF that is not a stage coordinate, in X, Y, θ order per node
    stage_rows = set(rows.tolist())
    interior = [q for q in range(own.shape[0]) if q not in stage_rows]
    x_rows[interior[0::3]] = True
    total = sum(s.mass for s in parts.stages) + 4 * BEAM_MASS
    assert x_rows.sum() == 5 + 4 * 31
    assert x_rows @ own @ x_rows == pytest.approx(total, rel=1e-12)


@pytest.fixture(scope="module")
def with_mass_20():
    """FE frequencies with beam mass at the reference's mesh (20 elements), Y1o → result."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.fe import compare_frequencies

    return {y: compare_frequencies(_sr4dof(Y1o=y), elements_per_beam=20) for y in REFERENCE}


@needs_opensees
@pytest.mark.parametrize("y1o", sorted(REFERENCE))
def test_sr4dof_with_beam_mass_matches_the_independent_fe(with_mass_20, y1o):
    result = with_mass_20[y1o]
    assert result.beam_mass == pytest.approx(4 * BEAM_MASS, rel=1e-12)
    np.testing.assert_allclose(result.fe_hz, REFERENCE[y1o], rtol=REFERENCE_TOLERANCE)
    # 4 g of beams on the pairs of each 18 g secondary stage lower f3 and f4
    # below the massless lumped model's (measured -7.2, -6.7 % at Y1o = 5 %;
    # -5.9, -6.7 % at 10 %); f1 and f2 move by ~1 %.
    assert np.all((-0.08 < result.relative_difference[2:]) & (result.relative_difference[2:] < -0.05))


@needs_opensees
def test_the_lowest_beam_internal_mode_is_a_clamped_beam_bending_mode(with_mass_20):
    # Far above the stage modes each beam vibrates with its ends all but
    # still: the first clamped-clamped bending mode (λ = 4.7300) of one beam,
    # f = λ²/(2π L²) √(E'I/ρA) with E'I = k L³/24, is 1525.4 Hz; the FE's next
    # mode is measured 0.013 % above it (tolerance 0.1 %: the stage ends do
    # move a little).
    params = flexnet.load(SR4DOF).parameters
    EI = params["k"] * L**3 / 24
    clamped = 4.730040745**2 / (2 * np.pi * L**2) * np.sqrt(EI / (RHO * H * T))
    assert with_mass_20[0.05].next_fe_hz == pytest.approx(clamped, rel=1e-3)


@needs_opensees
def test_beam_mass_frequencies_converge_with_the_mesh():
    # The discretization error falls as 1/n² (the shortening law): f3 at
    # Y1o = 10 % moves 0.0066 % from 32 to 64 elements (measured).
    from flexnet.fe import compare_frequencies

    mech = _sr4dof(Y1o=0.10)
    f32, f64 = (compare_frequencies(mech, elements_per_beam=n).fe_hz for n in (32, 64))
    np.testing.assert_allclose(f32, f64, rtol=1e-4)


@needs_opensees
def test_beams_with_mass_cannot_be_condensed():
    from flexnet.errors import ModelError
    from flexnet.fe import build_fe_model, fe_frequencies, fe_parts, opensees

    fe = build_fe_model(fe_parts(_sr4dof()), 4)
    try:
        with pytest.raises(ModelError, match="cannot be condensed"):
            fe_frequencies(fe, "condensed")
    finally:
        opensees().wipe()


def test_a_negative_beam_mass_is_refused():
    from flexnet.errors import ModelError
    from flexnet.fe import with_beam_mass

    with pytest.raises(ModelError, match="beam mass"):
        with_beam_mass(flexnet.load(SR4DOF), -1e-3)
