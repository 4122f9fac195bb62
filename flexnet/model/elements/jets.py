"""Second-order jets: values with their exact gradients and Hessians, batched.

A :class:`Jet` carries, for a batch of B independent evaluations, a value
f (B,), its gradient ∂f/∂u (B, n) and its Hessian ∂²f/∂u² (B, n, n) with
respect to n seeded variables u.  Arithmetic and the few functions the
spatial beam needs propagate all three by the chain rule,

    (fg)'  = f'g + fg',          (fg)''  = f''g + f'g'ᵀ + g'f'ᵀ + fg'',
    φ(f)'  = φ'(f) f',           φ(f)''  = φ'(f) f'' + φ''(f) f'f'ᵀ,

so an energy written once as plain arithmetic gives its exact gradient and
tangent (to roundoff), with no hand derivation and no finite differences.
This is forward-mode automatic differentiation to second order: autograd
(reverse mode) gives the same numbers, but its per-operation overhead makes
a batch of 12 × 12 element tangents some fifty times slower, and the
tangent of every sub-element is needed at every Newton step.

Examples
--------
>>> import numpy as np
>>> x, y = Jet.seeds(np.array([[2.0, 3.0]]))
>>> f = x * x * y
>>> float(f.value[0]), f.gradient[0].tolist(), f.hessian[0].tolist()
(12.0, [12.0, 4.0], [[6.0, 4.0], [4.0, 0.0]])
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["Jet", "Vec", "dot", "cross", "constant_vector"]


class Jet:
    """A batch of values with gradient and Hessian over ``n`` seeded variables.

    Parameters
    ----------
    value : (B,)
    gradient : (B, n)
    hessian : (B, n, n)
    """

    __slots__ = ("value", "gradient", "hessian")
    __array_priority__ = 100.0
    __array_ufunc__ = None  # numpy defers to the jet's own operators

    def __init__(self, value: np.ndarray, gradient: np.ndarray, hessian: np.ndarray):
        self.value = value
        self.gradient = gradient
        self.hessian = hessian

    @classmethod
    def seeds(cls, values: np.ndarray) -> list[Jet]:
        """One jet per column of ``values`` (B, n): the variables themselves."""
        B, n = values.shape
        eye = np.eye(n)
        zero = np.zeros((B, n, n))
        return [cls(values[:, k], np.broadcast_to(eye[k], (B, n)), zero) for k in range(n)]

    @classmethod
    def constant(cls, value: np.ndarray, n: int) -> Jet:
        """A value that does not depend on the variables."""
        value = np.asarray(value, float)
        return cls(value, np.zeros(value.shape + (n,)), np.zeros(value.shape + (n, n)))

    # --- arithmetic ------------------------------------------------------
    def __add__(self, other) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.value + other.value, self.gradient + other.gradient, self.hessian + other.hessian)
        return Jet(self.value + other, self.gradient, self.hessian)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet(-self.value, -self.gradient, -self.hessian)

    def __sub__(self, other) -> Jet:
        return self + (-other)

    def __rsub__(self, other) -> Jet:
        return (-self) + other

    def __mul__(self, other) -> Jet:
        if not isinstance(other, Jet):
            other = np.asarray(other, float)
            return Jet(
                self.value * other, self.gradient * other[..., None], self.hessian * other[..., None, None]
            )
        f, g = self, other
        cross_terms = f.gradient[..., :, None] * g.gradient[..., None, :]
        return Jet(
            f.value * g.value,
            f.gradient * g.value[..., None] + g.gradient * f.value[..., None],
            f.hessian * g.value[..., None, None]
            + g.hessian * f.value[..., None, None]
            + cross_terms
            + cross_terms.swapaxes(-1, -2),
        )

    __rmul__ = __mul__

    def __truediv__(self, other) -> Jet:
        if isinstance(other, Jet):
            return self * other.reciprocal()
        return self * (1.0 / np.asarray(other, float))

    def __rtruediv__(self, other) -> Jet:
        return self.reciprocal() * other

    # --- functions -------------------------------------------------------
    def apply(self, f0: np.ndarray, f1: np.ndarray, f2: np.ndarray) -> Jet:
        """φ(self) given φ, φ' and φ'' at the value."""
        g = self.gradient
        return Jet(
            f0,
            f1[..., None] * g,
            f1[..., None, None] * self.hessian + f2[..., None, None] * (g[..., :, None] * g[..., None, :]),
        )

    def reciprocal(self) -> Jet:
        """1/f."""
        r = 1.0 / self.value
        return self.apply(r, -r * r, 2 * r * r * r)

    def sqrt(self) -> Jet:
        """√f (f > 0)."""
        s = np.sqrt(self.value)
        return self.apply(s, 0.5 / s, -0.25 / (s * self.value))

    def arctan(self) -> Jet:
        """arctan f."""
        d = 1.0 / (1.0 + self.value * self.value)
        return self.apply(np.arctan(self.value), d, -2 * self.value * d * d)


#: A 3-vector of jets (or of arrays) as a tuple of its components.
Vec = Sequence


def dot(a: Vec, b: Vec):
    """a · b of two 3-vectors of jets or arrays."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> tuple:
    """a × b of two 3-vectors of jets or arrays."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def constant_vector(v: np.ndarray, n: int) -> tuple[Jet, Jet, Jet]:
    """The columns of ``v`` (B, 3) as constant jets."""
    return tuple(Jet.constant(v[:, k], n) for k in range(3))
