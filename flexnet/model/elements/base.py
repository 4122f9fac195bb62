"""The element interface: what every edge of a mechanism graph provides.

An element joins stage ``a`` to stage ``b`` and sees their **poses**: for each
end the displacement (x, y) [m] of the stage's reference point and its
rotation θ [rad] (counterclockwise positive), all measured from rest.  A
stage that does not rotate, ground, and coordinates held by a bearing
contribute zeros.  The six numbers of one element form its pose vector

    P = (x_a, y_a, θ_a, x_b, y_b, θ_b).

The element owns its geometry (where it attaches on each stage) and its
physics, evaluated for many elements of one class at once (a *bank*, arrays
over the elements, built by :meth:`Element.bank`):

* constraints g(P) = 0 with Jacobian and Hessians (may be none),
* elastic energy V(P) [J] with gradient [N, N m] and Hessian,
* a mass matrix on the pose velocities, per unit of :attr:`Element.mass_value`
  (the beams' own inertia; zero for massless elements).

:class:`flexnet.model.kinematics.Assembly` gathers P from the mechanism's
coordinates and scatters these back.  What an element class supports beyond
that (drawing, the beam finite-element check, the closed form, tolerance
perturbation) it declares in :attr:`Element.supports`; modules that need a
capability ask for it and report the element that lacks it.

Attachment points move with their stage as rigid-body points:

    p = P_s + u + R(θ)(X - P_s),

with P_s the stage's reference point (its ``position``), X the point at rest
and R(θ) the rotation by θ; :func:`attachment_motion` gives its displacement,
Jacobian and second derivative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

__all__ = [
    "Element",
    "ENDS",
    "POSE",
    "rotation",
    "attachment_motion",
    "relative_motion",
    "CAPABILITIES",
    "CLAMPED_CLAMPED",
    "Space",
    "PLANE",
    "SPACE",
    "space_of",
    "CondensedState",
]

#: Components of one end's pose: x [m], y [m], θ [rad].
POSE = 3
#: Components of an element's pose vector P.
ENDS = 2 * POSE


@dataclass(frozen=True)
class Space:
    """Where a mechanism lives: the components of a stage's pose, as data.

    The plane (``space: 2d``, the default) has x, y [m] and θ [rad]; space
    (``space: 3d``) has x, y, z [m] and rx, ry, rz [rad], small rotations
    about the global axes in the linear model and the components of the
    rotation vector in statics (:mod:`flexnet.model.elements.rotations`).
    Everything that gathers poses (:class:`~flexnet.model.kinematics.Assembly`)
    reads its sizes from here; an element class states its own
    (:attr:`Element.pose_size`) and whether it acts in space (``"space"`` in
    :attr:`Element.supports`)."""

    name: str
    axes: tuple[str, ...]
    rotations: tuple[str, ...]

    @property
    def pose(self) -> int:
        """Components of one stage's pose."""
        return len(self.axes)

    @property
    def dim(self) -> int:
        """Dimension of points and translations (2 or 3)."""
        return len(self.axes) - len(self.rotations)

    @property
    def translations(self) -> tuple[str, ...]:
        return self.axes[: self.dim]


#: The plane: x, y [m], θ [rad] (counterclockwise).
PLANE = Space("2d", ("x", "y", "theta"), ("theta",))
#: Space: x, y, z [m], rx, ry, rz [rad] about the global axes.
SPACE = Space("3d", ("x", "y", "z", "rx", "ry", "rz"), ("rx", "ry", "rz"))


def space_of(name: str) -> Space:
    """The :class:`Space` of a file's ``space`` field (``2d`` or ``3d``)."""
    return SPACE if name == "3d" else PLANE


#: What an element class may declare it supports.
#: ``points``: the batched methods may be given a bank of the elements repeated
#: over many configurations at once (what they return at a configuration does not
#: depend on the calls before, beyond where an internal solve starts: the spatial
#: beam's interior, solved to its tolerance from its last state).
#: ``space``: the class acts in a three-dimensional file (its pose vector has
#: :attr:`Element.pose_size` = 6 components per end); without it, the plane only.
CAPABILITIES = frozenset(
    {"drawing", "fe", "symbolic", "tolerance", "deflection", "stress", "points", "space"}
)

#: λ₁ of the first bending mode of a uniform beam clamped at both ends
#: (cos λ cosh λ = 1): ω₁ = λ₁²√(EI/(ρA))/L².
CLAMPED_CLAMPED = 4.730040745

_JZ = np.array([[0.0, -1.0], [1.0, 0.0]])  # d/dθ R(θ) = R(θ) J_z


def rotation(theta: np.ndarray) -> np.ndarray:
    """R(θ) = [[cos θ, -sin θ], [sin θ, cos θ]], shape ``theta.shape + (2, 2)``."""
    theta = np.asarray(theta, float)
    c, s = np.cos(theta), np.sin(theta)
    R = np.empty(theta.shape + (2, 2))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    return R


def attachment_motion(pose: np.ndarray, arm: np.ndarray):
    """Displacement of a point fixed to a stage, for many stages at once.

    Parameters
    ----------
    pose
        (E, 3): x, y [m], θ [rad] of each stage.
    arm
        (E, 2): the point minus the stage's reference point, at rest [m].

    Returns
    -------
    d : (E, 2)
        u + (R(θ) - I) arm [m].
    J : (E, 2, 3)
        ∂d/∂pose.
    d2 : (E, 2)
        ∂²d/∂θ² = -R(θ) arm (the only second derivative) [m].
    """
    R = rotation(pose[:, 2])
    turned = np.einsum("eij,ej->ei", R, arm)
    d = pose[:, :2] + (turned - arm)
    J = np.zeros((len(pose), 2, POSE))
    J[:, 0, 0] = J[:, 1, 1] = 1.0
    J[:, :, 2] = turned @ _JZ.T
    return d, J, -turned


def relative_motion(P: np.ndarray, arm_a: np.ndarray, arm_b: np.ndarray, span: np.ndarray, in_frame_a: bool):
    """Relative displacement r of two attachment points, with derivatives.

    With w = d_b - d_a the difference of the attachment displacements
    (:func:`attachment_motion`) and ``span`` = X_b - X_a at rest,

        r = R(θ_a)ᵀ (span + w) - span     (``in_frame_a``: seen from stage a)
        r = w                              (otherwise: in the global frame).

    Without rotation both are u_b - u_a exactly.

    Returns
    -------
    r : (E, 2) [m]
    J : (E, 2, 6)
        ∂r/∂P.
    H : (E, 2, 6, 6)
        ∂²r/∂P² (nonzero only in rows and columns of θ).
    """
    E = len(P)
    da, Ja, d2a = attachment_motion(P[:, :POSE], arm_a)
    db, Jb, d2b = attachment_motion(P[:, POSE:], arm_b)
    J = np.concatenate([-Ja, Jb], axis=2)
    H = np.zeros((E, 2, ENDS, ENDS))
    H[:, :, 2, 2] = -d2a
    H[:, :, 5, 5] = d2b
    w = db - da
    if not in_frame_a:
        return w, J, H
    S = rotation(-P[:, 2])  # R(θ_a)ᵀ; ∂S/∂θ_a = -J_z S, ∂²S/∂θ_a² = -S
    seen = np.einsum("eij,ej->ei", S, span + w)
    # S w + (S - I) span, not seen - span: exactly w when θ_a = 0
    r = np.einsum("eij,ej->ei", S, w) + (np.einsum("eij,ej->ei", S, span) - span)
    SJ = np.einsum("eij,ejk->eik", S, J)
    Jr = SJ.copy()
    Jr[:, :, 2] -= seen @ _JZ.T
    Hr = np.einsum("eij,ejkl->eikl", S, H)
    cross = np.einsum("ij,ejk->eik", -_JZ, SJ)  # (∂S/∂θ_a) ∂w/∂P
    Hr[:, :, 2, :] += cross
    Hr[:, :, :, 2] += cross
    Hr[:, :, 2, 2] -= seen
    return r, Jr, Hr


class CondensedState:
    """A mixin for element classes whose energy, end forces and tangent come from
    one state per poses (a chain condensed on its ends, cached): the class gives
    :meth:`state`, a mapping with ``V`` [J], ``gradient`` [N, N m] and ``hessian``."""

    @classmethod
    def state(cls, bank, P: np.ndarray) -> dict:
        raise NotImplementedError

    @classmethod
    def energy_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        return cls.state(bank, P)["V"]

    @classmethod
    def energy_gradient_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        return cls.state(bank, P)["gradient"]

    @classmethod
    def energy_hessian_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        return cls.state(bank, P)["hessian"]


@dataclass(frozen=True)
class Element:
    """Base class: an element joining stages ``a`` and ``b`` with no
    constraint, no energy and no mass.

    Subclasses override the batched class methods they need; shapes are
    over E elements of the class and P of shape (E, 6).
    """

    name: str
    a: str
    b: str

    #: Scalar constraints per element (a class may vary it per instance, and
    #: :class:`~flexnet.model.kinematics.Assembly` groups elements by class and count).
    n_constraints: ClassVar[int] = 0
    #: Capabilities beyond statics and dynamics (subset of :data:`CAPABILITIES`).
    supports: ClassVar[frozenset[str]] = frozenset()
    #: Human-readable kind for messages and tables.
    kind: ClassVar[str] = "element"
    #: The file field that sets :attr:`mass_value` (M is linear in it), or None.
    mass_field: ClassVar[str | None] = None
    #: The unit of :attr:`mass_field` (``"kg"``, ``"kg/m^3"``), or None.
    mass_unit: ClassVar[str | None] = None
    #: How descriptions name several elements of the class (``"flexures"``, ``"beams"``).
    noun: ClassVar[str] = "elements"
    #: Components of one end's pose the class sees (3 in the plane, 6 in space).
    pose_size: ClassVar[int] = POSE

    @property
    def strength(self) -> float | None:
        """The allowed stress of the element's material [Pa] from the file (``strength``), or None."""
        return None

    @property
    def stages(self) -> tuple[str, str]:
        return (self.a, self.b)

    @property
    def capabilities(self) -> frozenset[str]:
        """What this element supports: the class's :attr:`supports`, less what
        this instance cannot do (a torsional spring has no closed form)."""
        return type(self).supports

    @property
    def group_key(self) -> tuple:
        """Elements with equal keys are evaluated together in one bank (same class,
        same number of constraints; a class may split further)."""
        return (type(self), self.constraint_count)

    @property
    def beam_direction(self) -> np.ndarray | None:
        """Unit vector along which the element's beams run at rest, or None (no beams)."""
        return None

    @property
    def constraint_count(self) -> int:
        """Scalar constraints of this element."""
        return self.n_constraints

    @property
    def ties_rotation(self) -> bool:
        """True when the element constrains θ_b - θ_a = 0 (a rigid rotational tie)."""
        return False

    def untied(self) -> Element:
        """The element without its rotational tie, when other ties already imply it."""
        return self

    @property
    def mass_value(self) -> float:
        """The scale of the element's own inertia (0: massless); the mass matrix is
        :meth:`mass_batch` times this value."""
        return 0.0

    @property
    def length_scale(self) -> float | None:
        """A characteristic length [m] (for residual scaling), or None."""
        return None

    @property
    def own_mass(self) -> float:
        """The mass of the element's own material [kg] (0: massless)."""
        return 0.0

    @property
    def own_mode_hz(self) -> float | None:
        """The lowest natural frequency [Hz] of the element's own material with
        both ends held, a mode the lumped model lacks; None for a massless
        element (whose static condensation is exact)."""
        return None

    # --- batched physics -------------------------------------------------
    @classmethod
    def bank(cls, elements: list[Element]) -> Any:
        """Arrays over ``elements`` that the batched methods need (default: the list)."""
        return list(elements)

    @classmethod
    def constraint_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """g, shape (E, n_constraints) [m or rad]."""
        return np.zeros((len(P), 0))

    @classmethod
    def constraint_jacobian_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """∂g/∂P, shape (E, n_constraints, 6)."""
        return np.zeros((len(P), 0, 2 * cls.pose_size))

    @classmethod
    def constraint_hessians_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """∂²g/∂P², shape (E, n_constraints, 6, 6)."""
        return np.zeros((len(P), 0, 2 * cls.pose_size, 2 * cls.pose_size))

    @classmethod
    def energy_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """V [J], shape (E,)."""
        return np.zeros(len(P))

    @classmethod
    def energy_gradient_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """∂V/∂P [N, N m], shape (E, 6)."""
        return np.zeros((len(P), 2 * cls.pose_size))

    @classmethod
    def energy_hessian_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """∂²V/∂P², shape (E, 6, 6)."""
        return np.zeros((len(P), 2 * cls.pose_size, 2 * cls.pose_size))

    @classmethod
    def mass_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """Mass matrix on the pose velocities per unit :attr:`mass_value`, (E, 6, 6)."""
        return np.zeros((len(P), 2 * cls.pose_size, 2 * cls.pose_size))

    @classmethod
    def deflection_batch(cls, bank, P: np.ndarray) -> np.ndarray:
        """Transverse deflection [m] of each element (elements that support ``deflection``)."""
        return np.zeros(len(P))

    @classmethod
    def axial_force_batch(cls, bank, P: np.ndarray) -> np.ndarray | None:
        """Axial force [N] (tension positive) of elements that carry their own, or None
        (a constrained element's is its multiplier, see :mod:`flexnet.model.statics`)."""
        return None

    @classmethod
    def interior_margin_batch(cls, bank, P: np.ndarray) -> np.ndarray | None:
        """How far each element's condensed internal equilibrium is from losing its
        stability [-]: positive while stable, zero where it buckles internally
        (elements with internal coordinates, as beams), or None (none)."""
        return None

    @classmethod
    def interior_stable_batch(cls, bank, P: np.ndarray) -> np.ndarray | None:
        """Whether each element's condensed internal equilibrium is stable (bool),
        or None (no internal coordinates): :meth:`interior_margin_batch` > 0.  An
        element that knows it more cheaply (from a factorization it has made
        anyway) says so here."""
        margins = cls.interior_margin_batch(bank, P)
        return None if margins is None else margins > 0

    @classmethod
    def stress_batch(cls, bank, P: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
        """The largest stress [Pa] in each element, max over its length and section of
        |N|/A + |M| c/I (elements that support ``stress``; NaN where the element
        does not know its section).  ``multipliers`` are the forces of its
        constraints (E, n_constraints) at the state P."""
        raise NotImplementedError(f"{cls.__name__} does not compute its stresses")

    def summary(self) -> dict:
        """What ``flexnet info`` shows of the element: its physical quantities, keyed
        with their SI unit (``length_m``, ``stiffness_n_per_m``, …)."""
        return {}

    # --- capabilities ----------------------------------------------------
    def fe_parts(self, context) -> list:
        """The element in the beam finite-element model (``"fe"`` in :attr:`supports`):
        :mod:`flexnet.model.fe_description` parts, given a :class:`~flexnet.model.fe_description.FEContext`."""
        raise NotImplementedError(f"{type(self).__name__} has no finite-element description")

    def drawing(self, geometry) -> list:
        """The element as drawn (``"drawing"`` in :attr:`supports`):
        :mod:`flexnet.model.shapes` primitives, given a
        :class:`~flexnet.model.shapes.DrawingGeometry` (the stages' displayed poses)."""
        raise NotImplementedError(f"{type(self).__name__} has no drawing")

    # --- one element -----------------------------------------------------
    def _one(self, method: str, pose: np.ndarray) -> np.ndarray:
        cls = type(self)
        return getattr(cls, method)(cls.bank([self]), np.asarray(pose, float).reshape(1, 2 * cls.pose_size))[
            0
        ]

    def constraint(self, pose: np.ndarray) -> np.ndarray:
        """g at the pose vector ``pose`` (6,)."""
        return self._one("constraint_batch", pose)

    def constraint_jacobian(self, pose: np.ndarray) -> np.ndarray:
        return self._one("constraint_jacobian_batch", pose)

    def energy(self, pose: np.ndarray) -> float:
        return float(self._one("energy_batch", pose))

    def energy_gradient(self, pose: np.ndarray) -> np.ndarray:
        return self._one("energy_gradient_batch", pose)

    def energy_hessian(self, pose: np.ndarray) -> np.ndarray:
        return self._one("energy_hessian_batch", pose)
