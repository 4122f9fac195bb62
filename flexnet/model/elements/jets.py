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

    Notes
    -----
    Inside, the variables' axes come first, ``grad`` (n, B) and ``half`` (n, n, B),
    so that every operation runs over the batch in its innermost, contiguous loop
    (measured: a product twice as fast as with the batch first, n = 9, B = 384).
    The Hessian is kept as a half S with H = S + Sᵀ: the product rule then needs
    f'g'ᵀ once instead of f'g'ᵀ + g'f'ᵀ (S_fg = S_f g + f S_g + f'g'ᵀ,
    S_φ(f) = φ' S_f + ½φ'' f'f'ᵀ).  A first-order jet (:meth:`first_order`) has
    no Hessian (``half`` None), and whatever it enters has none either.
    """

    __slots__ = ("value", "grad", "half")
    __array_priority__ = 100.0
    __array_ufunc__ = None  # numpy defers to the jet's own operators

    def __init__(self, value: np.ndarray, gradient: np.ndarray, hessian: np.ndarray):
        self.value = value
        self.grad = np.moveaxis(np.asarray(gradient), -1, 0)
        self.half = 0.5 * np.moveaxis(np.asarray(hessian), (-2, -1), (0, 1))

    @classmethod
    def _of(cls, value: np.ndarray, grad: np.ndarray, half: np.ndarray | None) -> Jet:
        """A jet from its inner arrays: ``grad`` (n, B) and the half Hessian (n, n, B) or None."""
        out = cls.__new__(cls)
        out.value, out.grad, out.half = value, grad, half
        return out

    @classmethod
    def first_order(cls, value: np.ndarray, gradient: np.ndarray) -> Jet:
        """A jet carrying its gradient (B, n) alone (no Hessian)."""
        return cls._of(value, np.moveaxis(np.asarray(gradient), -1, 0), None)

    @property
    def gradient(self) -> np.ndarray:
        """∂f/∂u, (B, n)."""
        return np.moveaxis(self.grad, 0, -1)

    @property
    def hessian(self) -> np.ndarray | None:
        """∂²f/∂u², (B, n, n) (None for a first-order jet)."""
        if self.half is None:
            return None
        return np.moveaxis(self.half + self.half.swapaxes(0, 1), (0, 1), (-2, -1))

    @classmethod
    def seeds(cls, values: np.ndarray) -> list[Jet]:
        """One jet per column of ``values`` (B, n): the variables themselves."""
        B, n = values.shape
        eye = np.eye(n)
        zero = np.zeros((n, n, B))
        return [cls._of(values[:, k], np.broadcast_to(eye[k][:, None], (n, B)), zero) for k in range(n)]

    @classmethod
    def constant(cls, value: np.ndarray, n: int) -> Jet:
        """A value that does not depend on the variables."""
        value = np.asarray(value, float)
        return cls._of(value, np.zeros((n,) + value.shape), np.zeros((n, n) + value.shape))

    # --- arithmetic ------------------------------------------------------
    def __add__(self, other) -> Jet:
        if isinstance(other, Jet):
            half = None if self.half is None or other.half is None else self.half + other.half
            return Jet._of(self.value + other.value, self.grad + other.grad, half)
        return Jet._of(self.value + other, self.grad, self.half)

    __radd__ = __add__

    def __neg__(self) -> Jet:
        return Jet._of(-self.value, -self.grad, None if self.half is None else -self.half)

    def __sub__(self, other) -> Jet:
        if isinstance(other, Jet):
            half = None if self.half is None or other.half is None else self.half - other.half
            return Jet._of(self.value - other.value, self.grad - other.grad, half)
        return Jet._of(self.value - other, self.grad, self.half)

    def __rsub__(self, other) -> Jet:
        return (-self) + other

    def __mul__(self, other) -> Jet:
        if not isinstance(other, Jet):
            other = np.asarray(other, float)
            half = None if self.half is None else self.half * other
            return Jet._of(self.value * other, self.grad * other, half)
        f, g = self, other
        half = None
        if f.half is not None and g.half is not None:
            half = f.grad[:, None] * g.grad[None, :]
            half += f.half * g.value
            half += g.half * f.value
        return Jet._of(f.value * g.value, f.grad * g.value + g.grad * f.value, half)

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
        g = self.grad
        if self.half is None:
            return Jet._of(f0, f1 * g, None)
        half = (0.5 * f2) * (g[:, None] * g[None, :])
        half += f1 * self.half
        return Jet._of(f0, f1 * g, half)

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
