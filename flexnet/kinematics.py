"""Assembly of element physics into the mechanism's coordinates.

The coordinates q [m] are the X and Y displacements of every stage that are
not fixed by a bearing, named ``STAGE.x`` / ``STAGE.y`` in declaration order.
An element sees r = u_b - u_a; this module gathers r from q and scatters the
element's constraint Jacobians, Hessians, forces and stiffnesses back.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from .elements import Element
from .graph import AXES, Channel, MechanismData, coordinate_name

__all__ = ["Assembly", "SPARSE_FROM"]

#: Coordinates above which the incidence operator is stored sparse.
SPARSE_FROM = 120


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


@dataclass(frozen=True)
class _Group:
    """Elements of one class: their batched data, positions in the element
    list and constraint rows (E × n_constraints)."""

    cls: type
    bank: object
    positions: np.ndarray
    rows: np.ndarray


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
        self._incidence = self._incidence_operator()
        self._groups = self._element_groups()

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

    # --- all elements at once -------------------------------------------
    def _incidence_operator(self):
        """S (2E × n): R = (S q) reshaped (E, 2) is every element's r = u_b - u_a.

        Dense for small mechanisms, scipy.sparse CSR for large ones (where
        the n × n products below pay for its overhead)."""
        rows, cols, vals = [], [], []
        for p, e in enumerate(self.elements):
            ends = self._ends[e.name]
            for k in range(2):
                if ends.b[k] >= 0:
                    rows.append(2 * p + k), cols.append(ends.b[k]), vals.append(1.0)
                if ends.a[k] >= 0:
                    rows.append(2 * p + k), cols.append(ends.a[k]), vals.append(-1.0)
        shape = (2 * len(self.elements), self.n)
        if self.n <= SPARSE_FROM:
            S = np.zeros(shape)
            np.add.at(S, (np.array(rows, int), np.array(cols, int)), vals)
            return S
        return sparse.csr_matrix((vals, (rows, cols)), shape=shape)

    def _element_groups(self) -> list[_Group]:
        """Elements grouped by class, with their positions and constraint rows."""
        by_class: dict[type, list[int]] = {}
        for p, e in enumerate(self.elements):
            by_class.setdefault(type(e), []).append(p)
        groups = []
        for cls, positions in by_class.items():
            elements = [self.elements[p] for p in positions]
            spans = [self.constraint_rows.get(e.name, slice(0, 0)) for e in elements]
            rows = np.array([list(range(sp.start, sp.stop)) for sp in spans], int)
            rows = rows.reshape(len(elements), cls.n_constraints)
            groups.append(_Group(cls, cls.bank(elements), np.array(positions, int), rows))
        return groups

    def _relative_all(self, q: np.ndarray) -> np.ndarray:
        return np.asarray(self._incidence @ q).reshape(-1, 2)

    def _project(self, blocks: np.ndarray, keep_sparse: bool = False):
        """Sᵀ H S for H block-diagonal with 2 × 2 ``blocks`` (E × 2 × 2, element order);
        a scipy.sparse matrix with ``keep_sparse`` when S is sparse."""
        E = len(self.elements)
        S = self._incidence
        if isinstance(S, np.ndarray):
            H = np.zeros((2 * E, 2 * E))
            idx = 2 * np.arange(E)[:, None] + np.arange(2)
            H[idx[:, :, None], idx[:, None, :]] = blocks
            return S.T @ H @ S
        i = np.repeat(2 * np.arange(E), 4) + np.tile([0, 0, 1, 1], E)
        j = np.repeat(2 * np.arange(E), 4) + np.tile([0, 1, 0, 1], E)
        H = sparse.csr_matrix((blocks.reshape(-1), (i, j)), shape=(2 * E, 2 * E))
        product = S.T @ H @ S
        return product if keep_sparse else product.toarray()

    def constraints(self, q: np.ndarray) -> np.ndarray:
        """g(q), one entry per scalar constraint [m]."""
        R = self._relative_all(q)
        g = np.zeros(self.n_constraints)
        for grp in self._groups:
            if grp.cls.n_constraints:
                g[grp.rows] = grp.cls.constraint_batch(grp.bank, R[grp.positions])
        return g

    def constraint_jacobian(self, q: np.ndarray, keep_sparse: bool = False):
        """G = ∂g/∂q, shape (constraints, coordinates); a scipy.sparse matrix
        with ``keep_sparse`` when the incidence operator is sparse."""
        R = self._relative_all(q)
        if keep_sparse and sparse.issparse(self._incidence):
            rows, cols, values = [], [], []
            for grp in self._groups:
                if grp.cls.n_constraints:
                    jac = grp.cls.constraint_jacobian_batch(grp.bank, R[grp.positions])
                    rows.append(np.broadcast_to(grp.rows[:, :, None], jac.shape).ravel())
                    cols.append(
                        np.broadcast_to(
                            (2 * grp.positions[:, None] + np.arange(2))[:, None, :], jac.shape
                        ).ravel()
                    )
                    values.append(jac.ravel())
            shape = (self.n_constraints, 2 * len(self.elements))
            if not rows:
                return sparse.csr_matrix((self.n_constraints, self.n))
            G_r = sparse.csr_matrix(
                (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape=shape
            )
            return G_r @ self._incidence
        G_r = np.zeros((self.n_constraints, 2 * len(self.elements)))  # ∂g/∂R
        for grp in self._groups:
            if grp.cls.n_constraints:
                cols = 2 * grp.positions[:, None] + np.arange(2)
                G_r[grp.rows[:, :, None], cols[:, None, :]] = grp.cls.constraint_jacobian_batch(
                    grp.bank, R[grp.positions]
                )
        return np.asarray(G_r @ self._incidence)

    def constraint_hessian_sum(self, q: np.ndarray, multipliers: np.ndarray, keep_sparse: bool = False):
        """Σᵢ λᵢ ∇²gᵢ(q) [N/m]: the geometric (load) stiffness; a scipy.sparse
        matrix with ``keep_sparse`` when the incidence operator is sparse."""
        R = self._relative_all(q)
        blocks = np.zeros((len(self.elements), 2, 2))
        for grp in self._groups:
            if grp.cls.n_constraints:
                hess = grp.cls.constraint_hessians_batch(grp.bank, R[grp.positions])
                blocks[grp.positions] = np.einsum("ec,ecij->eij", multipliers[grp.rows], hess)
        return self._project(blocks, keep_sparse)

    def energy(self, q: np.ndarray) -> float:
        """Elastic energy V(q) [J]."""
        return float(sum(e.energy(self.relative(q, e)) for e in self.elements))

    def energy_gradient(self, q: np.ndarray) -> np.ndarray:
        """∇V(q) [N]."""
        R = self._relative_all(q)
        grad = np.zeros((len(self.elements), 2))
        for grp in self._groups:
            grad[grp.positions] = grp.cls.energy_gradient_batch(grp.bank, R[grp.positions])
        return np.asarray(self._incidence.T @ grad.reshape(-1))

    def elastic_stiffness(self, q: np.ndarray, keep_sparse: bool = False):
        """∇²V(q) [N/m]; a scipy.sparse matrix with ``keep_sparse`` when the
        incidence operator is sparse."""
        R = self._relative_all(q)
        blocks = np.zeros((len(self.elements), 2, 2))
        for grp in self._groups:
            blocks[grp.positions] = grp.cls.energy_hessian_batch(grp.bank, R[grp.positions])
        return self._project(blocks, keep_sparse)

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
