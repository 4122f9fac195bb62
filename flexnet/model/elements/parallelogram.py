"""The ideal parallelogram flexure (the paper's element) and the modules
built from it: the DPFM, and parallelograms made of two real beams.

Ideal parallelogram (``model: ideal``)
--------------------------------------
Two equal guided beams of length L along unit direction d (from stage a's
end to stage b's end), n = d rotated by +90°.  Seen from stage a, the far
end's relative displacement r has transverse deflection t = n·r, and
arc-length conservation of inextensible beams gives the constraint (paper
eqs. 1-2; docs/theory.md)

    g = d·r + (3/5) t²/L = 0,

so the far end always moves toward the near end.  The elastic energy is
½ k t² with k the transverse stiffness of the pair [N/m].  A parallelogram
holds the relative rotation of its stages: when either stage rotates, a
second constraint θ_b - θ_a = 0 is added.

The beams' own mass m_b [kg] (``beam_mass``) moves with the guided-beam
velocity field: transverse w(ξ) = w_a + t N₂(ξ), N₂ = 3ξ² - 2ξ³, and the
arc-length motion of the material along the beam, -(t²/2L) S(ξ) with
S(ξ) = ∫₀^ξ N₂'² = 12ξ³ - 18ξ⁴ + (36/5)ξ⁵.  Its kinetic energy, on the
attachment velocities v_a, v_b, is ½ vᵀ M_b v with (docs/theory.md,
"The beams' own mass")

    M_b = m_b [ A ⊗ d dᵀ + T ⊗ n nᵀ + κ τ² B ⊗ n nᵀ ],
    A = [[1/3, 1/6], [1/6, 1/3]],  T = [[13/35, 9/70], [9/70, 13/35]],
    B = [[1, -1], [-1, 1]],  κ = 162/1925,  τ = t/L,

exact for that field on the constraint manifold (the d-d block with the
linearized constraint already carries the deflection-proportional coupling
-(3/5)(t/L) of axial and transverse motion).

Stresses.  Each of the ``count`` beams is a guided beam (both ends clamped,
neither turning) of tension N = λ/count and transverse deflection t; its
moment is antisymmetric, largest at the two ends, where to first order in the
axial force (the order of the model's (6/5) λ/L stiffness term; docs/theory.md)

    M = 6 E'I t/L² + N t/10,

and the largest stress, on the outer fibre at an end, is
σ = |N|/A + |M| (T/2)/I  (= 3E'T|t|/L² at N = 0).  It is known when the file
gives the section (``beam``); with ``stiffness`` alone it is not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import Field, model_validator

from flexnet.format.schema import Direction, Name, Number, Spec
from flexnet.model.elements.base import (
    CLAMPED_CLAMPED,
    ENDS,
    POSE,
    Element,
    attachment_motion,
    relative_motion,
    rotation,
)
from flexnet.model.elements.registry import ElementType, Sampler
from flexnet.model.elements.section import BeamSection, SectionSpec, strength_of

__all__ = [
    "Parallelogram",
    "ARC_LENGTH_COEFFICIENT",
    "BEAM_MASS_AXIAL",
    "BEAM_MASS_TRANSVERSE",
    "BEAM_MASS_DEFLECTION",
    "normal_of",
    "build_parallelogram",
    "build_dpfm",
]

#: The 3/5 of the arc-length law d·r = -(3/5) t²/L (paper eqs. 1-2).
ARC_LENGTH_COEFFICIENT = 0.6
#: Consistent mass of the axial motion (linear shape), per unit beam mass.
BEAM_MASS_AXIAL = np.array([[1 / 3, 1 / 6], [1 / 6, 1 / 3]])
#: Consistent mass of the transverse motion (guided-beam cubic), per unit beam mass.
BEAM_MASS_TRANSVERSE = np.array([[13 / 35, 9 / 70], [9 / 70, 13 / 35]])
#: κ of the (t/L)² ṫ² term the arc-length motion adds: ∫S² - (12/25) = 162/1925.
BEAM_MASS_DEFLECTION = 162 / 1925
#: Transverse deflection |t|/L up to which the 3/5 law is accurate (its
#: shortening within 0.33 % of the exact elastica; frequencies within 0.4 % of
#: beam finite elements, docs/validation-fe.md) ...
ACCURATE_DEFLECTION = 0.10
#: ... and beyond which the ideal model is refused: at 25 % the 3/5 law's
#: shortening is 2.2 % short of the elastica's, and the error grows as (t/L)²
#: (3.2 % at 30 %, 9.3 % at 50 %; docs/theory.md).
VALID_DEFLECTION = 0.25


# ------------------------------------------------------------- file entries
class BeamSpec(Spec):
    """Beam geometry and material; the parallelogram's transverse stiffness is
    ``count * 12 * E' * I / L**3`` with ``I = height * thickness**3 / 12`` and
    the plate modulus ``E' = E / (1 - nu**2)`` (``modulus: plain`` uses E)."""

    thickness: Number = Field(description="In-plane beam thickness T [m].")
    height: Number = Field(description="Out-of-plane beam height H [m].")
    E: Number = Field(description="Young's modulus [Pa].")
    nu: Number = Field(default=0.0, description="Poisson's ratio [-].")
    modulus: Literal["plate", "plain"] = Field(
        default="plate", description="Bending modulus: plate E/(1-nu^2) (wide beams) or plain E."
    )
    count: int = Field(default=2, ge=1, le=1000, description="Number of parallel beams.")


_IDEAL_ONLY = ("stiffness", "beam", "beam_mass")
_BEAMS_ONLY = (
    "separation",
    "thickness",
    "height",
    "modulus",
    "density",
    "segments",
    "at",
    "poisson",
    "shear_modulus",
    "height_axis",
)


class FlexureSpec(SectionSpec):
    """What a parallelogram and a DPFM share: the beams, as an ideal pair (`model: ideal`) or two real beams (`model: beams`)."""

    length: Number = Field(description="Beam length L [m].")
    model: Literal["ideal", "beams"] = Field(
        default="ideal",
        description="`ideal`: the paper's parallelogram (3/5 arc-length law, rotation held); "
        "`beams`: two real beams (flexnet.model.elements.beam) at `separation`.",
    )
    stiffness: Number | None = Field(
        default=None, description="Transverse stiffness of the whole parallelogram [N/m] (ideal)."
    )
    beam: BeamSpec | None = Field(default=None, description="Beam geometry, instead of stiffness (ideal).")
    beam_mass: Number = Field(
        default=0.0, description="Mass of one parallelogram's beams [kg] (ideal; 0: massless)."
    )
    separation: Number | None = Field(default=None, description="Distance between the two beams [m] (beams).")
    at: tuple[Number, Number] | tuple[Number, Number, Number] | None = Field(
        default=None,
        description="Centre of the beams' `to` ends at rest [m] ([x, y, z] in space; beams; parallelogram "
        "only); default: the "
        "`to` stage's position, or with `to` ground the `from` ends centred on the `from` stage's position.",
    )
    segments: int = Field(
        default=8, ge=1, le=64, description="Sub-elements per beam (beams; default 8, 24 in a file in space)."
    )

    @model_validator(mode="after")
    def _fields_of_the_model(self):
        given = self.model_fields_set
        if self.model == "ideal":
            wrong = [f for f in _BEAMS_ONLY if f in given]
            if wrong:
                raise ValueError(
                    f"`{wrong[0]}` belongs to `model: beams`; an ideal parallelogram takes "
                    "`stiffness` or `beam` (and `beam_mass`)"
                )
            if (self.stiffness is None) == (self.beam is None):
                raise ValueError("give exactly one of `stiffness` or `beam`")
        else:
            wrong = [f for f in _IDEAL_ONLY if f in given]
            if wrong:
                raise ValueError(
                    f"`{wrong[0]}` belongs to `model: ideal`; `model: beams` takes "
                    "`separation`, `thickness`, `height`, `modulus` and optional `density`"
                )
            missing = [
                f for f in ("separation", "thickness", "height", "modulus") if getattr(self, f) is None
            ]
            if missing:
                raise ValueError(f"`model: beams` needs `{missing[0]}`")
        return self


class ParallelogramSpec(FlexureSpec):
    """A parallelogram flexure joining stage ``from`` to stage ``to``."""

    type: Literal["parallelogram"] = Field(description="Element type tag.")
    name: Name | None = Field(default=None, description="Element name (default: generated, `p1`, `p2`, ...).")
    from_: Name = Field(alias="from", description="Stage at the near end of the beams.")
    to: Name = Field(description="Stage at the far end of the beams.")
    direction: Direction = Field(description="Unit direction of the beams from `from` to `to`.")


class DPFMSpec(FlexureSpec):
    """A double parallelogram flexure module primary → secondary → reference (``at``
    is for single parallelograms).

    Expands to parallelograms ``NAME.ps`` (primary→secondary along
    ``direction``) and ``NAME.sr`` (secondary→reference along its opposite).
    """

    type: Literal["dpfm"] = Field(description="Element type tag.")
    name: Name | None = Field(
        default=None, description="Module name; its parallelograms are `NAME.ps` and `NAME.sr`."
    )

    @model_validator(mode="after")
    def _no_at(self):
        if self.at is not None:
            raise ValueError(
                "`at` places one parallelogram's beams; write the DPFM as two parallelograms to use it"
            )
        return self

    primary: Name = Field(description="The stage the module guides.")
    secondary: Name = Field(description="The secondary stage (declared under `stages`).")
    reference: Name = Field(description="The stage (or `ground`) the module is mounted on.")
    direction: Direction = Field(description="Unit direction of the primary→secondary beams.")


def normal_of(direction: np.ndarray) -> np.ndarray:
    """``direction`` rotated by +90°: n = (-d_y, d_x)."""
    return np.array([-direction[1], direction[0]])


@dataclass(frozen=True)
class _Bank:
    d: np.ndarray  # (E, 2)
    n: np.ndarray  # (E, 2)
    length: np.ndarray  # (E,)
    stiffness: np.ndarray  # (E,)
    arm_a: np.ndarray  # (E, 2)
    arm_b: np.ndarray  # (E, 2)
    holds_rotation: bool
    #: No stage of these elements rotates: r = u_b - u_a, a constant Jacobian, no Hessian.
    translating: bool = False
    #: Per element: E' [Pa], T [m], H [m], count (NaN where the file gave no section).
    sections: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    cache: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Parallelogram(Element):
    """An ideal parallelogram flexure of two guided beams (see the module notes).

    Parameters
    ----------
    direction
        Unit beam direction d from ``a``'s end to ``b``'s end.
    length
        Beam length L [m].
    stiffness
        Transverse stiffness k of the pair [N/m].
    section
        The beams' section and bending modulus when the stiffness came from
        beam geometry (:class:`~flexnet.model.elements.section.BeamSection`), else None.
    beam_mass
        Mass of the parallelogram's beams m_b [kg] (0: massless, the paper's model).
    holds_rotation
        Add the constraint θ_b - θ_a = 0 (when either stage rotates).
    arm_a, arm_b
        Attachment points minus the stages' reference points at rest [m]
        (zero for stages that do not rotate).

    Examples
    --------
    >>> p = Parallelogram("p", "A", "B", direction=np.array([1.0, 0.0]), length=0.05, stiffness=1e4)
    >>> t = 0.005
    >>> float(p.constraint([0, 0, 0, -0.6 * t**2 / 0.05, t, 0])[0])
    0.0
    """

    direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))
    length: float = 1.0
    stiffness: float = 0.0
    section: BeamSection | None = None
    beam_mass: float = 0.0
    holds_rotation: bool = False
    arm_a: np.ndarray = field(default_factory=lambda: np.zeros(2))
    arm_b: np.ndarray = field(default_factory=lambda: np.zeros(2))
    strength: float | None = None

    n_constraints: ClassVar[int] = 1
    supports: ClassVar[frozenset[str]] = frozenset(
        {"drawing", "fe", "symbolic", "tolerance", "deflection", "stress", "points"}
    )
    kind: ClassVar[str] = "parallelogram"
    noun: ClassVar[str] = "flexures"
    mass_field: ClassVar[str] = "beam_mass"
    mass_unit: ClassVar[str] = "kg"
    #: |t|/L up to which the model is accurate, and beyond which it is refused.
    accurate_deflection: ClassVar[float] = ACCURATE_DEFLECTION
    valid_deflection: ClassVar[float] = VALID_DEFLECTION

    @property
    def constraint_count(self) -> int:
        return 2 if self.holds_rotation else 1

    def summary(self) -> dict:
        out = {
            "direction": [float(v) for v in self.direction],
            "length_m": float(self.length),
            "stiffness_n_per_m": float(self.stiffness),
        }
        if self.beam_mass:
            out["beam_mass_kg"] = float(self.beam_mass)
        if self.holds_rotation:
            out["holds_rotation"] = True
        if self.strength is not None:
            out["strength_pa"] = float(self.strength)
        return out

    @property
    def beam_direction(self) -> np.ndarray:
        return self.direction

    @property
    def ties_rotation(self) -> bool:
        return self.holds_rotation

    def untied(self) -> Parallelogram:
        from dataclasses import replace

        return replace(self, holds_rotation=False)

    @property
    def normal(self) -> np.ndarray:
        """Unit normal n = d rotated by +90°."""
        return normal_of(self.direction)

    @property
    def mass_value(self) -> float:
        return self.beam_mass

    @property
    def length_scale(self) -> float:
        return self.length

    @property
    def own_mass(self) -> float:
        """The mass of the beams [kg] (``beam_mass``)."""
        return self.beam_mass

    @property
    def own_mode_hz(self) -> float | None:
        """First clamped-clamped bending mode of the beams [Hz]:
        ω = λ²√(EI/(μL⁴)) with λ = 4.7300, and with EI = kL³/12 and μ = m_b/L
        summed over the beams, ω = λ²√(k/(12 m_b)) (k the transverse stiffness
        [N/m], m_b the beams' mass [kg])."""
        if not self.beam_mass:
            return None
        return CLAMPED_CLAMPED**2 * math.sqrt(self.stiffness / (12 * self.beam_mass)) / (2 * math.pi)

    @property
    def bending_stiffness(self) -> float:
        """E'·(count·I) [N m²] of the equivalent beam: from the section when the
        file gave beam geometry, else from k = 12 E'(count·I)/L³ (= 24 E'I/L³ for a pair).

        Examples
        --------
        >>> p = Parallelogram("p", "A", "B", length=0.0475, stiffness=8826.0)
        >>> round(p.bending_stiffness, 5)
        0.07882
        """
        if self.section is not None:
            return self.section.modulus * self.section.count * self.section.inertia
        return self.stiffness * self.length**3 / 12.0

    def fe_parts(self, context) -> list:
        """One equivalent beam of summed EI (two beams whose ends cannot rotate
        deform alike), the beams' mass spread along it, laid from stage a's
        position along d (from b's backwards when a is ground); plus a rotation
        tie when a stage at either end rotates (flexnet.checks.fe module notes)."""
        from flexnet.model.fe_description import FEBeam, FETie

        EI = self.bending_stiffness
        d = np.asarray(self.direction, float)
        if self.a == "ground":
            start = np.asarray(context.positions[self.b], float) - self.length * d
        else:
            start = np.asarray(context.positions[self.a], float)
        end = start + self.length * d
        beam = FEBeam(
            self.name,
            self.a,
            self.b,
            (float(start[0]), float(start[1])),
            (float(end[0]), float(end[1])),
            EA=context.axial_ratio * 12.0 * EI / self.length**2,
            EI=EI,
            mass_per_length=self.beam_mass / self.length,
            **self._fe_stress(),
        )
        if not {self.a, self.b} & context.rotating:
            return [beam]
        return [beam, FETie(f"{self.name}.tie", self.a, self.b, context.tie_ratio * 12.0 * EI / self.length)]

    def _fe_stress(self) -> dict:
        """The equivalent beam's stress per force and moment: its N and M are the
        sums over the ``count`` beams, so 1/(count·A) and c/(count·I)."""
        if self.section is None:
            return {}
        sec = self.section
        return {
            "stress_per_force": 1.0 / (sec.count * sec.area),
            "stress_per_moment": sec.fibre / (sec.count * sec.inertia),
        }

    # --- closed form (flexnet.checks.symbolic) ------------------------------------------
    def symbolic_directions(self, exact):
        """d and n as sympy column vectors, each cosine through ``exact`` (float → sympy)."""
        import sympy as sp

        d = sp.Matrix([exact(float(v)) for v in self.direction])
        return d, sp.Matrix([-d[1], d[0]])

    def symbolic_constraint(self, exact, coupling):
        """The linearized arc-length row over r = u_b - u_a: (d + a n)ᵀ, a = (6/5) t/L (eq. 4)."""
        d, n = self.symbolic_directions(exact)
        return (d + coupling * n).T

    def symbolic_stiffness(self, exact, stiffness, length, axial_force):
        """∂²V/∂r² + λ ∂²g/∂r² = (k + (6/5) λ/L) n nᵀ over r [N/m]."""
        import sympy as sp

        _, n = self.symbolic_directions(exact)
        return (stiffness + axial_force * 2 * sp.nsimplify(ARC_LENGTH_COEFFICIENT) / length) * n * n.T

    def symbolic_mass(self, exact, coupling):
        """M_b per unit beam mass over (u_a, u_b) (4 × 4), with τ = t/L = (5/6) a."""
        import sympy as sp

        d, n = self.symbolic_directions(exact)
        tau = coupling / (2 * sp.nsimplify(ARC_LENGTH_COEFFICIENT))
        A = sp.Matrix([[sp.Rational(1, 3), sp.Rational(1, 6)], [sp.Rational(1, 6), sp.Rational(1, 3)]])
        T = sp.Matrix([[sp.Rational(13, 35), sp.Rational(9, 70)], [sp.Rational(9, 70), sp.Rational(13, 35)]])
        B = sp.Matrix([[1, -1], [-1, 1]])
        return sp.kronecker_product(A, d * d.T) + sp.kronecker_product(
            T + sp.Rational(162, 1925) * tau**2 * B, n * n.T
        )

    def drawing(self, geometry) -> list:
        """The flexure as drawn (``"drawing"`` in :attr:`supports`): a pair of
        guided beams of length L along d; the renderer places it on the stages
        (an ideal parallelogram has no transverse geometry of its own)."""
        from flexnet.model.shapes import GuidedPair

        return [
            GuidedPair(self.name, (self.a, self.b), np.asarray(self.direction, float), float(self.length))
        ]

    def scaled(self, factor: float) -> Parallelogram:
        """The same flexure with its transverse stiffness times ``factor`` (tolerance studies)."""
        from dataclasses import replace

        return replace(self, stiffness=self.stiffness * float(factor))

    # --- batched physics -------------------------------------------------
    @classmethod
    def bank(cls, elements: list[Parallelogram]) -> _Bank:
        d = np.array([e.direction for e in elements], float).reshape(-1, 2)
        return _Bank(
            d,
            np.column_stack([-d[:, 1], d[:, 0]]),
            np.array([e.length for e in elements], float),
            np.array([e.stiffness for e in elements], float),
            np.array([e.arm_a for e in elements], float).reshape(-1, 2),
            np.array([e.arm_b for e in elements], float).reshape(-1, 2),
            bool(elements and elements[0].holds_rotation),
            translating=not any(e.holds_rotation or np.any(e.arm_a) or np.any(e.arm_b) for e in elements),
            sections=np.array([_section_row(e.section) for e in elements], float).reshape(-1, 4),
        )

    @staticmethod
    def _motion(bank: _Bank, P: np.ndarray):
        """r, ∂r/∂P, ∂²r/∂P² (:func:`~flexnet.model.elements.base.relative_motion`), for
        the last poses seen (several methods ask for them in one evaluation)."""
        key = P.tobytes()
        if key not in bank.cache:
            if bank.translating and not (np.any(P[:, 2]) or np.any(P[:, 5])):
                bank.cache.clear()
                bank.cache[key] = _translation(P)
            else:
                span = bank.length[:, None] * bank.d
                bank.cache.clear()
                bank.cache[key] = relative_motion(P, bank.arm_a, bank.arm_b, span, in_frame_a=True)
        return bank.cache[key]

    @classmethod
    def constraint_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        r, _, _ = cls._motion(bank, P)
        t = np.einsum("ek,ek->e", bank.n, r)
        g = np.einsum("ek,ek->e", bank.d, r) + ARC_LENGTH_COEFFICIENT * t * t / bank.length
        if bank.holds_rotation:
            return np.column_stack([g, P[:, 5] - P[:, 2]])
        return g[:, None]

    @classmethod
    def constraint_jacobian_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """[d + (6/5)(t/L) n]·∂r/∂P: the linearized relation of eq. (4)."""
        r, J, _ = cls._motion(bank, P)
        t = np.einsum("ek,ek->e", bank.n, r)
        g_r = bank.d + (2 * ARC_LENGTH_COEFFICIENT * t / bank.length)[:, None] * bank.n
        rows = [np.einsum("ek,ekj->ej", g_r, J)]
        if bank.holds_rotation:
            turn = np.zeros((len(P), ENDS))
            turn[:, 5], turn[:, 2] = 1.0, -1.0
            rows.append(turn)
        return np.stack(rows, axis=1)

    @classmethod
    def constraint_hessians_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """(6/5)/L (nᵀJ)ᵀ(nᵀJ) + Σₖ (∂g/∂rₖ) ∂²rₖ/∂P²."""
        r, J, H = cls._motion(bank, P)
        t = np.einsum("ek,ek->e", bank.n, r)
        g_r = bank.d + (2 * ARC_LENGTH_COEFFICIENT * t / bank.length)[:, None] * bank.n
        nJ = np.einsum("ek,ekj->ej", bank.n, J)
        hess = (2 * ARC_LENGTH_COEFFICIENT / bank.length)[:, None, None] * np.einsum("ei,ej->eij", nJ, nJ)
        hess = hess + np.einsum("ek,ekij->eij", g_r, H)
        rows = [hess]
        if bank.holds_rotation:
            rows.append(np.zeros_like(hess))
        return np.stack(rows, axis=1)

    @classmethod
    def energy_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        t = cls.deflection_batch(bank, P)
        return 0.5 * bank.stiffness * t * t

    @classmethod
    def energy_gradient_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        r, J, _ = cls._motion(bank, P)
        t = np.einsum("ek,ek->e", bank.n, r)
        return (bank.stiffness * t)[:, None] * np.einsum("ek,ekj->ej", bank.n, J)

    @classmethod
    def energy_hessian_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        r, J, H = cls._motion(bank, P)
        t = np.einsum("ek,ek->e", bank.n, r)
        nJ = np.einsum("ek,ekj->ej", bank.n, J)
        k = bank.stiffness[:, None, None]
        return k * np.einsum("ei,ej->eij", nJ, nJ) + k * t[:, None, None] * np.einsum(
            "ek,ekij->eij", bank.n, H
        )

    @classmethod
    def deflection_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """t = n·r [m]."""
        r, _, _ = cls._motion(bank, P)
        return np.einsum("ek,ek->e", bank.n, r)

    @classmethod
    def stress_batch(cls, bank: _Bank, P: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
        """σ = |N|/A + |M| (T/2)/I [Pa] at the beams' ends, M = 6E'I t/L² + N t/10 and
        N = λ/count (module notes); NaN where the file gave no section."""
        modulus, thickness, height, count = bank.sections.T
        t = cls.deflection_batch(bank, P)
        N = multipliers[:, 0] / count
        inertia = height * thickness**3 / 12
        moment = 6 * modulus * inertia * t / bank.length**2 + N * t / 10
        return np.abs(N) / (height * thickness) + np.abs(moment) * (thickness / 2) / inertia

    @classmethod
    def mass_batch(cls, bank: _Bank, P: np.ndarray) -> np.ndarray:
        """M_b per unit beam mass on the pose velocities (module notes)."""
        E = len(P)
        tau = cls.deflection_batch(bank, P) / bank.length
        R = rotation(P[:, 2])  # the beams turn with stage a
        d = np.einsum("eij,ej->ei", R, bank.d)
        n = np.einsum("eij,ej->ei", R, bank.n)
        dd, nn = np.einsum("ei,ej->eij", d, d), np.einsum("ei,ej->eij", n, n)
        B = np.array([[1.0, -1.0], [-1.0, 1.0]])
        deflected = BEAM_MASS_DEFLECTION * tau**2
        M_att = (
            np.einsum("ab,eij->eaibj", BEAM_MASS_AXIAL, dd)
            + np.einsum("ab,eij->eaibj", BEAM_MASS_TRANSVERSE, nn)
            + deflected[:, None, None, None, None] * np.einsum("ab,eij->eaibj", B, nn)
        ).reshape(E, 4, 4)
        _, Ja, _ = attachment_motion(P[:, :POSE], bank.arm_a)
        _, Jb, _ = attachment_motion(P[:, POSE:], bank.arm_b)
        Jatt = np.zeros((E, 4, ENDS))
        Jatt[:, :2, :POSE], Jatt[:, 2:, POSE:] = Ja, Jb
        return np.einsum("eki,ekl,elj->eij", Jatt, M_att, Jatt)


def _section_row(section: BeamSection | None) -> tuple[float, float, float, float]:
    """(E', T, H, count) of a bank's row, NaN without a section."""
    if section is None:
        return (math.nan,) * 4
    return (section.modulus, section.thickness, section.height, section.count)


def _translation(P: np.ndarray):
    """r = u_b - u_a with its constant Jacobian and zero Hessian (no stage rotates)."""
    E = len(P)
    J = np.zeros((E, 2, ENDS))
    J[:, 0, 0] = J[:, 1, 1] = -1.0
    J[:, 0, 3] = J[:, 1, 4] = 1.0
    return P[:, 3:5] - P[:, 0:2], J, np.zeros((E, 2, ENDS, ENDS))


# --------------------------------------------------------------- building
def flexure_stiffness(spec: Any, length: float, path: str, ctx) -> tuple[float, tuple | None]:
    """Transverse stiffness [N/m]: given, or count·12·E'·I/L³ from ``beam``."""
    if spec.stiffness is not None:
        return ctx.number(spec.stiffness, f"{path}.stiffness", "N/m", positive=True), None
    beam = spec.beam
    b = f"{path}.beam"
    thickness = ctx.number(beam.thickness, f"{b}.thickness", "m", positive=True)
    height = ctx.number(beam.height, f"{b}.height", "m", positive=True)
    modulus = ctx.number(beam.E, f"{b}.E", "Pa", positive=True)
    nu = ctx.number(beam.nu, f"{b}.nu", "")
    if math.isfinite(nu) and not (-1.0 < nu < 0.5):
        ctx.problem(f"{b}.nu", f"Poisson's ratio must lie in (-1, 0.5), got {nu:g}")
    values = (thickness, height, modulus, length)
    if not (all(v > 0 and math.isfinite(v) for v in values) and -1.0 < nu < 0.5):
        return math.nan, None  # already reported
    bending = modulus / (1 - nu**2) if beam.modulus == "plate" else modulus
    section = BeamSection(bending, thickness, height, beam.count)
    stiffness = beam.count * 12 * bending * section.inertia / length**3
    if not 0 < stiffness <= ctx.max_magnitude:
        ctx.problem(b, f"the beams give a transverse stiffness of {stiffness:.3g} N/m, which is not physical")
    return stiffness, section


def _ideal(name, a, b, d, length, k, section, beam_mass, strength, ctx) -> Parallelogram:
    """An ideal parallelogram with its attachment arms (the `to` stage's position
    is the far end, or with `to` ground the `from` stage's is the near end)."""
    rotates = ctx.rotates(a) or ctx.rotates(b)
    arm_a, arm_b = np.zeros(2), np.zeros(2)
    pa, pb = ctx.position(a), ctx.position(b)
    if rotates and (pa is not None or pb is not None):  # a missing position is reported with the stage
        near, far = (pb - length * d, pb) if pb is not None else (pa, pa + length * d)
        arm_a = near - pa if ctx.rotates(a) and pa is not None else arm_a
        arm_b = far - pb if ctx.rotates(b) and pb is not None else arm_b
    return Parallelogram(
        name,
        a,
        b,
        direction=d,
        length=length,
        stiffness=k,
        section=section,
        beam_mass=beam_mass,
        holds_rotation=rotates,
        arm_a=arm_a,
        arm_b=arm_b,
        strength=strength,
    )


def _common(spec, path: str, ctx):
    length = ctx.number(spec.length, f"{path}.length", "m", positive=True)
    d = ctx.direction(spec.direction, f"{path}.direction")
    return length, d


def _ideal_fields(spec, length, path, ctx):
    k, section = flexure_stiffness(spec, length, path, ctx)
    beam_mass = ctx.number(spec.beam_mass, f"{path}.beam_mass", "kg")
    if not beam_mass >= 0:
        if math.isfinite(beam_mass):
            ctx.problem(f"{path}.beam_mass", f"must not be negative, got {beam_mass:g}")
    return k, section, beam_mass, strength_of(spec, path, ctx)


def _refused_in_space(spec, path: str, ctx) -> bool:
    """True (and the problem reported) for an ideal flexure in a file in space."""
    if ctx.space.pose == 6 and spec.model != "beams":
        ctx.problem(
            f"{path}.model",
            "an ideal flexure acts in its plane only; in a file in space (`space: 3d`) give it "
            "`model: beams` with its leaves' `thickness`, `height`, `modulus` and `poisson`",
        )
        return True
    return False


def build_parallelogram(spec, name: str, path: str, ctx) -> list[Element]:
    """The elements of a ``parallelogram`` entry."""
    if _refused_in_space(spec, path, ctx):
        return []
    a = ctx.stage(spec.from_, f"{path}.from")
    b = ctx.stage(spec.to, f"{path}.to")
    length, d = _common(spec, path, ctx)
    if spec.model == "beams":
        from flexnet.model.elements.beam import beam_pair

        return beam_pair(spec, name, a, b, d, length, path, ctx, at=spec.at)
    return [_ideal(name, a, b, d, length, *_ideal_fields(spec, length, path, ctx), ctx)]


def build_dpfm(spec, name: str, path: str, ctx) -> list[Element]:
    """A DPFM's two parallelograms ``NAME.ps`` (primary→secondary along d) and
    ``NAME.sr`` (secondary→reference along -d)."""
    if _refused_in_space(spec, path, ctx):
        return []
    p = ctx.stage(spec.primary, f"{path}.primary")
    s = ctx.stage(spec.secondary, f"{path}.secondary", allow_ground=False)
    r = ctx.stage(spec.reference, f"{path}.reference")
    length, d = _common(spec, path, ctx)
    if spec.model == "beams":
        from flexnet.model.elements.beam import beam_pair

        return [
            *beam_pair(spec, f"{name}.ps", p, s, d, length, path, ctx),
            *beam_pair(spec, f"{name}.sr", s, r, -d, length, path, ctx),
        ]
    fields = _ideal_fields(spec, length, path, ctx)
    return [
        _ideal(f"{name}.ps", p, s, d, length, *fields, ctx),
        _ideal(f"{name}.sr", s, r, -d, length, *fields, ctx),
    ]


# ------------------------------------------------------------- random entries
def _draw_parallelogram(g, name: str, a: str, b: str, direction: str):
    """A parallelogram between a and b, either way round (ties a and b along its axis)."""
    ends = {"from": a, "to": b} if g.choose.chance(0.5) else {"from": b, "to": a}
    return {"type": "parallelogram", "name": name, **ends, "direction": direction, **g.flexure_fields()}, [
        (a, b)
    ]


def _draw_dpfm(g, name: str, a: str, b: str, direction: str):
    """A DPFM guiding b from a through a new light secondary stage (ties b, it and a)."""
    secondary = g.new_stage((0.01, 0.05))
    entry = {
        "type": "dpfm",
        "name": name,
        "primary": b,
        "secondary": secondary,
        "reference": a,
        "direction": direction,
        **g.flexure_fields(),
    }
    return entry, [(b, secondary), (secondary, a)]


#: The ``parallelogram`` and ``dpfm`` entries (registered in :mod:`flexnet.model.elements`).
PARALLELOGRAM = ElementType(
    ParallelogramSpec,
    build_parallelogram,
    prefix="p",
    classes=(Parallelogram,),
    sampler=Sampler("module", _draw_parallelogram),
)
DPFM = ElementType(
    DPFMSpec, build_dpfm, prefix="dpfm", classes=(Parallelogram,), sampler=Sampler("module", _draw_dpfm)
)
