"""The beam finite-element check in space (flexnet.checks.fe, ``FEParts.space`` 3).

The reference case is the parallel leaf-spring guide of docs/validation-fe.md
("Three-dimensional beam FE: the parallel leaf-spring guide"): two steel
leaves along +x from ground at x = 0 to a 0.2 kg stage at x = L, at
y = ±15 mm, T thick along y and H high along z, massless; the stage's
node at (L, 0, 0) with inertia 1e-4 kg m² about each axis, all six
coordinates free, pushed along y by a constant holding force.  An
independent implementation (20 elements per leaf) measured the frequencies
and the z support stiffness 1/C_zz of :data:`REFERENCE`; :data:`MEASURED`
is what this FE computes (the section's table), kept as a regression
reference.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.spatial.transform import Rotation

from flexnet.errors import ModelError
from flexnet.model.fe_description import (
    FEBeam,
    FEChannel,
    FEParts,
    FEPrescription,
    FESpring,
    FEStage,
    FETie,
    free_coordinates,
)

from .test_fe_crosscheck import OPENSEES_PROBLEM, REGRESSION_TOLERANCE, needs_opensees

pytestmark = pytest.mark.fe

# The guide (docs/validation-fe.md, "Three-dimensional beam FE"): steel,
# G = E/(2(1 + ν)); leaves L long, T thick (y), H high (z), 2·W apart.
E, NU = 210e9, 0.3
G = E / (2 * (1 + NU))
L, T, H, W = 0.050, 0.5e-3, 0.020, 0.015
MASS, INERTIA = 0.2, 1e-4
#: Elements per leaf of the reference table.
ELEMENTS = 20
PUSHES = (0.0, 0.05, 0.10)

#: The independent implementation (the section's first table): stroke y/L →
#: (natural frequencies [Hz], 1/C_zz [N/m]), 20 elements per leaf.
REFERENCE = {
    0.0: ((32.61, 532.63, 875.59, 2062.88, 2188.42, 3261.71), 3.360e6),
    0.05: ((32.67, 422.69, 601.70, 1448.66, 1828.69, 2729.80), 2.013e6),
    0.10: ((32.83, 290.35, 374.36, 922.00, 1320.56, 1981.74), 9.150e5),
}
#: The acceptance bounds against it (the task's): frequencies 0.05 %, 1/C_zz 0.5 %.
FREQUENCY_BOUND, STIFFNESS_BOUND = 5e-4, 5e-3
#: This FE (the section's second table), 20 elements per leaf; reproduced to
#: REGRESSION_TOLERANCE (5e-6), far above the run-to-run roundoff (~1e-9).
MEASURED = {
    0.0: ((32.612528, 532.634316, 875.590871, 2062.883834, 2188.423940, 3261.705732), 3.360000e6),
    0.05: ((32.667747, 422.693477, 601.703561, 1448.664439, 1828.691320, 2729.803982), 2.013063e6),
    0.10: ((32.833391, 290.350696, 374.361246, 921.997561, 1320.557949, 1981.744536), 9.149569e5),
}


def torsion_constant(height: float, thickness: float) -> float:
    """Saint-Venant torsion constant of a thickness × height rectangle [m⁴]:
    J = (H T³/3)(1 - (192/π⁵)(T/H) Σ_{n odd} tanh(nπH/(2T))/n⁵), summed
    until a term no longer changes the sum."""
    total, n = 0.0, 1
    while True:
        term = math.tanh(n * math.pi * height / (2 * thickness)) / n**5
        if total + term == total:
            break
        total, n = total + term, n + 2
    return height * thickness**3 / 3 * (1 - 192 / math.pi**5 * thickness / height * total)


#: An arbitrary rotation (intrinsic z-y-x angles 0.4, -1.1, 2.3 rad) and shift [m].
Q = Rotation.from_euler("ZYX", (0.4, -1.1, 2.3)).as_matrix()
SHIFT = (0.3, -0.2, 0.1)


def guide(
    push: float,
    rotation: np.ndarray | None = None,
    shift=(0.0, 0.0, 0.0),
    inertia=(INERTIA, INERTIA, INERTIA),
    rho: float = 0.0,
    prescribed: tuple[str, float] | None = None,
) -> FEParts:
    """The guide pushed to ``push``·L along y, turned by ``rotation`` R and
    moved by ``shift`` [m]; ``inertia`` the principal inertias [kg m²] about
    the unturned x, y, z; ``rho`` the leaves' density [kg/m³] (0: massless).
    A turned guide is held along R·ŷ and ``prescribed`` = (axis, value [m])
    names the coordinate that fixes the stroke."""
    R = np.eye(3) if rotation is None else rotation
    at = lambda p: tuple(R @ np.asarray(p, float) + shift)  # noqa: E731
    J = torsion_constant(H, T)
    beams = tuple(
        FEBeam(
            f"leaf{k}",
            "ground",
            "s",
            start=at((0.0, y, 0.0)),
            end=at((L, y, 0.0)),
            EA=E * H * T,
            EI=E * H * T**3 / 12,  # across the thickness (y)
            EI_height=E * T * H**3 / 12,  # across the height (z)
            GJ=G * J,
            height_axis=tuple(R @ (0.0, 0.0, 1.0)),
            mass_per_length=rho * H * T,
            polar_mass_per_length=rho * (H * T**3 + T * H**3) / 12,
        )
        for k, y in enumerate((W, -W))
    )
    stage = FEStage("s", MASS, R @ np.diag(inertia) @ R.T, at((L, 0.0, 0.0)))
    direction = tuple(R @ (0.0, 1.0, 0.0))
    axis, value = prescribed or ("y", push * L)
    hold = FEPrescription(f"s.{axis}", value, FEChannel("hold", "s", (*direction, 0.0, 0.0, 0.0)))
    return FEParts("leaf-spring guide", (stage,), beams, prescriptions=(hold,), space=3)


def _stage_mass(parts: FEParts) -> np.ndarray:
    return parts.stages[0].mass_matrix(3)


def _hz(K: np.ndarray, M: np.ndarray) -> np.ndarray:
    return np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)) / (2 * np.pi)


def _solve(parts: FEParts, elements: int = ELEMENTS):
    """(state, frequencies [Hz], condensed tangent over the coordinates)."""
    from flexnet.checks.fe import build_fe_model, opensees, solve_operating_point, tangent_stiffness
    from flexnet.checks.fe.modes import fe_frequencies

    fe = build_fe_model(parts, elements)
    try:
        state = solve_operating_point(fe)
        hz, _ = fe_frequencies(fe)
        K = tangent_stiffness(fe)
    finally:
        opensees().wipe()
    return state, hz, K


@pytest.fixture(scope="module")
def table():
    """Stroke → (coordinates, K, C) of the stage from flexnet.checks.fe.stage_compliance."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe import stage_compliance

    return {push: stage_compliance(guide(push), "s", ELEMENTS) for push in PUSHES}


@needs_opensees
@pytest.mark.parametrize("push", PUSHES)
def test_the_guide_reproduces_the_independent_table(table, push):
    # REFERENCE to its bounds (0.05 %, 0.5 %); measured (docs/validation-fe.md,
    # the table's differences): 1.0e-4 at worst in frequency, the reference's
    # rounding to 0.01 Hz (32.8334 against 32.83 Hz; all other modes within
    # 8e-6), and 4.7e-5 in 1/C_zz.  MEASURED, this FE's own table, to the
    # regression tolerance.
    names, K, C = table[push]
    hz = _hz(K, _stage_mass(guide(push)))
    frequencies, stiffness = REFERENCE[push]
    np.testing.assert_allclose(hz, frequencies, rtol=FREQUENCY_BOUND)
    assert 1 / C[2, 2] == pytest.approx(stiffness, rel=STIFFNESS_BOUND)
    measured, measured_stiffness = MEASURED[push]
    np.testing.assert_allclose(hz, measured, rtol=REGRESSION_TOLERANCE)
    assert 1 / C[2, 2] == pytest.approx(measured_stiffness, rel=REGRESSION_TOLERANCE)


@needs_opensees
def test_stage_compliance_is_the_inverse_stiffness_over_six_coordinates(table):
    # stage_compliance returns the six coordinates in AXES_3D order, and K,
    # C symmetric and each other's inverse (to roundoff: 1e-9 of the scaled
    # identity).
    names, K, C = table[0.05]
    assert names == ["s.x", "s.y", "s.z", "s.rx", "s.ry", "s.rz"]
    assert K.shape == C.shape == (6, 6)
    np.testing.assert_array_equal(C, C.T)
    d = np.sqrt(np.diag(C))
    np.testing.assert_allclose((K @ C) * d[None, :] / d[:, None], np.eye(6), atol=1e-9)
    assert np.all(np.linalg.eigvalsh(K) > 0)


@needs_opensees
def test_the_push_stiffens_y_and_softens_z(table):
    # The first mode is the y stroke (32.6 Hz rising with the holding force's
    # stiffening); the z support stiffness falls from 3.36e6 to 9.15e5 N/m
    # at 10 % (the table): what a 3-D model adds to the planar check.
    stiffness_y = [1 / table[p][2][1, 1] for p in PUSHES]
    stiffness_z = [1 / table[p][2][2, 2] for p in PUSHES]
    assert stiffness_y[0] < stiffness_y[1] < stiffness_y[2]
    assert stiffness_z[0] > 3 * stiffness_z[2]


@needs_opensees
def test_the_condensed_frequencies_are_those_of_the_stage_stiffness(table):
    # fe_frequencies (K condensed onto the coordinates, stage mass) and the
    # stage stiffness of stage_compliance with the same mass are one
    # computation for a single stage: equal to roundoff (1e-9).
    state, hz, _ = _solve(guide(0.10))
    names, K, _ = table[0.10]
    np.testing.assert_allclose(hz, _hz(K, _stage_mass(guide(0.10))), rtol=1e-9)
    assert state.displacements["s.y"] == pytest.approx(0.10 * L, abs=1e-12)


def _rotated(push: float, R: np.ndarray, shift, inertia, state) -> FEParts:
    """The turned guide, its stroke fixed on the coordinate along which R·ŷ
    is largest, at the rotated displacement of the unrotated ``state``."""
    u = R @ np.array([state.displacements[f"s.{a}"] for a in ("x", "y", "z")])
    k = int(np.argmax(np.abs(R @ (0.0, 1.0, 0.0))))
    return guide(push, R, shift, inertia, prescribed=("xyz"[k], float(u[k])))


@needs_opensees
@pytest.mark.parametrize("inertia", [(INERTIA,) * 3, (1e-4, 2e-4, 3e-4)])
def test_a_rotated_guide_has_the_same_frequencies_and_rotated_compliance(inertia):
    # The guide at 10 % turned by an arbitrary rotation Q (and moved): the
    # same frequencies to 1e-6, the same holding force (to 1e-6), and
    # C' = Q₆ C Q₆ᵀ with Q₆ = diag(Q, Q) to 1e-6 of √(C_ii C_jj)
    # (docs/validation-fe.md, rotation check, measures 2.0e-10, 1e-15 and
    # 3.9e-9).  With principal inertias 1, 2, 3 × 1e-4 the
    # rotated inertia matrix is full: the products of inertia are carried.
    state, hz, K = _solve(guide(0.10, inertia=inertia))
    rotated = _rotated(0.10, Q, SHIFT, inertia, state)
    state_r, hz_r, K_r = _solve(rotated)
    np.testing.assert_allclose(hz_r, hz, rtol=1e-6)
    assert state_r.holding_forces == pytest.approx(
        {rotated.prescriptions[0].coordinate: state.holding_forces["s.y"]}
    )
    Q6 = scipy.linalg.block_diag(Q, Q)
    C, C_r = np.linalg.inv(K), np.linalg.inv(K_r)
    d = np.sqrt(np.diag(C))
    np.testing.assert_allclose((Q6.T @ C_r @ Q6) / np.outer(d, d), C / np.outer(d, d), atol=1e-6)


@needs_opensees
def test_the_opensees_eigen_solver_is_refused_for_products_of_inertia():
    from flexnet.checks.fe import FEUnsupportedError, build_fe_model, opensees
    from flexnet.checks.fe.modes import fe_frequencies

    fe = build_fe_model(guide(0.0, Q, inertia=(1e-4, 2e-4, 3e-4)), 4)
    try:
        with pytest.raises(FEUnsupportedError, match="products of inertia"):
            fe_frequencies(fe, "opensees")
    finally:
        opensees().wipe()


@needs_opensees
def test_the_discretization_error_of_20_elements_per_leaf():
    # 20 → 40 elements per leaf at 10 %: the error falls as 1/n² (40 → 80
    # divides the change by 4.00; docs/validation-fe.md, mesh study), so the
    # 20-element error is (4/3)(f₂₀ - f₄₀)/f₄₀.  Measured: +0.42 % for modes
    # 2-4 (the leaves' lateral-torsional modes, which feel the bowing of the
    # bent leaves that a chain of straight elements renders to O(1/n²)),
    # 1.5e-5 for the stroke mode, +0.85 % for 1/C_zz.  Bounds: 0.3-0.5 %,
    # 3e-5 and 0.7-1.0 %; the refined mesh is softer.
    _, hz20, K20 = _solve(guide(0.10), 20)
    _, hz40, K40 = _solve(guide(0.10), 40)
    error = 4 / 3 * (hz20 / hz40 - 1)
    assert np.all(error[1:4] > 3e-3) and np.all(error[1:4] < 5e-3)
    assert abs(error[0]) < 3e-5
    stiffness_error = 4 / 3 * (np.linalg.inv(K40)[2, 2] / np.linalg.inv(K20)[2, 2] - 1)
    assert 7e-3 < stiffness_error < 1e-2


def _arm_model(parts: FEParts, ratio: float, elements: int = ELEMENTS):
    """The guide with each rigid link replaced by one stiff corotational arm
    (ratio × the leaf's EA, EI, EI_height, GJ) from the stage node to the
    leaf's end node, built here with OpenSees directly; flexnet's statics and
    tangent then run on it as on any FE model."""
    from flexnet.checks.fe import FEModel, opensees
    from flexnet.checks.fe.spatial import elastic_section, section_axes

    ops = opensees()
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    ops.node(1, *parts.stages[0].position)
    tag = 2
    for k, b in enumerate(parts.beams):
        ops.geomTransf("Corotational", 2 * k + 1, *section_axes(b)[2])
        ops.geomTransf("Corotational", 2 * k + 2, *section_axes(b)[0])  # the arm runs across the leaf
        nodes = list(range(tag, tag + elements + 1))
        for i, node in enumerate(nodes):
            ops.node(node, *(np.asarray(b.start) + (np.asarray(b.end) - b.start) * i / elements))
        ops.fix(nodes[0], *[1] * 6)
        tag = nodes[-1] + 1
        section = elastic_section(b)
        for i in range(elements):
            ops.element("elasticBeamColumn", tag, nodes[i], nodes[i + 1], *section, 2 * k + 1)
            tag += 1
        A, _, G_, J_, Iy, Iz = section
        ops.element(
            "elasticBeamColumn",
            tag,
            1,
            nodes[-1],
            ratio * A,
            1.0,
            ratio * G_,
            J_,
            ratio * Iy,
            ratio * Iz,
            2 * k + 2,
        )
        tag += 1
    return FEModel(parts=parts, stage_nodes={"s": 1}, beam_nodes={}, elements_per_beam=elements)


@needs_opensees
@pytest.mark.parametrize("push, bound", [(0.0, 1e-5), (0.10, 1e-4)])
def test_rigid_links_are_the_limit_of_stiff_arms(push, bound):
    # The stage frequencies with stiff arms of 1e5 and 1e6 × the leaf's
    # stiffness, extrapolated as 1/ratio, against the rigid links
    # (docs/validation-fe.md, "Rigid links"): measured 7.2e-6 at rest (the
    # extrapolation's own error: 1e6 and 1e7 give 2.1e-7) and 7.0e-5 at
    # 10 %, where the links lack the offsets' geometric stiffness.  The
    # arm's error itself must fall by more than 5× from 1e5 to 1e6.
    from flexnet.checks.fe import opensees, solve_operating_point, tangent_stiffness

    parts = guide(push)
    M = _stage_mass(parts)
    _, link, _ = _solve(parts)
    arms = {}
    for ratio in (1e5, 1e6):
        fe = _arm_model(parts, ratio)
        try:
            solve_operating_point(fe)
            arms[ratio] = _hz(tangent_stiffness(fe), M)
        finally:
            opensees().wipe()
    limit = arms[1e6] + (arms[1e6] - arms[1e5]) / 9
    assert np.abs(limit / link - 1).max() < bound
    assert np.abs(arms[1e6] / link - 1).max() < 0.2 * np.abs(arms[1e5] / link - 1).max()


@needs_opensees
def test_the_beam_mass_in_space_is_opensees_own_at_rest():
    # Leaves of steel (7800 kg/m³) with their torsional rotary inertia: at
    # rest flexnet's mass matrix (current frames, rigid links, torsion) and
    # OpenSees's -cMass give the same 8 lowest frequencies to 1e-6 (measured
    # 2.8e-7, OpenSees's eigen accuracy); without the rotary inertia the
    # torsion modes (the 6th to 8th) rise by more than 20 % (measured 22-30 %).
    from flexnet.checks.fe import build_fe_model, opensees, solve_operating_point
    from flexnet.checks.fe.modes import fe_frequencies

    steel = guide(0.0, rho=7800.0)
    no_rotary = dataclasses.replace(
        steel, beams=tuple(dataclasses.replace(b, polar_mass_per_length=0.0) for b in steel.beams)
    )
    results = []
    for parts in (steel, no_rotary):
        fe = build_fe_model(parts, ELEMENTS)
        try:
            solve_operating_point(fe)
            full, _ = fe_frequencies(fe, "full", 8)
            own, _ = fe_frequencies(fe, "opensees", 8)
        finally:
            opensees().wipe()
        results.append((full, own))
    (full, own), (no_polar, _) = results
    np.testing.assert_allclose(own, full, rtol=1e-6)
    assert np.all(no_polar[5:8] / full[5:8] - 1 > 0.2)


@needs_opensees
def test_springs_and_ties_in_space_add_their_stiffness_exactly():
    # No beams: K over the stage's six coordinates is Σ k a aᵀ of the
    # translational springs, Σ k r rᵀ of the rotational ones, plus the tie's
    # k I on the rotations (relative to ground), to roundoff (1e-12).
    from flexnet.checks.fe import build_fe_model, opensees, solve_operating_point, tangent_stiffness

    k = (1e3, 2e3, 3e3)
    springs = [FESpring(f"t{i}", "ground", "s", tuple(Q[:, i]), k[i]) for i in range(3)]
    springs += [
        FESpring(f"r{i}", "s", "ground", None, 10 * k[i], rotation_axis=tuple(Q[:, i])) for i in range(3)
    ]
    stage = FEStage("s", MASS, tuple(map(tuple, INERTIA * np.eye(3))), (0.01, 0.02, 0.03))
    parts = FEParts(
        "springs", (stage,), springs=tuple(springs), ties=(FETie("tie", "ground", "s", 5.0),), space=3
    )
    fe = build_fe_model(parts)
    try:
        solve_operating_point(fe)
        K = tangent_stiffness(fe)
    finally:
        opensees().wipe()
    expected = scipy.linalg.block_diag(
        Q @ np.diag(k) @ Q.T, Q @ np.diag(10 * np.array(k)) @ Q.T + 5.0 * np.eye(3)
    )
    np.testing.assert_allclose(K, expected, atol=1e-12 * np.abs(expected).max())


@needs_opensees
def test_beam_forces_in_space_separate_the_two_bendings_and_torsion():
    # At 10 % the leaves are guided beams under the holding force F: their
    # end moments across the thickness average F L/4 (measured -0.57 %: the
    # axial forces of the bent leaves shift them, -3.9 % and +2.7 %), and
    # their axial forces ∓N form the couple 2 W N = F L/2 that balances the
    # moment of F about the leaves' tips (measured mean |N| within 0.02 %).
    # The push lies in the leaves' thin plane: no moment across the height
    # and no torque (measured exactly 0).  Bounds: 1 %, 1 %, 1e-9 F L.
    from flexnet.checks.fe import beam_forces, build_fe_model, opensees, solve_operating_point

    fe = build_fe_model(guide(0.10), ELEMENTS)
    try:
        state = solve_operating_point(fe)
        forces = list(beam_forces(fe).values())
    finally:
        opensees().wipe()
    F = state.holding_forces["s.y"]
    assert np.mean([leaf.max_moment_n_m for leaf in forces]) == pytest.approx(F * L / 4, rel=0.01)
    axial = [leaf.axial_force_n for leaf in forces]
    assert axial[0] * axial[1] < 0
    assert np.mean(np.abs(axial)) == pytest.approx(F * L / (4 * W), rel=0.01)
    for leaf in forces:
        assert leaf.max_height_moment_n_m < 1e-9 * F * L and leaf.max_torque_n_m < 1e-9 * F * L
        assert math.isnan(leaf.max_stress_pa)  # no section given


@needs_opensees
def test_collocated_zeros_in_space_interlace_with_the_poles():
    # Force and displacement along y, and along z, on the stage at 10 %: a
    # collocated channel of an undamped system has its zeros on the
    # imaginary axis (class MMP), one between each two consecutive poles it
    # observes; the modes it does not observe cancel.  Measured: zeros at
    # 1320.553 and 1967.50 Hz between the poles 32.83, 1320.558 and
    # 1981.74 Hz (y), at 372.92 and 789.45 Hz between 290.35, 374.36 and
    # 922.00 Hz (z).
    from flexnet.checks.fe import solve
    from flexnet.checks.fe.modes import fe_zeros, lowest_modes

    channels = tuple(FEChannel(n, "s", tuple(np.eye(6)[k])) for n, k in (("Y", 1), ("Z", 2)))
    state, lin = solve(dataclasses.replace(guide(0.10), inputs=channels, outputs=channels), ELEMENTS)
    poles = np.sqrt(lowest_modes(lin)[0]) / (2 * np.pi)
    for name in ("Y", "Z"):
        zeros = fe_zeros(lin, name, name, 5000.0)
        cancelled = zeros.cancelled_hz.imag[zeros.cancelled_hz.imag > 0]
        seen = [f for f in poles if not np.any(np.isclose(cancelled, f, rtol=1e-9))]
        inside = np.sort(zeros.zeros_hz.imag[zeros.zeros_hz.imag > 0])
        assert zeros.classes["MMP"] == 2 * len(inside) and zeros.cnmp == 0
        assert len(inside) == len(seen) - 1 == 2
        assert np.all(np.asarray(seen[:-1]) < inside) and np.all(inside < np.asarray(seen[1:]))


def test_free_coordinates_in_space_hold_the_rotations_of_a_stage_without_inertia():
    stages = (
        FEStage("a", 1.0, None, (0.0, 0.0, 0.0)),
        FEStage(
            "b", 1.0, ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)), (1.0, 0.0, 0.0), fixed=("z", "ry")
        ),
    )
    assert free_coordinates(stages, 3) == ("a.x", "a.y", "a.z", "b.x", "b.y", "b.rx", "b.rz")
    assert free_coordinates(stages[:1]) == ("a.x", "a.y")  # the plane
    assert not stages[0].rotates and stages[1].rotates


def test_unit_stage_masses_in_space_and_arrays_as_tuples():
    # with_unit_stage_masses sets a 3×3 inertia to the identity; numpy
    # arrays are stored as tuples, so parts built from them compare equal.
    parts = guide(0.05)
    unit = parts.with_unit_stage_masses()
    assert unit.stages[0].inertia == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    again = FEStage("s", MASS, INERTIA * np.eye(3), np.array([L, 0.0, 0.0]))
    assert again == parts.stages[0]
    np.testing.assert_array_equal(parts.stages[0].mass_matrix(3), np.diag([MASS] * 3 + [INERTIA] * 3))


def _change(parts: FEParts, **fields) -> dict:
    return {f.name: getattr(parts, f.name) for f in dataclasses.fields(parts)} | fields


_BEAM = guide(0.0).beams[0]
_STAGE = guide(0.0).stages[0]


@pytest.mark.parametrize(
    "change, message",
    [
        ({"space": 4}, "space must be 2"),
        ({"stages": (dataclasses.replace(_STAGE, position=(L, 0.0)),)}, "position of 3 coordinates"),
        ({"stages": (dataclasses.replace(_STAGE, inertia=1e-4),)}, "3x3 inertia"),
        (
            {"stages": (dataclasses.replace(_STAGE, inertia=((1, 0, 0), (1e-3, 1, 0), (0, 0, 1))),)},
            "not symmetric",
        ),
        (
            {"stages": (dataclasses.replace(_STAGE, inertia=((1, 0, 0), (0, -1, 0), (0, 0, 1))),)},
            "positive definite",
        ),
        ({"stages": (dataclasses.replace(_STAGE, fixed=("theta",)),)}, "unknown coordinates"),
        ({"beams": (dataclasses.replace(_BEAM, GJ=None),)}, "positive GJ"),
        ({"beams": (dataclasses.replace(_BEAM, EI_height=-1.0),)}, "positive EI_height"),
        ({"beams": (dataclasses.replace(_BEAM, height_axis=(0.0, 0.0, 2.0)),)}, "unit height_axis"),
        ({"beams": (dataclasses.replace(_BEAM, height_axis=(1.0, 0.0, 0.0)),)}, "parallel to the beam"),
        ({"beams": (dataclasses.replace(_BEAM, end=(L, W)),)}, "ends of 3 coordinates"),
        ({"beams": (dataclasses.replace(_BEAM, polar_mass_per_length=-1.0),)}, "polar mass"),
        ({"loads": (FEChannel("f", "s", (0.0, 1.0, 0.0)),)}, "needs 6 components"),
        ({"springs": (FESpring("r", "ground", "s", None, 1.0),)}, "rotation_axis"),
    ],
)
def test_impossible_spatial_parts_are_model_errors(change, message):
    with pytest.raises(ModelError, match=message):
        FEParts(**_change(guide(0.0), **change))
