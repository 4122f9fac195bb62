"""Dynamics analysis (issue 3): modes, zeros and their classes, the
discriminant of eq. (8), phase drop, state-space export, CLI contracts.

Reference values are the paper's (through :mod:`flexnet.paper.published`) and the
independent implementation recorded in docs/paper-comparison.md (Reference values); each tolerance says why
it is what it is.
"""

from __future__ import annotations

import json
from fractions import Fraction

import mpmath
import numpy as np
import pytest
import scipy.signal
from scipy.optimize import brentq, linear_sum_assignment

import flexnet
from flexnet.analysis import (
    classify_u,
    cubic_discriminant,
    damped_zeros,
    frequency_response,
    measured_phase_drop,
    modes,
    pencil_zeros,
    zeros,
)
from flexnet.paper import published as paper
from flexnet.paper.table2 import table2_phase_drops

from .conftest import SR4DOF, XY_STAGE

control = pytest.importorskip("control")


def sr4dof(Y1o: float, dm23: float) -> flexnet.LinearModel:
    return flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23).linearize()


def assert_same_roots(actual, expected, rtol: float) -> None:
    """Two root sets agree one-to-one: |a - e| ≤ rtol·|e| after optimal pairing."""
    actual, expected = np.asarray(actual, complex), np.asarray(expected, complex)
    assert actual.size == expected.size, (actual, expected)
    cost = np.abs(actual[:, None] - expected[None, :])
    rows, cols = linear_sum_assignment(cost)
    error = cost[rows, cols] / np.maximum(np.abs(expected[cols]), 1e-300)
    assert error.max(initial=0.0) <= rtol, (error.max(), actual, expected)


# ------------------------------------------------------------------ Table 1
# docs/paper-comparison.md (Reference values): the independent implementation's frequencies [Hz], given to
# two decimals.
MODEL_TABLE1_HZ = {0.0: (18.18, 27.61, 156.40, 157.31), 0.05: (18.17, 27.60, 153.16, 156.92)}


@pytest.mark.parametrize("dm23", [0.0, 0.05])
def test_table1_frequencies_match_paper(dm23):
    f = modes(sr4dof(paper.TABLE1_Y1O, dm23)).frequencies_hz
    published = np.array(paper.TABLE1[dm23].frequencies_hz)
    # docs/paper-comparison.md (Reference values): f1, f2 within 0.5 % of the paper; f3, f4 within 2.5 %
    # (the paper's secondary modes correspond to ≈18.6 g secondary masses).
    np.testing.assert_allclose(f[:2], published[:2], rtol=0.005)
    np.testing.assert_allclose(f[2:], published[2:], rtol=0.025)


@pytest.mark.parametrize("dm23", [0.0, 0.05])
def test_table1_frequencies_match_independent_implementation(dm23):
    f = modes(sr4dof(paper.TABLE1_Y1O, dm23)).frequencies_hz
    reference = np.array(MODEL_TABLE1_HZ[dm23])
    # 0.01 % agreement, on top of the ±0.005 Hz rounding of the two-decimal values.
    np.testing.assert_allclose(f, reference, rtol=1e-4, atol=0.005)


@pytest.mark.parametrize("dm23, tolerance", [(0.0, 0.002), (0.05, 0.03)])
def test_table1_eigenvectors_match_paper(dm23, tolerance):
    model = sr4dof(paper.TABLE1_Y1O, dm23)
    assert model.independent == ["1.x", "1.y", "2.y", "3.y"]  # (x1, y1, y2, y3)
    shapes = modes(model).shapes_unit
    published = paper.TABLE1[dm23].shape_matrix()
    for j in range(4):
        # Eigenvectors are defined up to sign: compare with the closer one.
        diff = min(np.abs(shapes[:, j] - published[:, j]).max(), np.abs(shapes[:, j] + published[:, j]).max())
        # docs/paper-comparison.md (Reference values): ±0.002 for Δm23 = 0, ±0.03 for Δm23 = 5 % (near veering
        # the shapes are sensitive to the ~2 % frequency offset).
        assert diff <= tolerance, (j + 1, shapes[:, j], published[:, j])


@pytest.mark.parametrize("dm23", [0.0, 0.05])
def test_table1_transcription_is_unit_norm_and_stiffness_orthogonal(dm23):
    """A check on flexnet.paper.published's transcription: the printed vectors are unit
    norm to their four decimals and K-orthogonal (K does not depend on the
    secondary masses, so the model's K is the paper's)."""
    shapes = paper.TABLE1[dm23].shape_matrix()
    np.testing.assert_allclose(np.linalg.norm(shapes, axis=0), 1.0, atol=5e-4)
    if dm23 == 0.05:
        # flexnet.paper.published notes that mode 1's y2, y3 signs look flipped in the table.
        shapes[2:, 0] *= -1
    K = sr4dof(paper.TABLE1_Y1O, dm23).K
    G = shapes.T @ K @ shapes
    cosines = G / np.sqrt(np.outer(np.diag(G), np.diag(G)))
    assert np.abs(cosines - np.eye(4)).max() < 2e-3


# ---------------------------------------------------- CNMP zeros of SR4DOF
def _crossing_y1o() -> float:
    """Y1o where, with Δm23 = 0, the in-phase secondary mode (y2 = y3) and the
    anti-phase one have the same frequency."""
    mech = flexnet.load(SR4DOF, dm23=0.0)

    def gap(y1o):
        m = modes(mech.with_parameters(Y1o=y1o).linearize())
        shapes = m.shapes_unit
        in_phase = max((2, 3), key=lambda j: abs(shapes[2, j] + shapes[3, j]))
        return m.frequencies_hz[in_phase] - m.frequencies_hz[5 - in_phase]

    return brentq(gap, 0.05, 0.08, xtol=1e-7)


def test_symmetric_design_has_no_cnmp_zeros():
    mech = flexnet.load(SR4DOF, dm23=0.0)
    for y1o in np.linspace(0.0, 0.10, 41):
        z = zeros(mech.with_parameters(Y1o=y1o).linearize(), "P", "X1")
        assert z.classes["CNMP"] == 0 and z.classes["CMP"] == 0, y1o
        assert z.classes["indeterminate"] == 0, y1o
        assert z.phase_drop_deg == 0.0
        # Eq. (8): D ≥ 0 without a complex pair (it touches 0 where a zero
        # crosses the cancelled pole, Y1o ≈ 4.6 %).
        assert z.discriminant > 0 or not z.discriminant_reliable, (y1o, z.discriminant)


def test_symmetric_design_cancels_the_in_phase_secondary_mode():
    """Paper Sec. 4.1: with Δm23 = 0 the fourth mode is unobservable in G(s).
    It is the mode in which y2 = y3 (Table 1); by frequency it is mode 4 up to
    the crossing of Fig. 7(a) and mode 3 beyond it.  Mode 2 (x1 = 0 in Table 1)
    is unobservable as well."""
    crossing = _crossing_y1o()
    mech = flexnet.load(SR4DOF, dm23=0.0)
    for y1o in np.linspace(0.0, 0.10, 41)[1:]:
        model = mech.with_parameters(Y1o=y1o).linearize()
        z = zeros(model, "P", "X1")
        shapes = modes(model).shapes_unit
        in_phase = 4 if y1o < crossing else 3
        assert {c["mode"] for c in z.cancellations} == {2, in_phase}, y1o
        assert all(c["reason"] == "unobservable" for c in z.cancellations)
        phi = shapes[:, in_phase - 1]
        assert abs(phi[0]) < 1e-12 and abs(phi[2] - phi[3]) < 1e-9, (y1o, phi)


def test_symmetric_modes_cross_where_model_md_says():
    """docs/paper-comparison.md (Reference values): with Δm23 = 0 modes 3 and 4 cross near Y1o ≈ 6.3 % at
    ≈ 155.7 Hz (paper Fig. 7(a): 6.6 %, 153 Hz)."""
    crossing = _crossing_y1o()
    f = modes(sr4dof(crossing, 0.0)).frequencies_hz
    # Both reference values are quoted to their last digit: ± half a unit.
    assert crossing == pytest.approx(0.063, abs=0.0005)
    assert f[2] == pytest.approx(155.7, abs=0.05)
    # The frequency offset from the paper is that of Table 1's f3, f4 (2.5 %).
    assert f[2] == pytest.approx(paper.FIG7_CROSSING_HZ, rel=0.025)


def test_asymmetric_design_has_one_cnmp_quartet():
    z = zeros(sr4dof(0.05, 0.05), "P", "X1")
    assert z.classes["CNMP"] == 2 and z.classes["CMP"] == 2  # one quartet
    assert z.classes["RNMP"] == 0 and z.classes["indeterminate"] == 0
    assert z.discriminant < 0 and z.discriminant_reliable  # eq. (8)
    assert z.phase_drop_deg == 360.0
    s = z.zeros_hz
    # A quartet: the zero set is closed under negation and conjugation.
    assert_same_roots(-s, s, 1e-9)
    assert_same_roots(s.conj(), s, 1e-9)
    rhp = s[(s.real > 0) & (s.imag > 0)]
    assert rhp.size == 1
    # docs/paper-comparison.md (Reference values): s/2π ≈ ±1.3 ± 155.6j Hz, quoted to 0.1 Hz: ±0.05 Hz.
    assert rhp[0].real == pytest.approx(1.3, abs=0.05)
    assert rhp[0].imag == pytest.approx(155.6, abs=0.05)


def test_cnmp_band_of_the_asymmetric_design():
    """docs/paper-comparison.md (Reference values): at Δm23 = 5 % the CNMP band is roughly Y1o ≈ 4-9.5 %
    (measured with this model: 4.15-9.7 %); points clear of its edges."""
    mech = flexnet.load(SR4DOF, dm23=0.05)
    for y1o, quartets in [(0.0, 0), (0.02, 0), (0.035, 0), (0.05, 1), (0.07, 1), (0.09, 1), (0.1, 0)]:
        z = zeros(mech.with_parameters(Y1o=y1o).linearize(), "P", "X1")
        assert z.classes["CNMP"] == 2 * quartets, y1o
        assert (z.discriminant < 0) == (quartets == 1), y1o


@pytest.mark.parametrize("dm23", [-0.05, -0.025])
def test_negative_asymmetry_is_free_of_cnmp_zeros(dm23):
    """Paper Sec. 4.2 (Fig. 6): "if m2 < m3, then the entire operating range
    is free of CNMP zeros"."""
    mech = flexnet.load(SR4DOF, dm23=dm23)
    for y1o in np.linspace(0.0, 0.10, 21):
        z = zeros(mech.with_parameters(Y1o=y1o).linearize(), "P", "X1")
        assert z.classes["CNMP"] == 0, y1o
        assert z.discriminant > 0, y1o


# -------------------------------------- zeros against SLICOT (python-control)
SR4DOF_POINTS = [(0.0, 0.0), (0.02, -0.03), (0.05, 0.0), (0.05, 0.05), (0.08, 0.04), (0.1, -0.05)]


def _channels():
    for Y1o, dm23 in SR4DOF_POINTS:
        yield pytest.param(SR4DOF, {"Y1o": Y1o, "dm23": dm23}, "P", "X1", id=f"sr4dof-{Y1o}-{dm23}")
    yield pytest.param(XY_STAGE, {"Ymso": 0.05}, "Fx", "Xms", id="xy_stage-0.05")


@pytest.mark.parametrize("path, params, input, output", list(_channels()))
def test_damped_zeros_match_slicot(path, params, input, output):
    model = flexnet.load(path, **params).linearize()
    expected = control.zeros(model.to_control(input, output))  # SLICOT ab08nd
    # Both are backward-stable eigenvalue computations of the same zeros.
    assert_same_roots(damped_zeros(model, input, output), expected, 1e-6)


@pytest.mark.parametrize("path, params, input, output", list(_channels()))
def test_undamped_invariant_zeros_match_slicot(path, params, input, output):
    """The undamped state space's invariant zeros are the transfer function's
    zeros plus ±jω of every cancelled (uncontrollable/unobservable) mode."""
    model = flexnet.load(path, **params).linearize()
    z = zeros(model, input, output)
    cancelled = np.array([2j * np.pi * c["frequency_hz"] for c in z.cancellations])
    invariant = np.concatenate([z.zeros, cancelled, -cancelled])
    expected = control.zeros(model.to_control(input, output, ratio=0.0))
    assert_same_roots(invariant, expected, 1e-6)
    assert_same_roots(damped_zeros(model, input, output, ratio=0.0), expected, 1e-6)


# ------------------------------------------------------------- phase drop
@pytest.mark.parametrize("dm23", paper.FIG5_DM23)
@pytest.mark.parametrize("Y1o", paper.FIG5_Y1O)
def test_phase_drop_from_zeros_equals_frequency_response(Y1o, dm23):
    """Fig. 5 cases: the drop predicted from the zero classes is the one the
    damped response shows (1°: the response is read at finite ζ = 1e-3 and
    finite band edges), and it is the paper's (Sec. 4.1)."""
    model = sr4dof(Y1o, dm23)
    z = zeros(model, "P", "X1")
    measured = measured_phase_drop(frequency_response(model, "P", "X1"))
    assert measured == pytest.approx(z.phase_drop_deg, abs=1.0)
    assert z.phase_drop_deg == paper.FIG5_PHASE_DROP_DEG[(Y1o, dm23)]


def test_table2_rows_phase_drop_from_zeros_equals_frequency_response():
    results = table2_phase_drops(XY_STAGE)
    assert [r.row for r in results] == list(paper.TABLE2)
    for r in results:
        assert r.measured_deg == pytest.approx(r.predicted_deg, abs=1.0), r.row
        assert r.predicted_deg == 180.0 * (r.classes["RNMP"] + r.classes["CNMP"])
        assert r.cnmp_zeros_hz.size == r.classes["CNMP"]
    # What this project's a..h labelling (docs/theory.md, section 11, XY stage) gives, as recorded in
    # docs/paper-comparison.md: rows 1 and 2 give the paper's 0° and 360°,
    # row 3 gives 0° instead of 720° (the paper's labelling is not in its text).
    assert [r.predicted_deg for r in results] == [0.0, 360.0, 0.0]


# ------------------------------------------------------------ discriminant
@pytest.mark.parametrize(
    "coefficients, expected",
    [
        ((1, -6, 11, -6), 4.0),  # roots 1, 2, 3: Π(rᵢ - rⱼ)² = (1·2·1)²
        ((1, -3, 7, -5), -256.0),  # roots 1, 1 ± 2j: (2j)²(2j)²(4j)² ... = -256
        ((2, -12, 22, -12), 64.0),  # 2·(roots 1, 2, 3): scales by 2⁴
        ((1, -4, 5, -2), 0.0),  # roots 1, 1, 2: a double root
    ],
)
def test_cubic_discriminant_of_known_roots(coefficients, expected):
    value, relative = cubic_discriminant(*map(float, coefficients))
    assert value == expected  # integer arithmetic in floats: exact
    assert (relative > 0) == (expected != 0)


def _exact_discriminant(residues, w2) -> Fraction:
    """Eq. (8) for N(u) = Σᵢ bᵢ Πⱼ≠ᵢ (u + ωⱼ²) in exact rational arithmetic."""
    b = [Fraction(float(x)) for x in residues]
    w = [Fraction(float(x)) for x in w2]
    coefficients = [Fraction(0)] * 4  # b3, b2, b1, b0
    for i in range(4):
        poly = [Fraction(1)]  # highest power first
        for j in range(4):
            if j != i:
                poly = [p + w[j] * q for p, q in zip([*poly, Fraction(0)], [Fraction(0), *poly], strict=True)]
        coefficients = [c + b[i] * p for c, p in zip(coefficients, poly, strict=True)]
    b3, b2, b1, b0 = coefficients
    return 18 * b3 * b2 * b1 * b0 - 4 * b2**3 * b0 + b2**2 * b1**2 - 4 * b3 * b1**3 - 27 * b3**2 * b0**2


@pytest.mark.parametrize(
    "Y1o, dm23",
    [(0.05, 0.05), (0.05, 0.0), (0.03, 0.05), (0.0415, 0.05), (0.0475, 0.0), (0.09, 0.05), (0.02, -0.03)],
)
def test_scaled_discriminant_sign_matches_exact_arithmetic(Y1o, dm23):
    """The scaled D of flexnet has the sign of the raw eq. (8), computed
    exactly from the same residues and ω² (points include D near 0: the CNMP
    band edge at 4.15 % and the double zero near 4.75 %)."""
    model = sr4dof(Y1o, dm23)
    z = zeros(model, "P", "X1")
    w2 = modes(model).omega ** 2
    exact = _exact_discriminant(z.residues, w2)
    assert z.discriminant_reliable
    assert np.sign(z.discriminant) == np.sign(exact)
    assert (exact < 0) == (z.classes["CNMP"] == 2)  # eq. (8) and the pencil agree
    # The scaling u → u/s, b → b/β multiplies D by β⁻⁴ s⁻⁶ (a positive factor).
    beta, s = Fraction(float(np.abs(z.residues).max())), Fraction(float(w2.max()))
    assert z.discriminant == pytest.approx(float(exact / beta**4 / s**6), rel=1e-6)


# ----------------------------------------------------------------- pencil
def test_pencil_zeros_match_high_precision_determinant():
    """Zeros of a random SISO pencil against the roots of its numerator
    det([[A - zE, b], [cᵀ, 0]]), interpolated and solved at 50 digits."""
    rng = np.random.default_rng(3)
    n = 6
    A, E = rng.standard_normal((n, n)), rng.standard_normal((n, n)) + 3 * np.eye(n)
    b, c = rng.standard_normal(n), rng.standard_normal(n)
    with mpmath.workdps(50):

        def numerator(x):
            bordered = mpmath.matrix(n + 1, n + 1)
            for i in range(n):
                for j in range(n):
                    bordered[i, j] = A[i, j] - x * E[i, j]
                bordered[i, n], bordered[n, i] = b[i], c[i]
            return mpmath.det(bordered)

        # Degree ≤ n - 1: n samples on a circle of radius R, inverse DFT.
        R = 3
        points = [R * mpmath.exp(2j * mpmath.pi * k / n) for k in range(n)]
        values = [numerator(p) for p in points]
        coefficients = [
            sum(values[j] * mpmath.exp(-2j * mpmath.pi * j * k / n) for j in range(n)) / n / R**k
            for k in range(n)
        ]
        roots = mpmath.polyroots([mpmath.re(a) for a in reversed(coefficients)], maxsteps=200, extraprec=200)
    expected = np.array([complex(r) for r in roots])
    # Double precision on a well-conditioned random pencil: 1e-10 relative.
    assert_same_roots(pencil_zeros(A, E, b, c), expected, 1e-10)


def test_pencil_zeros_of_system_with_known_zeros():
    """A descriptor system built to have given zeros: the controllable
    canonical form with numerator Π(z - zₖ), disguised by random W, T."""
    known = np.array([-2.0, 0.5, 1 + 3j, 1 - 3j, -0.25 + 0.5j, -0.25 - 0.5j])
    numerator = np.real(np.poly(known))[::-1]  # ascending powers
    n = known.size + 2
    denominator = np.poly(np.arange(1, n + 1) * -0.7)[1:][::-1]  # a0..a_{n-1}
    Ac = np.eye(n, k=1)
    Ac[-1] = -denominator
    bc, cc = np.eye(n)[-1], np.concatenate([numerator, np.zeros(n - numerator.size)])
    rng = np.random.default_rng(7)
    W, T = rng.standard_normal((n, n)) + 2 * np.eye(n), rng.standard_normal((n, n)) + 2 * np.eye(n)
    # W E T = I, W A T = Ac, W b = bc, c T = cc.
    Winv, Tinv = np.linalg.inv(W), np.linalg.inv(T)
    E, A, b, c = Winv @ Tinv, Winv @ Ac @ Tinv, Winv @ bc, cc @ Tinv
    assert_same_roots(pencil_zeros(A, E, b, c), known, 1e-8)


def test_classify_u_classes():
    counts, labels = classify_u(np.array([-4.0 + 0j]), 4.0)
    assert counts["MMP"] == 2 and labels == ["MMP"]
    counts, labels = classify_u(np.array([4.0 + 0j]), 4.0)
    assert (counts["RMP"], counts["RNMP"]) == (1, 1)
    counts, labels = classify_u(np.array([-1 + 0.1j, -1 - 0.1j]), 1.0)
    assert (counts["CMP"], counts["CNMP"]) == (2, 2) and labels == ["quartet", "quartet"]
    # A pair closer to the real axis than roundoff can resolve (REAL_TOLERANCE).
    counts, _ = classify_u(np.array([-1 + 1e-9j, -1 - 1e-9j]), 1.0)
    assert counts["indeterminate"] == 4 and counts["CNMP"] == 0


# --------------------------------------------------------- state space
def test_to_statespace_shapes_and_response():
    model = sr4dof(0.05, 0.05)
    ss = model.to_statespace("P", "X1")
    assert isinstance(ss, scipy.signal.StateSpace)
    n = model.dof
    assert (ss.A.shape, ss.B.shape, ss.C.shape, ss.D.shape) == (
        (2 * n, 2 * n),
        (2 * n, 1),
        (1, 2 * n),
        (1, 1),
    )
    f = np.array([1.0, 18.17, 100.0, 153.16, 155.6, 156.92, 1000.0])
    expected = frequency_response(model, "P", "X1", f_hz=f).response
    for fk, gk in zip(f, expected, strict=True):
        g = ss.C @ np.linalg.solve(2j * np.pi * fk * np.eye(2 * n) - ss.A, ss.B) + ss.D
        # Two direct solves of the same linear system: 1e-9 relative.
        assert g[0, 0] == pytest.approx(gk, rel=1e-9)


def test_to_statespace_of_all_channels():
    model = flexnet.load(XY_STAGE, Ymso=0.05).linearize()
    ss = model.to_statespace()
    n = model.dof
    assert (ss.A.shape, ss.B.shape, ss.C.shape, ss.D.shape) == (
        (2 * n, 2 * n),
        (2 * n, 2),
        (2, 2 * n),
        (2, 2),
    )
    f = 150.0
    G = ss.C @ np.linalg.solve(2j * np.pi * f * np.eye(2 * n) - ss.A, ss.B)
    for i, output in enumerate(model.outputs):
        for j, input in enumerate(model.inputs):
            expected = frequency_response(model, input, output, f_hz=[f]).response[0]
            assert G[i, j] == pytest.approx(expected, rel=1e-9, abs=1e-12 * abs(G).max())


# ------------------------------------------------------------------- CLI
def test_modes_json_contract(run_json):
    data = run_json("modes", SR4DOF, "--set", "Y1o=0.05", "--set", "dm23=0.05")
    for key in ("frequencies_hz", "shapes", "shapes_physical", "coordinates", "independent"):
        assert key in data
    f, shapes, physical = data["frequencies_hz"], np.array(data["shapes"]), np.array(data["shapes_physical"])
    assert all(isinstance(x, float) for x in f) and f == sorted(f)
    np.testing.assert_allclose(f, MODEL_TABLE1_HZ[0.05], rtol=1e-4, atol=0.005)
    assert data["independent"] == ["1.x", "1.y", "2.y", "3.y"]
    assert len(data["coordinates"]) == 8 and all(isinstance(c, str) for c in data["coordinates"])
    assert shapes.shape == (4, 4) and physical.shape == (4, 8)  # one row per mode
    np.testing.assert_allclose(np.linalg.norm(shapes, axis=1), 1.0, rtol=1e-12)
    # An independent coordinate's physical motion is its own shape component.
    for j, name in enumerate(data["independent"]):
        np.testing.assert_allclose(physical[:, data["coordinates"].index(name)], shapes[:, j], atol=1e-12)


def test_zeros_json_contract(run_json):
    data = run_json("zeros", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=0.05")
    for key in ("zeros", "zeros_hz", "classes", "cancellations", "discriminant", "phase_drop_deg"):
        assert key in data
    z = np.array([complex(v["re"], v["im"]) for v in data["zeros"]])
    z_hz = np.array([complex(v["re"], v["im"]) for v in data["zeros_hz"]])
    assert all(set(v) == {"re", "im"} for v in data["zeros"] + data["zeros_hz"])
    np.testing.assert_allclose(z / (2 * np.pi), z_hz, rtol=1e-12)  # rad/s and Hz agree
    classes = data["classes"]
    assert {"MMP", "RMP", "RNMP", "CMP", "CNMP"} <= set(classes)
    assert all(isinstance(v, int) for v in classes.values())
    assert classes["CNMP"] == 2 and classes["CMP"] == 2  # one quartet (Y1o = 5 % default)
    assert sum(classes.values()) == z.size
    assert isinstance(data["discriminant"], float) and data["discriminant"] < 0
    assert data["phase_drop_deg"] == 360.0
    assert data["phase_drop_measured_deg"] == pytest.approx(360.0, abs=1.0)
    assert data["cancellations"] == []


def test_zeros_json_reports_cancellations(run_json):
    data = run_json("zeros", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=0")
    assert [c["mode"] for c in data["cancellations"]] == [2, 4]
    for c in data["cancellations"]:
        assert c["reason"] == "unobservable" and isinstance(c["frequency_hz"], float)
        assert c["zero_hz"] == {"re": 0.0, "im": c["frequency_hz"]}
    assert data["classes"]["CNMP"] == 0


def test_zeros_json_discriminant_is_null_beyond_four_dof(run_json):
    data = run_json("zeros", XY_STAGE, "--input", "Fx", "--output", "Xms", "--set", "Ymso=0.05")
    assert data["discriminant"] is None
    assert len(data["zeros"]) == 18 and data["classes"]["MMP"] == 18


def test_bode_writes_png(run_cli, tmp_path):
    out, pz = tmp_path / "bode.png", tmp_path / "pz.png"
    code, stdout, err = run_cli("bode", SR4DOF, "--input", "P", "--output", "X1", "--out", out, "--pzmap", pz)
    assert code == 0, err
    for path in (out, pz):
        data = path.read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000
    code, stdout, err = run_cli(
        "bode", SR4DOF, "--input", "P", "--output", "X1", "--out", out, "--set", "dm23=0.05", "--json"
    )
    data = json.loads(stdout)
    assert data["phase_drop_deg"] == 360.0
    assert len(data["f_hz"]) == len(data["phase_deg"]) == len(data["magnitude_m_per_n"])


@pytest.mark.parametrize("command", ["zeros", "bode"])
def test_bad_input_exits_2_naming_file_and_input(run_cli, tmp_path, command):
    extra = ["--out", tmp_path / "x.png"] if command == "bode" else []
    code, out, err = run_cli(command, SR4DOF, "--input", "Q", "--output", "X1", *extra)
    assert code == 2
    assert str(SR4DOF) in err and "`Q`" in err
    assert not (tmp_path / "x.png").exists()


def test_bad_output_exits_2(run_cli):
    code, out, err = run_cli("zeros", SR4DOF, "--input", "P", "--output", "Y9")
    assert code == 2 and "`Y9`" in err and str(SR4DOF) in err


@pytest.mark.parametrize("Y1o, dm23", [(0.05, 0.05), (0.05, 0.0), (0.08, 0.03), (0.02, -0.04)])
def test_general_discriminant_sign_matches_eq8_on_the_cubic(Y1o, dm23):
    """The n-mode statement sign(Disc N) = (-1)^quartets reduces to eq. (8)'s D for SR4DOF."""
    z = zeros(flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23).linearize(), "P", "X1")
    assert z.discriminant_reliable
    # with a cancelled mode N(u) loses that root; its factor (u - u_k)² is positive so the sign survives
    assert z.discriminant_sign == (1 if z.discriminant > 0 else -1)


def test_general_discriminant_sign_on_the_xy_stage():
    """Ten modes: one CNMP quartet (Table 2 row 2, this project's labelling) gives a negative discriminant."""
    from flexnet.paper import published as paper

    row = paper.TABLE2[1]
    z = zeros(flexnet.load(XY_STAGE, **row.parameters()).linearize(), "Fx", "Xms")
    assert z.classes["CNMP"] == 2
    assert z.discriminant is None  # eq. (8) applies to 4 DOF only
    assert z.discriminant_sign == -1
