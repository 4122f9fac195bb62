"""The ``beam`` element of a three-dimensional file: a slender beam at any
orientation in space, bending about both section axes, Saint-Venant torsion,
stretching and large deflection.

The beam is clamped at ``start`` to stage ``a`` and at ``end`` to stage ``b``;
its ends follow the stages as rigid-body points and turn with them.  Its pose
vector is P = (uₐ, ψₐ, u_b, ψ_b): each stage's displacement [m] and rotation
vector [rad] (:mod:`flexnet.model.elements.rotations`).  Inside, it is a chain
of corotational sub-elements (:mod:`flexnet.model.elements.spatial_chain`)
whose interior nodes are solved for equilibrium and condensed out, exactly as
the planar beam (:mod:`flexnet.model.elements.beam`): energy, end forces
∂V/∂P (envelope theorem) and the tangent K = J_eᵀ(K_ee - K_ei K_ii⁻¹ K_ie)J_e
+ Σ gₑ ∂²e/∂P², with e the end nodes' positions and small rotations and
J_e = ∂e/∂P (both exact, in closed form).  The beam's own mass (``density``)
is the consistent mass of the sub-elements on the same static shapes, with
the torsional rotary inertia ρ(I_t + I_h).

Sections: a rectangle T × H (``thickness`` across the beam in the direction
``height_axis`` × axis, ``height`` along ``height_axis``; I_t = HT³/12,
I_h = TH³/12 and J from the Saint-Venant series), or a circle (``diameter``;
I = πd⁴/64 about both axes, J = πd⁴/32).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, NamedTuple

import numpy as np
from scipy.linalg.lapack import dlamch, dsbevx

from flexnet.errors import ConvergenceError
from flexnet.model.elements.base import CLAMPED_CLAMPED, CondensedState, Element
from flexnet.model.elements.rotations import (
    LEVI_CIVITA,
    increment,
    rotation_derivatives,
    rotation_matrix,
    skew_matrix,
    turn,
)
from flexnet.model.elements.spatial_chain import (
    BAND,
    NODE,
    ChainTangent,
    InteriorFactors,
    assemble_matrix,
    chain,
    consistent_mass,
    end_indices,
    equilibrium,
    initial_interior,
    interior,
    kept_tangent,
    section_forces,
    section_frame,
    torsion_constant,
)

_BLAS = None


def single_threaded_blas():
    """A context in which BLAS runs on one thread (threadpoolctl; the controller is made once)."""
    global _BLAS
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController

        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


__all__ = ["SpatialBeam", "SPATIAL_SEGMENTS", "Section", "SpatialSection", "spatial_section", "spatial_beam"]

#: Sub-elements per spatial beam: at 10 % stroke the leaf guide's frequencies
#: within 0.25 % and its support stiffness within 0.4 % of the converged 3-D
#: beam FE, the error falling as 1/N² (docs/validation-fe.md, "Beams in space").
SPATIAL_SEGMENTS = 24
#: The pose of one end: displacement (3) [m] and rotation vector (3) [rad].
SPATIAL_POSE = 6


@dataclass(frozen=True)
class Section:
    """A beam's section: area A [m²], second moments across the thickness I_t and
    across the height I_h [m⁴], torsion constant J [m⁴], and the distances of the
    extreme fibres from the axes, c_t (along the thickness) and c_h [m]."""

    area: float
    inertia_thickness: float
    inertia_height: float
    torsion: float
    fibre_thickness: float
    fibre_height: float
    round: bool = False

    @classmethod
    def rectangle(cls, thickness: float, height: float) -> Section:
        """A T × H rectangle."""
        return cls(
            thickness * height,
            height * thickness**3 / 12,
            thickness * height**3 / 12,
            torsion_constant(thickness, height),
            thickness / 2,
            height / 2,
        )

    @classmethod
    def circle(cls, diameter: float) -> Section:
        """A solid circle of ``diameter``."""
        inertia = math.pi * diameter**4 / 64
        return cls(
            math.pi * diameter**2 / 4, inertia, inertia, 2 * inertia, diameter / 2, diameter / 2, round=True
        )


@dataclass
class _Bank:
    names: list[str]
    rest: np.ndarray  # (E, N+1, 3)
    triad: np.ndarray  # (E, 3, 3) at rest
    start: np.ndarray
    end: np.ndarray
    length: np.ndarray
    arm_a: np.ndarray
    arm_b: np.ndarray
    segments: int
    sub: tuple  # (E, N) each: l0, EA, EI_t, EI_h, GJ
    area: np.ndarray
    polar: np.ndarray  # I_t + I_h [m⁴]
    fixed: dict = field(default_factory=dict)  # what depends on the rest geometry alone
    fibres: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (E, 4): c_t, c_h, I_t, I_h
    round: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))  # round sections
    cache: dict = field(default_factory=dict)


@dataclass(frozen=True)
class SpatialBeam(CondensedState, Element):
    """A slender beam in space clamped at ``start`` on stage ``a`` and ``end`` on stage ``b``.

    Parameters
    ----------
    start, end
        Attachment points at rest, global [m] (3-vectors).
    section
        The section's constants (:class:`Section`).
    height_axis
        Unit direction of the section's height at rest (normal to the axis).
    modulus, shear_modulus
        E and G [Pa].
    density
        ρ [kg/m³] (0: massless).
    segments
        Corotational sub-elements.
    arm_a, arm_b
        ``start`` and ``end`` minus the stages' reference points [m].
    """

    start: np.ndarray = field(default_factory=lambda: np.zeros(3))
    end: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0, 0.0]))
    section: Section = field(default_factory=lambda: Section.rectangle(1e-3, 1e-2))
    height_axis: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    modulus: float = 1e11
    shear_modulus: float = 4e10
    density: float = 0.0
    segments: int = SPATIAL_SEGMENTS
    arm_a: np.ndarray = field(default_factory=lambda: np.zeros(3))
    arm_b: np.ndarray = field(default_factory=lambda: np.zeros(3))
    strength: float | None = None

    pose_size: ClassVar[int] = SPATIAL_POSE
    supports: ClassVar[frozenset[str]] = frozenset(
        {"space", "drawing", "fe", "stress", "deflection", "points"}
    )
    #: |t|/L the chain was measured to against the 3-D beam FE (10 %; docs/validation-fe.md)
    #: and the limit of the planar chain's measurements it shares in the plane (40 %).
    accurate_deflection: ClassVar[float] = 0.1001  # 10 %, a stroke of exactly 10 % of L inside
    valid_deflection: ClassVar[float] = 0.40
    kind: ClassVar[str] = "beam"
    noun: ClassVar[str] = "beams"
    mass_field: ClassVar[str] = "density"
    mass_unit: ClassVar[str] = "kg/m^3"

    @property
    def length(self) -> float:
        """Rest length L [m]."""
        return float(np.linalg.norm(np.asarray(self.end) - np.asarray(self.start)))

    @property
    def beam_direction(self) -> np.ndarray:
        return (np.asarray(self.end) - np.asarray(self.start)) / self.length

    @property
    def group_key(self) -> tuple:
        return (type(self), self.segments)

    @property
    def mass_value(self) -> float:
        return self.density

    @property
    def length_scale(self) -> float:
        return self.length

    @property
    def own_mass(self) -> float:
        """ρ A L [kg]."""
        return self.density * self.section.area * self.length

    @property
    def own_mode_hz(self) -> float | None:
        """First clamped-clamped bending mode [Hz] about the weaker axis:
        ω = λ²√(EI/(ρA))/L², λ = 4.7300."""
        if not self.density:
            return None
        weak = min(self.section.inertia_thickness, self.section.inertia_height)
        omega = CLAMPED_CLAMPED**2 * math.sqrt(self.modulus * weak / (self.density * self.section.area))
        return omega / self.length**2 / (2 * math.pi)

    def summary(self) -> dict:
        s, L = self.section, self.length
        out = {
            "start_m": [float(v) for v in self.start],
            "end_m": [float(v) for v in self.end],
            "length_m": L,
            "height_axis": [float(v) for v in self.height_axis],
            "modulus_pa": float(self.modulus),
            "shear_modulus_pa": float(self.shear_modulus),
            "area_m2": s.area,
            "torsion_constant_m4": s.torsion,
            "transverse_stiffness_thickness_n_per_m": 12 * self.modulus * s.inertia_thickness / L**3,
            "transverse_stiffness_height_n_per_m": 12 * self.modulus * s.inertia_height / L**3,
            "torsional_stiffness_n_m_per_rad": self.shear_modulus * s.torsion / L,
            "axial_stiffness_n_per_m": self.modulus * s.area / L,
        }
        if self.density:
            out["density_kg_per_m3"] = float(self.density)
        return out

    def fe_parts(self, context) -> list:
        """The beam itself in the 3-D beam finite-element model, at its real
        geometry, with both bending stiffnesses, its torsion and its consistent mass."""
        from flexnet.model.fe_description import FEBeam

        s = self.section
        return [
            FEBeam(
                self.name,
                self.a,
                self.b,
                tuple(float(v) for v in self.start),
                tuple(float(v) for v in self.end),
                EA=self.modulus * s.area,
                EI=self.modulus * s.inertia_thickness,
                mass_per_length=self.density * s.area,
                stress_per_force=1.0 / s.area,
                stress_per_moment=s.fibre_thickness / s.inertia_thickness,
                EI_height=self.modulus * s.inertia_height,
                GJ=self.shear_modulus * s.torsion,
                height_axis=tuple(float(v) for v in self.height_axis),
                polar_mass_per_length=self.density * (s.inertia_thickness + s.inertia_height),
            )
        ]

    def drawing(self, geometry) -> list:
        """The beam as drawn in space (``"drawing"`` in :attr:`supports`): its rest
        points moved with its stages' displayed poses in ``geometry`` (a
        :class:`~flexnet.model.shapes.SpaceGeometry`), its ends turned with them."""
        from flexnet.model.shapes import SpaceBeamShape

        s = self.section
        return [
            SpaceBeamShape(
                self.name,
                (self.a, self.b),
                rest_start=np.asarray(self.start, float),
                rest_end=np.asarray(self.end, float),
                start=geometry.moved(self.a, self.start, self.arm_a),
                end=geometry.moved(self.b, self.end, self.arm_b),
                turns=(geometry.rotation(self.a), geometry.rotation(self.b)),
                width=2 * max(s.fibre_thickness, s.fibre_height),
            )
        ]

    # --- batched physics -------------------------------------------------
    @classmethod
    def bank(cls, elements: list[SpatialBeam]) -> _Bank:
        N = elements[0].segments
        start = np.array([e.start for e in elements], float).reshape(-1, 3)
        end = np.array([e.end for e in elements], float).reshape(-1, 3)
        xi = np.linspace(0.0, 1.0, N + 1)
        rest = start[:, None, :] + xi[None, :, None] * (end - start)[:, None, :]
        length = np.linalg.norm(end - start, axis=1)
        shape = (len(elements), N)

        def per_sub(values) -> np.ndarray:
            return np.broadcast_to(np.asarray(values, float)[:, None], shape).copy()

        sections = [e.section for e in elements]
        E_ = np.array([e.modulus for e in elements])
        sub = (
            per_sub(length / N),
            per_sub(E_ * [s.area for s in sections]),
            per_sub(E_ * [s.inertia_thickness for s in sections]),
            per_sub(E_ * [s.inertia_height for s in sections]),
            per_sub([e.shear_modulus * e.section.torsion for e in elements]),
        )
        return _Bank(
            names=[e.name for e in elements],
            rest=rest,
            triad=np.array([section_frame(end[k] - start[k], e.height_axis) for k, e in enumerate(elements)]),
            start=start,
            end=end,
            length=length,
            arm_a=np.array([e.arm_a for e in elements], float).reshape(-1, 3),
            arm_b=np.array([e.arm_b for e in elements], float).reshape(-1, 3),
            segments=N,
            sub=sub,
            area=np.array([s.area for s in sections]),
            polar=np.array([s.inertia_thickness + s.inertia_height for s in sections]),
            fibres=np.array(
                [[s.fibre_thickness, s.fibre_height, s.inertia_thickness, s.inertia_height] for s in sections]
            ),
            round=np.array([s.round for s in sections], bool),
        )

    @classmethod
    def state(cls, bank: _Bank, P: np.ndarray) -> dict:
        """The condensed chain at poses P (energy, end forces, tangent and what the mass needs)."""
        return _state(bank, P)

    @classmethod
    def deflection_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Transverse deflection [m] of ``end`` relative to ``start``, seen from stage a:
        the part across the beam's rest axis of r = R_aᵀ(span + w) - span, with w the
        difference of the ends' displacements."""
        Ra, Rb = rotation_matrix(P[:, 3:6]), rotation_matrix(P[:, 9:12])
        moved_a = P[:, 0:3] + np.einsum("eij,ej->ei", Ra, bank.arm_a) - bank.arm_a
        moved_b = P[:, 6:9] + np.einsum("eij,ej->ei", Rb, bank.arm_b) - bank.arm_b
        span = bank.end - bank.start
        r = np.einsum("eji,ej->ei", Ra, span + moved_b - moved_a) - span
        axis = span / bank.length[:, None]
        return np.linalg.norm(r - np.einsum("ei,ei->e", r, axis)[:, None] * axis, axis=1)

    @classmethod
    def interior_margin_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """The lowest eigenvalue of each chain's interior Hessian K_ii, Jacobi-scaled by
        its diagonal at rest (D K_ii D, D = diag(K_ii,rest)^(-1/2)), over its value at
        rest [-]: 1 at rest, 0 where the leaf buckles between its ends (compressed
        beyond its Euler load, or bent across its height beyond its lateral-torsional
        buckling moment), negative beyond."""
        st = _state(bank, P)
        if bank.segments == 1:
            return np.ones(len(P))
        if "margin" not in st:
            D, lowest = _rest_interior_scale(bank)
            with single_threaded_blas():
                st["margin"] = _lowest_eigenvalues(st["band"], D) / lowest
        return st["margin"]

    @classmethod
    def interior_stable_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Whether each chain's interior K_ii is positive definite (its margin above
        is positive), from the banded Cholesky factorization the interior's Newton
        made of it anyway: no eigensolver."""
        return _state(bank, P)["definite"]

    @classmethod
    def axial_force_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Mean axial force of the sub-elements [N], tension positive (N = EA·ε with
        the shallow-arch strain of both planes)."""
        st = _state(bank, P)
        return section_forces(st["x"], st["A"], bank.sub)["axial"].mean(axis=1)

    @classmethod
    def stress_batch(cls, bank: _Bank, P: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
        """The largest normal stress [Pa]: max over the sub-elements' ends of
        |N|/A + |M_t| c_t/I_t + |M_h| c_h/I_h, the corner of a rectangle where
        both bending stresses add (a circle: |N|/A + √(M_t² + M_h²) c/I).  The
        torsion's shear stress is left out (docs/theory.md, section 16)."""
        st = _state(bank, P)
        f = section_forces(st["x"], st["A"], bank.sub)
        Mt, Mh = np.abs(f["thickness_moment"]), np.abs(f["height_moment"])
        c_t, c_h, I_t, I_h = (bank.fibres[:, k, None, None] for k in range(4))
        bending = np.where(
            bank.round[:, None, None], np.hypot(Mt, Mh) * c_t / I_t, Mt * c_t / I_t + Mh * c_h / I_h
        )
        return (np.abs(f["axial"]) / bank.area[:, None] + bending.max(axis=2)).max(axis=1)

    @classmethod
    def mass_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """Guyan-condensed consistent mass per unit density on the pose velocities
        (the rotation vectors' rates equal the angular velocities where the stages
        do not rotate; elsewhere through ∂w/∂ψ)."""
        st = _state(bank, P)
        N = bank.segments
        l0 = bank.sub[0]
        Ms = consistent_mass(
            st["x"],
            st["A"],
            l0,
            bank.area[:, None] * np.ones_like(l0),
            bank.polar[:, None] * np.ones_like(l0),
        )
        M = assemble_matrix(Ms)
        T = np.zeros((len(P), NODE * (N + 1), 2 * NODE))
        T[:, end_indices(N), np.arange(2 * NODE)] = 1.0
        T[:, interior(N), :] = -st["X"]
        J = st["J"]
        return J.swapaxes(1, 2) @ (T.swapaxes(1, 2) @ M @ T) @ J


def _rest_interior_scale(bank: _Bank) -> tuple[np.ndarray, np.ndarray]:
    """D = diag(K_ii)^(-1/2) of the unloaded chains at rest and the lowest eigenvalue of
    D K_ii D there (computed once)."""
    if "rest_scale" not in bank.fixed:
        rest_triads = np.broadcast_to(bank.triad[:, None], bank.rest.shape[:2] + (3, 3))
        band = chain(bank.rest, rest_triads, bank.sub)[2].band()
        D = 1.0 / np.sqrt(band[:, BAND])
        with single_threaded_blas():
            bank.fixed["rest_scale"] = (D, _lowest_eigenvalues(band, D))
    return bank.fixed["rest_scale"]


def _lowest_eigenvalues(band: np.ndarray, scale: np.ndarray | None = None) -> np.ndarray:
    """The lowest eigenvalue of each of the chains' symmetric interior matrices K, given
    by their upper bands (E, BAND + 1, n) (half-bandwidth
    :data:`~flexnet.model.elements.spatial_chain.BAND`), or of D K D with
    D = diag(``scale``) (E, n): LAPACK's banded symmetric eigensolver, for the one
    eigenvalue alone."""
    if scale is not None:
        n = band.shape[2]
        rows = np.maximum(np.arange(n)[None, :] - BAND + np.arange(BAND + 1)[:, None], 0)
        band = band * scale[:, rows] * scale[:, None, :]
    # dsbevx as scipy.linalg.eigvals_banded calls it (range by index, abstol 2·safe
    # minimum), without its checks: those cost more than the banded solve
    tolerance = 2 * dlamch("s")
    return np.array([dsbevx(ab, 0.0, 0.0, 1, 1, compute_v=0, range=2, abstol=tolerance)[0][0] for ab in band])


def _end_jets(bank: _Bank, P: np.ndarray):
    """The end nodes at poses P: positions and triads (real), and the Jacobian
    (E, 12, 12) and second derivatives (E, 12, 12, 12) of their positions and
    small rotations (x₀, w₀, x_N, w_N) over P.  Each end follows its own stage's
    pose (p, ψ) alone, so both ends are one batch of 2E over six variables (J and
    the second derivatives block-diagonal), in closed form
    (:func:`~flexnet.model.elements.rotations.rotation_derivatives`): with r = R(ψ)a
    the turned arm, x = c + p + r - a and the increment w = vee(skew(R R*ᵀ)),

        ∂x/∂p = I,  ∂x/∂ψ = -r̂ T,  ∂w/∂ψ = T,
        ∂²x/∂ψₐ∂ψ_b = sym((D eₐ_b) × r + (T eₐ) × ((T e_b) × r)),  ∂²w/∂ψₐ∂ψ_b = sym(Dₐ_b),

    sym the symmetric part in (a, b)."""
    E = len(P)
    poses = np.concatenate([P[:, :6], P[:, 6:]])
    point, arm = np.concatenate([bank.start, bank.end]), np.concatenate([bank.arm_a, bank.arm_b])
    R_value = rotation_matrix(poses[:, 3:])
    T, D = rotation_derivatives(poses[:, 3:])
    r = np.einsum("bij,bj->bi", R_value, arm)
    turned = -skew_matrix(r) @ T  # (T e_b) × r in column b
    ends = point + poses[:, :3] + r - arm
    triads = R_value @ np.concatenate([bank.triad, bank.triad])
    Jb, Hb = np.zeros((2 * E, 6, 6)), np.zeros((2 * E, 6, 6, 6))
    Jb[:, :3, :3], Jb[:, :3, 3:], Jb[:, 3:, 3:] = np.eye(3), turned, T
    Hb[:, :3, 3:, 3:] = np.einsum("ijk,bjac,bk->biac", LEVI_CIVITA, D, r) + np.einsum(
        "ijk,bja,bkc->biac", LEVI_CIVITA, T, turned
    )
    Hb[:, 3:, 3:, 3:] = D
    Hb = 0.5 * (Hb + Hb.swapaxes(2, 3))
    J, H = np.zeros((E, 12, 12)), np.zeros((E, 12, 12, 12))
    for k, block in enumerate((slice(0, 6), slice(6, 12))):
        J[:, block, block] = Jb[k * E : (k + 1) * E]
        H[:, block, block, block] = Hb[k * E : (k + 1) * E]
    return (ends[:E], ends[E:]), (triads[:E], triads[E:]), J, H


def _state(bank: _Bank, P: np.ndarray) -> dict[str, Any]:
    """The condensed chain at poses P (cached for the last poses seen)."""
    key = P.tobytes()
    if key in bank.cache:
        return bank.cache[key]
    # the chains' interior systems (6(N-1) square, 138 for 24 sub-elements) are solved
    # one by one in LAPACK; a threaded BLAS only contends for the cores there, and on a
    # busy machine made each batched solve some 80 times slower (measured: 2.4 s
    # against 0.03 s for 16 chains)
    with single_threaded_blas():
        return _solved_state(bank, P, key)


def _solved_state(bank: _Bank, P: np.ndarray, key: bytes) -> dict[str, Any]:
    """:func:`_state` at poses P not seen last (``key`` their bytes), cached."""
    (x0, xN), (A0, AN), J, He = _end_jets(bank, P)
    x, A = _start(bank, x0, A0, xN, AN)
    chains = _interiors(bank, x, A)
    x, A, G, K, X, factors = chains.x, chains.A, chains.G, chains.K, chains.X, chains.factors
    ends = end_indices(bank.segments)
    Kc = K.end_block() - K.interior_ends().swapaxes(1, 2) @ X
    g_e = G[:, ends]
    hessian = J.swapaxes(1, 2) @ (0.5 * (Kc + Kc.swapaxes(1, 2))) @ J + np.einsum("ek,ekij->eij", g_e, He)
    result = {
        "V": chains.V,
        "gradient": np.einsum("eki,ek->ei", J, g_e),
        "hessian": hessian,
        "X": X,
        "J": J,
        "x": x,
        "A": A,
        "band": None if factors is None else factors.band,
        "definite": np.ones(len(P), bool) if factors is None else factors.definite,
    }
    bank.cache.clear()
    bank.cache["last"] = chains
    bank.cache[key] = result
    return result


#: Ends that have moved by less than this since their chain's last tangent (positions
#: relative to the beam's length, rotations [rad]) keep that tangent, their interior
#: checked by the gradient alone (:func:`~flexnet.model.elements.spatial_chain.kept_tangent`):
#: roundoff, so that the tangent is the one a fresh evaluation gives.  Not more: the
#: condensed tangent of a stretched leaf moves by some 10³ times the ends' relative
#: motion (its axial stiffness over its bending one), and a tangent kept over 3·10⁻¹¹
#: moved sr4dof_3d's frequencies by 10⁻⁷.  The points of a block that converged
#: before the others stand still while those take their last step: their chains
#: keep their tangents (docs/performance.md, "Kept tangents, banded chains, a
#: longer predictor").
KEPT_TANGENT = 1e-14


class _Chains(NamedTuple):
    """Some chains' states (the chains at ``index`` of a bank): node positions x and
    triads A, energy V, gradient G, tangent K, the interior's static response X, the
    interior factors (None without an interior) and the end nodes' (x, A) where K
    was computed."""

    index: np.ndarray
    x: np.ndarray
    A: np.ndarray
    V: np.ndarray
    G: np.ndarray
    K: ChainTangent
    X: np.ndarray
    factors: InteriorFactors | None
    tangent_at: tuple[np.ndarray, np.ndarray]


def _interiors(bank: _Bank, x: np.ndarray, A: np.ndarray) -> _Chains:
    """The chains' interiors at equilibrium from the prediction x, A.  A chain whose
    ends have moved by less than :data:`KEPT_TANGENT` since its last tangent keeps
    that tangent where the gradient confirms its interior; the others are solved by
    :func:`equilibrium`."""
    E, ends = len(x), [0, bank.segments]
    here = (x[:, ends], A[:, ends])
    keep = _keepable(bank, *here)
    parts = []
    if keep.any():
        index = np.flatnonzero(keep)
        last = bank.cache["last"]
        kept = kept_tangent(
            x[index], A[index], _chains(bank.sub, index), bank.length[index],
            last.factors.subset(index), last.K.subset(index),
        )  # fmt: skip
        confirmed = kept[-1]
        keep[index[~confirmed]] = False
        index = index[confirmed]
        parts.append(
            _Chains(
                index,
                *(v[confirmed] for v in kept[:4]),
                last.K.subset(index),
                last.X[index],
                last.factors.subset(index),
                (last.tangent_at[0][index], last.tangent_at[1][index]),
            )  # fmt: skip
        )
    if not keep.all():
        index = np.flatnonzero(~keep)
        solved = _equilibrium(bank, x[index], A[index], index)
        parts.append(_Chains(index, *solved, (here[0][index], here[1][index])))
    return parts[0] if len(parts) == 1 else _joined(E, parts)


def _keepable(bank: _Bank, x_ends: np.ndarray, A_ends: np.ndarray) -> np.ndarray:
    """Which chains' ends (x, A of their end nodes) have moved by less than
    :data:`KEPT_TANGENT` since their last tangent."""
    last = bank.cache.get("last")
    if last is None or last.factors is None or last.x.shape[0] != len(x_ends):
        return np.zeros(len(x_ends), bool)
    x_at, A_at = last.tangent_at
    moved = np.abs(x_ends - x_at).max(axis=(1, 2)) / bank.length
    turned = np.abs(increment(A_ends, A_at)).max(axis=(1, 2))
    return np.maximum(moved, turned) < KEPT_TANGENT


def _chains(sub: tuple, index: np.ndarray) -> tuple:
    """The sub-element properties (each (E, N)) of the chains at ``index``."""
    return tuple(np.asarray(v)[index] for v in sub)


def _equilibrium(bank: _Bank, x, A, index):
    """:func:`equilibrium` of the chains at ``index`` from x, A, or from the Hermite
    curve between their ends where that start does not converge."""
    sub, length, names = _chains(bank.sub, index), bank.length[index], [bank.names[k] for k in index]
    try:
        return equilibrium(x, A, sub, length, names)
    except ConvergenceError:
        N = bank.segments
        x, A = _fresh(bank, x[:, 0], A[:, 0], x[:, N], A[:, N])
        return equilibrium(x, A, sub, length, names)


def _joined(count: int, parts: list[_Chains]) -> _Chains:
    """The states of ``count`` chains from parts that hold them all."""

    def whole(name: str) -> np.ndarray:
        first = getattr(parts[0], name)
        out = np.empty((count,) + first.shape[1:], first.dtype)
        for part in parts:
            out[part.index] = getattr(part, name)
        return out

    factors = [(part.index, part.factors) for part in parts]
    at = [np.empty((count,) + parts[0].tangent_at[i].shape[1:]) for i in range(2)]
    for part in parts:
        at[0][part.index], at[1][part.index] = part.tangent_at
    return _Chains(
        np.arange(count), whole("x"), whole("A"), whole("V"), whole("G"),
        ChainTangent.joined(count, [(part.index, part.K) for part in parts]), whole("X"),
        None if any(f is None for _, f in factors) else InteriorFactors.joined(count, factors), tuple(at),
    )  # fmt: skip


def _fresh(bank: _Bank, x0, A0, xN, AN):
    N = bank.segments
    x, A = np.empty((len(x0), N + 1, 3)), np.empty((len(x0), N + 1, 3, 3))
    x[:, 0], x[:, N], A[:, 0], A[:, N] = x0, xN, A0, AN
    if N > 1:
        x[:, 1:-1], A[:, 1:-1] = initial_interior(x0, A0, xN, AN, N)
    return x, A


def _start(bank: _Bank, x0, A0, xN, AN):
    """The interior predicted from the last converged state on its static shapes
    (to first order in the ends' motion), or the Hermite curve between the ends."""
    last = bank.cache.get("last")
    N = bank.segments
    if last is None or last.x.shape[0] != len(x0) or N == 1:
        return _fresh(bank, x0, A0, xN, AN)
    moved = []
    for xe, Ae, k in ((x0, A0, 0), (xN, AN, N)):
        moved += [xe - last.x[:, k], increment(Ae, last.A[:, k])]
    delta = -np.einsum("eij,ej->ei", last.X, np.concatenate(moved, axis=1)).reshape(len(x0), N - 1, NODE)
    x, A = last.x.copy(), last.A.copy()
    x[:, 0], x[:, N], A[:, 0], A[:, N] = x0, xN, A0, AN
    x[:, 1:-1] += delta[..., :3]
    A[:, 1:-1] = turn(delta[..., 3:].reshape(-1, 3), A[:, 1:-1].reshape(-1, 3, 3)).reshape(A[:, 1:-1].shape)
    return x, A


# --------------------------------------------------------------- building
@dataclass(frozen=True)
class SpatialSection:
    """The section and material of an entry of real beams in space."""

    section: Section
    height_axis: np.ndarray
    modulus: float
    shear_modulus: float
    density: float
    strength: float | None


def spatial_section(spec, path: str, ctx) -> SpatialSection:
    """The section and material of an entry of real beams in a file in space:
    ``thickness`` and ``height`` (or ``diameter``), ``height_axis`` (default +z),
    ``modulus``, ``poisson`` or ``shear_modulus``, ``density``, ``strength``."""
    from flexnet.model.elements.section import strength_of

    diameter = getattr(spec, "diameter", None)
    if diameter is not None:
        if spec.thickness is not None or spec.height is not None:
            ctx.problem(f"{path}.diameter", "give either `diameter` or `thickness` and `height`, not both")
        section = Section.circle(ctx.number(diameter, f"{path}.diameter", "m", positive=True))
    else:
        for name in ("thickness", "height"):
            if getattr(spec, name) is None:
                ctx.problem(f"{path}.{name}", f"real beams need their `{name}` [m] (or a `diameter`)")
        T = ctx.number(
            spec.thickness if spec.thickness is not None else 1.0, f"{path}.thickness", "m", positive=True
        )
        H = ctx.number(spec.height if spec.height is not None else 1.0, f"{path}.height", "m", positive=True)
        section = Section.rectangle(T, H) if T > 0 and H > 0 else Section.rectangle(1.0, 1.0)
    modulus = ctx.number(spec.modulus, f"{path}.modulus", "Pa", positive=True)
    density = ctx.number(spec.density, f"{path}.density", "kg/m^3")
    if math.isfinite(density) and density < 0:
        ctx.problem(f"{path}.density", f"must not be negative, got {density:g}")
    height_axis = np.array([0.0, 0.0, 1.0])
    if spec.height_axis is not None:
        height_axis = ctx.direction(spec.height_axis, f"{path}.height_axis")
    return SpatialSection(
        section,
        height_axis,
        modulus,
        _shear_modulus(spec, modulus, path, ctx),
        density,
        strength_of(spec, path, ctx),
    )


def _shear_modulus(spec, modulus: float, path: str, ctx) -> float:
    """G from ``shear_modulus``, or E/(2(1 + ν)) from ``poisson`` [Pa]."""
    if spec.shear_modulus is not None:
        if spec.poisson is not None:
            ctx.problem(f"{path}.poisson", "give either `poisson` or `shear_modulus`, not both")
        return ctx.number(spec.shear_modulus, f"{path}.shear_modulus", "Pa", positive=True)
    if spec.poisson is None:
        ctx.problem(
            path,
            "beams in space twist: give the material's `poisson` (G = E/(2(1+nu))) or its `shear_modulus`",
        )
        return math.nan
    nu = ctx.number(spec.poisson, f"{path}.poisson", "")
    if not -1 < nu < 0.5:
        ctx.problem(f"{path}.poisson", f"Poisson's ratio must lie in (-1, 0.5), got {nu:g}")
    return modulus / (2 * (1 + nu))


def spatial_beam(name, a, b, start, end, material: SpatialSection, segments, arms, ctx, path) -> SpatialBeam:
    """A :class:`SpatialBeam` from its end points [m], material and arms (``start``
    and ``end`` minus the stages' reference points); a height axis along the beam
    is reported at ``path``."""
    axis = end - start
    height_axis = material.height_axis
    if np.all(np.isfinite(axis)) and np.linalg.norm(np.cross(axis, height_axis)) <= 1e-9 * np.linalg.norm(
        axis
    ):
        ctx.problem(
            f"{path}.height_axis", "the section's height axis lies along the beam; give one across it"
        )
        height_axis = np.roll(axis, 1) if np.any(axis) else np.array([0.0, 0.0, 1.0])
    return SpatialBeam(
        name,
        a,
        b,
        start=start,
        end=end,
        section=material.section,
        height_axis=height_axis,
        modulus=material.modulus,
        shear_modulus=material.shear_modulus,
        density=material.density,
        segments=segments,
        arm_a=arms[0],
        arm_b=arms[1],
        strength=material.strength,
    )
