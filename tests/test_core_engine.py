"""Core engine: YAML → graph → elimination → operating point → M, K (issue 2)."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
import flexnet.model.elements
from flexnet.model.elimination import velocity_map

from .conftest import SR4DOF, XY_STAGE

# Table 3 / docs/theory.md (the bending modulus): L, I, E' and the parallelogram stiffness k = 24 E' I / L³.
L = 0.0475
K_PARALLELOGRAM = 24 * 69e9 / (1 - 0.33**2) * 0.509e-12 / L**3
M1, M_SEC, M4 = 0.284, 0.018, 0.177
K_SPRING = 4.4e3


def paper_eq5(Y1o: float, dm23: float):
    """The paper's eq. (5): M, K, Q of SR4DOF in (x1, y1, y2, y3), a = 0.6 Y1o/L (eq. 6)."""
    a = 0.6 * Y1o  # Y1o is already a fraction of L
    m1, m2, m3, m4, m5 = M1, M_SEC * (1 + dm23), M_SEC, M4, M4
    k12 = k24 = k13 = k35 = K_PARALLELOGRAM
    k4 = k5 = K_SPRING
    M = np.array(
        [
            [m1 + m2 + m3 + m4 + m5, a * (m2 + m4 - m3 - m5), -a * (m2 + 2 * m4), a * (m3 + 2 * m5)],
            [
                a * (m2 + m4 - m3 - m5),
                m1 + a**2 * (m2 + m3 + m4 + m5),
                -(a**2) * (m2 + 2 * m4),
                -(a**2) * (m3 + 2 * m5),
            ],
            [-a * (m2 + 2 * m4), -(a**2) * (m2 + 2 * m4), m2 + a**2 * m2 + 4 * a**2 * m4, 0],
            [a * (m3 + 2 * m5), -(a**2) * (m3 + 2 * m5), 0, m3 + a**2 * m3 + 4 * a**2 * m5],
        ]
    )
    K = np.array(
        [
            [k4 + k5, a * (k4 - k5), -2 * a * k4, 2 * a * k5],
            [a * (k4 - k5), k12 + k13 + a**2 * (k4 + k5), -2 * a**2 * k4 - k12, -2 * a**2 * k5 - k13],
            [-2 * a * k4, -2 * a**2 * k4 - k12, 4 * a**2 * k4 + k24 + k12, 0],
            [2 * a * k5, -2 * a**2 * k5 - k13, 0, 4 * a**2 * k5 + k13 + k35],
        ]
    )
    Q = np.array([1, a, -2 * a, 0])
    return M, K, Q


def test_sr4dof_has_four_dof():
    mech = flexnet.load(SR4DOF)
    assert len(mech.coordinates) == 8
    assert mech.n_constraints == 4
    assert mech.dof == 4
    assert mech.independent == ["1.x", "1.y", "2.y", "3.y"]


def test_xy_stage_has_ten_dof():
    mech = flexnet.load(XY_STAGE)
    assert len(mech.stages) == 13
    assert sum(isinstance(e, flexnet.model.elements.Parallelogram) for e in mech.elements) == 16
    assert len(mech.coordinates) == 26
    assert mech.dof == 10


def test_graph_has_stages_as_nodes_and_flexures_as_edges():
    mech = flexnet.load(XY_STAGE)
    assert set(mech.graph.nodes) == set(mech.stages) | {"ground"}
    assert mech.graph.number_of_edges() == 16
    element = mech.graph.edges["ms", "a", "a.ps"]["element"]
    assert element.length == pytest.approx(L)


@pytest.mark.parametrize(
    "Y1o, dm23", [(0.0, 0.0), (0.02, 0.0), (0.05, 0.0), (0.05, 0.05), (0.08, -0.04), (0.1, 0.03)]
)
def test_sr4dof_equals_paper_eq5(Y1o, dm23):
    model = flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23).linearize()
    M, K, Q = paper_eq5(Y1o, dm23)
    # Exact equality up to floating-point roundoff (issue: 1e-9 relative).
    np.testing.assert_allclose(model.M, M, rtol=1e-9, atol=1e-9 * np.abs(M).max())
    np.testing.assert_allclose(model.K, K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
    np.testing.assert_allclose(model.inputs["P"], Q, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(model.outputs["X1"], [1, 0, 0, 0], atol=1e-12)


def test_secondary_stages_sit_at_half_the_operating_point():
    mech = flexnet.load(SR4DOF, Y1o=0.07, dm23=0.05)
    op = mech.operating_point()
    y1 = 0.07 * L
    assert op.displacements["1.y"] == pytest.approx(y1, rel=1e-12)
    assert op.displacements["2.y"] == pytest.approx(y1 / 2, rel=1e-9)
    assert op.displacements["3.y"] == pytest.approx(y1 / 2, rel=1e-9)
    assert np.abs(mech.assembly.constraints(op.q)).max() < 1e-15
    # every flexure deflects Y1o/2 and, pushed on stage 1, carries no axial force (docs/theory.md, sections 2 and 4)
    assert all(abs(abs(t) - y1 / 2) < 1e-12 for t in op.deflections.values())
    assert all(abs(f) < 1e-9 for f in op.axial_forces.values())
    # holding force = stiffness of two parallel DPFM legs in series: F = (k/2)·2·y1/2... = k·y1
    assert op.holding_forces["1.y"] == pytest.approx(K_PARALLELOGRAM * y1, rel=1e-9)


def test_xy_stage_actuator_load_stiffens_the_beams_it_pushes():
    op = flexnet.load(XY_STAGE, Ymso=0.05).operating_point()
    # the Y actuator pushes ms through DPFM c: those beams carry the actuator force axially
    assert abs(op.axial_forces["c.ps"]) == pytest.approx(abs(op.axial_forces["c.sr"]), rel=1e-9)
    assert abs(op.axial_forces["c.ps"]) > 1.0
    model_on = flexnet.load(XY_STAGE, Ymso=0.05).linearize()
    model_off = flexnet.load(XY_STAGE, Ymso=0.05).linearize(geometric_stiffness=False)
    assert not np.allclose(model_on.K, model_off.K)
    np.testing.assert_allclose(model_on.M, model_off.M)


def _transfer(model, u):
    Q, c = model.inputs["P"], model.outputs["X1"]
    return c @ np.linalg.solve(model.K + u * model.M, Q)


def test_transfer_function_is_independent_of_the_chosen_coordinates():
    text = SR4DOF.read_text().replace(
        "independent: [1.x, 1.y, 2.y, 3.y]", "independent: [4.x, 1.y, 2.y, 3.y]"
    )
    default = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize()
    other_mech = flexnet.loads(text, Y1o=0.05, dm23=0.05)
    assert other_mech.independent != default.independent
    assert "4.x" in other_mech.independent
    other = other_mech.linearize()
    for u in (-((2 * np.pi * 10) ** 2), -((2 * np.pi * 150) ** 2), 1e3, (2 * np.pi * 300) ** 2):
        assert _transfer(other, u) == pytest.approx(_transfer(default, u), rel=1e-9)


def test_xy_stage_modes_at_rest():
    from scipy.linalg import eigh

    model = flexnet.load(XY_STAGE, Ymso=0.0).linearize()
    f = np.sqrt(eigh(model.K, model.M, eigvals_only=True)) / (2 * np.pi)
    # docs/paper-comparison.md, Reference values: two modes ≈ 25.4 Hz and eight between 157 and 160 Hz
    assert np.all(np.abs(f[:2] - 25.4) < 0.5)
    assert np.all((f[2:] > 150) & (f[2:] < 160))


def test_velocity_map_spans_the_constraint_null_space():
    mech = flexnet.load(XY_STAGE, Ymso=0.08)
    op = mech.operating_point()
    C = velocity_map(mech.assembly, mech.elimination, op.q)
    G = mech.assembly.constraint_jacobian(op.q)
    assert np.abs(G @ C).max() < 1e-12
    assert np.linalg.matrix_rank(C) == mech.dof


def test_beam_geometry_gives_plate_modulus_stiffness():
    text = SR4DOF.read_text().replace("stiffness: k,", "beam: {thickness: T, height: H, E: E, nu: nu},")
    mech = flexnet.loads(text)
    k = mech.elements[0].stiffness
    # 24 E' I / L³ with E' = E/(1-ν²), I = H T³/12 = 0.5086 mm⁴ (docs/theory.md, the bending modulus: ≈ 8826 N/m)
    assert k == pytest.approx(24 * 69e9 / (1 - 0.33**2) * 0.025 * 0.000625**3 / 12 / L**3, rel=1e-12)
    plain = flexnet.loads(text.replace("nu: nu}", "nu: nu, modulus: plain}"))
    assert plain.elements[0].stiffness == pytest.approx(k * (1 - 0.33**2), rel=1e-12)
