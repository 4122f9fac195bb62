"""A slender elastic beam at any orientation, large deflection, axial
compliance: the ``beam`` element, and parallelograms built of two of them
(``model: beams``).

The beam is clamped at ``start`` to stage ``a`` and at ``end`` to stage ``b``
(global points at rest [m]); its ends follow the stages as rigid-body points
and turn with them.  Inside, it is a chain of :data:`SEGMENTS` corotational
sub-elements whose interior nodes are condensed out, so the element sees
only the poses of its two stages.

Sub-element (docs/theory.md, "Beams")
-------------------------------------
Between nodes i and j with rest length l₀ and rest direction c₀: chord
length l and rigid rotation α of the chord (its angle from c₀), local end
rotations θᵢ = φᵢ - α, θⱼ = φⱼ - α, and the shallow-arch strain of the
Euler-Bernoulli beam

    ε = (l - l₀)/l₀ + (2θᵢ² - θᵢθⱼ + 2θⱼ²)/30,

    V = ½ EA l₀ ε² + (EI/l₀)(2θᵢ² + 2θᵢθⱼ + 2θⱼ²).

The bowing term of ε is the arc-length shortening of the cubic deflected
shape, so even one sub-element obeys the 3/5 law of a guided beam; several
capture load stiffening, the elastokinematic effect (tension stretching the
bent beam) and large rotations.  Eight sub-elements reproduce a converged
corotational beam finite-element model to better than 0.1 % in frequency up
to deflections of 10 % of L (docs/validation-fe.md).

Condensation
------------
For the stages' poses the interior nodes are solved for equilibrium
(Newton from the cubic Hermite shape of the chord, batched over all beams),
and the beam's energy, end forces and tangent are those of the condensed
chain: ∂V/∂P at equilibrium (envelope theorem) and
K = K_ee - K_ei K_ii⁻¹ K_ie.  The beam's own mass (``density``) enters as the
consistent mass of the sub-elements on the same static shapes (Guyan):
M = Tᵀ M_chain T with T = [I; -K_ii⁻¹ K_ie], so no beam-internal mode is added.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field

from flexnet.errors import ConvergenceError, ModelError
from flexnet.format.schema import Name, Number
from flexnet.model.elements.base import (
    CLAMPED_CLAMPED,
    ENDS,
    POSE,
    CondensedState,
    Element,
    attachment_motion,
    relative_motion,
)
from flexnet.model.elements.registry import ElementType
from flexnet.model.elements.section import SectionSpec, strength_of
from flexnet.model.elements.spatial_beam import SpatialBeam

__all__ = ["Beam", "SEGMENTS", "build_beam", "beam_pair", "sub_element"]

#: Corotational sub-elements per beam (docs/validation-fe.md: convergence study).
SEGMENTS = 8
#: Newton on the interior nodes stops when the last increment is below this,
#: relative to the beam length (rotations: absolute, rad); the error after it
#: is the square of this (quadratic convergence), far below roundoff.
_INNER_TOLERANCE = 1e-10
_INNER_ITERATIONS = 30
#: A Newton increment below this (relative to L) is roundoff: the state it would
#: correct is already the equilibrium, and its chain needs no second evaluation.
_ROUNDOFF_STEP = 1e-14
#: |t|/L up to which the eight-segment chain is accurate (frequencies within
#: 0.15 %, parasitic rotation within 0.25 % of a 32-segment chain, which
#: converges to the elastica; docs/theory.md, "Beams") and beyond which it is
#: refused (0.23 % and 0.28 % at 40 %: the limit of what was measured).
ACCURATE_DEFLECTION = 0.20
VALID_DEFLECTION = 0.40


# ------------------------------------------------------------- file entry
class BeamElementSpec(SectionSpec):
    """A slender beam clamped at ``start`` on stage ``from`` and at ``end`` on stage ``to``
    (large deflection, stretching; see flexnet.model.elements.beam)."""

    type: Literal["beam"] = Field(description="Element type tag.")
    name: Name | None = Field(default=None, description="Element name (default: generated, `b1`, `b2`, ...).")
    from_: Name = Field(alias="from", description="Stage the beam is clamped to at `start`.")
    to: Name = Field(description="Stage the beam is clamped to at `end`.")
    start: tuple[Number, Number] | tuple[Number, Number, Number] = Field(
        description="Attachment point on `from`, global, at rest [m] ([x, y, z] in space)."
    )
    end: tuple[Number, Number] | tuple[Number, Number, Number] = Field(
        description="Attachment point on `to`, global, at rest [m] ([x, y, z] in space)."
    )
    thickness: Number | None = Field(default=None, description="In-plane beam thickness T [m].")
    height: Number | None = Field(default=None, description="Out-of-plane beam height H [m].")
    diameter: Number | None = Field(
        default=None,
        description="In space: the diameter of a round beam (a wire flexure) [m], instead of T and H.",
    )
    modulus: Number = Field(description="Young's modulus E [Pa], for bending and stretching.")
    segments: int = Field(
        default=8, ge=1, le=64, description="Corotational sub-elements (default 8; 24 in a file in space)."
    )


def sub_element(xi, xj, phii, phij, l0, c0, EA, EI):
    """Energy [J], gradient and Hessian of corotational shallow-arch sub-elements.

    Parameters
    ----------
    xi, xj : (..., 2)
        Current node positions [m].
    phii, phij : (...)
        Node rotations from rest [rad].
    l0 : (...)
        Rest lengths [m].
    c0 : (..., 2)
        Rest unit directions.
    EA, EI : (...)
        Axial [N] and bending [N m²] stiffness.

    Returns
    -------
    V : (...)
    g : (..., 6)
        ∂V/∂(xᵢ, yᵢ, φᵢ, xⱼ, yⱼ, φⱼ).
    H : (..., 6, 6)
    """
    chord, c, s, ti, tj, eps = _chord_frame(xi, xj, phii, phij, l0, c0)
    N = EA * eps
    gi, gj = (4 * ti - tj) / 30, (4 * tj - ti) / 30
    bend = EI / l0
    fi = N * l0 * gi + bend * (4 * ti + 2 * tj)
    fj = N * l0 * gj + bend * (2 * ti + 4 * tj)
    # local Hessian over (l, θᵢ, θⱼ)
    h00 = EA / l0
    h01, h02 = EA * gi, EA * gj
    h11 = EA * l0 * gi * gi + N * l0 * (4 / 30) + 4 * bend
    h22 = EA * l0 * gj * gj + N * l0 * (4 / 30) + 4 * bend
    h12 = EA * l0 * gi * gj - N * l0 / 30 + 2 * bend
    # R = ∂(l, θᵢ, θⱼ)/∂g and z: ∂l = y = ĉᵀ∂Δ, ∂β = z/l with z = n̂ᵀ∂Δ, ∂θ = e_φ - ∂β;
    # the Hessian is Rᵀ H R with the local Hessian bordered by the chord's curvature
    # terms: ∂²l = zzᵀ/l and ∂²β = -(zyᵀ + yzᵀ)/l² (∂²θ = -∂²β)
    shape = chord.shape
    R = np.zeros(shape + (4, 6))
    R[..., 0, 0], R[..., 0, 1], R[..., 0, 3], R[..., 0, 4] = -c, -s, c, s
    R[..., 3, 0], R[..., 3, 1], R[..., 3, 3], R[..., 3, 4] = s, -c, -s, c
    db = R[..., 3, :] / chord[..., None]
    R[..., 1, :] = -db
    R[..., 2, :] = -db
    R[..., 1, 2] += 1.0
    R[..., 2, 5] += 1.0
    g = N[..., None] * R[..., 0, :] + fi[..., None] * R[..., 1, :] + fj[..., None] * R[..., 2, :]
    Hx = np.zeros(shape + (4, 4))
    Hx[..., 0, 0], Hx[..., 1, 1], Hx[..., 2, 2] = h00, h11, h22
    Hx[..., 0, 1] = Hx[..., 1, 0] = h01
    Hx[..., 0, 2] = Hx[..., 2, 0] = h02
    Hx[..., 1, 2] = Hx[..., 2, 1] = h12
    Hx[..., 3, 3] = N / chord
    Hx[..., 0, 3] = Hx[..., 3, 0] = (fi + fj) / (chord * chord)
    H = R.swapaxes(-1, -2) @ (Hx @ R)
    V = 0.5 * EA * l0 * eps * eps + bend * (2 * ti * ti + 2 * ti * tj + 2 * tj * tj)
    return V, g, H


def sub_element_forces(xi, xj, phii, phij, l0, c0, EA, EI):
    """Axial force N [N, tension positive] and end bending moments Mᵢ, Mⱼ [N m] of
    sub-elements (arguments as :func:`sub_element`): N = EA·ε with the
    shallow-arch strain, M = (EI/ℓ)(4θᵢ + 2θⱼ) and (EI/ℓ)(2θᵢ + 4θⱼ) with θ the end
    rotations from the chord (the cubic's curvature at each end, times EI)."""
    _, _, _, ti, tj, eps = _chord_frame(xi, xj, phii, phij, l0, c0)
    bend = EI / l0
    return EA * eps, bend * (4 * ti + 2 * tj), bend * (2 * ti + 4 * tj)


def _chord_frame(xi, xj, phii, phij, l0, c0):
    """The chord length ℓ [m] and direction (c, s), the end rotations from the
    chord θᵢ, θⱼ [rad] and the shallow-arch strain ε = (ℓ - ℓ₀)/ℓ₀ + (2θᵢ² -
    θᵢθⱼ + 2θⱼ²)/30 of sub-elements (arguments as :func:`sub_element`)."""
    D = xj - xi
    chord = np.sqrt(D[..., 0] ** 2 + D[..., 1] ** 2)
    c, s = D[..., 0] / chord, D[..., 1] / chord
    alpha = np.arctan2(c0[..., 0] * s - c0[..., 1] * c, c0[..., 0] * c + c0[..., 1] * s)
    ti, tj = phii - alpha, phij - alpha
    eps = (chord - l0) / l0 + (2 * ti * ti - ti * tj + 2 * tj * tj) / 30
    return chord, c, s, ti, tj, eps


def consistent_mass(c, s, l0, mass_per_length):
    """Consistent mass of sub-elements of chord direction (c, s), in global
    node coordinates (xᵢ, yᵢ, φᵢ, xⱼ, yⱼ, φⱼ) [kg, kg m, kg m²]: linear axial,
    cubic Hermite transverse shapes."""
    m = mass_per_length * l0
    local = np.zeros(l0.shape + (6, 6))
    local[..., 0, 0] = local[..., 3, 3] = m / 3
    local[..., 0, 3] = local[..., 3, 0] = m / 6
    q = m / 420
    idx = [1, 2, 4, 5]
    table = np.array([[156, 22, 54, -13], [22, 4, 13, -3], [54, 13, 156, -22], [-13, -3, -22, 4]], float)
    powers = np.array([[0, 1, 0, 1], [1, 2, 1, 2], [0, 1, 0, 1], [1, 2, 1, 2]])
    for i, a in enumerate(idx):
        for j, b in enumerate(idx):
            local[..., a, b] = q * table[i, j] * l0 ** powers[i, j]
    T = np.zeros(l0.shape + (6, 6))  # global → local
    for k in (0, 3):
        T[..., k, k] = c
        T[..., k, k + 1] = s
        T[..., k + 1, k] = -s
        T[..., k + 1, k + 1] = c
        T[..., k + 2, k + 2] = 1.0
    return T.swapaxes(-1, -2) @ local @ T


@dataclass
class _Bank:
    names: list[str]
    rest: np.ndarray  # (E, N+1, 2) node positions at rest
    c0: np.ndarray  # (E, 2)
    length: np.ndarray  # (E,)
    EA: np.ndarray
    EI: np.ndarray
    area: np.ndarray
    arm_a: np.ndarray
    arm_b: np.ndarray
    segments: int
    fibre: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (E,) T/2 [m]
    cache: dict = field(default_factory=dict)
    #: What depends on the rest geometry alone (computed once).
    fixed: dict = field(default_factory=dict)
    #: Per sub-element (E × N): rest length, direction, EA, EI.
    sub: tuple = ()

    def __post_init__(self):
        shape = (len(self.length), self.segments)
        self.sub = (
            np.broadcast_to((self.length / self.segments)[:, None], shape).copy(),
            np.broadcast_to(self.c0[:, None, :], shape + (2,)).copy(),
            np.broadcast_to(self.EA[:, None], shape).copy(),
            np.broadcast_to(self.EI[:, None], shape).copy(),
        )


@dataclass(frozen=True)
class Beam(CondensedState, Element):
    """A slender beam clamped at ``start`` on stage ``a`` and ``end`` on stage ``b``.

    Parameters
    ----------
    start, end
        Attachment points at rest, global [m].
    thickness, height
        In-plane thickness T and out-of-plane height H [m]: A = HT, I = HT³/12.
    modulus
        Young's modulus E [Pa], for bending and stretching.
    density
        ρ [kg/m³] (0: massless).
    segments
        Corotational sub-elements.
    arm_a, arm_b
        ``start`` and ``end`` minus the stages' reference points [m] (zero
        for stages that do not rotate).
    """

    start: np.ndarray = field(default_factory=lambda: np.zeros(2))
    end: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))
    thickness: float = 1e-3
    height: float = 1e-2
    modulus: float = 1e11
    density: float = 0.0
    segments: int = SEGMENTS
    arm_a: np.ndarray = field(default_factory=lambda: np.zeros(2))
    arm_b: np.ndarray = field(default_factory=lambda: np.zeros(2))
    strength: float | None = None

    supports: ClassVar[frozenset[str]] = frozenset(
        {"drawing", "fe", "tolerance", "deflection", "stress", "points"}
    )
    kind: ClassVar[str] = "beam"
    noun: ClassVar[str] = "beams"
    mass_field: ClassVar[str] = "density"
    mass_unit: ClassVar[str] = "kg/m^3"
    accurate_deflection: ClassVar[float] = ACCURATE_DEFLECTION
    valid_deflection: ClassVar[float] = VALID_DEFLECTION

    def summary(self) -> dict:
        out = {
            "start_m": [float(v) for v in self.start],
            "end_m": [float(v) for v in self.end],
            "length_m": self.length,
            "thickness_m": float(self.thickness),
            "height_m": float(self.height),
            "modulus_pa": float(self.modulus),
            "transverse_stiffness_n_per_m": 12 * self.bending_stiffness / self.length**3,
            "axial_stiffness_n_per_m": self.axial_stiffness / self.length,
        }
        if self.density:
            out["density_kg_per_m3"] = float(self.density)
        if self.strength is not None:
            out["strength_pa"] = float(self.strength)
        return out

    @property
    def length(self) -> float:
        """Rest length L [m]."""
        return float(np.hypot(*(np.asarray(self.end) - np.asarray(self.start))))

    @property
    def beam_direction(self) -> np.ndarray:
        return self.direction

    @property
    def direction(self) -> np.ndarray:
        """Unit direction from ``start`` to ``end``."""
        return (np.asarray(self.end) - np.asarray(self.start)) / self.length

    @property
    def axial_stiffness(self) -> float:
        """EA [N]."""
        return self.modulus * self.height * self.thickness

    @property
    def bending_stiffness(self) -> float:
        """EI [N m²]."""
        return self.modulus * self.height * self.thickness**3 / 12

    @property
    def own_mass(self) -> float:
        """ρ·h·t·L [kg]."""
        return self.density * self.height * self.thickness * self.length

    @property
    def own_mode_hz(self) -> float | None:
        """First clamped-clamped bending mode of the beam [Hz]:
        ω = λ²√(EI/(ρA))/L² with λ = 4.7300."""
        if not self.density:
            return None
        area = self.height * self.thickness
        omega = (
            CLAMPED_CLAMPED**2 * math.sqrt(self.bending_stiffness / (self.density * area)) / self.length**2
        )
        return omega / (2 * math.pi)

    @property
    def mass_value(self) -> float:
        return self.density

    @property
    def length_scale(self) -> float:
        return self.length

    @property
    def group_key(self) -> tuple:
        return (type(self), self.segments)

    def fe_parts(self, context) -> list:
        """The beam itself, at its real geometry, with its consistent mass."""
        from flexnet.model.fe_description import FEBeam

        return [
            FEBeam(
                self.name,
                self.a,
                self.b,
                (float(self.start[0]), float(self.start[1])),
                (float(self.end[0]), float(self.end[1])),
                EA=self.axial_stiffness,
                EI=self.bending_stiffness,
                mass_per_length=self.density * self.height * self.thickness,
                stress_per_force=1.0 / (self.height * self.thickness),
                stress_per_moment=6.0 / (self.height * self.thickness**2),  # c/I = (T/2)/(HT³/12)
            )
        ]

    def drawing(self, geometry) -> list:
        """The beam as drawn (``"drawing"`` in :attr:`supports`): its rest
        points moved with its stages' displayed poses in ``geometry`` (a
        :class:`~flexnet.model.shapes.DrawingGeometry`), p = X + u + (R(θ) - I) arm,
        its ends turned by the stages' θ."""
        from flexnet.model.shapes import BeamShape

        return [
            BeamShape(
                self.name,
                (self.a, self.b),
                rest_start=np.asarray(self.start, float),
                rest_end=np.asarray(self.end, float),
                start=geometry.moved(self.a, self.start, self.arm_a),
                end=geometry.moved(self.b, self.end, self.arm_b),
                turns=(float(geometry.pose(self.a)[2]), float(geometry.pose(self.b)[2])),
                thickness=float(self.thickness),
            )
        ]

    def scaled(self, factor: float) -> Beam:
        """The same beam with its bending stiffness EI times ``factor``, through its
        thickness (T times the cube root; EA follows as T does): tolerance studies."""
        from dataclasses import replace

        return replace(self, thickness=self.thickness * float(factor) ** (1 / 3))

    # --- the condensed chain ----------------------------------------------
    @classmethod
    def bank(cls, elements: list[Beam]) -> _Bank:
        N = elements[0].segments
        start = np.array([e.start for e in elements], float).reshape(-1, 2)
        end = np.array([e.end for e in elements], float).reshape(-1, 2)
        xi = np.linspace(0.0, 1.0, N + 1)
        rest = start[:, None, :] + xi[None, :, None] * (end - start)[:, None, :]
        length = np.hypot(*(end - start).T)
        return _Bank(
            [e.name for e in elements],
            rest,
            (end - start) / length[:, None],
            length,
            np.array([e.axial_stiffness for e in elements]),
            np.array([e.bending_stiffness for e in elements]),
            np.array([e.height * e.thickness for e in elements]),
            np.array([e.arm_a for e in elements], float).reshape(-1, 2),
            np.array([e.arm_b for e in elements], float).reshape(-1, 2),
            N,
            np.array([e.thickness / 2 for e in elements]),
        )

    @classmethod
    def state(cls, bank: _Bank, P: np.ndarray) -> dict:
        """The condensed chain at poses P (energy, end forces, tangent and what the mass needs)."""
        return _state(bank, P)

    @classmethod
    def mass_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Guyan-condensed consistent mass per unit density [m³ …] on the pose velocities."""
        st = _state(bank, P)
        E, N = len(P), bank.segments
        x, phi = st["x"], st["phi"]
        D = x[:, 1:] - x[:, :-1]
        chord = np.hypot(D[..., 0], D[..., 1])
        l0 = np.broadcast_to((bank.length / N)[:, None], chord.shape)
        Ms = consistent_mass(
            D[..., 0] / chord, D[..., 1] / chord, l0, np.broadcast_to(bank.area[:, None], chord.shape)
        )
        M = _assemble_matrix(Ms, E, N)
        del phi
        T = _guyan(st["X"], N)
        Mc = T.swapaxes(1, 2) @ M @ T
        J = st["J"]
        return J.swapaxes(1, 2) @ Mc @ J

    @classmethod
    def deflection_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Transverse deflection t [m] of ``end`` relative to ``start``, seen from stage a."""
        span = bank.length[:, None] * bank.c0
        r, _, _ = relative_motion(P, bank.arm_a, bank.arm_b, span, in_frame_a=True)
        n = np.column_stack([-bank.c0[:, 1], bank.c0[:, 0]])
        return np.einsum("ek,ek->e", n, r)

    @classmethod
    def axial_force_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Mean axial force of the sub-elements [N], tension positive: N = EA·ε with
        the shallow-arch strain, which counts the shortening of the chord by bending
        (:func:`sub_element_forces`)."""
        return _state(bank, P)["axial"]

    @classmethod
    def interior_margin_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """The lowest eigenvalue of each beam's interior Hessian K_ii, Jacobi-scaled
        by its diagonal at rest (D K_ii D, D = diag(K_ii,rest)^(-1/2)), over its
        value at rest [-]: 1 for a beam at rest, 0 where the beam buckles between
        its ends (its interior equilibrium is then unstable), and linear in the
        axial force of a straight beam."""
        K_ii = _state(bank, P)["K_ii"]
        if K_ii.shape[-1] == 0:
            return np.ones(len(P))
        D, lowest = _rest_interior_scale(bank)
        return np.linalg.eigvalsh(D[:, :, None] * K_ii * D[:, None, :])[:, 0] / lowest

    @classmethod
    def stress_batch(cls, bank: _Bank, P: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
        """The largest stress [Pa]: max over the sub-elements' ends of
        |N|/A + |M| c/I, with N = EA·ε and the end moments M = (EI/ℓ)(4θᵢ + 2θⱼ),
        (EI/ℓ)(2θᵢ + 4θⱼ) of each sub-element (the moment is linear along it, so
        its ends hold its largest), c = T/2 (:func:`sub_element_forces`)."""
        state = _state(bank, P)
        x, phi = state["x"], state["phi"]
        N, Mi, Mj = sub_element_forces(x[:, :-1], x[:, 1:], phi[:, :-1], phi[:, 1:], *bank.sub)
        moment = np.maximum(np.abs(Mi), np.abs(Mj))
        inertia = bank.EI / (bank.EA / bank.area)  # I = EI/E, E = EA/A
        stress = np.abs(N) / bank.area[:, None] + moment * (bank.fibre / inertia)[:, None]
        return stress.max(axis=1)


# ------------------------------------------------------------ the chain
def _end_nodes(bank: _Bank, P: np.ndarray):
    """Positions, rotations and pose Jacobians of the two end nodes."""
    E, N = len(P), bank.segments
    da, Ja, d2a = attachment_motion(P[:, :POSE], bank.arm_a)
    db, Jb, d2b = attachment_motion(P[:, POSE:], bank.arm_b)
    J = np.zeros((E, ENDS, ENDS))  # node DOFs (x0, y0, φ0, xN, yN, φN) ← P
    J[:, 0:2, 0:3], J[:, 2, 2] = Ja, 1.0
    J[:, 3:5, 3:6], J[:, 5, 5] = Jb, 1.0
    return bank.rest[:, 0] + da, bank.rest[:, N] + db, P[:, 2], P[:, 5], J, d2a, d2b


def _initial_interior(bank: _Bank, p0, pN, phi0, phiN):
    """Interior node positions and rotations on the cubic Hermite curve of the
    chord with the ends' rotations (the small-deflection solution)."""
    N = bank.segments
    chord = pN - p0
    lc = np.hypot(chord[:, 0], chord[:, 1])
    u = chord / lc[:, None]
    alpha = np.arctan2(bank.c0[:, 0] * u[:, 1] - bank.c0[:, 1] * u[:, 0], np.einsum("ek,ek->e", bank.c0, u))
    t0, tN = phi0 - alpha, phiN - alpha
    xi = np.linspace(0.0, 1.0, N + 1)[1:-1]
    w = t0[:, None] * (xi - 2 * xi**2 + xi**3) + tN[:, None] * (xi**3 - xi**2)
    slope = t0[:, None] * (1 - 4 * xi + 3 * xi**2) + tN[:, None] * (3 * xi**2 - 2 * xi)
    normal = np.column_stack([-u[:, 1], u[:, 0]])
    x = (
        p0[:, None, :]
        + xi[None, :, None] * chord[:, None, :]
        + (lc[:, None] * w)[..., None] * normal[:, None, :]
    )
    return x, alpha[:, None] + slope


def _assemble_vector(g: np.ndarray, E: int, N: int) -> np.ndarray:
    out = np.zeros((E, 3 * (N + 1)))
    for k in range(N):
        out[:, 3 * k : 3 * k + 6] += g[:, k]
    return out


def _assemble_matrix(H: np.ndarray, E: int, N: int) -> np.ndarray:
    out = np.zeros((E, 3 * (N + 1), 3 * (N + 1)))
    for k in range(N):
        out[:, 3 * k : 3 * k + 6, 3 * k : 3 * k + 6] += H[:, k]
    return out


def _chain(bank: _Bank, x: np.ndarray, phi: np.ndarray):
    """Energies, gradient and tangent of the whole chain at node states x (E, N+1, 2), φ (E, N+1)."""
    E, N = x.shape[0], bank.segments
    V, g, H = sub_element(x[:, :-1], x[:, 1:], phi[:, :-1], phi[:, 1:], *bank.sub)
    return V.sum(axis=1), _assemble_vector(g, E, N), _assemble_matrix(H, E, N)


def _rest_interior_scale(bank: _Bank) -> tuple[np.ndarray, np.ndarray]:
    """D = diag(K_ii)^(-1/2) of the unloaded chains at rest (E × 3(N-1)) and the
    lowest eigenvalue of D K_ii D there (E,), computed once."""
    if "rest_scale" not in bank.fixed:
        _, _, K = _chain(bank, bank.rest, np.zeros(bank.rest.shape[:2]))
        _, interior = _ends_and_interior(bank.segments)
        K_ii = K[:, interior][:, :, interior]
        diagonal = np.einsum("eii->ei", K_ii)
        bad = ~np.all(np.isfinite(K_ii), axis=(1, 2)) | ~np.all(diagonal > 0, axis=1)
        if bad.any():
            raise ModelError(
                f"beam `{bank.names[int(np.argmax(bad))]}`: its stiffness at rest is not a finite positive "
                "number in double precision: its length, section or modulus is beyond what the beam model "
                "can represent"
            )
        D = 1.0 / np.sqrt(diagonal)
        lowest = np.linalg.eigvalsh(D[:, :, None] * K_ii * D[:, None, :])[:, 0]
        bank.fixed["rest_scale"] = (D, lowest)
    return bank.fixed["rest_scale"]


def _ends_and_interior(N: int):
    ends = np.array([0, 1, 2, 3 * N, 3 * N + 1, 3 * N + 2])
    return ends, np.arange(3, 3 * N)


def _guyan(X: np.ndarray, N: int) -> np.ndarray:
    """T (E, 3(N+1), 6): chain DOFs from the end DOFs on the static shapes."""
    E = X.shape[0]
    ends, interior = _ends_and_interior(N)
    T = np.zeros((E, 3 * (N + 1), ENDS))
    T[:, ends, np.arange(ENDS)] = 1.0
    T[:, interior, :] = -X
    return T


def _predicted_interior(bank: _Bank, ends_now: np.ndarray):
    """The interior after the end DOFs move from the last converged state, to
    first order (the static shapes -K_ii⁻¹K_ie of that state), or None."""
    last = bank.cache.get("last")
    if last is None or last["ends"].shape != ends_now.shape:
        return None
    delta = ends_now - last["ends"]
    inner = last["inner"] - np.einsum("eij,ej->ei", last["X"], delta)
    return inner.reshape(len(ends_now), bank.segments - 1, 3)


def _equilibrium(bank: _Bank, ends_now: np.ndarray, start):
    """Newton on the interior nodes for the end DOFs ``ends_now`` (E × 6: x, y, φ of
    both ends), from ``start`` (E × N-1 × 3) or the cubic Hermite curve of the chord."""
    E, N = len(ends_now), bank.segments
    p0, phi0, pN, phiN = ends_now[:, 0:2], ends_now[:, 2], ends_now[:, 3:5], ends_now[:, 5]
    if N == 1:
        inner_x, inner_phi = np.zeros((E, 0, 2)), np.zeros((E, 0))
    elif start is None:
        inner_x, inner_phi = _initial_interior(bank, p0, pN, phi0, phiN)
    else:
        inner_x, inner_phi = bank.rest[:, 1:-1] + start[..., :2], start[..., 2]
    _, interior = _ends_and_interior(N)
    for _ in range(_INNER_ITERATIONS + 1):
        x = np.concatenate([p0[:, None], inner_x, pN[:, None]], axis=1)
        phi = np.concatenate([phi0[:, None], inner_phi, phiN[:, None]], axis=1)
        V, G, K = _chain(bank, x, phi)
        if N == 1:
            return x, phi, V, G, K
        step = np.linalg.solve(K[:, interior][:, :, interior], G[:, interior][..., None])[..., 0]
        step = step.reshape(E, N - 1, 3)
        size = max(
            float(np.max(np.abs(step[..., :2]) / bank.length[:, None, None])),
            float(np.max(np.abs(step[..., 2]))),
        )
        if size < _ROUNDOFF_STEP:  # already at equilibrium to roundoff: this chain is the answer
            return x, phi, V, G, K
        inner_x = inner_x - step[..., :2]
        inner_phi = inner_phi - step[..., 2]
        if size < _INNER_TOLERANCE:
            # the last increment s is tiny: carry the chain to the new interior to first
            # order, G ← G - K[:, i] s and V ← V - G_i·s (errors O(s²) ~ 1e-20 relative;
            # the tangent's, O(s), is far below the outer Newton's tolerance)
            x = np.concatenate([p0[:, None], inner_x, pN[:, None]], axis=1)
            phi = np.concatenate([phi0[:, None], inner_phi, phiN[:, None]], axis=1)
            flat = step.reshape(E, -1)
            V = V - np.einsum("ei,ei->e", G[:, interior], flat)
            G = G - np.einsum("eij,ej->ei", K[:, :, interior], flat)
            return x, phi, V, G, K
    worst = bank.names[int(np.argmax(np.abs(step).reshape(E, -1).max(axis=1)))]
    raise ConvergenceError(
        f"beam `{worst}`: its interior did not reach equilibrium in {_INNER_ITERATIONS} Newton steps "
        "(the deflection is beyond what the beam model can follow)"
    )


def _state(bank: _Bank, P: np.ndarray) -> dict[str, Any]:
    """The condensed chain at poses P (cached for the last poses seen)."""
    key = P.tobytes()
    if key in bank.cache:
        return bank.cache[key]
    E, N = len(P), bank.segments
    p0, pN, phi0, phiN, J, d2a, d2b = _end_nodes(bank, P)
    ends_now = np.concatenate([p0, phi0[:, None], pN, phiN[:, None]], axis=1)
    try:
        x, phi, V, G, K = _equilibrium(bank, ends_now, _predicted_interior(bank, ends_now))
    except ConvergenceError:  # the prediction from the last state was too far: start afresh
        x, phi, V, G, K = _equilibrium(bank, ends_now, None)
    ends, interior = _ends_and_interior(N)
    K_ii = K[:, interior][:, :, interior]
    if N > 1:
        X = np.linalg.solve(K_ii, K[:, interior][:, :, ends])
        Kc = K[:, ends][:, :, ends] - K[:, interior][:, :, ends].swapaxes(1, 2) @ X
    else:
        X, Kc = np.zeros((E, 0, ENDS)), K[:, ends][:, :, ends]
    g_e = G[:, ends]
    gradient = np.einsum("eki,ek->ei", J, g_e)
    hessian = J.swapaxes(1, 2) @ (0.5 * (Kc + Kc.swapaxes(1, 2))) @ J
    hessian[:, 2, 2] += np.einsum("ek,ek->e", g_e[:, 0:2], d2a)
    hessian[:, 5, 5] += np.einsum("ek,ek->e", g_e[:, 3:5], d2b)
    axial, _, _ = sub_element_forces(x[:, :-1], x[:, 1:], phi[:, :-1], phi[:, 1:], *bank.sub)
    result = {
        "V": V,
        "gradient": gradient,
        "hessian": hessian,
        "X": X,
        "J": J,
        "x": x,
        "phi": phi,
        "K_ii": K_ii,
        "axial": axial.mean(axis=1),
    }
    inner = np.concatenate([x[:, 1:-1] - bank.rest[:, 1:-1], phi[:, 1:-1, None]], axis=2).reshape(E, -1)
    bank.cache.clear()
    bank.cache["last"] = {"ends": ends_now, "inner": inner, "X": X}
    bank.cache[key] = result
    return result


# --------------------------------------------------------------- building
def _section(spec, path: str, ctx) -> tuple[float, float, float, float, float | None]:
    """(T [m], H [m], E [Pa], ρ [kg/m³], strength [Pa] or None) of an entry of real beams."""
    for name in ("thickness", "height"):
        if getattr(spec, name) is None:
            ctx.problem(f"{path}.{name}", f"real beams need their `{name}` [m]")
    if getattr(spec, "diameter", None) is not None:
        ctx.problem(
            f"{path}.diameter",
            "a round beam is for files in space (`space: 3d`); give `thickness` and `height`",
        )
    for name in ("height_axis",):
        if getattr(spec, name, None) is not None:
            ctx.problem(f"{path}.{name}", f"`{name}` is for files in space (`space: 3d`)")
    thickness = ctx.number(
        spec.thickness if spec.thickness is not None else 1.0, f"{path}.thickness", "m", positive=True
    )
    height = ctx.number(spec.height if spec.height is not None else 1.0, f"{path}.height", "m", positive=True)
    modulus = ctx.number(spec.modulus, f"{path}.modulus", "Pa", positive=True)
    density = ctx.number(spec.density, f"{path}.density", "kg/m^3")
    if math.isfinite(density) and density < 0:
        ctx.problem(f"{path}.density", f"must not be negative, got {density:g}")
    return thickness, height, modulus, density, strength_of(spec, path, ctx)


def _arm(ctx, stage: str, point: np.ndarray) -> np.ndarray:
    """``point`` minus the stage's reference point, for stages that rotate."""
    position = ctx.position(stage)
    if not ctx.rotates(stage) or position is None:  # a missing position is reported with the stage
        return np.zeros(len(point))
    return point - position


def _beam(name, a, b, start, end, section, segments, ctx, path: str = "") -> Element:
    if ctx.space.pose == 6:
        from flexnet.model.elements.spatial_beam import spatial_beam

        arms = (_arm(ctx, a, start), _arm(ctx, b, end))
        return spatial_beam(name, a, b, start, end, section, segments, arms, ctx, path)
    thickness, height, modulus, density, strength = section
    return Beam(
        name,
        a,
        b,
        start=start,
        end=end,
        thickness=thickness,
        height=height,
        modulus=modulus,
        density=density,
        segments=segments,
        arm_a=_arm(ctx, a, start),
        arm_b=_arm(ctx, b, end),
        strength=strength,
    )


def build_beam(spec, name: str, path: str, ctx) -> list[Element]:
    """The element of a ``beam`` entry (a :class:`~flexnet.model.elements.spatial_beam.SpatialBeam`
    in a file in space)."""
    a = ctx.stage(spec.from_, f"{path}.from")
    b = ctx.stage(spec.to, f"{path}.to")
    start = ctx.point(spec.start, f"{path}.start")
    end = ctx.point(spec.end, f"{path}.end")
    section = _section_of(spec, path, ctx)
    if np.all(np.isfinite(start)) and np.all(np.isfinite(end)) and not np.linalg.norm(end - start) > 0:
        ctx.problem(f"{path}.end", "the beam has zero length: `end` equals `start`")
        return []
    return [_beam(name, a, b, start, end, section, _segments(spec, ctx), ctx, path)]


def _segments(spec, ctx) -> int:
    """The entry's ``segments``, or the default of the file's space (docs/validation-fe.md)."""
    if "segments" in spec.model_fields_set:
        return spec.segments
    if ctx.space.pose == 6:
        from flexnet.model.elements.spatial_beam import SPATIAL_SEGMENTS

        return SPATIAL_SEGMENTS
    return SEGMENTS


def _section_of(spec, path: str, ctx):
    """The section and material of an entry of real beams, for the file's space."""
    if ctx.space.pose == 6:
        from flexnet.model.elements.spatial_beam import spatial_section

        return spatial_section(spec, path, ctx)
    return _section(spec, path, ctx)


def beam_pair(
    spec, name: str, a: str, b: str, d: np.ndarray, length: float, path: str, ctx, at=None
) -> list[Element]:
    """A parallelogram of two beams (``model: beams``): along ``d``, ``length``
    long, at ±separation/2 along the normal; their `to` ends centred on the
    entry's ``at`` point or stage b's position, or (b ground or without a
    position) their `from` ends on a's."""
    separation = ctx.number(spec.separation, f"{path}.separation", "m", positive=True)
    section = _section_of(spec, path, ctx)
    pb, pa = ctx.position(b), ctx.position(a)
    if at is not None:
        near = ctx.point(at, f"{path}.at") - length * d
    elif pb is not None:
        near = pb - length * d
    elif pa is not None:
        near = pa
    else:
        near = np.zeros(len(d))
    for stage, position in ((a, pa), (b, pb)):
        if ctx.rotates(stage) and position is None:
            ctx.problem(path, f"stage `{stage}` rotates and needs a `position` for the beams' geometry")
            return []
    n = _separation_direction(d, section, ctx)
    if not np.all(np.isfinite(n)):
        ctx.problem(
            f"{path}.height_axis", "the section's height axis lies along the beams; give one across them"
        )
        return []
    return [
        _beam(
            f"{name}.{k}",
            a,
            b,
            near + side * n,
            near + side * n + length * d,
            section,
            _segments(spec, ctx),
            ctx,
            path,
        )
        for k, side in ((1, 0.5 * separation), (2, -0.5 * separation))
    ]


def _separation_direction(d: np.ndarray, section, ctx) -> np.ndarray:
    """Where a parallelogram's beams lie side by side: along their thickness, the
    normal of ``d`` in the plane, or height_axis × d in space."""
    if ctx.space.pose == 6:
        t = np.cross(section.height_axis, d)
        size = np.linalg.norm(t)
        return t / size if size > 1e-9 else np.full(3, np.nan)
    return np.array([-d[1], d[0]])


#: The ``beam`` entry (registered in :mod:`flexnet.model.elements`).
BEAM = ElementType(BeamElementSpec, build_beam, prefix="b", classes=(Beam,), space_classes=(SpatialBeam,))
