"""Design statics of the lumped model against beam finite elements: element
stresses, stage compliance, load-deflection, range of motion and buckling
(flexnet.checks.fe.sizing against flexnet.model.stresses,
flexnet.analysis.stiffness, flexnet.analysis.range_of_motion and
flexnet.analysis.buckling).

Every figure is in docs/validation-fe.md, "Design statics", and
``python benchmarks/fe_sizing.py`` prints them all.  The FE figures marked
"measured" were produced by this code (32 corotational elements per beam,
20 steps) and guard against silent changes of the FE model or solver.
"""

from __future__ import annotations

from pathlib import Path

import pytest

import flexnet
from flexnet.analysis.buckling import buckling
from flexnet.analysis.range_of_motion import range_of_motion
from flexnet.analysis.stiffness import stage_stiffness
from flexnet.checks.fe import (
    fe_buckling_factor,
    fe_load_deflection,
    fe_range,
    fe_stage_compliance,
    fe_stresses,
)
from flexnet.errors import ModelError
from flexnet.model.stresses import element_stresses

from .test_fe_crosscheck import needs_opensees

pytestmark = [pytest.mark.fe, needs_opensees]

DATA = Path(__file__).parent / "data"
FREE = DATA / "leaf_guide_free.yaml"
FREE_IDEAL = DATA / "leaf_guide_free_ideal.yaml"

#: The acceptance bound on |lumped/FE - 1| of every design-statics figure
#: (docs/validation-fe.md, "Design statics"), and of the load-deflection curve.
TARGET = 0.01
LOAD_DEFLECTION_TARGET = 0.005
#: Tolerance on the measured FE stresses, compliances and holding forces [-]:
#: Newton converges to 1e-12 of the shortest beam, so they reproduce to ~1e-9;
#: refining the mesh from 32 to 64 elements moves them by 2e-6 (holding force at
#: 5 % stroke) up to 1.2e-3 (axial compliance), so 1e-6 catches a change of mesh,
#: model or solver while ignoring round-off.
REGRESSION = 1e-6
#: The FE range is located to 1e-5 relative (fe_range's tolerance); 64 elements
#: move it by 9.3e-5.
RANGE_REGRESSION = 1e-5
#: The FE buckling factor is bisected to 1e-4 relative (fe_buckling_factor's
#: tolerance); 64 elements move it by 6e-4 (sway) to 2.4e-3 (a leaf's own mode).
BUCKLING_REGRESSION = 1e-4
#: Fy [N] that deflects the ideal twin by ~5 % of L (24 E I/L^3 = 8400 N/m).
IDEAL_FY = 21.0
STRENGTH = 600e6  # Pa, the leaf guide's sigma_allow


# ------------------------------------------------------------------------ stresses
#: Measured FE σ_max [Pa] by (file, parameters) and beam.
STRESS_MEASURED = {
    ("leaf_guide", "stroke", 0.01): {"leaves.1": 6.313137096e07, "leaves.2": 6.354946156e07},
    ("leaf_guide", "stroke", 0.05): {"leaves.1": 3.117290030e08, "leaves.2": 3.222059133e08},
    ("leaf_guide", "stroke", 0.10): {"leaves.1": 6.144939336e08, "leaves.2": 6.567127188e08},
    ("sr4dof_beams", "Y1o", 0.05): {
        f"{p}.{k}": 7.643474429e07 for p in ("12", "24", "13", "35") for k in (1, 2)
    },
    (str(FREE_IDEAL), "Fy", IDEAL_FY): {"leaves": 3.153225677e08},
}


@pytest.fixture(scope="module")
def stress_pairs():
    """(lumped ElementStress, FE FEBeamForces) by case and beam."""
    out = {}
    for case in STRESS_MEASURED:
        path, parameter, value = case
        mech = flexnet.load(path, **{parameter: value})
        lumped = element_stresses(mech.assembly, mech.operating_point())
        fe = fe_stresses(mech)
        out[case] = {name: (lumped[name], fe[name]) for name in fe}
    return out


@pytest.mark.parametrize("case", list(STRESS_MEASURED), ids=lambda c: f"{Path(c[0]).stem}-{c[1]}={c[2]}")
def test_every_beam_stress_matches_the_fe(stress_pairs, case):
    # docs/validation-fe.md, "Design statics": lumped within 0.21 % of the FE up to 10 % of L
    pairs = stress_pairs[case]
    assert set(pairs) == set(STRESS_MEASURED[case])
    for name, (lumped, fe) in pairs.items():
        assert lumped.max_stress_pa == pytest.approx(fe.max_stress_pa, rel=TARGET), name
        assert fe.max_stress_pa == pytest.approx(STRESS_MEASURED[case][name], rel=REGRESSION), name


def test_the_beams_axial_forces_match_the_fe(stress_pairs):
    # docs/validation-fe.md, "Design statics": the leaves' ±F L/(2s) agree to 1e-4
    for case in [c for c in STRESS_MEASURED if c[0] == "leaf_guide"]:
        for name, (lumped, fe) in stress_pairs[case].items():
            assert lumped.axial_force_n == pytest.approx(fe.axial_force_n, rel=TARGET), (case, name)


# ------------------------------------------------------------------ stage compliance
#: Measured FE compliance diagonals [m/N, rad/(N m)] over the stage's coordinates.
COMPLIANCE_MEASURED = {
    ("leaf_guide", "stroke", 0.0, "stage"): (1.190476190e-08, 1.190806848e-04, 5.290515428e-05),
    ("leaf_guide", "stroke", 0.05, "stage"): (4.433105926e-07, 1.182515729e-04, 7.582505962e-05),
    ("leaf_guide", "stroke", 0.10, "stage"): (1.719658545e-06, 1.157942082e-04, 1.458415471e-04),
    ("sr4dof_beams", "Y1o", 0.0, "1"): (1.136559934e-04, 1.133830474e-04, 1.223551090e-04),
    ("sr4dof_beams", "Y1o", 0.05, "1"): (1.137592738e-04, 1.131648741e-04, 1.300025078e-04),
    ("sr4dof_beams", "Y1o", 0.10, "1"): (1.140680526e-04, 1.125122267e-04, 1.530085560e-04),
    # the ideal SR4DOF: 0.77 % at 10 %, the stiffening the ideal energy lacks
    ("sr4dof", "Y1o", 0.10, "1"): (1.140468411e-04, 1.124292728e-04),
}


@pytest.mark.parametrize("case", list(COMPLIANCE_MEASURED), ids=lambda c: f"{c[0]}-{c[1]}={c[2]}")
def test_stage_compliance_diagonals_match_the_fe(case):
    # docs/validation-fe.md, "Design statics": within 0.18 % for real beams up to 10 %
    path, parameter, value, stage = case
    mech = flexnet.load(path, **{parameter: value})
    lumped = stage_stiffness(mech.linearize(), stage)
    names, compliance = fe_stage_compliance(mech, stage)
    assert names == lumped.coordinates
    for i, name in enumerate(names):
        assert lumped.compliance[i, i] == pytest.approx(compliance[i, i], rel=TARGET), name
        assert compliance[i, i] == pytest.approx(COMPLIANCE_MEASURED[case][i], rel=REGRESSION), name


# ------------------------------------------------------------------- load-deflection
STROKES = (0.0, 0.05, 0.10, 0.15, 0.20)
#: Measured FE holding force on stage.y [N] at each stroke.
HOLDING_MEASURED = (0.0, 2.104315755e01, 4.238305980e01, 6.433079049e01, 8.722744071e01)


@pytest.fixture(scope="module")
def holding_forces():
    """(lumped, FE) holding force [N] of leaf_guide's stage.y at each stroke."""
    mech = flexnet.load("leaf_guide")
    states = fe_load_deflection(mech, "stroke", STROKES)
    lumped = [mech.with_parameters(stroke=s).operating_point().holding_forces["stage.y"] for s in STROKES]
    return list(zip(lumped, (s.holding_forces["stage.y"] for s in states)))


@pytest.mark.parametrize("k", range(len(STROKES)), ids=[f"stroke={s}" for s in STROKES])
def test_the_holding_force_follows_the_fe_along_the_stroke(holding_forces, k):
    # docs/validation-fe.md, "Design statics": within 7.2e-5 up to 20 % of L
    lumped, fe = holding_forces[k]
    if STROKES[k] == 0:  # no stroke, no force: nothing to compare relatively
        assert abs(lumped) < 1e-9 and abs(fe) < 1e-9
        return
    assert lumped == pytest.approx(fe, rel=LOAD_DEFLECTION_TARGET)
    assert fe == pytest.approx(HOLDING_MEASURED[k], rel=REGRESSION)


def test_load_deflection_states_sit_at_their_strokes():
    states = fe_load_deflection(flexnet.load("leaf_guide"), "stroke", [0.02, 0.01])
    assert [s.displacements["stage.y"] for s in states] == pytest.approx([1e-3, 5e-4], rel=1e-9)


# -------------------------------------------------------------------- range of motion
#: Measured FE range of leaf_guide's stage.y at 600 MPa [m] (symmetric).
RANGE_MEASURED = 4.583192200e-03


def test_the_range_of_motion_matches_the_fe():
    # docs/validation-fe.md, "Design statics": lumped 4.5917 mm, FE 4.5832 mm (+0.19 %)
    mech = flexnet.load("leaf_guide")
    lumped = range_of_motion(mech, "stage.y", strength=STRENGTH)
    fe = fe_range(mech, "stage.y", STRENGTH)
    for sign, a, b in ((1, lumped.positive, fe.positive), (-1, lumped.negative, fe.negative)):
        assert a.displacement == pytest.approx(b.displacement, rel=TARGET)
        assert b.displacement == pytest.approx(sign * RANGE_MEASURED, rel=RANGE_REGRESSION)
        assert b.stress_pa == pytest.approx(STRENGTH, rel=1e-4)
        assert a.element == b.element  # the leaf in tension at its end: leaves.2 for +y


def test_the_fe_range_needs_a_prescribed_coordinate_and_a_strength():
    mech = flexnet.load("leaf_guide")
    with pytest.raises(ModelError, match="not prescribed"):
        fe_range(mech, "stage.x", STRENGTH)
    with pytest.raises(ModelError, match="positive"):
        fe_range(mech, "stage.y", -1.0)


# ----------------------------------------------------------------------------- buckling
#: Measured FE load factors (bisected to 1e-4).
BUCKLING_MEASURED = {"free": 345.6268, "ideal": 345.7184, "held": 138.6223}


@pytest.fixture(scope="module")
def free_guide_buckling():
    mech = flexnet.load(FREE)
    return buckling(mech, max_factor=1000), fe_buckling_factor(mech, 1000)


def test_the_free_guide_buckles_where_the_fe_does(free_guide_buckling):
    # docs/validation-fe.md, "Design statics": 345.41 against the FE's 345.63 (32 elements;
    # 345.37 at the mesh limit); Euler's 2π²EI/L² = 345.44 N
    lumped, fe = free_guide_buckling
    assert lumped.load_factor == pytest.approx(fe.load_factor, rel=TARGET)
    assert fe.load_factor == pytest.approx(BUCKLING_MEASURED["free"], rel=BUCKLING_REGRESSION)
    assert fe.kind == lumped.kind == "bifurcation"


def test_the_ideal_twin_buckles_at_its_documented_offset_above_the_fe():
    # docs/validation-fe.md, "Design statics": the ideal parallelogram's cubic shape gives
    # 20EI/L², 1.3 % above Euler (a known model error): 1.24 % above the 32-element FE,
    # 1.32 % above its mesh limit
    mech = flexnet.load(FREE_IDEAL)
    lumped, fe = buckling(mech, max_factor=1000), fe_buckling_factor(mech, 1000)
    assert 1.010 <= lumped.load_factor / fe.load_factor <= 1.016
    assert fe.load_factor == pytest.approx(BUCKLING_MEASURED["ideal"], rel=BUCKLING_REGRESSION)


def test_the_held_guide_under_axial_load_buckles_where_the_fe_does():
    # docs/validation-fe.md, "Design statics": stage.y held at 1 % stroke, Fx = -10 N: the
    # leaves' own clamped-clamped mode at 138.25 (lumped) against 138.62 (32 elements;
    # 138.18 at the mesh limit).  The FE path goes on through the singular tangent (a
    # bifurcation); the lumped model calls it a limit point (docs: not resolved)
    mech = flexnet.load("leaf_guide", Fx=-10.0, stroke=0.01)
    lumped, fe = buckling(mech, max_factor=1000), fe_buckling_factor(mech, 1000)
    assert lumped.load_factor == pytest.approx(fe.load_factor, rel=TARGET)
    assert fe.load_factor == pytest.approx(BUCKLING_MEASURED["held"], rel=BUCKLING_REGRESSION)
    assert fe.kind == "bifurcation"
    assert all(value > 0 for s, value in fe.path if s < 0.999 * fe.load_factor)


def test_fe_buckling_needs_loads():
    with pytest.raises(ModelError, match="loads"):
        fe_buckling_factor(flexnet.load("sr4dof_beams"), 1000)
