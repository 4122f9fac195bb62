"""Classification near the CNMP boundary against a 50-digit reference (issue 7).

On 10⁴ SR4DOF points concentrated along the D = 0 boundary of the CNMP
region (P → X1), flexnet's batched classification must agree with an
mpmath reference computed at 50 significant digits wherever it commits to a
class, and must say "indeterminate" rather than give a wrong class where
the zeros sit within its stated tolerance of a double real root.

Reference: with everything but dm23 fixed, K, Q, c are constant and M is
affine in dm23 (m2 = m_s (1 + dm23)), so the bordered determinant
N(u, dm) = det [[K + uM(dm), Q], [cᵀ, 0]] is a polynomial of degree ≤ 3 in
u and in dm.  It is interpolated exactly (in 50-digit arithmetic) from 4×5
nodes once per Y1o, and the discriminant of the cubic in u is evaluated at
each point's dm23 — a different algorithm from flexnet's (deflated pencil
eigenvalues in float64).
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

import flexnet
from flexnet.studies.sweep import analyze_chunk
from flexnet.studies.sweep.batched import _group

from .conftest import SR4DOF

M_SECONDARY = 0.018  # kg, mechanisms/sr4dof.yaml (Table 3)
POINTS_PER_EDGE = 250
Y1O_VALUES = np.linspace(0.045, 0.095, 40)  # inside the band of docs/paper-comparison.md, Reference values
#: |D| relative to the sum of |terms| above which flexnet must commit to a class.
#: A double real root splits by ~√ε ≈ 1.5e-8 under roundoff and flexnet calls
#: pairs within 10√ε of the real axis indeterminate; D ~ (root gap)², so from
#: 1e-9 on the roots stand ~3e-5 apart, far outside that band.
MUST_DECIDE = 1e-9


def _bordered(K, C, Q, c, masses, u):
    n = K.shape[0]
    A = mp.matrix(n + 1, n + 1)
    M = [
        [mp.fsum(mp.mpf(C[k, i]) * masses[k] * mp.mpf(C[k, j]) for k in range(C.shape[0])) for j in range(n)]
        for i in range(n)
    ]
    for i in range(n):
        for j in range(n):
            A[i, j] = mp.mpf(K[i, j]) + u * M[i][j]
        A[i, n] = mp.mpf(Q[i])
        A[n, i] = mp.mpf(c[i])
    return mp.det(A)


def _reference_polynomial(group, stage_masses):
    """Coefficients a[k][j] of N(u, dm) = Σ a_kj u^k dm^j, exact to 50 digits."""
    scale = mp.mpf(float(np.max(np.diag(group.K))))  # keeps the nodes well spread in u
    u_nodes = [mp.mpf(v) * scale for v in (-2, -1, 0, 1)]
    dm_nodes = [mp.mpf(v) / 10 for v in (-2, -1, 0, 1, 2)]
    values = mp.matrix(4, 5)
    for a, u in enumerate(u_nodes):
        for b, dm in enumerate(dm_nodes):
            masses = [mp.mpf(m) for m in stage_masses]
            masses[1] = mp.mpf(M_SECONDARY) * (1 + dm)  # stage "2"
            coordinate_masses = [masses[s] for s in group.coordinate_field]
            values[a, b] = _bordered(group.K, group.C, group.Q, group.c, coordinate_masses, u)
    Vu = mp.matrix([[u**k for k in range(4)] for u in u_nodes])
    Vd = mp.matrix([[d**j for j in range(5)] for d in dm_nodes])
    return mp.inverse(Vu) * values * mp.inverse(Vd).T


def _reference_discriminant(coef, dm: float):
    dm = mp.mpf(dm)
    b0, b1, b2, b3 = (mp.fsum(coef[k, j] * dm**j for j in range(5)) for k in range(4))
    terms = [18 * b3 * b2 * b1 * b0, -4 * b2**3 * b0, b2**2 * b1**2, -4 * b3 * b1**3, -27 * b3**2 * b0**2]
    return mp.fsum(terms), mp.fsum(abs(t) for t in terms)


def _edges(coef):
    """dm23 values in (0, 0.2) where the reference D changes sign (the CNMP boundary)."""
    grid = np.linspace(1e-4, 0.2, 400)
    signs = [mp.sign(_reference_discriminant(coef, d)[0]) for d in grid]
    edges = []
    for k in range(len(grid) - 1):
        if signs[k] != signs[k + 1]:
            f = lambda d: _reference_discriminant(coef, d)[0]  # noqa: E731
            edges.append(float(mp.findroot(f, (grid[k], grid[k + 1]), solver="anderson")))
    return edges


@pytest.fixture(scope="module")
def boundary_set():
    mp.mp.dps = 50
    base = flexnet.load(SR4DOF)
    rng = np.random.default_rng(7)
    rows = []
    for y1o in Y1O_VALUES:
        mech = base.with_parameters(Y1o=float(y1o))
        group = _group(mech, "P", "X1")
        stage_masses = [mech.stages[name].mass for name in group.stage_names]
        coef = _reference_polynomial(group, stage_masses)
        edges = _edges(coef)
        assert edges, f"no CNMP boundary found at Y1o = {y1o}"
        edge = edges[0]
        offsets = 10.0 ** rng.uniform(-13, -2, POINTS_PER_EDGE) * rng.choice([-1, 1], POINTS_PER_EDGE)
        dms = edge * (1 + offsets)
        masses = np.tile(stage_masses, (dms.size, 1))
        masses[:, group.stage_names.index("2")] = M_SECONDARY * (1 + dms)
        M = np.einsum("ci,pc,cj->pij", group.C, masses[:, group.coordinate_field], group.C)
        ours = analyze_chunk(group.K, M, group.Q, group.c)
        for k, dm in enumerate(dms):
            value, size = _reference_discriminant(coef, dm)
            rows.append(
                (
                    float(value / size),
                    ours["cnmp"][k],
                    ours["indeterminate"][k],
                    ours["discriminant"][k],
                    ours["discriminant_reliable"][k],
                )
            )
    mp.mp.dps = 15
    return np.array(rows, dtype=float)


def test_boundary_set_has_ten_thousand_points_on_both_sides(boundary_set):
    ref = boundary_set[:, 0]
    assert ref.size == len(Y1O_VALUES) * POINTS_PER_EDGE == 10_000
    assert np.sum(ref < 0) > 1000 and np.sum(ref > 0) > 1000
    assert np.sum(np.abs(ref) < MUST_DECIDE) > 1000  # many points really are within reach of roundoff


def test_classification_agrees_with_the_reference_wherever_it_commits(boundary_set):
    ref, cnmp, indeterminate = boundary_set[:, 0], boundary_set[:, 1], boundary_set[:, 2]
    decided = indeterminate == 0
    assert np.array_equal(cnmp[decided] > 0, ref[decided] < 0)


def test_discriminant_sign_agrees_wherever_it_is_flagged_reliable(boundary_set):
    ref, D, reliable = boundary_set[:, 0], boundary_set[:, 3], boundary_set[:, 4].astype(bool)
    assert np.array_equal(np.sign(D[reliable]), np.sign(ref[reliable]))


def test_classification_commits_wherever_the_reference_is_clear(boundary_set):
    ref, indeterminate, reliable = boundary_set[:, 0], boundary_set[:, 2], boundary_set[:, 4].astype(bool)
    clear = np.abs(ref) > MUST_DECIDE
    assert np.all(indeterminate[clear] == 0)
    assert np.all(reliable[clear])
