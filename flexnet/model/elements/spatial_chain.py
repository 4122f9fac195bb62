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
rotation w (the triad turned to exp(ŵ)A) are exact and in closed form, over
the nine variables the seven local deformations depend on (the chord d and
the end rotations wᵢ, wⱼ): the gradient by reverse mode on 3-vectors, the
tangent from the first-order Jacobians contracted with the same adjoints in a
few batched products (:class:`_Deformations`), the energy's derivatives over
the seven local deformations in closed form; the triads are updated by the
exponential map, so finite rotations of the nodes are exact.

The interior is solved by Newton's steps, each followed by chord steps on the
same tangent that need the gradient alone (a fifth of a full evaluation),
with K_ii factored banded (it couples nodes only to their neighbours).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from flexnet.errors import ConvergenceError
from flexnet.model.elements.rotations import rotation_matrix, turn

__all__ = ["sub_elements", "chain", "equilibrium", "NODE", "torsion_constant", "section_frame"]

#: Coordinates of one node of the chain: position (3) [m] and small rotation (3) [rad].
NODE = 6
#: Half-bandwidth of a chain's interior tangent K_ii: a sub-element couples the 12
#: coordinates of its two nodes, so Kₐᵦ = 0 for |a - b| > 11.
BAND = 2 * NODE - 1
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
#: The same for the tangent's 12 × 12 entries, as flat indices into the 9 × 9 (one gather).
_NODE_PAIRS = (_NODE_FROM[:, None] * _VARIABLES + _NODE_FROM).ravel()
_NODE_PAIR_SIGNS = (_NODE_SIGN[:, None] * _NODE_SIGN).ravel()


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of vectors (B, 3) (numpy's cross, without its overhead: a third of its time)."""
    a0, a1, a2, b0, b1, b2 = a[:, 0], a[:, 1], a[:, 2], b[:, 0], b[:, 1], b[:, 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=1)


def _hat(v: np.ndarray) -> np.ndarray:
    """The cross-product matrices v̂ (B, 3, 3) of vectors v (B, 3): v̂b = v × b."""
    out = np.zeros(v.shape + (3,))
    out[:, 0, 1], out[:, 0, 2], out[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    out[:, 1, 0], out[:, 2, 0], out[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return out


def _unit_curvature(e: np.ndarray, size: np.ndarray, adjoint: np.ndarray) -> np.ndarray:
    """ē·∂²e/∂n² (B, 3, 3) of e = n/|n| (e (B, 3), |n| (B,), ē (B, 3)):
    (3(ē·e)eeᵀ - ēeᵀ - eēᵀ - (ē·e)I)/|n|², from ∂²eᵢ/∂nⱼ∂nₖ = (3eᵢeⱼeₖ - δᵢⱼeₖ - δᵢₖeⱼ - δⱼₖeᵢ)/|n|²."""
    along = np.einsum("bi,bi->b", adjoint, e)[:, None, None]
    outer = adjoint[:, :, None] * e[:, None, :]
    return (
        3 * along * (e[:, :, None] * e[:, None, :]) - outer - outer.swapaxes(1, 2) - along * np.eye(3)
    ) / (size * size)[:, None, None]


#: The angles z = arctan(y/x) of the local deformations after the length (the
#: thickness angles, the height angles, the twist angles φᵢ, φⱼ) as the indices (y, x)
#: of their dot products e_f·aᵥ among the 12 = 3 × 4 of the frame (e₁, e₂, e₃) with
#: the columns (a₁ᵢ, a₁ⱼ, a₂ᵢ, a₂ⱼ), 4f + v; and as 0/1 matrices (6, 12) picking them.
_ANGLES = ((4, 0), (5, 1), (8, 0), (9, 1), (10, 6), (11, 7))
_Y_OF, _X_OF = (np.array([pair[k] for pair in _ANGLES]) for k in (0, 1))
_PICK_Y, _PICK_X = np.eye(12)[_Y_OF], np.eye(12)[_X_OF]
#: The rotation block (wᵢ or wⱼ, from :data:`_VARIABLES`' offset) each column turns with.
_COLUMN_OFFSETS = (3, 6, 3, 6)
#: The first-order rows :meth:`_Deformations.tangent` contracts: ∂z, the angles' y and x,
#: the frame's J_f (f, component) and ∂n.
_ROWS = {"z": slice(0, 7), "y": slice(7, 13), "x": slice(13, 19), "frame": slice(19, 28), "n": slice(28, 31)}


class _Deformations:
    """The local deformations z = (ℓ, θ_tᵢ, θ_tⱼ, θ_hᵢ, θ_hⱼ, φᵢ, φⱼ) of sub-elements
    (``values``, B × 7), with, for weights g = ∂U/∂z (B, 7) of an energy U(z), the
    gradient Σₖ gₖ ∂zₖ (:meth:`gradient`, B × 9) and, built with ``tangent``, the
    Hessian Jᵀ(∂²U/∂z²)J + Σₖ gₖ ∂²zₖ (:meth:`tangent`, B × 9 × 9) over the chord and
    the end rotations (:data:`_VARIABLES`), all in closed form.

    Parameters
    ----------
    xi, xj : (B, 3)
        The end nodes' positions [m].
    Ai, Aj : (B, 3, 3)
        Their triads.
    tangent
        Whether to build the Jacobians the Hessian needs (the gradient needs none).

    Notes
    -----
    The frame and the columns: e₁ = d/ℓ, aᵥ turned by exp(ŵ) at w = 0,
    m = (a₂ᵢ + a₂ⱼ)/2, n = e₁ × m, e₃ = n/|n|, e₂ = e₃ × e₁; the dot products
    s_fv = e_f·aᵥ [1], each angle z = arctan(y/x) of two of them, with
    ∂z/∂(y, x) = (x, -y)/r² and (∂²z/∂y², ∂²z/∂x∂y, ∂²z/∂x²) = (-2xy, y² - x², 2xy)/r⁴
    (r² = x² + y²).

    The gradient runs backward (reverse mode) on 3-vectors alone: the dot products'
    adjoints s̄ = Σₖ gₖ ∂zₖ/∂s give ē_f = Σᵥ s̄_fv aᵥ and āᵥ = Σ_f s̄_fv e_f, then
    ē₃ += e₁ × ē₂, ē₁ += ē₂ × e₃ (through e₂), n̄ = (I - e₃e₃ᵀ)ē₃/|n|, ē₁ += m × n̄,
    m̄ = n̄ × e₁, ā₂ += m̄/2; so ∂U/∂d = (I - e₁e₁ᵀ)ē₁/ℓ + g_ℓ e₁ and ∂U/∂w = Σ aᵥ × āᵥ
    over the columns turning with w (∂a/∂w = -â).

    The Hessian is the first-order Jacobians (B, 3, 9) contracted with those adjoints
    (reverse over forward mode): ∂e₁/∂d = P = (I - e₁e₁ᵀ)/ℓ, ∂aᵥ/∂w = -âᵥ,
    ∂n = ê₁∂m - m̂∂e₁, ∂e₃ = (I - e₃e₃ᵀ)∂n/|n|, ∂e₂ = ê₃∂e₁ - ê₁∂e₃, ∂s_fv = J_fᵀaᵥ + J_vᵀe_f.
    Each operation adds its own second derivative once: the angles
    Σₐ gₐ[∂y ∂x] (∂²z/∂(y, x)²) [∂y ∂x]ᵀ, a bilinear c(u, v) = uᵀCv with adjoint
    weight the terms J_uᵀ C J_v + (J_uᵀ C J_v)ᵀ (C = I for a dot product, -ĉ̄ for a
    cross product u × v with adjoint c̄), the normalization J_nᵀ(ē₃·∂²e₃)J_n
    (:func:`_unit_curvature`), the chord ē₁·∂²e₁ + g_ℓ P, and each column
    ½(āaᵀ + aāᵀ) - (ā·a)I, the second derivative of (I + ŵ + ŵ²/2)a contracted with ā.
    """

    def __init__(self, xi: np.ndarray, xj: np.ndarray, Ai: np.ndarray, Aj: np.ndarray, tangent: bool = True):
        d = xj - xi
        self.length = np.sqrt(np.einsum("bi,bi->b", d, d))
        self.columns = np.stack([Ai[:, :, 0], Aj[:, :, 0], Ai[:, :, 1], Aj[:, :, 1]], axis=1)  # (B, 4, 3)
        self.m = 0.5 * (self.columns[:, 2] + self.columns[:, 3])
        # a collapsed sub-element (zero chord, or its section turned onto the chord) has no
        # frame: its NaNs make the residual non-finite, which the solvers report
        with np.errstate(invalid="ignore", divide="ignore"):
            self.e1 = d / self.length[:, None]
            n = _cross(self.e1, self.m)
            self.size = np.sqrt(np.einsum("bi,bi->b", n, n))
            self.e3 = n / self.size[:, None]
        self.frame = np.stack([self.e1, _cross(self.e3, self.e1), self.e3], axis=1)  # (B, 3, 3)
        dots = (self.frame @ self.columns.swapaxes(1, 2)).reshape(-1, 12)
        self.y, self.x = dots[:, _Y_OF], dots[:, _X_OF]
        self.r2 = self.x * self.x + self.y * self.y
        self.values = np.concatenate([self.length[:, None], np.arctan(self.y * (1.0 / self.x))], axis=1)
        if tangent:
            self._jacobians()

    def _jacobians(self) -> None:
        """The first-order Jacobians over :data:`_VARIABLES`, as the rows of one array
        (B, 31, 9) that :meth:`tangent` contracts at once (:data:`_ROWS`): ∂z (7), the
        angles' dot products y and x (6 each), the frame J_f (3 × 3) and ∂n (3)."""
        B, e1, e3 = len(self.e1), self.e1, self.e3
        self.project = (np.eye(3) - e1[:, :, None] * e1[:, None, :]) / self.length[:, None, None]
        self.hats = _hat(self.columns.reshape(-1, 3)).reshape(B, 4, 3, 3)
        self.hats_m = np.concatenate([self.hats[:, 2], self.hats[:, 3]], axis=2)  # (â₂ᵢ, â₂ⱼ), (B, 3, 6)
        hat_e1 = _hat(e1)
        self.rows = np.zeros((B, _ROWS["n"].stop, _VARIABLES))
        J, Y, X, Jf, Jn = (self.rows[:, _ROWS[k]] for k in ("z", "y", "x", "frame", "n"))
        Jn[:, :, :3] = -_hat(self.m) @ self.project
        Jn[:, :, 3:] = -0.5 * hat_e1 @ self.hats_m
        J1, J2, J3 = Jf[:, 0:3], Jf[:, 3:6], Jf[:, 6:9]
        J1[:, :, :3] = self.project
        J3[:] = (np.eye(3) - e3[:, :, None] * e3[:, None, :]) / self.size[:, None, None] @ Jn
        J2[:] = -hat_e1 @ J3
        J2[:, :, :3] += _hat(e3) @ self.project
        grads = self.columns[:, None] @ Jf.reshape(B, 3, 3, _VARIABLES)  # (B, 3, 4, 9): J_fᵀaᵥ
        turned = self.hats @ self.frame.swapaxes(1, 2)[:, None]  # (B, 4, 3, 3): J_vᵀe_f = aᵥ × e_f
        for v, offset in enumerate(_COLUMN_OFFSETS):
            grads[:, :, v, offset : offset + 3] += turned[:, v].swapaxes(1, 2)
        grads = grads.reshape(B, 12, _VARIABLES)
        Y[:], X[:] = grads[:, _Y_OF], grads[:, _X_OF]
        J[:, 0, :3] = e1
        J[:, 1:] = (self.x[:, :, None] * Y - self.y[:, :, None] * X) / self.r2[:, :, None]
        self.jacobian = J

    def _adjoints(self, g: np.ndarray) -> dict[str, np.ndarray]:
        """The adjoints (class notes) of the dot products s̄ (B, 3, 4), of e₁, e₂ and n
        (B, 3) and of the columns (B, 4, 3), for weights g = ∂U/∂z (B, 7)."""
        B, e1, e3 = len(g), self.e1, self.e3
        along_y, along_x = g[:, 1:] * self.x / self.r2, -g[:, 1:] * self.y / self.r2
        dots = (along_y @ _PICK_Y + along_x @ _PICK_X).reshape(B, 3, 4)
        frame_bar = dots @ self.columns  # ē_f = Σᵥ s̄_fv aᵥ
        column_bar = dots.swapaxes(1, 2) @ self.frame  # āᵥ = Σ_f s̄_fv e_f
        e2_bar = frame_bar[:, 1]
        e3_bar = frame_bar[:, 2] + _cross(e1, e2_bar)
        n_bar = (e3_bar - e3 * np.einsum("bi,bi->b", e3, e3_bar)[:, None]) / self.size[:, None]
        e1_bar = frame_bar[:, 0] + _cross(e2_bar, e3) + _cross(self.m, n_bar)
        column_bar[:, 2:] += 0.5 * _cross(n_bar, e1)[:, None]
        return {"dots": dots, "e1": e1_bar, "e2": e2_bar, "e3": e3_bar, "n": n_bar, "columns": column_bar}

    def gradient(self, g: np.ndarray, adjoints: dict | None = None) -> np.ndarray:
        """Σₖ gₖ ∂zₖ (B, 9) for weights g = ∂U/∂z (B, 7) (class notes)."""
        adjoints = self._adjoints(g) if adjoints is None else adjoints
        e1, e1_bar = self.e1, adjoints["e1"]
        out = np.empty((len(g), _VARIABLES))
        out[:, :3] = (e1_bar - e1 * np.einsum("bi,bi->b", e1, e1_bar)[:, None]) / self.length[:, None]
        out[:, :3] += g[:, :1] * e1
        turned = _cross(self.columns.reshape(-1, 3), adjoints["columns"].reshape(-1, 3)).reshape(-1, 4, 3)
        out[:, 3:6], out[:, 6:] = turned[:, 0] + turned[:, 2], turned[:, 1] + turned[:, 3]
        return out

    def tangent(self, g: np.ndarray, G: np.ndarray, adjoints: dict | None = None) -> np.ndarray:
        """Jᵀ G J + Σₖ gₖ ∂²zₖ (B, 9, 9) for g = ∂U/∂z (B, 7) and G = ∂²U/∂z² (B, 7, 7):
        the Hessian of U over the chord and the end rotations (class notes), as
        S + Sᵀ with S = Lᵀ R, L the first-order rows (:meth:`_jacobians`) and R what
        each is contracted with (the symmetric terms halved)."""
        adjoints = self._adjoints(g) if adjoints is None else adjoints
        e1, e3 = self.e1, self.e3
        weights = 0.5 * g[:, 1:] / (self.r2 * self.r2)
        xy, square = (
            (2 * self.x * self.y * weights)[:, :, None],
            ((self.y**2 - self.x**2) * weights)[:, :, None],
        )
        J, Y, X, Jn = (self.rows[:, _ROWS[k]] for k in ("z", "y", "x", "n"))
        right = np.empty_like(self.rows)
        right[:, _ROWS["z"]] = 0.5 * (G @ J)
        right[:, _ROWS["y"]] = square * X - xy * Y
        right[:, _ROWS["x"]] = square * Y + xy * X
        right[:, _ROWS["frame"]] = self._frame_rows(adjoints)
        right[:, _ROWS["n"]] = 0.5 * _unit_curvature(e3, self.size, adjoints["e3"]) @ Jn
        S = self.rows.swapaxes(1, 2) @ right
        H = S + S.swapaxes(1, 2)
        H[:, :3, :3] += _unit_curvature(e1, self.length, adjoints["e1"]) + g[:, 0, None, None] * self.project
        bar = adjoints["columns"]
        along = np.einsum("bvc,bvc->bv", bar, self.columns)
        outer = bar[:, :, :, None] * self.columns[:, :, None, :]
        turned = 0.5 * (outer + outer.swapaxes(2, 3)) - along[:, :, None, None] * np.eye(3)
        H[:, 3:6, 3:6] += turned[:, 0] + turned[:, 2]
        H[:, 6:, 6:] += turned[:, 1] + turned[:, 3]
        return H

    def _frame_rows(self, adjoints: dict) -> np.ndarray:
        """What the frame's Jacobians J_f are contracted with (B, 9, 9): the dot products'
        Σᵥ s̄_fv J_v (J_v = -âᵥ in its rotation's block), e₂ = e₃ × e₁'s -ē₂^ J₁ (J₃'s rows)
        and n = e₁ × m's -n̄^ J_m (J₁'s rows; J_m = -½(â₂ᵢ, â₂ⱼ) in the rotations' blocks)."""
        B, dots, columns = len(self.e1), adjoints["dots"], self.columns
        sums = np.stack(
            [
                dots[:, :, 0, None] * columns[:, None, 0] + dots[:, :, 2, None] * columns[:, None, 2],
                dots[:, :, 1, None] * columns[:, None, 1] + dots[:, :, 3, None] * columns[:, None, 3],
            ],
            axis=1,
        )  # (B, 2, 3, 3): Σᵥ s̄_fv aᵥ over the columns turning with wᵢ, then wⱼ, for f = 0, 1, 2
        hats = _hat(sums.reshape(-1, 3)).reshape(B, 2, 9, 3)
        out = np.empty((B, 9, _VARIABLES))
        out[:, :, 3:6], out[:, :, 6:] = -hats[:, 0], -hats[:, 1]
        out[:, :6, :3] = 0.0
        out[:, 6:, :3] = -_hat(adjoints["e2"]) @ self.project
        out[:, :3, 3:] += 0.5 * _hat(adjoints["n"]) @ self.hats_m
        return out


def _local_values(xi, xj, Ai, Aj):
    """The chord length, the bending angles across the thickness (θ_tᵢ, θ_tⱼ) and the
    height (θ_hᵢ, θ_hⱼ) and the twist angles (φᵢ, φⱼ) of sub-elements (arrays)."""
    z = _Deformations(xi, xj, Ai, Aj, tangent=False).values.T
    return z[0], (z[1], z[2]), (z[3], z[4]), (z[5], z[6])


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
    local = _Deformations(*_flat_ends(x, A), tangent)
    V, dU, ddU = _local_energy(local.values, l0, (EA, EIt, EIh, GJ), tangent)
    adjoints = local._adjoints(dU)
    # back to the node coordinates: d = xⱼ - xᵢ
    g = local.gradient(dU, adjoints)[:, _NODE_FROM] * _NODE_SIGN
    if not tangent:
        return V.reshape(E, N), g.reshape(E, N, 12), None
    H = local.tangent(dU, ddU, adjoints)
    H = H.reshape(-1, _VARIABLES * _VARIABLES)[:, _NODE_PAIRS] * _NODE_PAIR_SIGNS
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


def _local_energy(local: np.ndarray, l0: np.ndarray, stiffness: tuple, tangent: bool = True):
    """The sub-elements' energy V [J] over their local deformations z = (ℓ, θ_tᵢ, θ_tⱼ,
    θ_hᵢ, θ_hⱼ, φᵢ, φⱼ) (B, 7), with its gradient (B, 7) and Hessian (B, 7, 7; None
    without ``tangent``) in closed form: V = ½EAℓ₀ε² + Σ_planes (EI/ℓ₀)(2θᵢ² + 2θᵢθⱼ + 2θⱼ²)
    + ½(GJ/ℓ₀)τ² + Σ Tₚ_qᵣ tₚh_qφᵣ (:func:`_coupling_tensors`), ε and τ of the module notes."""
    EA, EIt, EIh, GJ = stiffness
    B = len(local)
    t, h, phi = local[:, 1:3], local[:, 3:5], local[:, 5:7]
    d_eps = np.zeros((B, 7))
    d_eps[:, 0] = 1 / l0
    d_eps[:, 1:3], d_eps[:, 3:5] = t @ _BOW, h @ _BOW
    # (2θᵢ² - θᵢθⱼ + 2θⱼ²)/30 = ½ θᵀ _BOW θ in each plane
    eps = (local[:, 0] - l0) / l0 + 0.5 * np.einsum("bi,bi->b", local[:, 1:5], d_eps[:, 1:5])
    T = (np.stack([EIt - EIh, EIt, EIh, GJ], axis=1) / l0[:, None]) @ _COUPLING.reshape(4, 8)
    T = T.reshape(B, 2, 2, 2)
    th = T[..., 0] * phi[:, 0, None, None] + T[..., 1] * phi[:, 1, None, None]  # Σᵣ Tₚ_qᵣφᵣ
    hp = T[:, 0] * t[:, 0, None, None] + T[:, 1] * t[:, 1, None, None]  # Σₚ Tₚ_qᵣtₚ
    Tt = th[:, :, 0] * h[:, 0, None] + th[:, :, 1] * h[:, 1, None]
    Th = th[:, 0] * t[:, 0, None] + th[:, 1] * t[:, 1, None]
    Tp = hp[:, 0] * h[:, 0, None] + hp[:, 1] * h[:, 1, None]
    axial, bend_t, bend_h, torsion = EA * l0, EIt / l0, EIh / l0, GJ / l0
    twist = phi[:, 1] - phi[:, 0]
    bent_t, bent_h = t @ _BEND, h @ _BEND
    V = 0.5 * (
        axial * eps * eps
        + bend_t * np.einsum("bi,bi->b", t, bent_t)
        + bend_h * np.einsum("bi,bi->b", h, bent_h)
        + torsion * twist * twist
    ) + np.einsum("bp,bp->b", Tt, t)
    force = axial * eps
    g = force[:, None] * d_eps
    g[:, 1:3] += bend_t[:, None] * bent_t + Tt
    g[:, 3:5] += bend_h[:, None] * bent_h + Th
    g[:, 5] += Tp[:, 0] - torsion * twist
    g[:, 6] += Tp[:, 1] + torsion * twist
    if not tangent:
        return V, g, None
    H = axial[:, None, None] * (d_eps[:, :, None] * d_eps[:, None, :])
    for rows, inertia in ((slice(1, 3), bend_t), (slice(3, 5), bend_h)):
        H[:, rows, rows] += force[:, None, None] * _BOW + inertia[:, None, None] * _BEND
    H[:, 5:7, 5:7] += torsion[:, None, None] * np.array([[1.0, -1.0], [-1.0, 1.0]])
    tp = T[:, :, 0] * h[:, 0, None, None] + T[:, :, 1] * h[:, 1, None, None]  # Σ_q Tₚ_qᵣh_q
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
    """Energy (E,), gradient (E, 6(N+1)) and tangent (:class:`ChainTangent`; None
    without ``tangent``) of whole chains."""
    V, g, H = sub_elements(x, A, sub, tangent)
    return V.sum(axis=1), assemble_vector(g), None if H is None else ChainTangent(H)


def _local_band_indices() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where a sub-element's 12 × 12 block H lands in LAPACK's upper band storage of
    half-bandwidth :data:`BAND` over its own 12 columns: lb[r, b] = H[a, b] with
    a = r + b - BAND, for 0 ≤ a ≤ b (``valid``)."""
    r, b = np.meshgrid(np.arange(BAND + 1), np.arange(2 * NODE), indexing="ij")
    a = r + b - BAND
    return np.maximum(a, 0), b, a >= 0


_LOCAL_ROWS, _LOCAL_COLUMNS, _LOCAL_VALID = _local_band_indices()


class ChainTangent:
    """The tangent of chains held as their sub-elements' 12 × 12 blocks H (E, N, 12,
    12) over (xᵢ, wᵢ, xⱼ, wⱼ): the assembled K (E, 6(N+1), 6(N+1)) couples a node to
    its neighbours alone, so its parts are read from the blocks without forming it
    (the interior's band for LAPACK, the interior-to-ends and the ends' blocks)."""

    def __init__(self, H: np.ndarray):
        self.H = H
        self._band: np.ndarray | None = None

    @property
    def segments(self) -> int:
        return self.H.shape[1]

    def band(self) -> np.ndarray:
        """The interior block K_ii (n = 6(N-1) square) in LAPACK's upper band storage
        (E, BAND + 1, n), ab[BAND + i - j, j] = K_ii[i, j]; zero outside the matrix.
        Sub-element k fills the chain's columns 6k … 6k + 11, so the even ones and the
        odd ones each fill disjoint columns: two sums, no loop over the sub-elements."""
        if self._band is None:
            E, N = self.H.shape[:2]
            local = np.where(_LOCAL_VALID, self.H[:, :, _LOCAL_ROWS, _LOCAL_COLUMNS], 0.0)
            local[:, 0] *= _LOCAL_ROWS >= NODE  # rows of the end node 0 are outside K_ii
            out = np.zeros((E, BAND + 1, NODE * (N + 1)))
            for first in (0, 1):
                blocks = local[:, first::2].transpose(0, 2, 1, 3).reshape(E, BAND + 1, -1)
                start = NODE * first
                out[:, :, start : start + blocks.shape[2]] += blocks
            self._band = out[:, :, NODE : NODE * N]
        return self._band

    def interior_ends(self) -> np.ndarray:
        """K_ie (E, n, 12): the interior's coupling to the end nodes (0, then N), through
        the first and the last sub-element alone."""
        E, N = self.H.shape[:2]
        out = np.zeros((E, NODE * (N - 1), 2 * NODE))
        out[:, :NODE, :NODE] = self.H[:, 0, NODE:, :NODE]
        out[:, NODE * (N - 2) :, NODE:] += self.H[:, -1, :NODE, NODE:]
        return out

    def end_block(self) -> np.ndarray:
        """K_ee (E, 12, 12) over the end nodes (0, then N)."""
        if self.segments == 1:
            return self.H[:, 0]
        out = np.zeros((len(self.H), 2 * NODE, 2 * NODE))
        out[:, :NODE, :NODE] = self.H[:, 0, :NODE, :NODE]
        out[:, NODE:, NODE:] = self.H[:, -1, NODE:, NODE:]
        return out

    def times_interior(self, step: np.ndarray) -> np.ndarray:
        """K[:, :, interior] s (E, 6(N+1)) for interior increments s (E, N-1, 6)."""
        E, N = self.H.shape[:2]
        nodes = np.zeros((E, N + 1, NODE))
        nodes[:, 1:N] = step.reshape(E, N - 1, NODE)
        pairs = np.concatenate([nodes[:, :-1], nodes[:, 1:]], axis=2)  # (E, N, 12)
        return assemble_vector(np.einsum("enab,enb->ena", self.H, pairs))

    def dense(self) -> np.ndarray:
        """The assembled K (E, 6(N+1), 6(N+1))."""
        return assemble_matrix(self.H)

    def subset(self, index: np.ndarray) -> ChainTangent:
        """The tangents of the chains at ``index``."""
        out = ChainTangent(self.H[index])
        out._band = None if self._band is None else self._band[index]
        return out

    @classmethod
    def joined(cls, count: int, parts: list[tuple[np.ndarray, ChainTangent]]) -> ChainTangent:
        """The tangents of ``count`` chains from parts (chain indices, their tangents)."""
        H = np.empty((count,) + parts[0][1].H.shape[1:])
        for index, part in parts:
            H[index] = part.H
        return cls(H)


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


def upper_band(K: np.ndarray) -> np.ndarray:
    """The upper band of square matrices K (E, n, n) in LAPACK's storage (E, BAND + 1, n):
    ab[BAND + i - j, j] = K[i, j] for j - BAND ≤ i ≤ j (zero outside the matrix)."""
    n = K.shape[1]
    rows = np.arange(n)[None, :] - BAND + np.arange(BAND + 1)[:, None]
    columns = np.broadcast_to(np.arange(n)[None, :], rows.shape)
    inside = rows >= 0
    return np.where(inside, K[:, np.where(inside, rows, 0), columns], 0.0)


class InteriorFactors:
    """The chains' interior tangents K_ii factored for solves, from their upper bands
    ``band`` (E, BAND + 1, n): banded Cholesky (LAPACK dpbtrf, O(n·BAND²) against a
    dense LU's O(n³)) of each symmetric K_ii, or where one is not positive definite
    (an interior beyond its own buckling) that matrix itself, ``dense(e)``, for a
    dense LU at each solve."""

    def __init__(self, band: np.ndarray, dense: Callable[[int], np.ndarray]):
        self.band = band
        self.factors: list[np.ndarray | None] = []
        for ab in band:
            factor, info = dpbtrf(ab)
            self.factors.append(factor if info == 0 else None)
        self.definite = np.array([factor is not None for factor in self.factors])
        # each chain's dense K_ii as (the function that builds it, its index there):
        # subsets and joins pick from these, so they never nest
        self.sources = [(dense, e) for e in range(len(band))]

    def dense(self, e: int) -> np.ndarray:
        """The dense K_ii of chain e."""
        build, index = self.sources[e]
        return build(index)

    @classmethod
    def of(cls, tangent: ChainTangent) -> InteriorFactors:
        """The factors of chains' interiors from their :class:`ChainTangent`."""
        inner, built = interior(tangent.segments), {}

        def dense(e: int) -> np.ndarray:  # built once per chain: a solve may ask again
            if e not in built:
                built[e] = tangent.subset([e]).dense()[0][inner, inner]
            return built[e]

        return cls(tangent.band(), dense)

    @classmethod
    def of_matrices(cls, K_ii: np.ndarray) -> InteriorFactors:
        """The factors of dense interior matrices K_ii (E, n, n)."""
        return cls(upper_band(K_ii), K_ii.__getitem__)

    @classmethod
    def _picked(cls, band: np.ndarray, factors: list, sources: list) -> InteriorFactors:
        out = cls.__new__(cls)
        out.band, out.factors, out.sources = band, factors, sources
        out.definite = np.array([factor is not None for factor in factors], bool)
        return out

    @classmethod
    def joined(cls, count: int, parts: list[tuple[np.ndarray, InteriorFactors]]) -> InteriorFactors:
        """The factors of ``count`` chains from parts (chain indices, their factors)."""
        band = np.empty((count,) + parts[0][1].band.shape[1:])
        factors, sources = [None] * count, [None] * count
        for index, part in parts:
            band[index] = part.band
            for k, e in enumerate(index):
                factors[e], sources[e] = part.factors[k], part.sources[k]
        return cls._picked(band, factors, sources)

    def subset(self, index: np.ndarray) -> InteriorFactors:
        """The factors of the chains at ``index``."""
        return self._picked(
            self.band[index], [self.factors[k] for k in index], [self.sources[k] for k in index]
        )

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """K_ii⁻¹ rhs for each chain, rhs (E, n, k).

        Raises
        ------
        numpy.linalg.LinAlgError
            Where a K_ii that is not positive definite is singular."""
        out = np.empty_like(rhs)
        for e, factor in enumerate(self.factors):
            out[e] = np.linalg.solve(self.dense(e), rhs[e]) if factor is None else dpbtrs(factor, rhs[e])[0]
        return out


def _step_sizes(step: np.ndarray, length: np.ndarray) -> np.ndarray:
    """Each chain's largest increment of its interior nodes (E, N-1, 6): positions
    relative to the beam's length, rotations [rad]."""
    return np.maximum(np.abs(step[..., :3]).max(axis=(1, 2)) / length, np.abs(step[..., 3:]).max(axis=(1, 2)))


def _step_size(step: np.ndarray, length: np.ndarray) -> float:
    """The largest increment of all chains' interior nodes (:func:`_step_sizes`)."""
    return float(_step_sizes(step, length).max())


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
    alone (:meth:`_Deformations.gradient`), a fifth of a full evaluation's cost.  They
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


def _carried(V, G, K: ChainTangent, step, inner):
    """The chain's energy and gradient carried to an interior moved by -step to first
    order, V ← V - G_i·s and G ← G - K[:, i] s (errors O(s²))."""
    flat = step.reshape(len(G), -1)
    return V - np.einsum("ei,ei->e", G[:, inner], flat), G - K.times_interior(step)


def kept_tangent(x, A, sub: tuple, length: np.ndarray, factors: InteriorFactors, K: ChainTangent):
    """The interiors predicted at x, A checked by the gradient alone against tangents
    K kept from states their ends have barely left (and their interior
    ``factors``): (x, A, V, G) with the last increment applied and carried
    (:func:`_carried`), and which chains that increment left below the Newton
    tolerance (E) bool, the others for :func:`equilibrium` to take."""
    E, N = x.shape[0], x.shape[1] - 1
    inner = interior(N)
    V, G, _ = chain(x, A, sub, tangent=False)
    try:
        step = factors.solve(G[:, inner, None])[..., 0].reshape(E, N - 1, NODE)
    except np.linalg.LinAlgError:
        return x, A, V, G, np.zeros(E, bool)
    x, A = _moved(x, A, step)
    return (x, A, *_carried(V, G, K, step, inner), _step_sizes(step, length) < _INNER_TOLERANCE)


def _singular(names: list[str], factors: InteriorFactors) -> ConvergenceError:
    """The error of a chain whose interior tangent is singular (the first of the
    chains that are not positive definite)."""
    worst = names[int(np.argmin(factors.definite))]
    return ConvergenceError(
        f"beam `{worst}`: the stiffness of its interior is singular, so it has no equilibrium to follow "
        "(a leaf at its buckling load, or dimensions and moduli beyond what double precision represents)"
    )


def equilibrium(x: np.ndarray, A: np.ndarray, sub: tuple, length: np.ndarray, names: list[str]):
    """Newton on the interior nodes of chains whose end nodes are given in
    ``x``, ``A`` (the interior there is the start): full steps, positions
    additive and triads turned by the exponential map, each followed by chord
    steps (:func:`_chord_steps`) until the next is below the tolerance.

    Returns x, A at equilibrium, the chain's V, G, K there, the interior's static
    response to its ends, X = K_ii⁻¹ K_ie (E, 6(N-1), 12), solved with each step,
    and the :class:`InteriorFactors` of K_ii (``definite``: whether each is
    positive definite, its banded Cholesky succeeded: the interior is a stable
    equilibrium).
    The step stops when the last increment is below 10⁻¹⁰ (relative to the beam's
    length; rotations absolute), its error then the square of that.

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
            return x, A, V, G, K, np.zeros((E, 0, 2 * NODE)), None
        factors = InteriorFactors.of(K)
        try:
            solved = factors.solve(np.concatenate([G[:, inner, None], K.interior_ends()], axis=2))
        except np.linalg.LinAlgError:
            raise _singular(names, factors) from None
        X, step = solved[:, :, 1:], solved[:, :, 0].reshape(E, N - 1, NODE)
        size = _step_size(step, length)
        if size < _ROUNDOFF_STEP:
            return x, A, V, G, K, X, factors
        x, A = _moved(x, A, step)
        if size < _INNER_TOLERANCE:
            # the last increment s is tiny: carry the chain to the new interior to first
            # order (errors O(s²) ~ 1e-20 relative; the tangent's, O(s), is far below
            # the outer Newton's tolerance)
            return (x, A, *_carried(V, G, K, step, inner), K, X, factors)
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
