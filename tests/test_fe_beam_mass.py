"""Distributed beam mass in the beam FE model (flexnet.checks.fe), and the lumped
model's beam mass against it.

Reference figures come from an independent beam FE with distributed mass
(20 elements per beam), recorded in docs/validation-fe.md ("Beam mass"):
the SR4DOF with aluminium beams, ρ = 2700 kg/m³, L × H × T = 47.5 × 25 ×
0.625 mm, beam_mass = 2 ρ H T L per parallelogram (the shipped file with
``rho=2700``).  Figures marked "measured" were produced by this code
(benchmarks/fe_tables.py, section beam-mass) and are recorded in
docs/validation-fe.md ("The lumped beam mass against the FE").
"""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.analysis import modes

from .conftest import SR4DOF
from .test_fe_crosscheck import FREQUENCY_TOLERANCE, OPENSEES_PROBLEM, REGRESSION_TOLERANCE, needs_opensees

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
    return flexnet.load(SR4DOF, rho=RHO, **params)


def _opensees_mass(ops) -> np.ndarray:
    """OpenSees's own mass matrix (``-cMass`` and the nodal masses) by the
    GimmeMCK integrator; the analysis step it takes moves nothing (A = M)."""
    from flexnet.checks.fe import quiet

    ops.wipeAnalysis()
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("FullGeneral")
    ops.algorithm("Linear")
    ops.integrator("GimmeMCK", 1.0, 0.0, 0.0)
    ops.analysis("Transient")
    with quiet():
        ops.analyze(1, 0.0)
    size = ops.systemSize()
    return np.array(ops.printA("-ret"), float).reshape(size, size)


@pytest.fixture(scope="module")
def mass_matrices():
    """Y1o → (own M, OpenSees's M, K, coordinate rows, parts) of the SR4DOF with beam mass."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe import build_fe_model, fe_parts, linearize, opensees, solve_operating_point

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
    from flexnet.checks.fe import opensees  # noqa: F401  (module fixture ran the model)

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
    from flexnet.checks.fe.compare import compare_frequencies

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
    massless = modes(flexnet.load(SR4DOF, Y1o=y1o).linearize()).frequencies_hz
    lowered = result.fe_hz[2:] / massless[2:] - 1
    assert np.all((-0.08 < lowered) & (lowered < -0.05)), lowered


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
    from flexnet.checks.fe.compare import compare_frequencies

    mech = _sr4dof(Y1o=0.10)
    f32, f64 = (compare_frequencies(mech, elements_per_beam=n).fe_hz for n in (32, 64))
    np.testing.assert_allclose(f32, f64, rtol=1e-4)


@needs_opensees
def test_beams_with_mass_cannot_be_condensed():
    from flexnet.checks.fe import build_fe_model, fe_parts, opensees
    from flexnet.checks.fe.modes import fe_frequencies
    from flexnet.errors import ModelError

    fe = build_fe_model(fe_parts(_sr4dof()), 4)
    try:
        with pytest.raises(ModelError, match="cannot be condensed"):
            fe_frequencies(fe, "condensed")
    finally:
        opensees().wipe()


def test_a_negative_beam_density_is_a_user_error(run_cli):
    # rho < 0 makes every beam_mass = 2 rho H T L negative: exit 2, the field named.
    code, out, err = run_cli("fe-check", SR4DOF, "--set", "rho=-2700")
    assert code == 2 and out == ""
    assert "elements.0.beam_mass" in err and "must not be negative" in err and "Traceback" not in err


# --- the lumped model's beam mass against the FE --------------------------------------

Y1O = (0.0, 0.025, 0.05, 0.075, 0.10)
DM23 = (0.0, 0.05)
#: Measured FE / lumped - 1 with beam mass on both sides (32 elements per
#: beam), modes 1-4, by (Y1o, dm23); docs/validation-fe.md.
LUMPED_MEASURED = {
    (0.0, 0.0): (5.0589e-08, -1.9471e-06, -3.2209e-04, -3.0085e-04),
    (0.025, 0.0): (-3.7457e-07, 2.3893e-04, -7.7888e-05, -5.4092e-05),
    (0.05, 0.0): (-1.0244e-06, 9.6209e-04, 6.4996e-04, 6.7147e-04),
    (0.075, 0.0): (-1.7271e-06, 2.1691e-03, 1.8476e-03, 1.8358e-03),
    (0.10, 0.0): (-2.3416e-06, 3.8625e-03, 3.3837e-03, 3.4938e-03),
    (0.0, 0.05): (5.0540e-08, -1.9450e-06, -2.9707e-04, -3.0026e-04),
    (0.025, 0.05): (-3.7472e-07, 2.3893e-04, -5.1800e-05, -5.4890e-05),
    (0.05, 0.05): (-1.0247e-06, 9.6209e-04, 6.7847e-04, 6.6779e-04),
    (0.075, 0.05): (-1.7275e-06, 2.1691e-03, 1.8676e-03, 1.8413e-03),
    (0.10, 0.05): (-2.3415e-06, 3.8625e-03, 3.4354e-03, 3.4710e-03),
}
#: Issue 10's goal: within 0.1 % (met up to Y1o = 5 %).
GOAL = 0.001


@pytest.fixture(scope="module")
def lumped_against_fe():
    """FE against the lumped model, both with beam mass, at every (Y1o, dm23) (≈ 5 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe.compare import compare_frequencies

    return {(y, dm): compare_frequencies(_sr4dof(Y1o=y, dm23=dm)) for y in Y1O for dm in DM23}


@needs_opensees
@pytest.mark.parametrize("key", sorted(LUMPED_MEASURED))
def test_lumped_beam_mass_is_within_half_a_percent_of_the_fe(lumped_against_fe, key):
    # Issue 10's target, 0.5 %, for every frequency up to Y1o = 10 %; the
    # goal, 0.1 %, holds up to Y1o = 5 % (largest measured: 0.032 % at 0,
    # 0.024 % at 2.5 %, 0.096 % at 5 %, 0.217 % at 7.5 %, 0.386 % at 10 %).
    result = lumped_against_fe[key]
    assert result.beam_mass > 0 and not np.isnan(result.next_fe_hz)
    assert np.all(np.abs(result.relative_difference) < FREQUENCY_TOLERANCE)
    if key[0] <= 0.05:
        assert np.all(np.abs(result.relative_difference) < GOAL)
    np.testing.assert_allclose(result.relative_difference, LUMPED_MEASURED[key], atol=REGRESSION_TOLERANCE)
    assert np.all(result.mac > 0.9999)  # measured 0.999994 at worst


@needs_opensees
def test_the_lumped_beam_mass_errs_only_by_its_static_shapes_at_rest(lumped_against_fe):
    # At Y1o = 0 the beams are straight and the lumped stiffness is exact, so
    # what is left is the beam mass: its guided-beam (static) shape is a
    # Rayleigh-Ritz estimate, an upper bound, which the FE's free beam
    # interior lowers by 0.030-0.032 % in f3, f4 (the modes in which the 4 g
    # beams swing against 18 g stages); f1 and f2 stay within 2e-6.
    for dm23 in DM23:
        d = lumped_against_fe[(0.0, dm23)].relative_difference
        assert np.all(np.abs(d[:2]) < 2e-6)
        assert np.all((-3.5e-4 < d[2:]) & (d[2:] < -2.5e-4))


#: Measured change of the lumped frequencies when the deflection term κτ² of
#: the lumped beam mass is dropped (BEAM_MASS_DEFLECTION = 0), modes 1-4:
#: (without / with) - 1, by Y1o at dm23 = 0 (docs/validation-fe.md).
DEFLECTION_TERM = {
    0.05: (2.84e-11, 3.53e-07, 9.91e-06, 1.01e-05),
    0.10: (4.55e-10, 1.41e-06, 3.70e-05, 3.81e-05),
}


@pytest.mark.parametrize("y1o", sorted(DEFLECTION_TERM))
def test_the_deflection_term_of_the_lumped_beam_mass_is_small(monkeypatch, y1o):
    # The arc-length motion of the beam material adds κ (t/L)² ṫ² to the
    # kinetic energy (κ = 162/1925); without it f3 and f4 rise by at most
    # 3.8e-5 (0.0038 %) at Y1o = 10 % and 1.0e-5 at 5 %, about 1 % of the
    # lumped-against-FE differences there (0.34 %, 0.066 %, set by the
    # beams' large-deflection stiffening the lumped energy lacks).
    # Tolerance: 2 % of each measured change (rounded to 3 digits) plus 1e-12
    # of roundoff.
    import flexnet.model.elements.parallelogram as parallelogram

    full = modes(_sr4dof(Y1o=y1o).linearize()).frequencies_hz
    monkeypatch.setattr(parallelogram, "BEAM_MASS_DEFLECTION", 0.0)
    plain = modes(_sr4dof(Y1o=y1o).linearize()).frequencies_hz
    measured = np.array(DEFLECTION_TERM[y1o])
    np.testing.assert_allclose(plain / full - 1, measured, rtol=0.02, atol=1e-12)
