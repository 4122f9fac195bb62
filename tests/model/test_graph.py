"""The mechanism graph (flexnet/model/graph.py): stages are nodes (plus ground),
elements are edges, a DPFM is two parallelograms, and problems in a file are
reported with the path of the field that causes them."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.errors import SchemaError
from flexnet.model.elements import Parallelogram, Spring

L = 0.05  # beam length [m]
K = 1000.0  # transverse stiffness of a parallelogram [N/m]


def line_of(text: str, fragment: str) -> int:
    """1-based line of the first line of ``text`` containing ``fragment``."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if fragment in line)


def only_problem(error: pytest.ExceptionInfo[SchemaError]):
    assert len(error.value.problems) == 1, error.value.describe_all()
    return error.value.problems[0]


MIXED = f"""
stages:
  a: {{mass: 0.3}}
  s: {{mass: 0.02}}
  b: {{mass: 0.1}}
elements:
  - {{type: parallelogram, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: dpfm, name: D, primary: a, secondary: s, reference: b, direction: +y, length: {L}, stiffness: {K}}}
  - {{type: spring, from: b, axis: +x, stiffness: 250}}
"""


def test_nodes_are_the_stages_plus_ground_and_edges_are_the_elements():
    graph = flexnet.loads(MIXED).graph
    assert set(graph.nodes) == {"ground", "a", "s", "b"}
    # one parallelogram, a DPFM (two parallelograms) and a spring: four edges, keyed by name
    edges = {key: frozenset((u, v)) for u, v, key in graph.edges(keys=True)}
    assert edges == {
        "p1": frozenset(("ground", "a")),
        "D.ps": frozenset(("a", "s")),
        "D.sr": frozenset(("s", "b")),
        "k3": frozenset(("b", "ground")),
    }
    for u, v, key, element in graph.edges(keys=True, data="element"):
        assert element.name == key
        assert {element.a, element.b} == {u, v}
    assert graph.nodes["ground"]["stage"] is None
    assert graph.nodes["a"]["stage"].mass == 0.3


def test_a_dpfm_is_two_parallelograms_folded_at_its_secondary_stage():
    mech = flexnet.loads(MIXED)
    ps, sr = (next(e for e in mech.elements if e.name == n) for n in ("D.ps", "D.sr"))
    # primary -> secondary along d, secondary -> reference along -d (docs/theory.md, section 2)
    assert (ps.a, ps.b) == ("a", "s")
    assert (sr.a, sr.b) == ("s", "b")
    assert isinstance(ps, Parallelogram) and isinstance(sr, Parallelogram)
    np.testing.assert_array_equal(ps.direction, [0.0, 1.0])
    np.testing.assert_array_equal(sr.direction, [0.0, -1.0])
    for half in (ps, sr):
        assert half.length == L and half.stiffness == K
    assert mech.data.origins["D.ps"] == mech.data.origins["D.sr"] == "elements.1"


def test_unnamed_elements_are_named_by_type_and_entry_number():
    text = f"""
stages:
  a: {{mass: 0.3, inertia: 1.0e-4, position: [0, 0]}}
  s: {{mass: 0.02}}
elements:
  - {{type: parallelogram, from: ground, to: s, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: dpfm, primary: s, secondary: a, reference: ground, direction: +y, length: {L}, stiffness: {K}}}
  - {{type: spring, from: a, axis: theta, stiffness: 2.0}}
  - {{type: beam, from: ground, to: a, start: [-{L}, 0], end: [0, 0], thickness: 0.5e-3, height: 1.0e-2,
      modulus: 70e9}}
"""
    # prefix p, dpfm, k, b by type, numbered by the entry's place (1-based) among all entries
    names = [e.name for e in flexnet.loads(text).elements]
    assert names == ["p1", "dpfm2.ps", "dpfm2.sr", "k3", "b4"]


TO_GROUND = "{type: spring, from: s, axis: [1, 1], stiffness: 100}"  # acts on x and y
TORSIONAL = "{type: spring, from: s, axis: theta, stiffness: 2}"  # acts on theta


@pytest.mark.parametrize(
    "stage, springs, axes",
    [
        ("{mass: 0.1}", [TO_GROUND], ("x", "y")),
        ("{mass: 0.1, fixed: [y]}", [TO_GROUND], ("x",)),
        ("{mass: 0.1, inertia: 2.0e-5, position: [0, 0]}", [TO_GROUND, TORSIONAL], ("x", "y", "theta")),
        ("{mass: 0.1, inertia: 2.0e-5, position: [0, 0], fixed: [theta]}", [TO_GROUND], ("x", "y")),
        ("{mass: 0.1, inertia: 2.0e-5, position: [0, 0], fixed: [x, y]}", [TORSIONAL], ("theta",)),
    ],
)
def test_a_stage_has_x_y_and_theta_only_with_an_inertia_less_its_fixed_ones(stage, springs, axes):
    # docs/theory.md sections 1 and 13: a stage translates in x and y; an `inertia` adds
    # `NAME.theta`; a bearing (`fixed`) removes a coordinate
    elements = "".join(f"  - {spring}\n" for spring in springs)
    mech = flexnet.loads(f"stages:\n  s: {stage}\nelements:\n{elements}")
    assert mech.stages["s"].free_axes() == axes
    assert mech.coordinates == [f"s.{a}" for a in axes]


def test_coordinates_follow_the_declaration_order_of_the_stages():
    mech = flexnet.loads(MIXED)
    assert mech.coordinates == ["a.x", "a.y", "s.x", "s.y", "b.x", "b.y"]


def test_stage_quantities_are_read_in_si_units():
    text = f"""
stages:
  s: {{mass: 250 g, inertia: 20 kg*cm^2, position: [10 mm, -2 mm]}}
elements:
  - {{type: parallelogram, from: ground, to: s, direction: +x, length: {L}, stiffness: {K}}}
"""
    stage = flexnet.loads(text).stages["s"]
    assert stage.mass == pytest.approx(0.25, rel=1e-15)  # 250 g = 0.25 kg
    assert stage.inertia == pytest.approx(20e-4, rel=1e-15)  # 1 kg cm^2 = 1e-4 kg m^2
    assert stage.position == pytest.approx((0.01, -0.002), rel=1e-15)
    assert stage.rotates


def test_a_stage_with_an_inertia_but_no_position_is_refused():
    text = f"""
stages:
  s: {{mass: 0.1, inertia: 2.0e-5}}
elements:
  - {{type: parallelogram, from: ground, to: s, direction: +x, length: {L}, stiffness: {K}}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "stages.s.position"
    assert "field `stages.s.position`" in error.value.describe()
    assert "needs a `position`" in problem.message


def test_an_element_joining_a_stage_to_itself_is_refused():
    text = f"""
stages:
  a: {{mass: 0.1}}
elements:
  - {{type: parallelogram, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: spring, from: a, to: a, axis: +x, stiffness: 250}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "elements.1"
    assert problem.line == line_of(text, "to: a, axis")
    assert "element `k2` joins stage `a` to itself" in problem.message
    assert error.value.describe().startswith(f"<mechanism>:{problem.line}: field `elements.1`:")


def test_a_dpfm_whose_secondary_is_its_primary_is_refused():
    text = f"""
stages:
  a: {{mass: 0.1}}
elements:
  - {{type: dpfm, name: D, primary: a, secondary: a, reference: ground, direction: +x, length: {L},
      stiffness: {K}}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "elements.0"
    assert "element `D` joins stage `a` to itself" in problem.message


def test_a_duplicate_element_name_is_refused_naming_the_first():
    text = f"""
stages:
  a: {{mass: 0.1}}
elements:
  - {{type: parallelogram, name: f, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: spring, name: f, from: a, axis: +x, stiffness: 250}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "elements.1.name"
    assert "duplicate element name `f` (also elements.0)" in problem.message
    assert "field `elements.1.name`" in error.value.describe()


def test_an_unknown_stage_is_refused_listing_the_declared_ones():
    text = f"""
stages:
  a: {{mass: 0.1}}
  b: {{mass: 0.1}}
elements:
  - {{type: parallelogram, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: spring, from: b, to: zz, axis: +x, stiffness: 250}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "elements.1.to"
    assert problem.message == "stage `zz` is not declared under `stages` (declared: a, b)"
    assert "field `elements.1.to`" in error.value.describe()


def test_every_problem_of_the_graph_is_reported_at_once():
    text = f"""
stages:
  a: {{mass: 0.1}}
elements:
  - {{type: parallelogram, name: f, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: spring, name: f, from: a, axis: +x, stiffness: 250}}
  - {{type: parallelogram, from: nowhere, to: a, direction: +y, length: {L}, stiffness: {K}}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    assert [p.path for p in error.value.problems] == ["elements.1.name", "elements.2.from"]
    assert "(and 1 more problem" in error.value.describe()


def test_stages_with_no_path_to_ground_are_refused_unless_free_floating_is_allowed():
    text = f"""
stages:
  a: {{mass: 0.1}}
  b: {{mass: 0.1}}
  c: {{mass: 0.1}}
elements:
  - {{type: parallelogram, from: ground, to: a, direction: +x, length: {L}, stiffness: {K}}}
  - {{type: spring, from: b, to: c, axis: +x, stiffness: 250}}
"""
    with pytest.raises(SchemaError) as error:
        flexnet.loads(text)
    problem = only_problem(error)
    assert problem.path == "stages.b"  # the first stage of the floating group, named with the others
    assert "stages `b`, `c` have no path to ground" in problem.message
    mech = flexnet.loads(text, allow_free=True)
    spring = mech.graph.edges["b", "c", "k2"]["element"]
    assert isinstance(spring, Spring) and (spring.a, spring.b) == ("b", "c")


def test_a_bearing_counts_as_a_path_to_ground():
    text = """
stages:
  b: {mass: 0.1, fixed: [x, y]}
  c: {mass: 0.1}
elements:
  - {type: spring, from: b, to: c, axis: +x, stiffness: 250}
  - {type: spring, from: b, to: c, axis: +y, stiffness: 250}
"""
    # b's bearings hold the group {b, c} with no element to ground: no SchemaError
    # (docs/theory.md, section 1); b has no coordinates left
    mech = flexnet.loads(text)
    assert not mech.graph.has_edge("b", "ground") and not mech.graph.has_edge("c", "ground")
    assert mech.coordinates == ["c.x", "c.y"]
