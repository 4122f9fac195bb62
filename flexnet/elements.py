"""Elements: the edges of a mechanism graph, and the physics each one owns.

Every element joins two stages ``a`` and ``b`` and sees only their relative
displacement ``r = u_b - u_a`` [m] (a 2-vector; ground contributes zero).
An element provides

* its constraints ``g(r) = 0`` with Jacobian and Hessians (may be none),
* its elastic energy ``V(r)`` [J] with gradient [N] and Hessian [N/m].

Assembly into the mechanism's coordinates is done by :mod:`flexnet.statics`
and :mod:`flexnet.linear`; adding a new flexure type means adding one class
here with these methods.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Element", "Parallelogram", "Spring", "ARC_LENGTH_COEFFICIENT", "normal_of"]

#: The 3/5 of the arc-length law d·r = -(3/5) t²/L (paper eqs. 1-2).
ARC_LENGTH_COEFFICIENT = 0.6


def normal_of(direction: np.ndarray) -> np.ndarray:
    """``direction`` rotated by +90°: n = (-d_y, d_x)."""
    return np.array([-direction[1], direction[0]])


@dataclass(frozen=True)
class Element:
    """Base class: a two-stage element with no constraint and no energy."""

    name: str
    a: str
    b: str

    #: Number of scalar constraints the element imposes.
    n_constraints = 0

    @property
    def stages(self) -> tuple[str, str]:
        return (self.a, self.b)

    def constraint(self, r: np.ndarray) -> np.ndarray:
        """Constraint values g(r), shape ``(n_constraints,)`` [m]."""
        return np.zeros(0)

    def constraint_jacobian(self, r: np.ndarray) -> np.ndarray:
        """∂g/∂r, shape ``(n_constraints, 2)`` [-]."""
        return np.zeros((0, 2))

    def constraint_hessians(self, r: np.ndarray) -> np.ndarray:
        """∂²g/∂r², shape ``(n_constraints, 2, 2)`` [1/m]."""
        return np.zeros((0, 2, 2))

    def energy(self, r: np.ndarray) -> float:
        """Elastic energy V(r) [J]."""
        return 0.0

    def energy_gradient(self, r: np.ndarray) -> np.ndarray:
        """∂V/∂r [N], shape ``(2,)``."""
        return np.zeros(2)

    def energy_hessian(self, r: np.ndarray) -> np.ndarray:
        """∂²V/∂r² [N/m], shape ``(2, 2)``."""
        return np.zeros((2, 2))

    # --- batched evaluation over many elements of one class ----------------
    # R has shape (E, 2): one relative displacement per element.  The defaults
    # loop over the scalar methods above, so a new element class needs only
    # those; a class may override these with array code for speed.
    @classmethod
    def bank(cls, elements: list[Element]):
        """Whatever the batched methods need about ``elements`` (default: the list)."""
        return list(elements)

    @classmethod
    def constraint_batch(cls, bank, R: np.ndarray) -> np.ndarray:
        """g for every element, shape (E, n_constraints)."""
        return np.array([e.constraint(r) for e, r in zip(bank, R)]).reshape(len(R), cls.n_constraints)

    @classmethod
    def constraint_jacobian_batch(cls, bank, R: np.ndarray) -> np.ndarray:
        """∂g/∂r for every element, shape (E, n_constraints, 2)."""
        return np.array([e.constraint_jacobian(r) for e, r in zip(bank, R)]).reshape(
            len(R), cls.n_constraints, 2
        )

    @classmethod
    def constraint_hessians_batch(cls, bank, R: np.ndarray) -> np.ndarray:
        """∂²g/∂r² for every element, shape (E, n_constraints, 2, 2)."""
        return np.array([e.constraint_hessians(r) for e, r in zip(bank, R)]).reshape(
            len(R), cls.n_constraints, 2, 2
        )

    @classmethod
    def energy_gradient_batch(cls, bank, R: np.ndarray) -> np.ndarray:
        """∂V/∂r for every element, shape (E, 2)."""
        return np.array([e.energy_gradient(r) for e, r in zip(bank, R)]).reshape(len(R), 2)

    @classmethod
    def energy_hessian_batch(cls, bank, R: np.ndarray) -> np.ndarray:
        """∂²V/∂r² for every element, shape (E, 2, 2)."""
        return np.array([e.energy_hessian(r) for e, r in zip(bank, R)]).reshape(len(R), 2, 2)


@dataclass(frozen=True)
class _ParallelogramBank:
    """Directions d, normals n (E × 2), lengths L and stiffnesses k (E) of many parallelograms."""

    d: np.ndarray
    n: np.ndarray
    length: np.ndarray
    stiffness: np.ndarray


@dataclass(frozen=True)
class Parallelogram(Element):
    """A parallelogram flexure of two guided beams of length ``length``.

    With beam direction d (unit, from ``a``'s end to ``b``'s end) and normal
    n = d rotated +90°, the transverse deflection is t = n·r and arc-length
    conservation of inextensible beams gives the constraint (MODEL.md §1)

        g(r) = d·r + (3/5) t² / L = 0,

    so the far end always moves toward the near end.  The elastic energy is
    ½ k t² with k the transverse stiffness of the whole parallelogram [N/m].

    Examples
    --------
    >>> p = Parallelogram("p", "A", "B", direction=np.array([1.0, 0.0]), length=0.05, stiffness=1e4)
    >>> float(p.constraint(np.array([-0.6 * 0.005**2 / 0.05, 0.005]))[0])
    0.0
    """

    direction: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))
    length: float = 1.0
    stiffness: float = 0.0
    #: Section data ``(E', I, count)`` when the stiffness came from beam geometry.
    section: tuple[float, float, int] | None = None
    beam_mass: float = 0.0  # total mass of the parallelogram's beams [kg]

    n_constraints = 1

    @property
    def normal(self) -> np.ndarray:
        """Unit normal n = d rotated by +90°."""
        return normal_of(self.direction)

    def transverse_deflection(self, r: np.ndarray) -> float:
        """t = n·r [m]."""
        return float(self.normal @ r)

    def axial_shortening(self, r: np.ndarray) -> float:
        """-d·r [m]: how far the far end has moved toward the near end."""
        return float(-(self.direction @ r))

    def constraint(self, r: np.ndarray) -> np.ndarray:
        t = self.normal @ r
        return np.array([self.direction @ r + ARC_LENGTH_COEFFICIENT * t * t / self.length])

    def constraint_jacobian(self, r: np.ndarray) -> np.ndarray:
        """[d + (6/5)(t/L) n]: the linearized relation of eq. (4)."""
        t = self.normal @ r
        return (self.direction + 2 * ARC_LENGTH_COEFFICIENT * t / self.length * self.normal)[None, :]

    def constraint_hessians(self, r: np.ndarray) -> np.ndarray:
        """(6/5)/L · n nᵀ (constant)."""
        n = self.normal
        return (2 * ARC_LENGTH_COEFFICIENT / self.length * np.outer(n, n))[None, :, :]

    def energy(self, r: np.ndarray) -> float:
        t = self.normal @ r
        return 0.5 * self.stiffness * float(t * t)

    def energy_gradient(self, r: np.ndarray) -> np.ndarray:
        return self.stiffness * (self.normal @ r) * self.normal

    def energy_hessian(self, r: np.ndarray) -> np.ndarray:
        return self.stiffness * np.outer(self.normal, self.normal)

    # --- the same equations for many parallelograms at once -----------------
    @classmethod
    def bank(cls, elements: list[Parallelogram]) -> _ParallelogramBank:
        d = np.array([e.direction for e in elements], float).reshape(-1, 2)
        return _ParallelogramBank(
            d,
            np.column_stack([-d[:, 1], d[:, 0]]),
            np.array([e.length for e in elements], float),
            np.array([e.stiffness for e in elements], float),
        )

    @classmethod
    def constraint_batch(cls, bank: _ParallelogramBank, R: np.ndarray) -> np.ndarray:
        t = np.einsum("ek,ek->e", bank.n, R)
        return (np.einsum("ek,ek->e", bank.d, R) + ARC_LENGTH_COEFFICIENT * t * t / bank.length)[:, None]

    @classmethod
    def constraint_jacobian_batch(cls, bank: _ParallelogramBank, R: np.ndarray) -> np.ndarray:
        t = np.einsum("ek,ek->e", bank.n, R)
        return (bank.d + (2 * ARC_LENGTH_COEFFICIENT * t / bank.length)[:, None] * bank.n)[:, None, :]

    @classmethod
    def constraint_hessians_batch(cls, bank: _ParallelogramBank, R: np.ndarray) -> np.ndarray:
        nn = np.einsum("ei,ej->eij", bank.n, bank.n)
        return ((2 * ARC_LENGTH_COEFFICIENT / bank.length)[:, None, None] * nn)[:, None, :, :]

    @classmethod
    def energy_gradient_batch(cls, bank: _ParallelogramBank, R: np.ndarray) -> np.ndarray:
        t = np.einsum("ek,ek->e", bank.n, R)
        return (bank.stiffness * t)[:, None] * bank.n

    @classmethod
    def energy_hessian_batch(cls, bank: _ParallelogramBank, R: np.ndarray) -> np.ndarray:
        return bank.stiffness[:, None, None] * np.einsum("ei,ej->eij", bank.n, bank.n)


@dataclass(frozen=True)
class Spring(Element):
    """A linear spring along unit ``axis``: V = ½ k (axis·r)²."""

    axis: np.ndarray = field(default_factory=lambda: np.array([1.0, 0.0]))
    stiffness: float = 0.0

    def energy(self, r: np.ndarray) -> float:
        s = self.axis @ r
        return 0.5 * self.stiffness * float(s * s)

    def energy_gradient(self, r: np.ndarray) -> np.ndarray:
        return self.stiffness * (self.axis @ r) * self.axis

    def energy_hessian(self, r: np.ndarray) -> np.ndarray:
        return self.stiffness * np.outer(self.axis, self.axis)
