"""Assembly of element physics into the mechanism's coordinates.

The coordinates q [m] are the X and Y displacements of every stage that are
not fixed by a bearing, named ``STAGE.x`` / ``STAGE.y`` in declaration order.
An element sees r = u_b - u_a; this module gathers r from q and scatters the
element's constraint Jacobians, Hessians, forces and stiffnesses back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elements import Element
from .graph import AXES, Channel, MechanismData, coordinate_name

__all__ = ["Assembly"]


_SIGNS = np.array([1.0, 1.0, -1.0, -1.0])  # ∂r/∂(u_b, u_a) = [I, -I]


@dataclass(frozen=True)
class _Ends:
    """Coordinate indices of an element's two ends (-1: ground or fixed), with
    the index maps that gather r from q and scatter 2 × 2 blocks into n × n
    (precomputed: assembly runs once per residual evaluation)."""

    a: np.ndarray  # (2,) int
    b: np.ndarray  # (2,) int
    gather: tuple  # (a index, a is a coordinate, b index, b is a coordinate)
    rows: tuple  # np.ix_ of the kept coordinates of [b, a]
    h_index: tuple  # np.ix_ into the 2 × 2 block h for each kept entry
    signs: np.ndarray  # sign signᵀ of the kept entries

    @classmethod
    def of(cls, a: np.ndarray, b: np.ndarray) -> _Ends:
        # ∂r/∂qᵀ h ∂r/∂q = [[h, h], [h, h]] ⊙ (sign signᵀ) on the coordinates [b, a]
        idx = np.concatenate([b, a])
        kept = np.flatnonzero(idx >= 0)
        return cls(
            a,
            b,
            (np.maximum(a, 0), a >= 0, np.maximum(b, 0), b >= 0),
            np.ix_(idx[kept], idx[kept]),
            np.ix_(kept % 2, kept % 2),
            np.outer(_SIGNS[kept], _SIGNS[kept]),
        )


class Assembly:
    """Coordinates of a mechanism and the element-to-coordinate maps.

    Parameters
    ----------
    data
        The evaluated mechanism.
    """

    def __init__(self, data: MechanismData):
        self.data = data
        self.coordinates: list[str] = [
            coordinate_name(s.name, axis)
            for s in data.stages.values()
            for axis in AXES
            if axis not in s.fixed
        ]
        self.index = {c: i for i, c in enumerate(self.coordinates)}
        self.elements: list[Element] = list(data.elements)
        self.constrained = [e for e in self.elements if e.n_constraints]
        self._ends = {
            e.name: _Ends.of(self._stage_indices(e.a), self._stage_indices(e.b)) for e in self.elements
        }
        rows, start = {}, 0
        for e in self.constrained:
            rows[e.name] = slice(start, start + e.n_constraints)
            start += e.n_constraints
        self.constraint_rows = rows
        self.n_constraints = start

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    def _stage_indices(self, stage: str) -> np.ndarray:
        return np.array([self.index.get(coordinate_name(stage, axis), -1) for axis in AXES])

    def constraint_names(self) -> list[str]:
        """One name per scalar constraint (the element's name)."""
        return [e.name for e in self.constrained for _ in range(e.n_constraints)]

    def relative(self, q: np.ndarray, element: Element) -> np.ndarray:
        """r = u_b - u_a [m] for ``element`` at coordinates ``q``."""
        ia, keep_a, ib, keep_b = self._ends[element.name].gather
        qa = np.where(keep_a, q[ia], 0.0)
        qb = np.where(keep_b, q[ib], 0.0)
        return qb - qa

    def _scatter_vector(self, out: np.ndarray, element: Element, v: np.ndarray) -> None:
        """Add ∂r/∂qᵀ v into ``out`` (last axis over coordinates)."""
        ends = self._ends[element.name]
        for k in range(2):
            if ends.b[k] >= 0:
                out[..., ends.b[k]] += v[..., k]
            if ends.a[k] >= 0:
                out[..., ends.a[k]] -= v[..., k]

    def _scatter_matrix(self, out: np.ndarray, element: Element, h: np.ndarray) -> None:
        """Add ∂r/∂qᵀ h ∂r/∂q into ``out`` (n × n)."""
        ends = self._ends[element.name]
        out[ends.rows] += h[ends.h_index] * ends.signs

    def constraints(self, q: np.ndarray) -> np.ndarray:
        """g(q), one entry per scalar constraint [m]."""
        if not self.constrained:
            return np.zeros(0)
        return np.concatenate([e.constraint(self.relative(q, e)) for e in self.constrained])

    def constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        """G = ∂g/∂q, shape (constraints, coordinates)."""
        G = np.zeros((self.n_constraints, self.n))
        for e in self.constrained:
            self._scatter_vector(
                G[self.constraint_rows[e.name]], e, e.constraint_jacobian(self.relative(q, e))
            )
        return G

    def constraint_hessian_sum(self, q: np.ndarray, multipliers: np.ndarray) -> np.ndarray:
        """Σᵢ λᵢ ∇²gᵢ(q) [N/m]: the geometric (load) stiffness."""
        H = np.zeros((self.n, self.n))
        for e in self.constrained:
            lam = multipliers[self.constraint_rows[e.name]]
            hess = np.tensordot(lam, e.constraint_hessians(self.relative(q, e)), axes=1)
            self._scatter_matrix(H, e, hess)
        return H

    def energy(self, q: np.ndarray) -> float:
        """Elastic energy V(q) [J]."""
        return float(sum(e.energy(self.relative(q, e)) for e in self.elements))

    def energy_gradient(self, q: np.ndarray) -> np.ndarray:
        """∇V(q) [N]."""
        out = np.zeros(self.n)
        for e in self.elements:
            self._scatter_vector(out, e, e.energy_gradient(self.relative(q, e)))
        return out

    def elastic_stiffness(self, q: np.ndarray) -> np.ndarray:
        """∇²V(q) [N/m]."""
        out = np.zeros((self.n, self.n))
        for e in self.elements:
            self._scatter_matrix(out, e, e.energy_hessian(self.relative(q, e)))
        return out

    def masses(self) -> np.ndarray:
        """Mass [kg] attached to each coordinate (the diagonal of the mass matrix)."""
        return np.array([self.data.stages[c.rpartition(".")[0]].mass for c in self.coordinates])

    def force_vector(self, channel: Channel) -> np.ndarray:
        """Generalized force [N per unit input] of a force along ``channel.direction``;
        also the output row of a displacement along it."""
        f = np.zeros(self.n)
        for k, axis in enumerate(AXES):
            i = self.index.get(coordinate_name(channel.stage, axis))
            if i is not None:
                f[i] += channel.direction[k]
        return f
