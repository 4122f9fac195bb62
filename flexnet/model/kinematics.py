"""Assembly of element physics into the mechanism's coordinates.

The coordinates q are the pose components of every stage that are not held
by a bearing, in declaration order: in the plane ``STAGE.x``, ``STAGE.y`` [m]
and, for a stage with an inertia, ``STAGE.theta`` [rad]; in space
``STAGE.x .y .z`` [m] and ``.rx .ry .rz`` [rad] (the pose's components are
data, :class:`~flexnet.model.elements.base.Space`, and nothing below depends
on their number p).  Every element sees its pose vector, both ends' poses
(in the plane P = (x_a, y_a, θ_a, x_b, y_b, θ_b), :mod:`flexnet.model.elements.base`):
one incidence operator S (2pE × n) gathers all of them, P = (S q) reshaped
(E, 2p), and scatters the elements' forces, constraint Jacobians, Hessians,
stiffnesses and masses back (Sᵀ f, Sᵀ H S).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import sparse

from flexnet.model.elements import Element
from flexnet.model.elements.rotations import left_jacobian, rotation_matrix
from flexnet.model.graph import Channel, MechanismData, coordinate_name

__all__ = ["Assembly", "StackedTerms", "SPARSE_FROM"]

#: Coordinates above which the incidence operator is stored sparse.
SPARSE_FROM = 120


def _group_key(element: Element) -> tuple:
    """Elements batched together: same class and, by default, same constraint count."""
    return element.group_key


@dataclass(frozen=True)
class _Group:
    """Elements batched together: their data, positions in the element list and
    constraint rows (E × constraints per element)."""

    cls: type
    bank: object
    positions: np.ndarray
    rows: np.ndarray

    @property
    def n_constraints(self) -> int:
        return self.rows.shape[1]


@dataclass(frozen=True)
class StackedTerms:
    """The static terms of many configurations (leading axis), in the
    coordinates: ∇V [N, N m], g [m, rad], G = ∂g/∂q, ∇²V and Σλ∇²g."""

    gradient: np.ndarray
    constraints: np.ndarray
    jacobian: np.ndarray
    elastic: np.ndarray
    geometric: np.ndarray


def _stacked_constraints(grp: _Group, bank, Pg: np.ndarray, L: np.ndarray, out: tuple, count: int) -> None:
    """A constrained group's g, ∂g/∂P and Σλ∇²g at every configuration, into ``out``."""
    g, G_P, hess_g = out
    k, c, ENDS = len(grp.positions), grp.n_constraints, Pg.shape[1]
    g[:, grp.rows] = grp.cls.constraint_batch(bank, Pg).reshape(count, k, c)
    columns = ENDS * grp.positions[:, None] + np.arange(ENDS)
    jac = grp.cls.constraint_jacobian_batch(bank, Pg).reshape(count, k, c, ENDS)
    G_P[:, grp.rows[:, :, None], columns[:, None, :]] = jac
    hess = grp.cls.constraint_hessians_batch(bank, Pg).reshape(count, k, c, ENDS, ENDS)
    hess_g[:, grp.positions] = np.einsum("pkc,pkcij->pkij", L[:, grp.rows], hess)


class Assembly:
    """Coordinates of a mechanism and the element-to-coordinate maps.

    Parameters
    ----------
    data
        The evaluated mechanism.
    """

    def __init__(self, data: MechanismData):
        self.data = data
        #: Components of a stage's pose, and of an element's pose vector (both ends).
        self.pose = data.space.pose
        self.ends = 2 * self.pose
        self.coordinates: list[str] = [
            coordinate_name(s.name, axis) for s in data.stages.values() for axis in s.free_axes()
        ]
        self.index = {c: i for i, c in enumerate(self.coordinates)}
        self.elements: list[Element] = list(data.elements)
        self.constrained = [e for e in self.elements if e.constraint_count]
        rows, start = {}, 0
        for e in self.constrained:
            rows[e.name] = slice(start, start + e.constraint_count)
            start += e.constraint_count
        self.constraint_rows = rows
        self.n_constraints = start
        self._incidence = self._incidence_operator()
        self._groups = self._element_groups()
        self._positions = {e.name: p for p, e in enumerate(self.elements)}

    @property
    def n(self) -> int:
        """Number of coordinates."""
        return len(self.coordinates)

    def _stage_indices(self, stage: str) -> list[int]:
        """Coordinate index of each pose component of ``stage`` (-1: held or ground)."""
        return [self.index.get(coordinate_name(stage, axis), -1) for axis in self.data.space.axes]

    def constraint_names(self) -> list[str]:
        """One name per scalar constraint (the element's name)."""
        return [e.name for e in self.constrained for _ in range(e.constraint_count)]

    # --- all elements at once -------------------------------------------
    def _incidence_operator(self):
        """S (6E × n): P = (S q) reshaped (E, 6) is every element's pose vector.

        Dense for small mechanisms, scipy.sparse CSR for large ones (where
        the n × n products below pay for its overhead)."""
        rows, cols = [], []
        for p, e in enumerate(self.elements):
            for end, stage in enumerate((e.a, e.b)):
                for k, i in enumerate(self._stage_indices(stage)):
                    if i >= 0:
                        rows.append(self.ends * p + self.pose * end + k)
                        cols.append(i)
        shape = (self.ends * len(self.elements), self.n)
        if self.n <= SPARSE_FROM:
            S = np.zeros(shape)
            S[np.array(rows, int), np.array(cols, int)] = 1.0
            return S
        return sparse.csr_matrix((np.ones(len(rows)), (rows, cols)), shape=shape)

    def _element_groups(self) -> list[_Group]:
        """Elements grouped for batching, with their positions and constraint rows."""
        by_key: dict[tuple, list[int]] = {}
        for p, e in enumerate(self.elements):
            by_key.setdefault(_group_key(e), []).append(p)
        groups = []
        for positions in by_key.values():
            elements = [self.elements[p] for p in positions]
            count = elements[0].constraint_count
            spans = [self.constraint_rows.get(e.name, slice(0, 0)) for e in elements]
            rows = np.array([list(range(sp.start, sp.stop)) for sp in spans], int).reshape(
                len(elements), count
            )
            cls = type(elements[0])
            groups.append(_Group(cls, cls.bank(elements), np.array(positions, int), rows))
        return groups

    def poses(self, q: np.ndarray) -> np.ndarray:
        """Every element's pose vector P, shape (E, 6) [m, rad]."""
        return np.asarray(self._incidence @ q).reshape(-1, self.ends)

    def pose_of(self, q: np.ndarray, element: Element) -> np.ndarray:
        """The pose vector (6,) of one element."""
        return self.poses(q)[self._positions[element.name]]

    def _project(self, blocks: np.ndarray, keep_sparse: bool = False):
        """Sᵀ H S for H block-diagonal with 6 × 6 ``blocks`` (E × 6 × 6, element order);
        a scipy.sparse matrix with ``keep_sparse`` when S is sparse."""
        E = len(self.elements)
        S = self._incidence
        if isinstance(S, np.ndarray):
            H = np.zeros((self.ends * E, self.ends * E))
            idx = self.ends * np.arange(E)[:, None] + np.arange(self.ends)
            H[idx[:, :, None], idx[:, None, :]] = blocks
            return S.T @ H @ S
        i = np.repeat(self.ends * np.arange(E), self.ends * self.ends) + np.tile(
            np.repeat(np.arange(self.ends), self.ends), E
        )
        j = np.repeat(self.ends * np.arange(E), self.ends * self.ends) + np.tile(
            np.tile(np.arange(self.ends), self.ends), E
        )
        H = sparse.csr_matrix((blocks.reshape(-1), (i, j)), shape=(self.ends * E, self.ends * E))
        product = S.T @ H @ S
        return product if keep_sparse else product.toarray()

    def _each_group(self, method: str, P: np.ndarray, shape: tuple, constrained: bool = False):
        """Call ``method`` of every group on its poses, into an array (E, *shape)."""
        out = np.zeros((len(self.elements), *shape))
        for grp in self._groups:
            if constrained and not grp.n_constraints:
                continue
            out[grp.positions] = getattr(grp.cls, method)(grp.bank, P[grp.positions])
        return out

    def constraints(self, q: np.ndarray) -> np.ndarray:
        """g(q), one entry per scalar constraint [m or rad]."""
        P = self.poses(q)
        g = np.zeros(self.n_constraints)
        for grp in self._groups:
            if grp.n_constraints:
                g[grp.rows] = grp.cls.constraint_batch(grp.bank, P[grp.positions])
        return g

    def constraint_jacobian(self, q: np.ndarray, keep_sparse: bool = False):
        """G = ∂g/∂q, shape (constraints, coordinates); a scipy.sparse matrix
        with ``keep_sparse`` when the incidence operator is sparse."""
        P = self.poses(q)
        if keep_sparse and sparse.issparse(self._incidence):
            rows, cols, values = [], [], []
            for grp in self._groups:
                if grp.n_constraints:
                    jac = grp.cls.constraint_jacobian_batch(grp.bank, P[grp.positions])
                    rows.append(np.broadcast_to(grp.rows[:, :, None], jac.shape).ravel())
                    columns = self.ends * grp.positions[:, None] + np.arange(self.ends)
                    cols.append(np.broadcast_to(columns[:, None, :], jac.shape).ravel())
                    values.append(jac.ravel())
            shape = (self.n_constraints, self.ends * len(self.elements))
            if not rows:
                return sparse.csr_matrix((self.n_constraints, self.n))
            G_P = sparse.csr_matrix(
                (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))), shape=shape
            )
            return G_P @ self._incidence
        G_P = np.zeros((self.n_constraints, self.ends * len(self.elements)))  # ∂g/∂P
        for grp in self._groups:
            if grp.n_constraints:
                columns = self.ends * grp.positions[:, None] + np.arange(self.ends)
                G_P[grp.rows[:, :, None], columns[:, None, :]] = grp.cls.constraint_jacobian_batch(
                    grp.bank, P[grp.positions]
                )
        return np.asarray(G_P @ self._incidence)

    def constraint_hessian_sum(self, q: np.ndarray, multipliers: np.ndarray, keep_sparse: bool = False):
        """Σᵢ λᵢ ∇²gᵢ(q): the geometric (load) stiffness [N/m, N, N m]; a
        scipy.sparse matrix with ``keep_sparse`` when the incidence operator is sparse."""
        P = self.poses(q)
        blocks = np.zeros((len(self.elements), self.ends, self.ends))
        for grp in self._groups:
            if grp.n_constraints:
                hess = grp.cls.constraint_hessians_batch(grp.bank, P[grp.positions])
                blocks[grp.positions] = np.einsum("ec,ecij->eij", multipliers[grp.rows], hess)
        return self._project(blocks, keep_sparse)

    def energy(self, q: np.ndarray) -> float:
        """Elastic energy V(q) [J]."""
        return float(self._each_group("energy_batch", self.poses(q), ()).sum())

    def energy_gradient(self, q: np.ndarray) -> np.ndarray:
        """∇V(q) [N, N m]."""
        grad = self._each_group("energy_gradient_batch", self.poses(q), (self.ends,))
        return np.asarray(self._incidence.T @ grad.reshape(-1))

    def elastic_stiffness(self, q: np.ndarray, keep_sparse: bool = False):
        """∇²V(q); a scipy.sparse matrix with ``keep_sparse`` when the incidence operator is sparse."""
        blocks = self._each_group("energy_hessian_batch", self.poses(q), (self.ends, self.ends))
        return self._project(blocks, keep_sparse)

    def deflections(self, q: np.ndarray) -> dict[str, float]:
        """Transverse deflection [m] of every element that supports ``deflection``."""
        P = self.poses(q)
        out = {}
        for grp in self._groups:
            elements = [self.elements[p] for p in grp.positions]
            if "deflection" in grp.cls.supports:
                for e, t in zip(elements, grp.cls.deflection_batch(grp.bank, P[grp.positions])):
                    out[e.name] = float(t)
        return out

    def element_axial_forces(self, q: np.ndarray) -> dict[str, float]:
        """Axial force [N] of every element that computes its own (beams), tension positive."""
        P = self.poses(q)
        out = {}
        for grp in self._groups:
            forces = grp.cls.axial_force_batch(grp.bank, P[grp.positions])
            if forces is not None:
                for p, f in zip(grp.positions, forces):
                    out[self.elements[p].name] = float(f)
        return out

    def interior_margins(self, q: np.ndarray) -> dict[str, float]:
        """Each element's margin from internal buckling at q [-]
        (:meth:`~flexnet.model.elements.Element.interior_margin_batch`), for the
        elements that condense internal coordinates."""
        P = self.poses(q)
        out = {}
        for grp in self._groups:
            margins = grp.cls.interior_margin_batch(grp.bank, P[grp.positions])
            if margins is not None:
                out.update((self.elements[p].name, float(m)) for p, m in zip(grp.positions, margins))
        return out

    def unstable_interiors(self, q: np.ndarray) -> list[str]:
        """The elements whose condensed interior is in an unstable equilibrium at q
        (a beam compressed beyond its own buckling load between its ends)."""
        P = self.poses(q)
        out = []
        for grp in self._groups:
            stable = grp.cls.interior_stable_batch(grp.bank, P[grp.positions])
            if stable is not None:
                out.extend(self.elements[p].name for p, ok in zip(grp.positions, stable) if not ok)
        return out

    def element_stresses(self, q: np.ndarray, multipliers: np.ndarray) -> dict[str, float]:
        """The largest stress [Pa] of every element at state (q, λ): max over its
        length and section of |N|/A + |M| c/I (elements that support ``stress``;
        NaN for the others and where an element does not know its section)."""
        P = self.poses(q)
        out = {}
        for grp in self._groups:
            names = [self.elements[p].name for p in grp.positions]
            if "stress" in grp.cls.supports:
                lam = multipliers[grp.rows] if grp.n_constraints else np.zeros((len(names), 0))
                values = grp.cls.stress_batch(grp.bank, P[grp.positions], lam)
            else:
                values = np.full(len(names), np.nan)
            out.update(zip(names, map(float, values)))
        return out

    # --- many configurations at once ---------------------------------------
    def stacks(self) -> bool:
        """True when the static terms of many configurations can be evaluated in
        one call (:meth:`stacked_static_terms`): a dense incidence operator, and
        every element class declares ``points`` (what it returns at a configuration
        does not depend on the calls before it, beyond the start of an internal
        solve to its tolerance)."""
        return isinstance(self._incidence, np.ndarray) and all(
            "points" in g.cls.supports for g in self._groups
        )

    def _stacked_banks(self, count: int) -> list:
        """Each group's bank of its elements repeated ``count`` times (kept for the last count)."""
        cached = getattr(self, "_stacked", None)
        if cached is None or cached[0] != count:
            banks = [g.cls.bank([self.elements[p] for p in g.positions] * count) for g in self._groups]
            self._stacked = cached = (count, banks)
        return cached[1]

    def stacked_static_terms(self, Q: np.ndarray, L: np.ndarray) -> StackedTerms:
        """The static terms at ``count`` configurations at once, ``Q`` (count × n) [m,
        rad] with multipliers ``L`` (count × m): the same numbers as
        :meth:`energy_gradient`, :meth:`constraints`, :meth:`constraint_jacobian`,
        :meth:`elastic_stiffness` and :meth:`constraint_hessian_sum` at each
        (only where :meth:`stacks`)."""
        count, E = len(Q), len(self.elements)
        P = (Q @ self._incidence.T).reshape(count, E, self.ends)
        grad, hess_V = np.zeros((count, E, self.ends)), np.zeros((count, E, self.ends, self.ends))
        hess_g, g = np.zeros((count, E, self.ends, self.ends)), np.zeros((count, self.n_constraints))
        G_P = np.zeros((count, self.n_constraints, self.ends * E))
        for grp, bank in zip(self._groups, self._stacked_banks(count)):
            k = len(grp.positions)
            Pg = P[:, grp.positions].reshape(count * k, self.ends)
            grad[:, grp.positions] = grp.cls.energy_gradient_batch(bank, Pg).reshape(count, k, self.ends)
            hess_V[:, grp.positions] = grp.cls.energy_hessian_batch(bank, Pg).reshape(
                count, k, self.ends, self.ends
            )
            if grp.n_constraints:
                _stacked_constraints(grp, bank, Pg, L, (g, G_P, hess_g), count)
        S = self._incidence
        return StackedTerms(
            gradient=grad.reshape(count, -1) @ S,
            constraints=g,
            jacobian=G_P @ S,
            elastic=self._stacked_projection(hess_V),
            geometric=self._stacked_projection(hess_g),
        )

    def stacked_checks(self, Q: np.ndarray) -> tuple[list[dict[str, float]], list[list[str]]]:
        """:meth:`element_axial_forces` and :meth:`unstable_interiors` at ``count``
        configurations at once, ``Q`` (count × n) [m, rad] (only where
        :meth:`stacks`): one call per group on the stacked banks, whose state at
        the configurations of the last :meth:`stacked_static_terms` is kept."""
        count, E = len(Q), len(self.elements)
        P = (Q @ self._incidence.T).reshape(count, E, self.ends)
        axial: list[dict[str, float]] = [{} for _ in range(count)]
        unstable: list[list[str]] = [[] for _ in range(count)]
        for grp, bank in zip(self._groups, self._stacked_banks(count)):
            names = [self.elements[p].name for p in grp.positions]
            Pg = P[:, grp.positions].reshape(count * len(names), self.ends)
            forces = grp.cls.axial_force_batch(bank, Pg)
            stable = grp.cls.interior_stable_batch(bank, Pg)
            for k in range(count):
                part = slice(k * len(names), (k + 1) * len(names))
                if forces is not None:
                    axial[k].update(zip(names, map(float, forces[part])))
                if stable is not None:
                    unstable[k] += [name for name, ok in zip(names, stable[part]) if not ok]
        return axial, unstable

    def _stacked_projection(self, blocks: np.ndarray) -> np.ndarray:
        """Sᵀ H S for each configuration's 6 × 6 element blocks (count × E × 6 × 6)."""
        count, E = blocks.shape[:2]
        H = np.zeros((count, self.ends * E, self.ends * E))
        idx = self.ends * np.arange(E)[:, None] + np.arange(self.ends)
        H[:, idx[:, :, None], idx[:, None, :]] = blocks
        S = self._incidence
        return S.T @ H @ S

    # --- inertia ----------------------------------------------------------
    def masses(self) -> np.ndarray:
        """The stages' inertia on each coordinate: mass [kg] on translations,
        moment of inertia [kg m²] on rotations (the diagonal of the stages' mass matrix)."""
        out = np.empty(self.n)
        for i, c in enumerate(self.coordinates):
            stage, _, axis = c.rpartition(".")
            out[i] = self.data.stages[stage].inertia_between(axis, axis)
        return out

    def stage_mass_product(self, C: np.ndarray, q: np.ndarray | None = None) -> np.ndarray:
        """Cᵀ M_s C for the stages' mass matrix M_s (:meth:`stage_mass_matrix` at q)
        and a velocity map C (n × k, or stacked: count × n × k, with q count × n)."""
        Ct = C.swapaxes(-1, -2)
        if self.data.space.pose == 3:
            return Ct @ (self.masses()[:, None] * C)
        return Ct @ self.stage_mass_matrix(q) @ C

    def stage_mass_matrix(self, q: np.ndarray | None = None) -> np.ndarray:
        """The stages' mass matrix over the coordinates [kg, kg m²] at q (default rest;
        q (count × n) gives count × n × n).

        In the plane diag(:meth:`masses`).  In space a stage's kinetic energy is
        ½ m|u̇|² + ½ ωᵀ R J Rᵀ ω with ω = T(ψ) ψ̇ (:func:`~flexnet.model.elements.rotations.left_jacobian`),
        so its rotation block is Tᵀ R J Rᵀ T: the inertia J turned with the stage,
        on the rates of its rotation vector."""
        M = np.diag(self.masses())
        if self.data.space.pose == 3:
            return M
        if q is not None and np.ndim(q) == 2:
            M = np.broadcast_to(M, (len(q), self.n, self.n)).copy()
        for stage, rows in self._rotation_blocks():
            J = np.asarray(self.data.stages[stage].inertia, float)
            if q is not None:
                psi = self._rotation_vector(q, stage)
                R, T = rotation_matrix(psi), left_jacobian(psi)
                J = T.swapaxes(-1, -2) @ R @ J @ R.swapaxes(-1, -2) @ T
            axes = self._axes_of(rows)
            M[..., np.array(rows)[:, None], rows] = J[..., np.array(axes)[:, None], axes]
        return M

    def _rotation_blocks(self) -> list[tuple[str, list[int]]]:
        """(stage, coordinate indices of its free rotations) of every rotating stage in space."""
        out = []
        for name in self.data.stages:
            rows = [i for i in self._stage_indices(name)[3:] if i >= 0]
            if rows:
                out.append((name, rows))
        return out

    def _axes_of(self, rows: list[int]) -> list[int]:
        """Which of rx, ry, rz (0, 1, 2) each coordinate index is."""
        return [self.data.space.rotations.index(self.coordinates[i].rpartition(".")[2]) for i in rows]

    def _rotation_vector(self, q: np.ndarray, stage: str) -> np.ndarray:
        """The stage's rotation vector ψ [rad] at q (held components zero); (count × 3)
        for q (count × n)."""
        q = np.asarray(q, float)
        idx = self._stage_indices(stage)[3:]
        return np.stack([q[..., i] if i >= 0 else np.zeros(q.shape[:-1]) for i in idx], axis=-1)

    def rotation_rates(self, q: np.ndarray) -> np.ndarray:
        """T_q (n × n): the small global rotations δw = T_q δq the coordinates' change
        δq makes (identity on translations and in the plane; T(ψ) on each stage's
        rotation vector in space)."""
        T = np.eye(self.n)
        if self.data.space.pose == 3:
            return T
        for stage, rows in self._rotation_blocks():
            axes = self._axes_of(rows)
            T[np.ix_(rows, rows)] = left_jacobian(self._rotation_vector(q, stage))[np.ix_(axes, axes)]
        return T

    def element_mass_blocks(self, q: np.ndarray) -> np.ndarray:
        """Each element's mass matrix on its pose velocities, per unit of its
        :attr:`~flexnet.model.elements.Element.mass_value`, shape (E, 6, 6)."""
        return self._each_group("mass_batch", self.poses(q), (self.ends, self.ends))

    def element_mass_term(self, q: np.ndarray, blocks: np.ndarray, index: int) -> np.ndarray:
        """One element's mass matrix over the coordinates, Sₑᵀ Mₑ Sₑ, per unit of
        its mass value (``blocks`` from :meth:`element_mass_blocks`)."""
        rows = self._incidence[self.ends * index : self.ends * (index + 1)]
        S = rows.toarray() if sparse.issparse(rows) else rows
        return S.T @ blocks[index] @ S

    def has_element_mass(self) -> bool:
        """True when some element carries its own inertia (beams with mass)."""
        return any(e.mass_value for e in self.elements)

    def element_mass_matrix(self, q: np.ndarray, values: np.ndarray | None = None, keep_sparse: bool = False):
        """Σₑ μₑ Sᵀ Mₑ S over the coordinates, with μₑ the elements' mass values
        (``values`` replaces them, one per element)."""
        mu = np.array([e.mass_value for e in self.elements], float) if values is None else np.asarray(values)
        return self._project(mu[:, None, None] * self.element_mass_blocks(q), keep_sparse)

    def mass_matrix(self, q: np.ndarray, keep_sparse: bool = False):
        """Full mass matrix over the coordinates: stages plus elements."""
        if keep_sparse and sparse.issparse(self._incidence):
            M = sparse.csr_matrix(self.stage_mass_matrix(q))
            return M + self.element_mass_matrix(q, keep_sparse=True) if self.has_element_mass() else M
        M = self.stage_mass_matrix(q)
        if self.has_element_mass():
            M = M + self.element_mass_matrix(q)
        return M

    def force_vector(self, channel: Channel) -> np.ndarray:
        """Generalized force [N or N m per unit input] of a force (moment) along
        ``channel.direction`` over the stage's pose; also the output row of a
        displacement (rotation) along it."""
        f = np.zeros(self.n)
        for k, i in enumerate(self._stage_indices(channel.stage)):
            if i >= 0:
                f[i] += channel.direction[k]
        return f
