"""Constraint elimination (flexnet/model/elimination.py): which coordinates stay
independent, the DOF, and the velocity map C with q̇ = C ż (docs/theory.md, section 3)."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.errors import ModelError
from flexnet.model.elimination import select_independent, velocity_map
from flexnet.model.kinematics import Assembly

L = 0.05  # beam length [m]
K = 1000.0  # transverse stiffness of a parallelogram [N/m]


def flexure(name: str, a: str, b: str, direction: str) -> str:
    return (
        f"  - {{type: parallelogram, name: {name}, from: {a}, to: {b}, direction: {direction}, "
        f"length: {L}, stiffness: {K}}}\n"
    )


def mechanism(stages: dict[str, float], *flexures: str, extra: str = "") -> Assembly:
    lines = "".join(f"  {name}: {{mass: {mass}}}\n" for name, mass in stages.items())
    return Assembly(flexnet.loads(f"stages:\n{lines}elements:\n{''.join(flexures)}{extra}").data)


SINGLE = (flexure("p", "ground", "s", "+x"),)
# ground → a along +x, a → b along +x: b rides on a
CHAIN = (flexure("p1", "ground", "a", "+x"), flexure("p2", "a", "b", "+x"))
# ground → a along +x, a → b along +y, and b back to ground along +x: the loop closes
LOOP = (*CHAIN[:1], flexure("p2", "a", "b", "+y"), flexure("p3", "ground", "b", "+x"))


def test_a_single_parallelogram_leaves_the_transverse_coordinate_independent():
    asm = mechanism({"s": 0.1}, *SINGLE)
    elim = select_independent(asm)
    # 2 coordinates, 1 arc-length relation s.x + (3/5) s.y²/L = 0 whose row at rest is
    # (1, 0): s.x is the dependent (axial) coordinate, DOF = 2 - 1
    assert (elim.independent, elim.dependent, elim.rank, elim.dof) == (["s.y"], ["s.x"], 1, 1)
    assert elim.notes == []
    # at rest ẋ = 0 (no first-order parasitic motion): C = [[0], [1]], exactly
    np.testing.assert_array_equal(velocity_map(asm, elim, np.zeros(2)), [[0.0], [1.0]])


def test_a_deflected_parallelogram_maps_transverse_speed_to_axial_speed():
    asm = mechanism({"s": 0.1}, *SINGLE)
    elim = select_independent(asm)
    t = 0.05 * L
    q = np.array([-0.6 * t * t / L, t])
    # eq. (4): ẋ = -(6/5)(t/L) ẏ, so C = [[-(6/5) t/L], [1]] (one division: roundoff)
    np.testing.assert_allclose(velocity_map(asm, elim, q), [[-1.2 * t / L], [1.0]], rtol=1e-15)


def test_a_chain_of_two_parallelograms_keeps_both_transverse_coordinates():
    asm = mechanism({"a": 0.3, "b": 0.1}, *CHAIN)
    elim = select_independent(asm)
    assert elim.independent == ["a.y", "b.y"]
    assert elim.dependent == ["a.x", "b.x"]
    assert elim.dof == 2  # 4 coordinates - 2 relations
    t1, t2 = 0.04 * L, -0.03 * L  # deflections of p1 (a.y) and of p2 (b.y - a.y)
    q = np.array([-0.6 * t1**2 / L, t1, -0.6 * t1**2 / L - 0.6 * t2**2 / L, t1 + t2])
    # ȧx = -(6/5)(t1/L) ȧy and ḃx = ȧx - (6/5)(t2/L)(ḃy - ȧy), over z = (a.y, b.y):
    c1, c2 = 1.2 * t1 / L, 1.2 * t2 / L
    C_hand = np.array([[-c1, 0.0], [1.0, 0.0], [-c1 + c2, -c2], [0.0, 1.0]])
    np.testing.assert_allclose(velocity_map(asm, elim, q), C_hand, rtol=1e-14, atol=1e-16)


def test_closing_a_loop_removes_one_degree_of_freedom():
    open_chain = select_independent(mechanism({"a": 0.3, "b": 0.1}, *LOOP[:2]))
    closed = mechanism({"a": 0.3, "b": 0.1}, *LOOP)
    loop = select_independent(closed)
    # rows at rest: p1 a.x, p2 b.y - a.y, p3 b.x: rank 2 open, 3 closed, of 4 coordinates
    assert (open_chain.dof, loop.dof) == (2, 1)
    # the heavier stage a keeps its y; b follows it across p2's beams (b.y = a.y) with
    # a.x = b.x = 0 to first order: C = (0, 1, 0, 1)ᵀ at rest
    assert loop.independent == ["a.y"]
    np.testing.assert_array_equal(velocity_map(closed, loop, np.zeros(4)), [[0.0], [1.0], [0.0], [1.0]])


def test_the_heavier_stages_coordinate_is_preferred_as_independent():
    # the loop again with b the heavier: b.y is kept instead of a.y
    loop = select_independent(mechanism({"a": 0.1, "b": 0.3}, *LOOP))
    assert loop.independent == ["b.y"]


def test_an_output_coordinate_is_preferred_over_a_heavier_stage():
    extra = "outputs:\n  Y: {stage: b, direction: +y}\n"
    loop = select_independent(mechanism({"a": 0.3, "b": 0.1}, *LOOP, extra=extra))
    assert loop.independent == ["b.y"]


def test_a_preferred_independent_coordinate_is_honoured_when_possible():
    loop = select_independent(mechanism({"a": 0.3, "b": 0.1}, *LOOP, extra="independent: [b.y]\n"))
    assert loop.independent == ["b.y"]
    assert loop.notes == []


def test_a_preferred_axial_coordinate_is_refused_with_a_note():
    # s.x cannot be independent: the relation's row at rest has no s.y entry to solve for
    elim = select_independent(mechanism({"s": 0.1}, *SINGLE, extra="independent: [s.x]\n"))
    assert elim.independent == ["s.y"]
    assert len(elim.notes) == 1
    assert elim.notes[0].startswith("could not keep s.x independent")
    assert elim.notes[0].endswith("chose s.y")


def test_two_parallelograms_along_the_same_axis_are_redundant():
    # both relations have the row (1, 0) at rest: rank 1 for 2 constraints
    twice = "".join(SINGLE) + flexure("q", "ground", "s", "+x")
    with pytest.raises(ModelError) as error:
        flexnet.loads(f"stages:\n  s: {{mass: 0.1}}\nelements:\n{twice}")
    message = str(error.value)
    assert message.startswith("redundant or conflicting constraints")
    assert "p (elements.0, line 4)" in message and "q (elements.1, line 5)" in message


def test_a_stage_guided_along_both_axes_has_no_degree_of_freedom():
    both = "".join(SINGLE) + flexure("q", "ground", "s", "+y")
    with pytest.raises(ModelError, match="the mechanism has no degree of freedom"):
        flexnet.loads(f"stages:\n  s: {{mass: 0.1}}\nelements:\n{both}")


@pytest.fixture(scope="module")
def sr4dof():
    return flexnet.load("sr4dof", Y1o=0.05)


def test_sr4dof_keeps_the_papers_independent_coordinates(sr4dof):
    # docs/theory.md section 11: 8 coordinates, 4 constraints, 4 DOF; x1, y1, y2, y3
    assert sr4dof.elimination.rank == 4 and sr4dof.dof == 4
    assert sr4dof.independent == ["1.x", "1.y", "2.y", "3.y"]


def test_the_velocity_map_of_sr4dof_spans_the_null_space_of_g(sr4dof):
    asm, elim = sr4dof.assembly, sr4dof.elimination
    rng = np.random.default_rng(7)
    for q in (np.zeros(asm.n), sr4dof.operating_point().q, 0.03 * L * rng.standard_normal(asm.n)):
        G = asm.constraint_jacobian(q)
        C = velocity_map(asm, elim, q)
        # G C = G_D (-G_D⁻¹ G_I) + G_I: zero but for the roundoff of one 4 × 4 solve with
        # entries O(1), so a few ε·|G|·|C|
        scale = np.abs(G).max() * np.abs(C).max()
        assert np.abs(G @ C).max() <= 1e-14 * scale
        assert np.linalg.matrix_rank(C) == sr4dof.dof
        rows = [asm.index[c] for c in elim.independent]
        np.testing.assert_array_equal(C[rows], np.eye(sr4dof.dof))  # ż are the independent q̇


def test_the_velocity_map_of_sr4dof_carries_the_papers_coupling(sr4dof):
    op = sr4dof.operating_point()
    C = velocity_map(sr4dof.assembly, sr4dof.elimination, op.q)
    a = 0.6 * 0.05  # eq. (6): a = 0.6 Y1o
    # Parallelogram 12 runs along d = -x (n = -y), t12 = -(y2 - y1) = y1/2 at the operating
    # point (y2 = y1/2: equal stiffnesses, 4.y fixed, no axial load), so its relation
    # -(ẋ2 - ẋ1) - (6/5)(t12/L)(ẏ2 - ẏ1) = 0 gives ẋ2 = ẋ1 + a ẏ1 - a ẏ2; over
    # z = (x1, y1, y2, y3).  y2 is solved to 1e-9 L (the statics' acceptance), so 1e-8.
    row = sr4dof.assembly.index["2.x"]
    np.testing.assert_allclose(C[row], [1.0, a, -a, 0.0], atol=1e-8)
