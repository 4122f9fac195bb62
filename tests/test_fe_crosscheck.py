"""Beam finite elements against the lumped model (issue 6, "Beam finite
elements (OpenSeesPy)").

The FE model (flexnet.checks.fe) is massless corotational elastic beams, stages as
lumped masses with rotation held, pushed to the operating point by
displacement control; its tangent eigenvalues are compared with flexnet's
lumped frequencies (flexnet.checks.fe.compare).  Reference numbers marked
"measured" were produced by this code (32 elements per beam,
EA/L = 10⁶ · 12EI/L³, 20 steps) and are recorded in docs/validation-fe.md
(benchmarks/fe_tables.py prints them); they guard against silent changes.
"""

from __future__ import annotations

import json
import sys

import numpy as np
import pytest

import flexnet
from flexnet.errors import FlexnetError
from flexnet.model.elements import Element

from . import guided_beam
from .conftest import SR4DOF, XY_STAGE


def _opensees_problem() -> str | None:
    try:
        from flexnet.checks.fe import opensees

        opensees()
    except FlexnetError as exc:
        return str(exc)
    return None


OPENSEES_PROBLEM = _opensees_problem()
needs_opensees = pytest.mark.skipif(
    OPENSEES_PROBLEM is not None, reason=f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}"
)
pytestmark = pytest.mark.fe

#: The issue's acceptance bound on |f_FE / f_lumped - 1| (issue 6).
FREQUENCY_TOLERANCE = 0.005
#: Tolerance on the measured regression values of f_FE / f_lumped - 1 [-]:
#: the FE and lumped solutions are deterministic to ~1e-9; refining the mesh
#: from 32 to 64 elements moves them by up to 7.5e-5, so 5e-6 catches any
#: change of model, mesh or linearization while ignoring round-off.
REGRESSION_TOLERANCE = 5e-6

Y1O = (0.0, 0.025, 0.05, 0.075, 0.10)
DM23 = (0.0, 0.05)

#: Measured f_FE / f_lumped - 1 for the four SR4DOF modes, by (Y1o, dm23).
SR4DOF_MEASURED = {
    (0.0, 0.0): (0.0, 0.0, 0.0, 0.0),
    (0.025, 0.0): (-2.6451e-07, 2.4084e-04, 2.4345e-04, 2.4653e-04),
    (0.05, 0.0): (-9.8683e-07, 9.6390e-04, 9.6811e-04, 9.6855e-04),
    (0.075, 0.0): (-1.7279e-06, 2.1707e-03, 2.1190e-03, 2.1576e-03),
    (0.10, 0.0): (-2.2658e-06, 3.8639e-03, 3.6353e-03, 3.7869e-03),
    (0.0, 0.05): (0.0, 0.0, 0.0, 0.0),
    (0.025, 0.05): (-2.6520e-07, 2.4084e-04, 2.4406e-04, 2.4574e-04),
    (0.05, 0.05): (-9.8755e-07, 9.6390e-04, 9.6824e-04, 9.6840e-04),
    (0.075, 0.05): (-1.7281e-06, 2.1707e-03, 2.1362e-03, 2.1425e-03),
    (0.10, 0.05): (-2.2658e-06, 3.8639e-03, 3.6677e-03, 3.7629e-03),
}

#: An independent beam-FE implementation, recorded in docs/validation-fe.md
#: ("An independent check"): largest |f_FE/f_lumped - 1| at Y1o = 2.5, 5, 10 %.
#: Its mesh is not recorded and its figures are rounded; ours agree to 0.034
#: percentage points at worst (0.386 % against 0.42 % at 10 %), so 0.05 points
#: is the tolerance.
INDEPENDENT_LARGEST = {0.025: 0.0003, 0.05: 0.0011, 0.10: 0.0042}
INDEPENDENT_TOLERANCE = 0.0005


@pytest.fixture(scope="module")
def sr4dof_comparisons():
    """FE against lumped for every (Y1o, dm23) of the issue (≈ 5 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe.compare import compare_frequencies

    return {(y, dm): compare_frequencies(flexnet.load(SR4DOF, Y1o=y, dm23=dm)) for y in Y1O for dm in DM23}


# --- SR4DOF frequencies ---------------------------------------------------------


@needs_opensees
@pytest.mark.parametrize("dm23", DM23)
@pytest.mark.parametrize("y1o", Y1O)
def test_every_sr4dof_frequency_within_half_a_percent_of_beam_elements(sr4dof_comparisons, y1o, dm23):
    result = sr4dof_comparisons[(y1o, dm23)]
    assert result.fe_hz.shape == (4,)
    assert np.all(np.abs(result.relative_difference) < FREQUENCY_TOLERANCE), result.relative_difference


@needs_opensees
@pytest.mark.parametrize("key", sorted(SR4DOF_MEASURED))
def test_sr4dof_fe_differences_match_measured_references(sr4dof_comparisons, key):
    measured = np.array(SR4DOF_MEASURED[key])
    np.testing.assert_allclose(
        sr4dof_comparisons[key].relative_difference, measured, atol=REGRESSION_TOLERANCE
    )


@needs_opensees
@pytest.mark.parametrize("y1o", sorted(INDEPENDENT_LARGEST))
def test_lumped_error_agrees_with_an_independent_fe(sr4dof_comparisons, y1o):
    for dm23 in DM23:
        largest = np.abs(sr4dof_comparisons[(y1o, dm23)].relative_difference).max()
        assert largest == pytest.approx(INDEPENDENT_LARGEST[y1o], abs=INDEPENDENT_TOLERANCE)


@needs_opensees
def test_lumped_error_grows_with_the_operating_point(sr4dof_comparisons):
    # The lumped model drops the beams' large-deflection stiffening (a t⁴ term
    # of the energy), so its error should grow roughly as Y1o².
    largest = [np.abs(sr4dof_comparisons[(y, 0.0)].relative_difference).max() for y in Y1O]
    # At the undeformed state both are the same linear model but for the beams'
    # finite axial stiffness, which lowers mode 1 by 1.0e-7 at EA/L = 10⁶·12EI/L³
    # (measured -1.0e-5 at 10⁴ and -1.0e-6 at 10⁵), plus ~1e-7 of roundoff in the
    # condensation of the stiff axial DOFs (measured +1.1e-7 in all): 3e-7 bounds both.
    assert largest[0] < 3e-7
    assert np.all(np.diff(largest) > 0)
    assert largest[4] / largest[2] == pytest.approx(4.0, rel=0.05)


@needs_opensees
def test_sr4dof_mode_shapes_agree_with_beam_elements(sr4dof_comparisons):
    # Mass-weighted MAC; the lowest measured is 0.999996 (Y1o = 10 %, dm23 = 5 %).
    # Paired by shape, the four modes are the four lowest FE modes in order,
    # and the FE modes left over (the axial ones) lie above them.
    for result in sr4dof_comparisons.values():
        assert np.all(result.mac > 0.9999), result.mac
        assert list(result.fe_rank) == [1, 2, 3, 4] and result.fe_unpaired_hz.size == 0


@needs_opensees
def test_sr4dof_operating_point_agrees_with_beam_elements(sr4dof_comparisons):
    # Measured: at most 1.4e-8 m (1.3e-5 of the 1.06 mm secondary-stage shift
    # at Y1o = 10 %); the holding force differs by the beams' stiffening
    # (+0.26 % at Y1o = 10 %).
    for result in sr4dof_comparisons.values():
        assert result.displacement_difference < 2e-8
        fe, lumped = result.fe_holding["1.y"], result.lumped_holding["1.y"]
        assert fe == pytest.approx(lumped, rel=0.005, abs=1e-9)
        assert result.next_fe_hz > 20 * result.fe_hz.max()  # axial modes stay out of the way


@needs_opensees
def test_condensed_tangent_matches_opensees_eigen():
    from flexnet.checks.fe import build_fe_model, fe_parts, opensees, solve_operating_point
    from flexnet.checks.fe.modes import fe_frequencies

    mech = flexnet.load(SR4DOF, Y1o=0.10)
    fe = build_fe_model(fe_parts(mech))
    try:
        solve_operating_point(fe)
        condensed, shapes = fe_frequencies(fe, "condensed")
        own, own_shapes = fe_frequencies(fe, "opensees")
        full, _ = fe_frequencies(fe, "full")
    finally:
        opensees().wipe()
    # The full (K_t, M) eigenproblem, solved as M φ = (1/ω²) K φ, equals the
    # condensed one to roundoff (massless interior DOFs condense exactly); the
    # roundoff is largest in mode 1, set by the springs k4, k5 against the
    # stiff axial DOFs (measured 6e-8; ~1e-7, see the undeformed state).
    np.testing.assert_allclose(full, condensed, rtol=2e-7)
    # Same tangent, two eigen-solvers.  OpenSees's dense QZ works on the full
    # matrix with a singular mass matrix and condition ~1e10, so it is good
    # to ~1e-6 only (repeated calls scatter by 3e-6; measured up to 5e-6
    # here); the condensed solution is deterministic.
    np.testing.assert_allclose(condensed[:4], own[:4], rtol=2e-5)
    masses = np.array([mech.stages[c.split(".")[0]].mass for c in mech.coordinates])
    for k in range(4):
        assert abs(shapes[:, k] @ (masses * own_shapes[:, k])) == pytest.approx(1.0, abs=1e-4)


# --- other operating points: axial loads and several prescriptions ---------------


@needs_opensees
def test_xy_stage_confirms_the_load_stiffening_term():
    # Held by the Y actuator, the beams between ms and yb carry up to 63 N
    # (λ ≠ 0): the lumped model needs its geometric stiffness Σλ∇²g to match.
    from flexnet.checks.fe.compare import compare_frequencies

    mech = flexnet.load(XY_STAGE, Ymso=0.10)
    result = compare_frequencies(mech)
    assert np.all(np.abs(result.relative_difference) < FREQUENCY_TOLERANCE), result.relative_difference
    assert np.all(result.mac > 0.998), result.mac  # measured 0.99885 at worst
    plain = mech.linearize(geometric_stiffness=False)
    import scipy.linalg

    without = np.sqrt(scipy.linalg.eigh(plain.K, plain.M, eigvals_only=True)) / (2 * np.pi)
    # Mode 1 (X of the motion stage): measured -0.009 % with the term, +0.40 % without.
    assert abs(result.relative_difference[0]) < 2e-4
    assert abs(result.fe_hz[0] / without[0] - 1) > 3e-3
    measured = [-8.9003e-05, 3.8637e-03, 3.0422e-03, 3.1273e-03, 2.9892e-03]
    measured += [3.2863e-03, 4.0023e-04, 5.0160e-04, 5.5642e-04, 4.6809e-04]
    np.testing.assert_allclose(result.relative_difference, measured, atol=REGRESSION_TOLERANCE)


def _sr4dof_variant(old: str, new: str, **params) -> flexnet.Mechanism:
    text = SR4DOF.read_text()
    assert old in text
    return flexnet.loads(text.replace(old, new), name="sr4dof-variant", **params)


_PRESCRIPTION = '    - {coordinate: 1.y, value: "Y1o*L"}'


@needs_opensees
def test_sr4dof_under_an_axial_load_matches_beam_elements():
    # A constant 5 N on 4.x loads every parallelogram axially (±4.4 N).
    from flexnet.checks.fe.compare import compare_frequencies

    mech = _sr4dof_variant(
        "  prescribed:", '  loads:\n    - {stage: "4", direction: +x, force: 5.0}\n  prescribed:', Y1o=0.08
    )
    assert max(abs(f) for f in mech.operating_point().axial_forces.values()) > 1.0
    result = compare_frequencies(mech)
    assert np.all(np.abs(result.relative_difference) < FREQUENCY_TOLERANCE)
    assert result.displacement_difference < 1e-7  # measured 6.3e-8 m


@needs_opensees
def test_several_prescriptions_are_pushed_together():
    # 1.y and 4.x prescribed, each held on itself: the FE Newton iteration on
    # the holding forces must land on both values and agree with the lumped
    # holding forces to the beams' stiffening (measured 0.16 % and 0.002 %).
    from flexnet.checks.fe.compare import compare_frequencies

    mech = _sr4dof_variant(_PRESCRIPTION, _PRESCRIPTION + "\n    - {coordinate: 4.x, value: 0.001}", Y1o=0.08)
    result = compare_frequencies(mech)
    assert result.fe_state["1.y"] == pytest.approx(0.08 * 0.0475, abs=1e-11)
    assert result.fe_state["4.x"] == pytest.approx(0.001, abs=1e-11)
    for c in ("1.y", "4.x"):
        assert result.fe_holding[c] == pytest.approx(result.lumped_holding[c], rel=0.005)
    assert np.all(np.abs(result.relative_difference) < FREQUENCY_TOLERANCE)


# --- the 3/5 arc-length law in a single DPFM ------------------------------------------

PUSHES = (0.02, 0.04, 0.06, 0.08, 0.10)
#: Measured FE X_S / (-(3/5) t²/L) - 1 at the pushes above and at 0.20 L.
SHIFT_MEASURED = (-7.8062e-04, -6.7795e-04, -5.0675e-04, -2.6689e-04, 4.1828e-05, 2.6284e-03)


@pytest.fixture(scope="module")
def dpfm_shifts():
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe.compare import dpfm_axial_shift

    return dpfm_axial_shift([*PUSHES, 0.20])


@needs_opensees
def test_secondary_stage_shift_follows_the_three_fifths_law(dpfm_shifts):
    for point in dpfm_shifts[: len(PUSHES)]:
        assert point.transverse == pytest.approx(point.push / 2, rel=1e-9)  # equal legs share the push
        assert abs(point.relative_error) < 0.02  # issue 6: within 2 % up to 10 % of L
        assert point.fe_shift == pytest.approx(point.lumped_shift, rel=0.02)
    errors = [p.relative_error for p in dpfm_shifts]
    np.testing.assert_allclose(errors, SHIFT_MEASURED, atol=REGRESSION_TOLERANCE)


@needs_opensees
def test_beam_elements_reproduce_the_exact_elastica(dpfm_shifts):
    # The departure from the 3/5 law is real beam mechanics: against the exact
    # elastica the FE shortening is off only by its discretization error,
    # about -(1/1.2)/n² = -0.081 % at n = 32 (measured -0.082 % throughout).
    for point in dpfm_shifts:
        exact = guided_beam.shortening_ratio(point.transverse / 0.0475)
        fe = point.fe_shift / point.law_shift
        assert fe / exact - 1 == pytest.approx(-0.00081, abs=0.0002)
    # At t = 0.1 L the elastica shortens 0.345 % more than the 3/5 law.
    assert guided_beam.shortening_ratio(0.1) - 1 == pytest.approx(0.00345, abs=1e-5)


@needs_opensees
def test_one_element_per_beam_gives_the_rigid_link_law():
    # A single corotational element keeps its chord: shortening t²/(2L),
    # 5/6 of the 3/5 law.  This is why each beam is subdivided.
    from flexnet.checks.fe.compare import dpfm_axial_shift

    (point,) = dpfm_axial_shift([0.02], elements_per_beam=1)
    assert point.relative_error == pytest.approx(-1 / 6, abs=1e-3)


# --- what the lumped parallelogram lacks ----------------------------------------------


def test_the_guided_beam_elastica_stiffens_as_36_over_35():
    # F/t = (1 + a (t/L)²) 12EI/L³ with a → 36/35 = 1.02857 (measured 1.0287 at
    # t/L = 0.01, 1.0316 at 0.05, 1.0407 at 0.1: the next term is ~0.12 (t/L)⁴).
    for t_over_L, a in ((0.01, 1.0287), (0.05, 1.0316), (0.10, 1.0407)):
        assert (guided_beam.secant_stiffness_ratio(t_over_L) - 1) / t_over_L**2 == pytest.approx(a, abs=1e-4)
    assert guided_beam.secant_stiffness_ratio(0.003) - 1 == pytest.approx(
        guided_beam.STIFFENING * 0.003**2, rel=1e-3
    )


#: Measured FE / lumped - 1 with the lumped energy ½kt² + (9/35)kt⁴/L² (a
#: proposed change, docs/validation-fe.md), by (mechanism, operating point).
QUARTIC_MEASURED = {
    ("sr4dof", 0.10, 0.0): (-5.1133e-06, 1.4114e-05, -1.9990e-04, -5.9778e-05),
    ("sr4dof", 0.10, 2700.0): (-5.2030e-06, 1.2724e-05, -4.5060e-04, -3.5170e-04),
    ("xy_stage", 0.10, 0.0): (-7.1934e-05, 1.3943e-05, -2.4314e-04, -2.1567e-04, -2.2624e-04,
                              -7.6806e-05, -1.7678e-05, -2.2782e-05, -6.8610e-05, -9.4696e-05),
}  # fmt: skip


@needs_opensees
@pytest.mark.parametrize("key", sorted(QUARTIC_MEASURED))
def test_the_elastica_quartic_term_would_bring_the_lumped_model_within_the_goal(key):
    # The lumped error grows as (t/L)² because ½kt² lacks the elastica's
    # stiffening: with (9/35)kt⁴/L² added the worst difference at 10 % falls
    # from 0.386 % to 0.020 % (massless SR4DOF), 0.045 % (with beam mass,
    # where the beam mass's own -0.03 % remains) and 0.024 % (XY stage), and
    # the holding force from +0.26 % to +0.0005 %: inside issue 10's 0.1 % goal.
    from flexnet.checks.fe.compare import compare_frequencies

    name, operating_point, rho = key
    parameters = {"Ymso": operating_point} if name == "xy_stage" else {"Y1o": operating_point, "rho": rho}
    with guided_beam.quartic_parallelogram():
        result = compare_frequencies(flexnet.load(name, **parameters))
    assert np.all(np.abs(result.relative_difference) < 5e-4)
    np.testing.assert_allclose(result.relative_difference, QUARTIC_MEASURED[key], atol=REGRESSION_TOLERANCE)
    # the prescription that carries the load (the XY stage also holds ms.x, at 0 N)
    holder = max(result.lumped_holding, key=lambda h: abs(result.lumped_holding[h]))
    assert result.fe_holding[holder] / result.lumped_holding[holder] - 1 == pytest.approx(4.5e-6, abs=1e-6)


# --- errors and the command line ---------------------------------------------------


@needs_opensees
def test_unsupported_elements_are_refused():
    from flexnet.checks.fe import FEUnsupportedError, fe_parts

    mech = flexnet.load(SR4DOF)
    mech.data.elements.append(Element("hinge", "1", "2"))
    with pytest.raises(FEUnsupportedError, match="hinge"):
        fe_parts(mech)


def test_missing_opensees_is_a_clear_error(monkeypatch, run_cli):
    from flexnet.checks.fe import FEUnavailableError, opensees

    monkeypatch.setitem(sys.modules, "openseespy.opensees", None)
    with pytest.raises(FEUnavailableError, match="OpenSeesPy") as info:
        opensees()
    assert isinstance(info.value, ImportError)
    code, out, err = run_cli("fe-check", SR4DOF)
    assert code == 2
    assert "needs OpenSeesPy" in err and "apt-get install libblas3" in err
    assert out == ""


@needs_opensees
def test_fe_check_command_prints_the_table(run_cli):
    code, out, err = run_cli("fe-check", SR4DOF, "--set", "Y1o=0.05")
    assert code == 0, err
    assert "lumped [Hz]" in out and "FE [Hz]" in out
    assert "+0.0969%" in out  # mode 4 (measured, above)
    assert "holding force on 1.y" in out


@needs_opensees
def test_fe_check_json(run_cli):
    code, out, err = run_cli("fe-check", SR4DOF, "--set", "Y1o=0.05", "--set", "dm23=0.05", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["elements_per_beam"] == 32
    np.testing.assert_allclose(
        data["relative_difference"], SR4DOF_MEASURED[(0.05, 0.05)], atol=REGRESSION_TOLERANCE
    )
    assert len(data["fe_hz"]) == len(data["lumped_hz"]) == 4


def test_fe_check_rejects_a_bad_step_count(run_cli):
    code, _, err = run_cli("fe-check", SR4DOF, "--steps", "0")
    assert code == 2
    assert "at least 1" in err


@needs_opensees
def test_the_tables_script_prints_every_section(tmp_path):
    # benchmarks/fe_tables.py prints the tables of docs/validation-fe.md; its
    # smoke run does one case per section.
    import subprocess

    from .conftest import ROOT

    script = ROOT / "benchmarks" / "fe_tables.py"
    done = subprocess.run(
        [sys.executable, str(script), "--smoke"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,  # hang guard
    )
    assert done.returncode == 0, done.stderr
    for title in (
        "SR4DOF, massless beams",
        "XY stage",
        "3/5 law",
        "Convergence",
        "from FE parts",
        "lumped (with beam mass) → FE",
        "deflection term",
        "The beam element against FE",
        "Orientation",
        "sr4dof_beams against its FE, rho = 2700",
        "(9/35)kt⁴/L²",
    ):
        assert title in done.stdout, title
    assert "wall time" in done.stdout
