"""The physics of a spatial beam: a chain of corotational sub-elements in three
dimensions, its interior condensed (docs/theory.md, "Beams in space").

Every node of the chain has a position x [m] and a triad A = [a₁ a₂ a₃]
(3 × 3, columns: the beam's axis, the thickness direction, the height
direction of the section there), rotated from rest.  A sub-element between
nodes i and j (rest length ℓ₀) has the chord d = xⱼ - xᵢ, ℓ = |d|, e₁ = d/ℓ,
and a frame (e₁, e₂, e₃) with e₃ ∥ e₁ × (a₂ᵢ + a₂ⱼ)/2 and e₂ = e₃ × e₁.  Its
local deformations are the end rotations from the chord, across the
thickness and across the height,

    θᵤₖ = arctan(e₂·a₁ₖ / e₁·a₁ₖ),   θₕₖ = arctan(e₃·a₁ₖ / e₁·a₁ₖ),

and the twist τ = φⱼ - φᵢ with φₖ = arctan(e₃·a₂ₖ / e₂·a₂ₖ).  With the
shallow-arch strain of both planes,

    ε = (ℓ - ℓ₀)/ℓ₀ + Σ_planes (2θᵢ² - θᵢθⱼ + 2θⱼ²)/30,

    V = ½ EA ℓ₀ ε² + Σ_planes (EI/ℓ₀)(2θᵢ² + 2θᵢθⱼ + 2θⱼ²) + ½ (GJ/ℓ₀) τ².

In a plane motion (every a₃ = e₃ = the plane's normal) this is the planar
sub-element exactly (:func:`flexnet.model.elements.beam.sub_element`): the
angles are the same arctangents, the twist and the out-of-plane angles zero.
The gradient and tangent over each node's position and small global
rotation w (the triad turned to exp(ŵ)A) are exact: the seven local
deformations carry second-order jets (:mod:`flexnet.model.elements.jets`)
over the nine variables they depend on (the chord d and the end rotations
wᵢ, wⱼ; the chord's and the turned columns' own derivatives in closed form),
the energy's derivatives over the seven are in closed form; the triads are
updated by the exponential map, so finite rotations of the nodes are exact.

The interior is solved by Newton's steps, each followed by chord steps on the
same tangent that need the gradient alone (a third of a full evaluation),
with K_ii factored banded (it couples nodes only to their neighbours).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from flexnet.errors import ConvergenceError
from flexnet.model.elements.jets import Jet, cross, dot
from flexnet.model.elements.rotations import rotation_matrix, turn

__all__ = ["sub_elements", "chain", "equilibrium", "NODE", "torsion_constant", "section_frame"]

#: Coordinates of one node of the chain: position (3) [m] and small rotation (3) [rad].
NODE = 6
_INNER_TOLERANCE = 1e-10
_INNER_ITERATIONS = 30
_ROUNDOFF_STEP = 1e-14
#: Terms of the Saint-Venant series for the torsion of a rectangle: the first
#: left out is below 10⁻¹⁵ of the sum (its terms fall as 1/n⁵).
_TORSION_TERMS = 2000


def torsion_constant(thickness: float, height: float) -> float:
    """Saint-Venant torsion constant J [m⁴] of a T × H rectangle (T ≤ H or not):

        J = (H T³/3) (1 - (192/π⁵)(T/H) Σ_{n odd} tanh(nπH/(2T))/n⁵)

    with T the shorter side."""
    t, h = sorted((float(thickness), float(height)))
    n = np.arange(1, 2 * _TORSION_TERMS, 2, dtype=float)
    series = np.sum(np.tanh(n * np.pi * h / (2 * t)) / n**5)
    return h * t**3 / 3 * (1 - 192 / np.pi**5 * (t / h) * series)


def section_frame(axis: np.ndarray, height_axis: np.ndarray) -> np.ndarray:
    """The triad at rest, columns (axis, thickness direction, height direction):
    t = h × a normalized, h' = a × t (the height direction made normal to the axis)."""
    a = axis / np.linalg.norm(axis)
    t = np.cross(height_axis, a)
    t = t / np.linalg.norm(t)
    return np.column_stack([a, t, np.cross(a, t)])


#: The variables of a sub-element's jets: its chord d = xⱼ - xᵢ [m] and the small
#: rotations wᵢ, wⱼ of its end triads [rad].  The local deformations do not depend
#: on where the chord lies, so 9 variables carry them, not the 12 node coordinates.
_VARIABLES = 9
#: Where each of the 12 node coordinates (xᵢ, wᵢ, xⱼ, wⱼ) enters the 9 variables, and
#: with which sign (d = xⱼ - xᵢ).
_NODE_FROM = np.array([0, 1, 2, 3, 4, 5, 0, 1, 2, 6, 7, 8])
_NODE_SIGN = np.array([-1.0, -1, -1, 1, 1, 1, 1, 1, 1, 1, 1, 1])
#: εᵢⱼₖ = (i - j)(j - k)(k - i)/2 for indices 0, 1, 2.
_LEVI_CIVITA = np.array(
    [[[(i - j) * (j - k) * (k - i) / 2 for k in range(3)] for j in range(3)] for i in range(3)]
)


def _block_jets(value: np.ndarray, gradient: np.ndarray, hessian: np.ndarray | None, offset: int) -> tuple:
    """A 3-vector (B, 3) whose gradient (B, 3, 3) and Hessian (B, 3, 3, 3) are over the
    three variables from ``offset`` on, as jets over all nine (first-order jets
    where ``hessian`` is None)."""
    B = len(value)
    block = slice(offset, offset + 3)
    g = np.zeros((3, _VARIABLES, B))
    g[:, block] = gradient.transpose(1, 2, 0)
    if hessian is None:
        return tuple(Jet._of(value[:, k], g[k], None) for k in range(3))
    half = np.zeros((3, _VARIABLES, _VARIABLES, B))
    half[:, block, block] = 0.5 * hessian.transpose(1, 2, 3, 0)
    return tuple(Jet._of(value[:, k], g[k], half[k]) for k in range(3))


def _turned(a: np.ndarray, offset: int, tangent: bool = True) -> tuple:
    """exp(ŵ)a = (I + ŵ + ŵ²/2)a at w = 0 for vectors a (B, 3), as jets in w (the
    variables from ``offset``): ∂/∂w = -â, ∂²aᵢ/∂wₚ∂w_q = ½(δᵢₚa_q + δᵢ_q aₚ) - aᵢδₚ_q."""
    eye = np.eye(3)
    gradient = np.einsum("ijk,bk->bij", _LEVI_CIVITA, a)  # εᵢⱼₖaₖ = -âᵢⱼ
    if not tangent:
        return _block_jets(a, gradient, None, offset)
    outer = np.einsum("ip,bq->bipq", eye, a)
    return _block_jets(a, gradient, 0.5 * (outer + outer.swapaxes(2, 3)) - a[:, :, None, None] * eye, offset)


def _chord_jets(d: np.ndarray, tangent: bool = True) -> tuple:
    """ℓ = |d| and e₁ = d/ℓ as jets in d (B, 3): ∂ℓ/∂d = e₁, ∂²ℓ/∂d² = (I - e₁e₁ᵀ)/ℓ,
    ∂e₁ᵢ/∂dⱼ = (δᵢⱼ - e₁ᵢe₁ⱼ)/ℓ, ∂²e₁ᵢ/∂dⱼ∂dₖ = (3e₁ᵢe₁ⱼe₁ₖ - δᵢⱼe₁ₖ - δᵢₖe₁ⱼ - δⱼₖe₁ᵢ)/ℓ²."""
    eye = np.eye(3)
    length = np.sqrt(np.einsum("bi,bi->b", d, d))
    e1 = d / length[:, None]
    project = (eye - e1[:, :, None] * e1[:, None, :]) / length[:, None, None]
    g = np.zeros((_VARIABLES, len(d)))
    g[:3] = e1.T
    if not tangent:
        return Jet._of(length, g, None), _block_jets(e1, project, None, 0)
    terms = np.einsum("ij,bk->bijk", eye, e1)
    hessian = (
        3 * e1[:, :, None, None] * e1[:, None, :, None] * e1[:, None, None, :]
        - terms
        - terms.transpose(0, 1, 3, 2)
        - terms.transpose(0, 3, 1, 2)
    ) / (length * length)[:, None, None, None]
    half = np.zeros((_VARIABLES, _VARIABLES, len(d)))
    half[:3, :3] = 0.5 * project.transpose(1, 2, 0)
    return Jet._of(length, g, half), _block_jets(e1, project, hessian, 0)


def _arctan(v):
    return v.arctan() if isinstance(v, Jet) else np.arctan(v)


def _reciprocal(v):
    return v.reciprocal() if isinstance(v, Jet) else 1.0 / v


def _frame_angles(length, e1, a1i, a2i, a1j, a2j):
    """The chord length, the four bending angles and the twist angles of sub-elements
    from the chord's direction e₁ and the end triads' first two columns (module notes;
    jets or arrays, 3-vectors as tuples; 1/|n| and 1/(e₁·a₁) formed once)."""
    n = cross(e1, tuple(0.5 * (a2i[k] + a2j[k]) for k in range(3)))
    size = _reciprocal(dot(n, n))
    size = size.sqrt() if isinstance(size, Jet) else np.sqrt(size)
    e3 = tuple(c * size for c in n)
    e2 = cross(e3, e1)
    ci, cj = _reciprocal(dot(e1, a1i)), _reciprocal(dot(e1, a1j))
    thickness_angles = (_arctan(dot(e2, a1i) * ci), _arctan(dot(e2, a1j) * cj))
    height_angles = (_arctan(dot(e3, a1i) * ci), _arctan(dot(e3, a1j) * cj))
    phi_i = _arctan(dot(e3, a2i) * _reciprocal(dot(e2, a2i)))
    phi_j = _arctan(dot(e3, a2j) * _reciprocal(dot(e2, a2j)))
    return length, thickness_angles, height_angles, (phi_i, phi_j)


def _local(xi, xj, Ai, Aj, tangent: bool = True):
    """Chord length, the four bending angles and the twist of sub-elements, as jets
    over the chord and the end rotations (:data:`_VARIABLES`; first-order jets
    without ``tangent``)."""
    length, e1 = _chord_jets(xj - xi, tangent)
    a1i, a2i = _turned(Ai[:, :, 0], 3, tangent), _turned(Ai[:, :, 1], 3, tangent)
    a1j, a2j = _turned(Aj[:, :, 0], 6, tangent), _turned(Aj[:, :, 1], 6, tangent)
    return _frame_angles(length, e1, a1i, a2i, a1j, a2j)


def _local_values(xi, xj, Ai, Aj):
    """:func:`_local`'s values alone (arrays)."""
    d = xj - xi
    length = np.sqrt(np.einsum("bi,bi->b", d, d))
    e1 = tuple((d / length[:, None]).T)
    columns = [tuple(M[:, :, c].T) for M in (Ai, Aj) for c in (0, 1)]
    return _frame_angles(length, e1, columns[0], columns[1], columns[2], columns[3])


def sub_elements(x: np.ndarray, A: np.ndarray, sub: tuple, tangent: bool = True):
    """Energy [J], gradient and tangent of the sub-elements of chains.

    Parameters
    ----------
    x : (E, N+1, 3)
        Node positions [m].
    A : (E, N+1, 3, 3)
        Node triads.
    sub
        Per sub-element (E, N): rest length ℓ₀ [m], EA [N], EI across the
        thickness and across the height [N m²], GJ [N m²].

    Returns
    -------
    V : (E, N)
    g : (E, N, 12)
        ∂V/∂(xᵢ, wᵢ, xⱼ, wⱼ) [N, N m].
    H : (E, N, 12, 12)
        None without ``tangent`` (the energy and gradient alone, through first-order jets).
    """
    E, N = x.shape[0], x.shape[1] - 1
    l0, EA, EIt, EIh, GJ = (np.asarray(v).reshape(-1) for v in sub)
    length, (ti, tj), (hi, hj), (phi_i, phi_j) = _local(*_flat_ends(x, A), tangent)
    # the chain rule in two stages: the seven local deformations' jets over the
    # nine variables, then the energy's jet over the seven (cheaper than carrying
    # 9 × 9 Hessians through the energy's arithmetic)
    local = (length, ti, tj, hi, hj, phi_i, phi_j)
    Jl = np.stack([q.gradient for q in local], axis=1)  # (B, 7, 9)
    V, dU, ddU = _local_energy(np.stack([q.value for q in local], axis=1), l0, (EA, EIt, EIh, GJ))
    # back to the node coordinates: d = xⱼ - xᵢ
    g = np.einsum("bk,bki->bi", dU, Jl)[:, _NODE_FROM] * _NODE_SIGN
    if not tangent:
        return V.reshape(E, N), g.reshape(E, N, 12), None
    # Σₖ (∂U/∂zₖ) ∂²zₖ = S + Sᵀ with S = Σₖ (∂U/∂zₖ) Sₖ over the jets' half Hessians
    half = sum((q.half * dU[:, k] for k, q in enumerate(local)), np.zeros_like(local[0].half))
    H = Jl.swapaxes(1, 2) @ ddU @ Jl + np.moveaxis(half + half.swapaxes(0, 1), (0, 1), (1, 2))
    H = H[:, _NODE_FROM][:, :, _NODE_FROM] * (_NODE_SIGN[:, None] * _NODE_SIGN)
    return V.reshape(E, N), g.reshape(E, N, 12), H.reshape(E, N, 12, 12)


def _flat_ends(x: np.ndarray, A: np.ndarray) -> tuple:
    """Both end nodes of every sub-element of chains, flattened over (chain, sub-element)."""
    return (
        x[:, :-1].reshape(-1, 3),
        x[:, 1:].reshape(-1, 3),
        A[:, :-1].reshape(-1, 3, 3),
        A[:, 1:].reshape(-1, 3, 3),
    )


def _coupling_tensors() -> np.ndarray:
    """The third-order terms of the material curvatures inside a sub-element bent on
    its cubic shapes, ½∫[EI_t v''(φw'' - w'φ') + EI_h w''(v'φ' - φv'') + GJ φ'(w'v'' - v'w'')] ds,
    are trilinear in the thickness angles t, the height angles h and the twist angles
    φ = (φᵢ, φⱼ): Σ Tₚ_qᵣ tₚ h_q φᵣ with T = Σₛ (cₛ/ℓ₀) Tˢ over the stiffnesses
    c = (EI_t - EI_h, EI_t, EI_h, GJ).  Returns the four 2 × 2 × 2 tensors Tˢ
    (four-point Gauss, exact for these polynomials; x = ℓ₀ξ, φ linear, the bending
    slopes' shapes d₁ = ∂/∂ξ and curvatures' d₂ = ∂²/∂ξ² of the cubics per unit angle)."""
    out = np.zeros((4, 2, 2, 2))
    for x, weight in zip(*np.polynomial.legendre.leggauss(4)):
        xi = 0.5 * (x + 1)
        d1 = np.array([1 - 4 * xi + 3 * xi**2, 3 * xi**2 - 2 * xi])
        d2 = np.array([6 * xi - 4, 6 * xi - 2])
        f, tau = np.array([1 - xi, xi]), np.array([-1.0, 1.0])
        terms = (
            np.einsum("p,q,r->pqr", d2, d2, f),
            -np.einsum("p,q,r->pqr", d2, d1, tau),
            np.einsum("p,q,r->pqr", d1, d2, tau),
            np.einsum("p,q,r->pqr", d2, d1, tau) - np.einsum("p,q,r->pqr", d1, d2, tau),
        )
        out += 0.25 * weight * np.array(terms)
    return out


_COUPLING = _coupling_tensors()
#: ∂²ε/∂(θᵢ, θⱼ)² of the shallow-arch strain in each plane and ∂²/∂(θᵢ, θⱼ)² of the
#: cubic's bending energy 2θᵢ² + 2θᵢθⱼ + 2θⱼ² over EI/ℓ₀.
_BOW = np.array([[4.0, -1.0], [-1.0, 4.0]]) / 30
_BEND = np.array([[4.0, 2.0], [2.0, 4.0]])


def _local_energy(local: np.ndarray, l0: np.ndarray, stiffness: tuple):
    """The sub-elements' energy V [J] over their local deformations z = (ℓ, θ_tᵢ, θ_tⱼ,
    θ_hᵢ, θ_hⱼ, φᵢ, φⱼ) (B, 7), with its gradient (B, 7) and Hessian (B, 7, 7) in
    closed form: V = ½EAℓ₀ε² + Σ_planes (EI/ℓ₀)(2θᵢ² + 2θᵢθⱼ + 2θⱼ²) + ½(GJ/ℓ₀)τ²
    + Σ Tₚ_qᵣ tₚh_qφᵣ (:func:`_coupling_tensors`), ε and τ of the module notes."""
    EA, EIt, EIh, GJ = stiffness
    B = len(local)
    t, h, phi = local[:, 1:3], local[:, 3:5], local[:, 5:7]
    # (2θᵢ² - θᵢθⱼ + 2θⱼ²)/30 = ½ θᵀ _BOW θ in each plane
    eps = (local[:, 0] - l0) / l0 + 0.5 * (
        np.einsum("bi,ij,bj->b", t, _BOW, t) + np.einsum("bi,ij,bj->b", h, _BOW, h)
    )
    d_eps = np.zeros((B, 7))
    d_eps[:, 0] = 1 / l0
    d_eps[:, 1:3], d_eps[:, 3:5] = t @ _BOW, h @ _BOW
    T = np.einsum("sb,spqr->bpqr", np.stack([EIt - EIh, EIt, EIh, GJ]) / l0, _COUPLING)
    Tt, Th, Tp = (
        np.einsum(*spec)
        for spec in (
            ("bpqr,bq,br->bp", T, h, phi),
            ("bpqr,bp,br->bq", T, t, phi),
            ("bpqr,bp,bq->br", T, t, h),
        )
    )
    axial, bend_t, bend_h, torsion = EA * l0, EIt / l0, EIh / l0, GJ / l0
    twist = phi[:, 1] - phi[:, 0]
    V = (
        0.5 * axial * eps * eps
        + 0.5 * bend_t * np.einsum("bi,ij,bj->b", t, _BEND, t)
        + 0.5 * bend_h * np.einsum("bi,ij,bj->b", h, _BEND, h)
        + 0.5 * torsion * twist * twist
        + np.einsum("bp,bp->b", Tt, t)
    )
    g = (axial * eps)[:, None] * d_eps
    g[:, 1:3] += bend_t[:, None] * (t @ _BEND) + Tt
    g[:, 3:5] += bend_h[:, None] * (h @ _BEND) + Th
    g[:, 5:7] += (torsion * twist)[:, None] * np.array([-1.0, 1.0]) + Tp
    H = axial[:, None, None] * (d_eps[:, :, None] * d_eps[:, None, :])
    for rows, inertia in ((slice(1, 3), bend_t), (slice(3, 5), bend_h)):
        H[:, rows, rows] += (axial * eps)[:, None, None] * _BOW + inertia[:, None, None] * _BEND
    H[:, 5:7, 5:7] += torsion[:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])
    th, tp, hp = (
        np.einsum(*spec)
        for spec in (("bpqr,br->bpq", T, phi), ("bpqr,bq->bpr", T, h), ("bpqr,bp->bqr", T, t))
    )
    for (rows, cols), block in zip(
        ((slice(1, 3), slice(3, 5)), (slice(1, 3), slice(5, 7)), (slice(3, 5), slice(5, 7))), (th, tp, hp)
    ):
        H[:, rows, cols] += block
        H[:, cols, rows] += block.swapaxes(1, 2)
    return V, g, H


def section_forces(x: np.ndarray, A: np.ndarray, sub: tuple) -> dict[str, np.ndarray]:
    """The forces in every sub-element of chains at node states x, A (E, N+1, …):
    the axial force N [N] (tension positive, EA·ε), the end moments across the
    thickness and across the height [N m], (EI/ℓ₀)(4θᵢ + 2θⱼ) and (EI/ℓ₀)(2θᵢ + 4θⱼ),
    each (E, N, 2), and the torque GJ τ/ℓ₀ [N m] (E, N)."""
    E, N = x.shape[0], x.shape[1] - 1
    l0, EA, EIt, EIh, GJ = (np.asarray(v).reshape(-1) for v in sub)
    length, (ti, tj), (hi, hj), (phi_i, phi_j) = _local_values(*_flat_ends(x, A))
    eps = (length - l0) / l0 + (2 * ti**2 - ti * tj + 2 * tj**2 + 2 * hi**2 - hi * hj + 2 * hj**2) / 30

    def ends(stiffness, a, b):
        return np.stack(
            [stiffness / l0 * (4 * a + 2 * b), stiffness / l0 * (2 * a + 4 * b)], axis=-1
        ).reshape(E, N, 2)

    return {
        "axial": (EA * eps).reshape(E, N),
        "thickness_moment": ends(EIt, ti, tj),
        "height_moment": ends(EIh, hi, hj),
        "torque": (GJ * (phi_j - phi_i) / l0).reshape(E, N),
    }


def assemble_vector(g: np.ndarray) -> np.ndarray:
    E, N = g.shape[:2]
    out = np.zeros((E, NODE * (N + 1)))
    for k in range(N):
        out[:, NODE * k : NODE * k + 12] += g[:, k]
    return out


def assemble_matrix(H: np.ndarray) -> np.ndarray:
    E, N = H.shape[:2]
    out = np.zeros((E, NODE * (N + 1), NODE * (N + 1)))
    for k in range(N):
        out[:, NODE * k : NODE * k + 12, NODE * k : NODE * k + 12] += H[:, k]
    return out


def chain(x: np.ndarray, A: np.ndarray, sub: tuple, tangent: bool = True):
    """Energy (E,), gradient (E, 6(N+1)) and tangent of whole chains (None without ``tangent``)."""
    V, g, H = sub_elements(x, A, sub, tangent)
    return V.sum(axis=1), assemble_vector(g), None if H is None else assemble_matrix(H)


def interior(N: int) -> slice:
    """The interior nodes' coordinates in a chain of N sub-elements (a slice: the
    blocks it cuts from a chain's matrices are views, not copies)."""
    return slice(NODE, NODE * N)


def end_indices(N: int) -> np.ndarray:
    """Indices of the two end nodes' coordinates."""
    return np.concatenate([np.arange(NODE), NODE * N + np.arange(NODE)])


def initial_interior(x0, A0, xN, AN, N: int):
    """Interior nodes on the cubic Hermite curve between the ends (tangents the
    ends' axes, scaled by the chord), triads interpolated on the geodesic between
    the ends' triads: a start for :func:`equilibrium`."""
    xi = np.linspace(0.0, 1.0, N + 1)[1:-1]
    chord = np.linalg.norm(xN - x0, axis=1)[:, None, None]
    h00, h10 = 2 * xi**3 - 3 * xi**2 + 1, xi**3 - 2 * xi**2 + xi
    h01, h11 = -2 * xi**3 + 3 * xi**2, xi**3 - xi**2
    x = (
        h00[None, :, None] * x0[:, None]
        + h10[None, :, None] * chord * A0[:, None, :, 0]
        + h01[None, :, None] * xN[:, None]
        + h11[None, :, None] * chord * AN[:, None, :, 0]
    )
    from scipy.spatial.transform import Rotation

    relative = Rotation.from_matrix(AN @ A0.swapaxes(1, 2)).as_rotvec()  # (E, 3)
    A = rotation_matrix(xi[None, :, None] * relative[:, None, :]) @ A0[:, None]
    return x, A


#: Half-bandwidth of a chain's interior tangent K_ii: a sub-element couples the 12
#: coordinates of its two nodes, so Kₐᵦ = 0 for |a - b| > 11.
BAND = 2 * NODE - 1


def upper_band(K: np.ndarray) -> np.ndarray:
    """The upper band of square matrices K (E, n, n) in LAPACK's storage (E, BAND + 1, n):
    ab[BAND + i - j, j] = K[i, j] for j - BAND ≤ i ≤ j (zero outside the matrix)."""
    n = K.shape[1]
    rows = np.arange(n)[None, :] - BAND + np.arange(BAND + 1)[:, None]
    columns = np.broadcast_to(np.arange(n)[None, :], rows.shape)
    inside = rows >= 0
    return np.where(inside, K[:, np.where(inside, rows, 0), columns], 0.0)


class InteriorFactors:
    """The chains' interior tangents K_ii (E, n, n) factored for solves: banded
    Cholesky (LAPACK dpbtrf, O(n·BAND²) against a dense LU's O(n³)) of each
    symmetric K_ii, or where one is not positive definite (an interior beyond its
    own buckling) that matrix itself, for a dense LU at each solve."""

    def __init__(self, K_ii: np.ndarray):
        self.K_ii = K_ii
        self.factors: list[np.ndarray | None] = []
        for ab in upper_band(K_ii):
            factor, info = dpbtrf(ab)
            self.factors.append(factor if info == 0 else None)

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K_ii⁻¹ rhs for each chain, rhs (E, n, k).

        Raises
        ------
        numpy.linalg.LinAlgError
            Where a K_ii that is not positive definite is singular."""
        out = np.empty_like(rhs)
        for e, factor in enumerate(self.factors):
            out[e] = np.linalg.solve(self.K_ii[e], rhs[e]) if factor is None else dpbtrs(factor, rhs[e])[0]
        return out


def _step_size(step: np.ndarray, length: np.ndarray) -> float:
    """The largest increment of interior nodes (E, N-1, 6): positions relative to the
    beam's length, rotations [rad]."""
    return max(
        float(np.max(np.abs(step[..., :3]) / length[:, None, None])), float(np.max(np.abs(step[..., 3:])))
    )


def _moved(x: np.ndarray, A: np.ndarray, step: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The interior nodes moved by -step (E, N-1, 6): positions additive, triads turned."""
    E, inner = x.shape[0], x.shape[1] - 2
    x, A = x.copy(), A.copy()
    x[:, 1:-1] -= step[..., :3]
    A[:, 1:-1] = turn(-step[..., 3:].reshape(-1, 3), A[:, 1:-1].reshape(-1, 3, 3)).reshape(E, inner, 3, 3)
    return x, A


#: Chord steps at most after each Newton step, and the ratio of successive chord steps above
#: which they stop (converging too slowly to pay for themselves).
_CHORD_STEPS, _CHORD_RATE = 8, 0.3


def _chord_steps(x, A, sub: tuple, length: np.ndarray, factors: InteriorFactors, previous: float):
    """Chord (simplified Newton) steps on the interior after a Newton step of size
    ``previous``: the tangent of the state before it (``factors``) and the gradient
    alone, through first-order jets, a third of a full evaluation's cost.  They
    converge linearly, at about the relative change of K_ii over that step (O(step),
    where Newton's next step would be O(step²) but cost a full evaluation); they stop
    below the Newton tolerance, or where they shrink too slowly (:data:`_CHORD_RATE`),
    and a Newton step with the exact tangent finishes (one, below its tolerance)."""
    E, N = x.shape[0], x.shape[1] - 1
    inner = interior(N)
    for _ in range(_CHORD_STEPS):
        _, G, _ = chain(x, A, sub, tangent=False)
        try:
            step = factors.solve(G[:, inner, None])[..., 0].reshape(E, N - 1, NODE)
        except np.linalg.LinAlgError:
            return x, A
        size = _step_size(step, length)
        if not size < previous:
            return x, A
        x, A = _moved(x, A, step)
        if size < _INNER_TOLERANCE or size > _CHORD_RATE * previous:
            return x, A
        previous = size
    return x, A


def equilibrium(x: np.ndarray, A: np.ndarray, sub: tuple, length: np.ndarray, names: list[str]):
    """Newton on the interior nodes of chains whose end nodes are given in
    ``x``, ``A`` (the interior there is the start): full steps, positions
    additive and triads turned by the exponential map, each followed by chord
    steps (:func:`_chord_steps`) until the next is below the tolerance.

    Returns x, A at equilibrium, the chain's V, G, K there and the interior's static
    response to its ends, X = K_ii⁻¹ K_ie (E, 6(N-1), 12), solved with each step.
    The step stops when the last increment is below 10⁻¹⁰ (relative to the beam's
    length; rotations absolute), its error then the square of that.

    Raises
    ------
    ConvergenceError
        When the interior does not converge (a deflection beyond the model).
    """
    E, N = x.shape[0], x.shape[1] - 1
    inner, ends = interior(N), end_indices(N)
    for _ in range(_INNER_ITERATIONS + 1):
        V, G, K = chain(x, A, sub)
        if N == 1:
            return x, A, V, G, K, np.zeros((E, 0, 2 * NODE))
        K_i = K[:, inner]
        factors = InteriorFactors(K_i[:, :, inner])
        solved = factors.solve(np.concatenate([G[:, inner, None], K_i[:, :, ends]], axis=2))
        X, step = solved[:, :, 1:], solved[:, :, 0].reshape(E, N - 1, NODE)
        size = _step_size(step, length)
        if size < _ROUNDOFF_STEP:
            return x, A, V, G, K, X
        x, A = _moved(x, A, step)
        if size < _INNER_TOLERANCE:
            # the last increment s is tiny: carry the chain to the new interior to first
            # order, G ← G - K[:, i] s and V ← V - G_i·s (errors O(s²) ~ 1e-20 relative;
            # the tangent's, O(s), is far below the outer Newton's tolerance)
            flat = step.reshape(E, -1)
            V = V - np.einsum("ei,ei->e", G[:, inner], flat)
            G = G - np.einsum("eij,ej->ei", K[:, :, inner], flat)
            return x, A, V, G, K, X
        x, A = _chord_steps(x, A, sub, length, factors, size)
    worst = names[int(np.argmax(np.abs(step).reshape(E, -1).max(axis=1)))]
    raise ConvergenceError(
        f"beam `{worst}`: its interior did not reach equilibrium in {_INNER_ITERATIONS} Newton steps "
        "(the deflection is beyond what the beam model can follow)"
    )


def consistent_mass(x: np.ndarray, A: np.ndarray, l0: np.ndarray, mass_per_length, polar_per_length):
    """Consistent mass of sub-elements over their nodes' (velocity, angular velocity),
    global axes, (E, N, 12, 12) [kg, kg m, kg m²]: linear axial and torsional
    shapes, cubic Hermite transverse shapes across the thickness and the height
    (the planar sub-element's in each plane), in the frame (e₁, e₂, e₃) of the chord.

    ``mass_per_length`` ρA [kg/m] and ``polar_per_length`` ρ(I_t + I_h) [kg m]
    are per sub-element (E, N)."""
    d = x[:, 1:] - x[:, :-1]
    e1 = d / np.linalg.norm(d, axis=-1, keepdims=True)
    n = np.cross(e1, 0.5 * (A[:, :-1, :, 1] + A[:, 1:, :, 1]))
    e3 = n / np.linalg.norm(n, axis=-1, keepdims=True)
    e2 = np.cross(e3, e1)
    frame = np.stack([e1, e2, e3], axis=-2)  # rows: local axes in global
    m = mass_per_length * l0
    local = np.zeros(l0.shape + (12, 12))
    for a, b, value in ((0, 0, 1 / 3), (0, 6, 1 / 6), (6, 6, 1 / 3)):
        local[..., a, b] = local[..., b, a] = m * value
        local[..., 3 + a, 3 + b] = local[..., 3 + b, 3 + a] = polar_per_length * l0 * value
    table = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]], float)
    powers = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    # across the thickness: (u₂, r₃) at each end; across the height: (u₃, -r₂)
    planes = (([1, 5, 7, 11], [1, 1, 1, 1]), ([2, 4, 8, 10], [1, -1, 1, -1]))
    for idx, sign in planes:
        for i, p in enumerate(idx):
            for j, r in enumerate(idx):
                local[..., p, r] += sign[i] * sign[j] * m / 420 * table[i, j] * l0 ** powers[i, j]
    T = np.zeros(l0.shape + (12, 12))
    for k in range(4):
        T[..., 3 * k : 3 * k + 3, 3 * k : 3 * k + 3] = frame
    return T.swapaxes(-1, -2) @ local @ T
