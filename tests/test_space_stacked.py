"""The fast paths of beams in space against plain references.

The spatial chain's sub-elements carry their derivatives over the chord and the
end rotations (nine variables) in closed form, checked against second-order
jets of the module notes' formulas; the interior is
solved by banded Cholesky, with chord steps (gradient-only evaluations on a
tangent kept from the last Newton step) between Newton's; the interior margins
come from a banded eigensolver.  Each is checked here against what it replaces:
finite differences and the module notes' energy written out, dense LAPACK,
Newton alone, and the one-by-one linear models of a path's points.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import flexnet
from flexnet.errors import ConvergenceError
from flexnet.model.elements import spatial_beam
from flexnet.model.elements import spatial_chain as chain_module
from flexnet.model.elements.jets import Jet, cross, dot
from flexnet.model.elements.rotations import (
    increment_jets,
    left_jacobian,
    rotation_derivatives,
    rotation_jets,
    rotation_matrix,
    turn,
)
from flexnet.model.elements.spatial_beam import _end_jets, _lowest_eigenvalues
from flexnet.model.elements.spatial_chain import (
    InteriorFactors,
    equilibrium,
    initial_interior,
    interior,
    sub_elements,
    upper_band,
)
from flexnet.studies.sweep import sweep
from tests.conftest import MECHANISMS

SR4DOF_3D = MECHANISMS / "sr4dof_3d.yaml"
E_CHAINS, N_SUB, LENGTH = 3, 6, 0.05


def _chains(seed: int = 1, scatter: float = 1e-5, turns: float = 0.05):
    """A few bent, twisted chains (at rest without ``scatter`` and ``turns``): node
    positions [m], triads (nodes turned by ``turns`` rad) and sub-element constants."""
    rng = np.random.default_rng(seed)
    x = np.linspace(0, LENGTH, N_SUB + 1)[None, :, None] * np.array([1.0, 0, 0])
    x = x + scatter * rng.standard_normal((E_CHAINS, N_SUB + 1, 3))
    A = rotation_matrix(turns * rng.standard_normal((E_CHAINS, N_SUB + 1, 3)))
    ones = np.ones((E_CHAINS, N_SUB))
    sub = (LENGTH / N_SUB * ones, 7e10 * 1e-5 * ones, 1e-3 * ones, 1e-1 * ones, 5e-3 * ones)
    return x, A, sub


def _reference_energy(x, A, sub) -> np.ndarray:
    """The module notes' energy written out from the local deformations' values,
    the coupling by its Gauss sum (not the closed form's tensors)."""
    l0, EA, EIt, EIh, GJ = (np.asarray(v).reshape(-1) for v in sub)
    ell, (ti, tj), (hi, hj), (pi, pj) = chain_module._local_values(*chain_module._flat_ends(x, A))
    eps = (ell - l0) / l0 + (2 * ti**2 - ti * tj + 2 * tj**2 + 2 * hi**2 - hi * hj + 2 * hj**2) / 30
    V = 0.5 * EA * l0 * eps**2 + EIt / l0 * (2 * ti**2 + 2 * ti * tj + 2 * tj**2)
    V = V + EIh / l0 * (2 * hi**2 + 2 * hi * hj + 2 * hj**2) + 0.5 * GJ / l0 * (pj - pi) ** 2
    for xg, weight in zip(*np.polynomial.legendre.leggauss(4)):
        xi = 0.5 * (xg + 1)
        d1, d2 = (1 - 4 * xi + 3 * xi**2, 3 * xi**2 - 2 * xi), (6 * xi - 4, 6 * xi - 2)
        a, b = ti * d2[0] + tj * d2[1], hi * d2[0] + hj * d2[1]
        At, Bh = ti * d1[0] + tj * d1[1], hi * d1[0] + hj * d1[1]
        tau, f = pj - pi, pi + (pj - pi) * xi
        term = (
            a * b * f * (EIt - EIh) - a * Bh * tau * EIt + b * At * tau * EIh + tau * (Bh * a - At * b) * GJ
        )
        V = V + 0.25 * weight * term / l0
    return V.reshape(x.shape[0], -1)


def _perturbed(x, A, k: int, h: float):
    """The chain with node coordinate k of every first sub-element's 12 moved by h."""
    x, A = x.copy(), A.copy()
    node, c = (0, k) if k < 6 else (1, k - 6)
    if c < 3:
        x[:, node, c] += h
    else:
        w = np.zeros((len(x), 3))
        w[:, c - 3] = h
        A[:, node] = turn(w, A[:, node])
    return x, A


def test_the_energy_is_the_module_notes_energy():
    # the closed-form energy stage against the formula evaluated directly: roundoff only
    x, A, sub = _chains()
    V, _, _ = sub_elements(x, A, sub)
    np.testing.assert_allclose(V, _reference_energy(x, A, sub), rtol=1e-12, atol=1e-18)


def test_gradient_and_tangent_are_the_derivatives_of_energy_and_gradient():
    # central differences of step h have a truncation error O(h²) ~ 1e-12 of the
    # derivatives' scale and a roundoff error ~ 1e-16/h ~ 1e-10: 1e-6 bounds both
    x, A, sub = _chains()
    _, g, H = sub_elements(x, A, sub)
    h = 1e-6
    for k in range(12):
        (Vp, gp, _), (Vm, gm, _) = (sub_elements(*_perturbed(x, A, k, s), sub) for s in (h, -h))
        np.testing.assert_allclose(
            (Vp - Vm)[:, 0] / (2 * h), g[:, 0, k], rtol=1e-6, atol=1e-6 * np.abs(g).max()
        )
        np.testing.assert_allclose(
            (gp - gm)[:, 0] / (2 * h), H[:, 0, :, k], rtol=1e-6, atol=1e-6 * np.abs(H[:, 0]).max()
        )


def test_the_gradient_alone_is_the_full_evaluations_gradient():
    x, A, sub = _chains()
    V, g, H = sub_elements(x, A, sub)
    V1, g1, H1 = sub_elements(x, A, sub, tangent=False)
    assert H1 is None
    np.testing.assert_array_equal(V1, V)
    np.testing.assert_array_equal(g1, g)


def _jet_deformations(x, A) -> list[Jet]:
    """The seven local deformations of the first sub-elements as second-order jets over
    (d, wᵢ, wⱼ), written out from the module notes: the columns turned by
    (I + ŵ + ŵ²/2)a (exact to second order at w = 0), e₁ = d/|d|, e₃ ∥ e₁ × m."""
    xi, xj, Ai, Aj = x[:, 0], x[:, 1], A[:, 0], A[:, 1]
    u = Jet.seeds(np.concatenate([xj - xi, np.zeros((len(x), 6))], axis=1))
    d, wi, wj = u[0:3], u[3:6], u[6:9]

    def turned(a, w):
        wa = cross(w, tuple(a.T))
        twice = cross(w, wa)
        return tuple(a[:, k] + wa[k] + 0.5 * twice[k] for k in range(3))

    a1i, a2i, a1j, a2j = (
        turned(Ai[:, :, 0], wi),
        turned(Ai[:, :, 1], wi),
        turned(Aj[:, :, 0], wj),
        turned(Aj[:, :, 1], wj),
    )
    length = dot(d, d).sqrt()
    e1 = tuple(c / length for c in d)
    n = cross(e1, tuple(0.5 * (a2i[k] + a2j[k]) for k in range(3)))
    size = dot(n, n).sqrt()
    e3 = tuple(c / size for c in n)
    e2 = cross(e3, e1)
    pairs = ((e2, a1i, e1), (e2, a1j, e1), (e3, a1i, e1), (e3, a1j, e1), (e3, a2i, e2), (e3, a2j, e2))
    return [length] + [(dot(u, a) / dot(v, a)).arctan() for u, a, v in pairs]


def test_the_closed_form_local_derivatives_are_the_jets():
    # two exact derivations of the same functions differ by roundoff alone (~1e-15 of
    # each array's scale); the arctangents and normalizations are well conditioned at
    # these angles (below 0.1 rad), so 1e-12 bounds the difference
    x, A, sub = _chains(scatter=2e-4, turns=0.08)
    jets = _jet_deformations(x, A)
    ends = chain_module._flat_ends(x[:, :2], A[:, :2])
    local = chain_module._Deformations(*ends)
    z = np.stack([q.value for q in jets], axis=1)
    J = np.stack([q.gradient for q in jets], axis=1)
    H = np.stack([q.hessian for q in jets], axis=1)
    np.testing.assert_allclose(local.values, z, rtol=0, atol=1e-12 * np.abs(z).max())
    np.testing.assert_allclose(local.jacobian, J, rtol=0, atol=1e-12 * np.abs(J).max())
    rng = np.random.default_rng(3)
    g = rng.standard_normal((len(z), 7))
    G = rng.standard_normal((len(z), 7, 7))
    G = G + G.swapaxes(1, 2)
    reference = J.swapaxes(1, 2) @ G @ J + np.einsum("bk,bkij->bij", g, H)
    tangent = local.tangent(g, G)
    np.testing.assert_allclose(tangent, reference, rtol=0, atol=1e-12 * np.abs(reference).max())
    gradient = np.einsum("bk,bki->bi", g, J)
    for built in (local, chain_module._Deformations(*ends, tangent=False)):
        np.testing.assert_allclose(built.gradient(g), gradient, rtol=0, atol=1e-12 * np.abs(gradient).max())


def test_the_rotation_vectors_derivatives_are_those_of_the_left_jacobian():
    # central differences of step h: truncation O(h²) ~ 1e-12, roundoff ~ 1e-16/h ~ 1e-10
    psi = np.array([[0.0, 0.0, 0.0], [1e-9, -2e-9, 0.5e-9], [0.3, -0.2, 0.1], [1.2, 0.9, -1.5]])
    T, D = rotation_derivatives(psi)
    h = 1e-6
    for e, p in enumerate(psi):
        np.testing.assert_allclose(T[e], left_jacobian(p), rtol=0, atol=1e-15)
        for b in range(3):
            step = h * np.eye(3)[b]
            difference = (left_jacobian(p + step) - left_jacobian(p - step)) / (2 * h)
            np.testing.assert_allclose(D[e, :, :, b], difference, rtol=0, atol=1e-8)


def test_the_ends_closed_form_derivatives_are_the_rotation_jets():
    # the ends' positions and increments against jets through Rodrigues' series:
    # both exact, roundoff alone (~1e-16 of arms of order 1): 1e-13
    rng = np.random.default_rng(5)
    E = 4
    P = 0.4 * rng.standard_normal((E, 12))
    P[0, 3:6], P[1, 9:12] = 0.0, 1e-10
    bank = SimpleNamespace(
        start=rng.standard_normal((E, 3)),
        end=rng.standard_normal((E, 3)),
        arm_a=rng.standard_normal((E, 3)),
        arm_b=rng.standard_normal((E, 3)),
        triad=rotation_matrix(rng.standard_normal((E, 3))),
    )
    (x0, xN), (A0, AN), J, H = _end_jets(bank, P)
    for k, (point, arm) in enumerate(((bank.start, bank.arm_a), (bank.end, bank.arm_b))):
        pose = P[:, 6 * k : 6 * k + 6]
        seeds = Jet.seeds(pose)
        R = rotation_jets(seeds[3:])
        x = [
            point[:, i] + seeds[i] + sum((R[i][j] * arm[:, j] for j in range(3)), 0.0) - arm[:, i]
            for i in range(3)
        ]
        jets = x + increment_jets(R, rotation_matrix(pose[:, 3:]))
        block = slice(6 * k, 6 * k + 6)
        np.testing.assert_allclose((x0, xN)[k], np.stack([c.value for c in x], axis=1), rtol=0, atol=1e-13)
        np.testing.assert_allclose((A0, AN)[k], rotation_matrix(pose[:, 3:]) @ bank.triad, rtol=0, atol=1e-15)
        np.testing.assert_allclose(
            J[:, block, block], np.stack([j.gradient for j in jets], axis=1), rtol=0, atol=1e-13
        )
        np.testing.assert_allclose(
            H[:, block, block, block], np.stack([j.hessian for j in jets], axis=1), rtol=0, atol=1e-13
        )


@pytest.mark.parametrize("segments", [1, 2, 3, 6])
def test_the_chain_tangents_parts_are_those_of_the_assembled_matrix(segments):
    # the band, the interior-to-ends and ends blocks and the product with an interior
    # increment are read from the sub-elements' blocks; the same numbers as cut from
    # the assembled K (the band and product add the same terms in another order:
    # 1e-13 of the largest entry)
    x, A, sub = _chains(scatter=1e-4, turns=0.02)
    keep = slice(0, segments + 1)
    x, A, sub = x[:, keep], A[:, keep], tuple(v[:, :segments] for v in sub)
    K = chain_module.chain(x, A, sub)[2]
    dense = K.dense()
    inner, ends, scale = interior(segments), chain_module.end_indices(segments), np.abs(dense).max()
    np.testing.assert_array_equal(K.end_block(), dense[:, ends][:, :, ends])
    if segments == 1:
        return
    np.testing.assert_array_equal(K.interior_ends(), dense[:, inner][:, :, ends])
    np.testing.assert_allclose(K.band(), upper_band(dense[:, inner][:, :, inner]), rtol=0, atol=1e-13 * scale)
    step = np.random.default_rng(3).standard_normal((E_CHAINS, segments - 1, 6))
    product = np.einsum("eij,ej->ei", dense[:, :, inner], step.reshape(E_CHAINS, -1))
    np.testing.assert_allclose(
        K.times_interior(step), product, rtol=0, atol=1e-13 * scale * np.abs(step).max()
    )


def test_chains_whose_ends_stand_still_keep_their_tangent_and_the_others_are_solved(monkeypatch):
    # a stack of chains evaluated again with half its ends moved: the still ones keep
    # their tangent (checked by the gradient), the moved ones are solved; both as a
    # fresh bank gives them, to the interior's tolerance (1e-10 of L: the stretched
    # leaves' tangent moves by ~1e3 times that, so 1e-6 of the largest entry)
    mech = flexnet.load(SR4DOF_3D)
    ops = [flexnet.load(SR4DOF_3D, Y1o=y).operating_point() for y in (0.02, 0.05)]
    Q = np.array([op.q for op in ops])
    assembly, lam = mech.assembly, np.zeros((2, mech.assembly.n_constraints))
    first = assembly.stacked_static_terms(Q, lam)
    moved = Q.copy()
    moved[1] = flexnet.load(SR4DOF_3D, Y1o=0.051).operating_point().q
    solved = []

    def spy(x, *args):
        solved.append(len(x))
        return equilibrium(x, *args)

    monkeypatch.setattr(spatial_beam, "equilibrium", spy)
    kept = assembly.stacked_static_terms(moved, lam)
    monkeypatch.undo()
    assert solved == [8, 2]  # the moved point's eight leaves and two bearing leaves; none of the still one's
    fresh = flexnet.load(SR4DOF_3D).assembly.stacked_static_terms(moved, lam)
    for part in ("gradient", "elastic", "geometric"):
        a, b = getattr(kept, part), getattr(fresh, part)
        np.testing.assert_allclose(a, b, rtol=0, atol=1e-6 * np.abs(b).max())
    # the still point's terms are the first call's (its gradient evaluated again:
    # roundoff), the moved one's have moved with it (by far more)
    scale = np.abs(first.elastic).max()
    np.testing.assert_allclose(kept.elastic[0], first.elastic[0], rtol=0, atol=1e-12 * scale)
    assert np.abs(kept.elastic[1] - first.elastic[1]).max() > 1e-6 * scale


def test_banded_cholesky_solves_as_the_dense_lu_and_falls_back_where_not_definite():
    x, A, sub = _chains(scatter=0, turns=0)  # at rest: K_ii positive definite
    K = chain_module.chain(x, A, sub)[2].dense()
    inner = interior(N_SUB)
    K_ii = K[:, inner][:, :, inner]
    lowest = np.linalg.eigvalsh(K_ii[1])[:2]
    K_ii[1] -= lowest.mean() * np.eye(K_ii.shape[1])  # one negative eigenvalue: indefinite
    rhs = np.random.default_rng(2).standard_normal((E_CHAINS, K_ii.shape[1], 3))
    factors = InteriorFactors.of_matrices(K_ii)
    assert factors.factors[1] is None and factors.factors[0] is not None
    # both backward stable; the shifted matrix's condition (~1e10) bounds their
    # agreement: 1e-5 relative
    np.testing.assert_allclose(factors.solve(rhs), np.linalg.solve(K_ii, rhs), rtol=1e-5, atol=0)


def test_the_banded_lowest_eigenvalue_is_the_dense_one():
    x, A, sub = _chains(turns=0.01)
    K = chain_module.chain(x, A, sub)[2].dense()
    inner = interior(N_SUB)
    K_ii = K[:, inner][:, :, inner]
    D = 1 / np.sqrt(np.abs(np.einsum("eii->ei", K_ii)))  # any scaling serves the comparison
    scaled = D[:, :, None] * K_ii * D[:, None, :]
    dense = np.linalg.eigvalsh(0.5 * (scaled + scaled.swapaxes(1, 2)))[:, 0]
    # two backward-stable eigensolvers of matrices of norm ~1: ~1e-15 absolute
    np.testing.assert_allclose(_lowest_eigenvalues(upper_band(scaled)), dense, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_lowest_eigenvalues(upper_band(K_ii), D), dense, rtol=0, atol=1e-12)


def test_a_singular_interior_is_a_convergence_error_naming_the_beam():
    # chains that stretch but neither bend nor twist: their interior tangent at rest is
    # singular (not positive definite, and the dense LU fails too); the error names
    # the first such chain instead of leaking numpy's LinAlgError
    x, A, sub = _chains(scatter=0, turns=0)
    sub = (sub[0], sub[1], 0 * sub[2], 0 * sub[3], 0 * sub[4])
    names = [f"c{k}" for k in range(E_CHAINS)]
    with pytest.raises(ConvergenceError, match="beam `c0`: the stiffness of its interior is singular"):
        equilibrium(x, A, sub, np.full(E_CHAINS, LENGTH), names)


def test_chord_steps_reach_newtons_equilibrium(monkeypatch):
    # both stop on an increment below 1e-10 (relative to L; rad) and carry the last
    # one to first order: the interiors agree to that tolerance, the tangents to O(1e-10)
    x, A, sub = _chains(scatter=0, turns=0)
    x[:, -1] += [0.0, 1e-3, 5e-4]  # the far end moved, the interior on the Hermite curve
    A[:, -1] = rotation_matrix(np.array([[0.02, 0.0, 0.01]] * E_CHAINS)) @ A[:, -1]
    x[:, 1:-1], A[:, 1:-1] = initial_interior(x[:, 0], A[:, 0], x[:, -1], A[:, -1], N_SUB)
    length = np.full(E_CHAINS, LENGTH)
    names = [f"c{k}" for k in range(E_CHAINS)]
    chord = equilibrium(x, A, sub, length, names)
    monkeypatch.setattr(chain_module, "_CHORD_STEPS", 0)
    newton = equilibrium(x, A, sub, length, names)
    np.testing.assert_allclose(chord[0], newton[0], rtol=0, atol=1e-9 * LENGTH)
    np.testing.assert_allclose(chord[1], newton[1], rtol=0, atol=1e-9)
    K_chord, K_newton = chord[4].dense(), newton[4].dense()
    np.testing.assert_allclose(K_chord, K_newton, rtol=1e-8, atol=1e-8 * np.abs(K_newton).max())


def _frequencies(model) -> np.ndarray:
    w2 = np.sort(np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real)
    return np.sqrt(np.abs(w2)) / (2 * np.pi)


@pytest.mark.slow
def test_a_path_of_operating_points_gives_the_one_by_one_linear_models():
    # the sweep continues each operating point from the path and the chains' interiors
    # from the state before; the one-by-one solve starts from rest.  Both stop at the
    # residual tolerance 1e-9 and an interior increment of 1e-10, whose tangent error
    # O(1e-10) sets how far the models may differ: 1e-8 relative bounds it
    mech = flexnet.load(SR4DOF_3D)
    y1o, dm23 = np.array([0.0, 0.03, 0.06, 0.09]), np.array([0.0, 0.1])
    result = sweep(mech, "P", "X1", grid={"Y1o": y1o, "dm23": dm23}, progress=False)
    for i in (1, 3):
        for j, d in enumerate(dm23):
            model = flexnet.load(SR4DOF_3D, Y1o=float(y1o[i]), dm23=float(d)).linearize()
            np.testing.assert_allclose(result.data["frequencies_hz"][i, j], _frequencies(model), rtol=1e-8)


@pytest.mark.slow
def test_operating_points_solved_together_are_those_solved_one_by_one():
    # beyond the path's first three points the sweep solves its operating points
    # together (the chains of all points in one bank, each interior started from the
    # bank's last state); the one-by-one solve starts each from rest.  Both stop at the
    # residual tolerance 1e-9 and an interior increment of 1e-10: the models agree to
    # the tangent's O(1e-10), within 1e-8 relative
    mech = flexnet.load(SR4DOF_3D)
    assert mech.assembly.stacks()
    y1o = np.linspace(0.0, 0.08, 8)
    result = sweep(mech, "P", "X1", grid={"Y1o": y1o, "dm23": np.array([0.0])}, progress=False)
    for i in (4, 7):  # solved together
        point = flexnet.load(SR4DOF_3D, Y1o=float(y1o[i]))
        np.testing.assert_allclose(
            result.data["frequencies_hz"][i, 0], _frequencies(point.linearize()), rtol=1e-8
        )


def test_stacked_checks_are_the_one_by_one_checks():
    # axial forces and interior stability of several configurations from the stacked
    # banks equal those of each configuration alone (same interiors to 1e-10: forces
    # to 1e-6 relative of the largest, far above that roundoff; stability the same)
    mech = flexnet.load(SR4DOF_3D)
    ops = [flexnet.load(SR4DOF_3D, Y1o=y).operating_point() for y in (0.02, 0.05, 0.09)]
    Q = np.array([op.q for op in ops])
    assembly = mech.assembly
    assembly.stacked_static_terms(Q, np.zeros((len(Q), assembly.n_constraints)))
    axial, unstable = assembly.stacked_checks(Q)
    for k, op in enumerate(ops):
        alone = assembly.element_axial_forces(op.q)
        scale = max(abs(v) for v in alone.values())
        assert alone.keys() == axial[k].keys()
        for name, value in alone.items():
            assert abs(axial[k][name] - value) <= 1e-6 * scale
        assert unstable[k] == assembly.unstable_interiors(op.q) == []
