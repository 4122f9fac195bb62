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
rotation w (the triad turned to exp(ŵ)A) are exact, through second-order
jets (:mod:`flexnet.model.elements.jets`); the triads are updated by the
exponential map, so finite rotations of the nodes are exact.
"""

from __future__ import annotations

import numpy as np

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


def _turned(w: list[Jet], a: np.ndarray) -> tuple:
    """(I + ŵ + ŵ²/2) a for jets w and vectors a (B, 3): exp(ŵ)a to second order."""
    av = (a[:, 0], a[:, 1], a[:, 2])
    wa = cross(w, av)
    wwa = cross(w, wa)
    return tuple(av[k] + wa[k] + 0.5 * wwa[k] for k in range(3))


def _angle(opposite, adjacent) -> Jet:
    return (opposite / adjacent).arctan()


def _local(xi, xj, Ai, Aj, l0):
    """Chord length, the four bending angles and the twist of sub-elements (jets)."""
    seeds = Jet.seeds(np.concatenate([xi, np.zeros_like(xi), xj, np.zeros_like(xj)], axis=1))
    pi, wi, pj, wj = seeds[0:3], seeds[3:6], seeds[6:9], seeds[9:12]
    a1i, a2i = _turned(wi, Ai[:, :, 0]), _turned(wi, Ai[:, :, 1])
    a1j, a2j = _turned(wj, Aj[:, :, 0]), _turned(wj, Aj[:, :, 1])
    d = tuple(pj[k] - pi[k] for k in range(3))
    length = dot(d, d).sqrt()
    e1 = tuple(c / length for c in d)
    n = cross(e1, tuple(0.5 * (a2i[k] + a2j[k]) for k in range(3)))
    size = dot(n, n).sqrt()
    e3 = tuple(c / size for c in n)
    e2 = cross(e3, e1)
    ci, cj = dot(e1, a1i), dot(e1, a1j)
    thickness_angles = (_angle(dot(e2, a1i), ci), _angle(dot(e2, a1j), cj))
    height_angles = (_angle(dot(e3, a1i), ci), _angle(dot(e3, a1j), cj))
    phi_i, phi_j = _angle(dot(e3, a2i), dot(e2, a2i)), _angle(dot(e3, a2j), dot(e2, a2j))
    return length, thickness_angles, height_angles, (phi_i, phi_j)


def sub_elements(x: np.ndarray, A: np.ndarray, sub: tuple):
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
    """
    E, N = x.shape[0], x.shape[1] - 1
    l0, EA, EIt, EIh, GJ = (np.asarray(v).reshape(-1) for v in sub)
    flat = (
        x[:, :-1].reshape(-1, 3),
        x[:, 1:].reshape(-1, 3),
        A[:, :-1].reshape(-1, 3, 3),
        A[:, 1:].reshape(-1, 3, 3),
    )
    length, (ti, tj), (hi, hj), (phi_i, phi_j) = _local(*flat, l0)
    # the chain rule in two stages: the seven local deformations' jets over the
    # twelve node coordinates, then the energy's jet over the seven (cheaper
    # than carrying 12 × 12 Hessians through the energy's arithmetic)
    local = (length, ti, tj, hi, hj, phi_i, phi_j)
    Jl = np.stack([q.gradient for q in local], axis=1)  # (B, 7, 12)
    Hl = np.stack([q.hessian for q in local], axis=1)  # (B, 7, 12, 12)
    U = _local_energy(Jet.seeds(np.stack([q.value for q in local], axis=1)), l0, (EA, EIt, EIh, GJ))
    g = np.einsum("bk,bki->bi", U.gradient, Jl)
    H = Jl.swapaxes(1, 2) @ U.hessian @ Jl + np.einsum("bk,bkij->bij", U.gradient, Hl)
    return U.value.reshape(E, N), g.reshape(E, N, 12), H.reshape(E, N, 12, 12)


def _local_energy(local: list[Jet], l0: np.ndarray, stiffness: tuple) -> Jet:
    """The sub-element's energy [J] from its chord length and end angles (module notes)."""
    EA, EIt, EIh, GJ = stiffness
    length, ti, tj, hi, hj, phi_i, phi_j = local
    twist = phi_j - phi_i
    eps = (length - l0) / l0 + (_bow(ti, tj) + _bow(hi, hj)) * (1 / 30)
    V = 0.5 * (EA * l0) * (eps * eps) + _bend(ti, tj) * (EIt / l0) + _bend(hi, hj) * (EIh / l0)
    V = V + 0.5 * (GJ / l0) * (twist * twist)
    return V + _coupling((ti, tj), (hi, hj), (phi_i, twist), (EIt, EIh, GJ), l0)


_GAUSS = np.polynomial.legendre.leggauss(4)


def _coupling(t, h, phi, stiffness, l0):
    """The third-order terms of the material curvatures inside a sub-element bent
    on its cubic shapes: ½∫[EI_t v''(φw'' - w'φ') + EI_h w''(v'φ' - φv'') + GJ φ'(w'v'' - v'w'')] ds."""
    EIt, EIh, GJ = stiffness
    total = 0.0
    for x, weight in zip(*_GAUSS):
        xi = 0.5 * (x + 1)
        d1 = (1 - 4 * xi + 3 * xi**2, 3 * xi**2 - 2 * xi)
        d2 = (6 * xi - 4, 6 * xi - 2)
        a = t[0] * d2[0] + t[1] * d2[1]
        b = h[0] * d2[0] + h[1] * d2[1]
        A = t[0] * d1[0] + t[1] * d1[1]
        B = h[0] * d1[0] + h[1] * d1[1]
        f = phi[0] + phi[1] * xi
        tau = phi[1]
        term = (
            (a * b * f) * (EIt - EIh)
            - (a * B * tau) * EIt
            + (b * A * tau) * EIh
            + (tau * (B * a - A * b)) * GJ
        )
        total = term * (0.25 * weight) + total
    return total / l0


def section_forces(x: np.ndarray, A: np.ndarray, sub: tuple) -> dict[str, np.ndarray]:
    """The forces in every sub-element of chains at node states x, A (E, N+1, …):
    the axial force N [N] (tension positive, EA·ε), the end moments across the
    thickness and across the height [N m], (EI/ℓ₀)(4θᵢ + 2θⱼ) and (EI/ℓ₀)(2θᵢ + 4θⱼ),
    each (E, N, 2), and the torque GJ τ/ℓ₀ [N m] (E, N)."""
    E, N = x.shape[0], x.shape[1] - 1
    l0, EA, EIt, EIh, GJ = (np.asarray(v).reshape(-1) for v in sub)
    flat = (
        x[:, :-1].reshape(-1, 3),
        x[:, 1:].reshape(-1, 3),
        A[:, :-1].reshape(-1, 3, 3),
        A[:, 1:].reshape(-1, 3, 3),
    )
    length, (ti, tj), (hi, hj), (phi_i, phi_j) = (
        q.value if isinstance(q, Jet) else tuple(p.value for p in q) for q in _local(*flat, l0)
    )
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


def _bow(ti: Jet, tj: Jet) -> Jet:
    """2θᵢ² - θᵢθⱼ + 2θⱼ² (30 × the shortening of the cubic per unit length)."""
    return 2 * (ti * ti) - ti * tj + 2 * (tj * tj)


def _bend(ti: Jet, tj: Jet) -> Jet:
    """2θᵢ² + 2θᵢθⱼ + 2θⱼ² (the cubic's bending energy over EI/ℓ₀)."""
    return 2 * (ti * ti) + 2 * (ti * tj) + 2 * (tj * tj)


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


def chain(x: np.ndarray, A: np.ndarray, sub: tuple):
    """Energy (E,), gradient (E, 6(N+1)) and tangent of whole chains."""
    V, g, H = sub_elements(x, A, sub)
    return V.sum(axis=1), assemble_vector(g), assemble_matrix(H)


def interior(N: int) -> np.ndarray:
    """Indices of the interior nodes' coordinates in a chain of N sub-elements."""
    return np.arange(NODE, NODE * N)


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


def equilibrium(x: np.ndarray, A: np.ndarray, sub: tuple, length: np.ndarray, names: list[str]):
    """Newton on the interior nodes of chains whose end nodes are given in
    ``x``, ``A`` (the interior there is the start): full steps, positions
    additive and triads turned by the exponential map.

    Returns x, A at equilibrium and the chain's V, G, K there.  The step stops
    when the last increment is below 10⁻¹⁰ (relative to the beam's length;
    rotations absolute), its error then the square of that.

    Raises
    ------
    ConvergenceError
        When the interior does not converge (a deflection beyond the model).
    """
    E, N = x.shape[0], x.shape[1] - 1
    inner = interior(N)
    for _ in range(_INNER_ITERATIONS + 1):
        V, G, K = chain(x, A, sub)
        if N == 1:
            return x, A, V, G, K
        step = np.linalg.solve(K[:, inner][:, :, inner], G[:, inner][..., None])[..., 0]
        step = step.reshape(E, N - 1, NODE)
        size = max(
            float(np.max(np.abs(step[..., :3]) / length[:, None, None])), float(np.max(np.abs(step[..., 3:])))
        )
        if size < _ROUNDOFF_STEP:
            return x, A, V, G, K
        x = x.copy()
        A = A.copy()
        x[:, 1:-1] -= step[..., :3]
        A[:, 1:-1] = turn(-step[..., 3:].reshape(-1, 3), A[:, 1:-1].reshape(-1, 3, 3)).reshape(E, N - 1, 3, 3)
        if size < _INNER_TOLERANCE:
            # the last increment s is tiny: carry the chain to the new interior to first
            # order, G ← G - K[:, i] s and V ← V - G_i·s (errors O(s²) ~ 1e-20 relative;
            # the tangent's, O(s), is far below the outer Newton's tolerance)
            flat = step.reshape(E, -1)
            V = V - np.einsum("ei,ei->e", G[:, inner], flat)
            G = G - np.einsum("eij,ej->ei", K[:, :, inner], flat)
            return x, A, V, G, K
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
