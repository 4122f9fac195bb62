"""Design statics of the lumped model: element stresses, stage stiffness,
buckling and range of motion (flexnet.model.stresses, flexnet.analysis.stiffness,
flexnet.analysis.buckling, flexnet.analysis.range_of_motion).

Closed forms used as references (docs/statics.md): a guided beam of
thickness T deflected by t has the end stress 3E T|t|/L² at zero axial force;
a pair of guided beams has the transverse stiffness 24 E I/L³; two
fixed-guided beams sway together at 2π² E I/L² (Euler), and the ideal
parallelogram's cubic shape gives 20 E I/L² for the same pair.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import flexnet
from flexnet.analysis.buckling import buckling
from flexnet.analysis.range_of_motion import range_of_motion
from flexnet.analysis.stiffness import stage_stiffness
from flexnet.errors import ModelError
from flexnet.model.stresses import element_stresses

DATA = Path(__file__).parent / "data"
FREE = DATA / "leaf_guide_free.yaml"
FREE_IDEAL = DATA / "leaf_guide_free_ideal.yaml"

#: The leaf guide's leaves (mechanisms/leaf_guide.yaml): steel, L 50, T 0.5, H 20 mm.
E, L, T, H = 210e9, 0.05, 0.5e-3, 20e-3
INERTIA = H * T**3 / 12
EULER_PAIR = 2 * math.pi**2 * E * INERTIA / L**2  # two fixed-guided beams swaying together [N]


def stresses(mech):
    return element_stresses(mech.assembly, mech.operating_point())


# --------------------------------------------------------------------- stresses
def test_ideal_parallelogram_stress_is_the_s_shape_of_its_beams():
    mech = flexnet.load(FREE_IDEAL, Fx=0.0, Fy=5.0)
    t = mech.operating_point().deflections["leaves"]
    # no axial force: σ = 3E T|t|/L² (the guided beam's end moment 6EIt/L² over I/(T/2))
    assert stresses(mech)["leaves"].max_stress_pa == pytest.approx(3 * E * T * abs(t) / L**2, rel=1e-12)


def test_an_axial_force_adds_its_share_per_beam_and_its_moment():
    mech = flexnet.load(FREE_IDEAL, Fx=40.0, Fy=5.0)
    op = mech.operating_point()
    t, N = op.deflections["leaves"], op.axial_forces["leaves"] / 2
    moment = 6 * E * INERTIA * t / L**2 + N * t / 10
    expected = abs(N) / (H * T) + abs(moment) * (T / 2) / INERTIA
    assert N == pytest.approx(20.0, rel=1e-3)  # the tension is the axial load, shared
    assert stresses(mech)["leaves"].max_stress_pa == pytest.approx(expected, rel=1e-12)


def test_the_leaf_guide_at_one_percent_stroke_matches_the_beam_fe():
    # docs/validation-fe.md, "Stresses": 63.55 MPa in the FE (OpenSees, 32 corotational
    # elements per leaf); the lumped beam (8 sub-elements) is within 0.05 % of it
    result = stresses(flexnet.load("leaf_guide", stroke=0.01))
    assert max(s.max_stress_pa for s in result.values()) == pytest.approx(63.55e6, rel=5e-4)
    assert {s.name for s in result.values()} == {"leaves.1", "leaves.2"}


def test_a_beam_axial_force_counts_the_shortening_by_bending():
    # the leaves of a guide pushed sideways carry ±F L/(2s) (the stage's moment
    # balance), not the stretch of their chords alone
    mech = flexnet.load("leaf_guide", stroke=0.01)
    op = mech.operating_point()
    F = op.holding_forces["stage.y"]
    expected = F * L / (2 * 0.03)
    assert op.axial_forces["leaves.2"] == pytest.approx(expected, rel=0.02)
    assert op.axial_forces["leaves.1"] == pytest.approx(-expected, rel=0.02)


def test_a_flexure_given_by_its_stiffness_has_no_known_stress():
    result = stresses(flexnet.load("sr4dof"))
    assert all(not s.known and s.safety_factor is None for s in result.values())


def test_strength_comes_from_the_caller_then_the_element_then_a_parameter():
    mech = flexnet.load("leaf_guide")
    own = element_stresses(mech.assembly, mech.operating_point())
    assert {s.strength_pa for s in own.values()} == {600e6}  # the element's `strength: sigma_allow`
    given = element_stresses(mech.assembly, mech.operating_point(), strength=300e6)
    assert {s.strength_pa for s in given.values()} == {300e6}
    s = given["leaves.1"]
    assert s.safety_factor == pytest.approx(300e6 / s.max_stress_pa)
    text = FREE.read_text().replace("  Fx: -1 N\n", "  Fx: -1 N\n  strength: 250 MPa\n")
    by_parameter = flexnet.loads(text)
    assert {s.strength_pa for s in stresses(by_parameter).values()} == {250e6}


def test_a_negative_strength_is_a_user_error_naming_the_field():
    text = (Path(__file__).parents[1] / "mechanisms" / "leaf_guide.yaml").read_text()
    text = text.replace("600 MPa", "-600 MPa")
    with pytest.raises(flexnet.SchemaError) as info:
        flexnet.loads(text)
    assert [(p.path, p.message) for p in info.value.problems] == [
        ("elements.0.strength", "must be positive, got -6e+08")
    ]


# --------------------------------------------------------------- stage stiffness
def test_the_guide_at_rest_has_the_pair_stiffness_across_its_leaves():
    result = stage_stiffness(flexnet.load("leaf_guide", stroke=0.0).linearize(), "stage")
    assert result.coordinates == ["stage.x", "stage.y", "stage.theta"]
    # y with x and θ held: the pair's 24EI/L³; with them free the stage turns a little
    # on the leaves' axial compliance (0.03 %)
    assert result.stiffness[1, 1] == pytest.approx(24 * E * INERTIA / L**3, rel=1e-6)
    assert result.diagonal_stiffness["stage.y"] == pytest.approx(24 * E * INERTIA / L**3, rel=5e-4)
    # along the leaves: the two in parallel, 2 EA/L
    assert result.diagonal_stiffness["stage.x"] == pytest.approx(2 * E * H * T / L, rel=1e-5)
    assert np.allclose(result.stiffness @ result.compliance, np.eye(3), atol=1e-9)
    assert result.unit(0, 2) == "N" and result.compliance_unit(2, 2) == "rad/(N m)"


def test_an_ideal_parallelogram_holds_its_stage_rigidly_along_its_beams():
    result = stage_stiffness(flexnet.load(FREE_IDEAL, Fx=0.0).linearize(), "stage")
    assert result.stiffness is None
    assert np.allclose(np.abs(result.rigid_directions), [[1.0, 0.0]])
    assert result.compliance[1, 1] == pytest.approx(L**3 / (24 * E * INERTIA), rel=1e-9)
    assert "rigid" in result.notes[0]


def test_stiffness_of_an_unknown_stage_names_the_stages():
    with pytest.raises(ModelError, match="stages: stage"):
        stage_stiffness(flexnet.load("leaf_guide").linearize(), "rotor")


# --------------------------------------------------------------------- buckling
def test_two_fixed_guided_beams_sway_at_twice_euler():
    result = buckling(flexnet.load(FREE, Fx=-1.0))
    # 8 sub-elements per beam: within 0.01 % of 2π²EI/L² (345.44 N)
    assert result.load_factor == pytest.approx(EULER_PAIR, rel=1e-4)
    assert result.kind == "bifurcation"
    assert max(result.mode, key=lambda c: abs(result.mode[c])) == "stage.y"


def test_the_ideal_pair_buckles_at_its_cubic_shapes_rayleigh_value():
    result = buckling(flexnet.load(FREE_IDEAL, Fx=-1.0))
    # k + (6/5) λ/L = 0 with k = 24EI/L³: λ = -20 EI/L², 1.3 % above Euler
    assert result.load_factor == pytest.approx(20 * E * INERTIA / L**2, rel=1e-6)
    assert result.linear_estimate == pytest.approx(20 * E * INERTIA / L**2, rel=1e-6)  # K falls linearly
    assert result.kind == "bifurcation"


def test_the_load_factor_scales_inversely_with_the_load():
    one, ten = (buckling(flexnet.load(FREE, Fx=-f)).load_factor for f in (1.0, 10.0))
    assert ten == pytest.approx(one / 10, rel=1e-6)


def test_a_lateral_imperfection_softens_without_a_singular_point():
    result = buckling(flexnet.load(FREE, Fx=-1.0, Fy=0.01))
    assert result.load_factor is None and result.kind is None
    assert any("valid range" in n for n in result.notes)
    assert any("falls to" in n for n in result.notes)  # ω₁ collapses near the Euler load


def test_a_guide_held_at_its_stroke_buckles_at_a_limit_point():
    # stage.y prescribed at 1 % of L, Fx = -10 N: the leaves buckle as fixed-fixed
    # beams (4π²EI/L² each) through the rotation of the stage
    result = buckling(flexnet.load("leaf_guide", Fx=-10.0))
    assert result.kind == "limit point" and result.load_work > 1e-3
    assert 10 * result.load_factor == pytest.approx(4 * EULER_PAIR, rel=5e-3)
    straight = buckling(flexnet.load("leaf_guide", Fx=-10.0, stroke=0.0))
    assert straight.kind == "bifurcation" and straight.load_work < 1e-8


def test_tension_never_buckles():
    result = buckling(flexnet.load(FREE_IDEAL, Fx=1.0), max_factor=50.0)
    assert result.load_factor is None
    assert "up to a load factor of 50" in result.notes[0]


def test_buckling_without_loads_is_a_user_error_naming_the_field():
    with pytest.raises(ModelError) as info:
        buckling(flexnet.load("sr4dof"))
    assert info.value.path == "operating_point.loads"


# -------------------------------------------------------------- range of motion
def test_the_range_of_an_ideal_guide_is_where_its_bending_stress_reaches_the_strength():
    result = range_of_motion(flexnet.load(FREE_IDEAL, Fx=0.0), "stage.y", strength=600e6)
    # σ = 3ETδ/L² = S  ⇒  δ = S L²/(3 E T)
    expected = 600e6 * L**2 / (3 * E * T)
    assert result.positive.displacement == pytest.approx(expected, rel=1e-6)
    assert result.negative.displacement == pytest.approx(-expected, rel=1e-6)
    assert result.positive.stress_pa == pytest.approx(600e6, rel=1e-6)
    assert not result.prescribed_by_file and result.unit == "m"


def test_the_range_of_the_leaf_guide_is_symmetric_and_ends_at_the_strength():
    result = range_of_motion(flexnet.load("leaf_guide"), "stage.y")
    assert result.positive.limit == "strength" and result.positive.element == "leaves.2"
    assert result.positive.displacement == pytest.approx(-result.negative.displacement, rel=1e-9)
    assert result.positive.stress_pa == pytest.approx(600e6, rel=1e-6)
    # the leaves stretch and shorten: a little shorter than the ideal guide's 4.76 mm
    assert 4.5e-3 < result.positive.displacement < 4.7e-3


def test_pushing_the_guide_along_its_leaves_ends_in_buckling():
    result = range_of_motion(flexnet.load("leaf_guide"), "stage.x")
    assert result.negative.limit == "buckling" and result.negative.element is None
    # y held: the leaves buckle as fixed-fixed beams, 4π²EI/L² each
    assert -result.negative.holding_force == pytest.approx(4 * EULER_PAIR, rel=5e-3)
    assert result.positive.limit == "strength"


def test_range_without_any_strength_is_a_user_error():
    with pytest.raises(ModelError, match="no element has both a known stress and a strength"):
        range_of_motion(flexnet.load(FREE), "stage.y")


def test_range_of_a_missing_coordinate_names_the_coordinates():
    with pytest.raises(ModelError, match="stage.x, stage.y, stage.theta"):
        range_of_motion(flexnet.load("leaf_guide"), "stage.z")


# ------------------------------------------------------------- beam interiors
def test_a_straight_beam_loses_its_interior_stability_at_its_own_euler_load():
    # the stage held in y (stroke 0): under Fx each leaf is a fixed-fixed column,
    # 4π²EI/L² (691 N); its interior margin is 1 at rest and crosses zero there
    mech = flexnet.load("leaf_guide", stroke=0.0)
    column = 4 * math.pi**2 * E * INERTIA / L**2

    def margin(per_leaf: float) -> float:
        return mech.assembly.interior_margins(mech.operating_point_at(Fx=-2 * per_leaf).q)["leaves.1"]

    assert margin(0.0) == pytest.approx(1.0, abs=1e-12)
    assert 0 < margin(0.99 * column) < margin(0.5 * column) < 1
    assert margin(1.01 * column) < 0
