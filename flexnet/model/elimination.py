"""Constraint elimination: independent coordinates, DOF and the velocity map.

The constraints g(q) = 0 (one per parallelogram) are eliminated by splitting
the coordinates into dependent ones q_D (one per independent constraint) and
independent ones q_I.  The split is chosen once, on the constraint Jacobian
of the undeformed mechanism G₀ = ∂g/∂q(0), by Gaussian elimination with
column pivoting in a priority order: coordinates least wanted as independent
are tried first as pivots.  At q = 0 a parallelogram's row holds only its
axial coordinates, so the dependent set is a set of axial coordinates; it stays
valid at every operating point the small-deflection model covers (the
transverse terms of G are O(t/L)), and :func:`velocity_map` checks this.

With G = [G_D  G_I] at an operating point the velocity map is

    q̇ = C ż,   C = P [ I ; -G_D⁻¹ G_I ]

(the coordinate-partition formula of sympy.physics.mechanics' Linearizer).

Both steps are sparse where it pays: the elimination keeps G₀'s rows sparse
(a flexure's row has at most four entries), and for mechanisms above
:data:`~flexnet.model.kinematics.SPARSE_FROM` coordinates G_D is factored by sparse
LU, so a chain of hundreds of modules eliminates in about linear time.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from flexnet.errors import ModelError
from flexnet.model.kinematics import SPARSE_FROM, Assembly

__all__ = [
    "Elimination",
    "select_independent",
    "velocity_map",
    "velocity_maps",
    "PIVOT_TOLERANCE",
    "SINGULAR_CONDITION",
]

#: Relative size below which an entry of the reduced G₀ counts as zero.  G₀'s
#: entries are direction cosines (|d| = 1), so roundoff is ~1e-16; 1e-9 also
#: treats slightly skewed directions as independent when they are.
PIVOT_TOLERANCE = 1e-9
#: Condition number of G_D above which the velocity map is refused.
SINGULAR_CONDITION = 1e10


@dataclass
class Elimination:
    """Result of choosing independent coordinates.

    Attributes
    ----------
    coordinates
        All coordinates (``STAGE.x``/``STAGE.y``).
    constraints
        Name of the element owning each scalar constraint.
    rank
        Rank of the constraint Jacobian.
    dof
        Degrees of freedom: coordinates - rank.
    independent, dependent
        Coordinate names, in the order used for M and K (independent) and
        for G_D (dependent).
    notes
        Human-readable remarks (e.g. preferred coordinates that could not be kept).
    """

    coordinates: list[str]
    constraints: list[str]
    rank: int
    independent: list[str]
    dependent: list[str]
    notes: list[str] = field(default_factory=list)

    @property
    def dof(self) -> int:
        return len(self.coordinates) - self.rank


def _independence_priority(assembly: Assembly) -> list[str]:
    """Coordinates ordered from most wanted independent to least wanted.

    Order: the user's ``independent`` list; coordinates of outputs, inputs and
    prescribed displacements (the motion coordinates a designer reads); then
    heavier stages first; then declaration order.
    """
    data = assembly.data
    wanted: list[str] = [c for c in data.preferred_independent if c in assembly.index]
    for channel in [*data.outputs.values(), *data.inputs.values()]:
        wanted += [c for c, v in zip(assembly.coordinates, assembly.force_vector(channel)) if v]
    wanted += [p.coordinate for p in data.prescribed]
    by_mass = sorted(
        assembly.coordinates,
        key=lambda c: (-data.stages[c.rpartition(".")[0]].mass, assembly.index[c]),
    )
    return list(dict.fromkeys([*wanted, *by_mass]))


def _eliminate(G0: sparse.spmatrix, order: list[int], tolerance: float):
    """Gauss-Jordan elimination of G₀ with the pivot column taken in ``order``.

    For each column j in turn, the free row with the largest |entry| (the
    first such row on ties) becomes the pivot if that entry exceeds
    ``tolerance``, and column j is eliminated from every other row.  Rows are
    kept sparse (column → value): a flexure's row starts with at most four
    entries and, for chains and trees, fills in little, so the work grows
    about linearly with the mechanism instead of as rows² × columns.  The
    arithmetic on every stored entry is the dense algorithm's, so the choice
    is the same.

    Returns
    -------
    dependent
        Pivot columns, in pivoting order.
    free_rows
        Rows left without a pivot (redundant or conflicting constraints).
    combination
        Each row of the reduced matrix as a combination of the rows of G₀
        (sparse: row → coefficient).
    """
    m = G0.shape[0]
    rows: list[dict[int, float]] = [{} for _ in range(m)]
    in_column: dict[int, set[int]] = {}
    entries = sparse.coo_matrix(G0)
    for i, j, value in zip(entries.row.tolist(), entries.col.tolist(), entries.data.tolist()):
        if value != 0.0:
            rows[i][j] = value
            in_column.setdefault(j, set()).add(i)
    combination: list[dict[int, float]] = [{i: 1.0} for i in range(m)]
    free = set(range(m))
    dependent: list[int] = []
    for j in order:
        if not free:
            break
        best, size = -1, -1.0
        for r in sorted(in_column.get(j, set()) & free):
            if abs(rows[r][j]) > size:
                best, size = r, abs(rows[r][j])
        if size <= tolerance:
            continue
        free.discard(best)
        pivot, pivot_combination = rows[best], combination[best]
        for r in in_column[j] - {best}:
            factor = rows[r][j] / pivot[j]
            for k, v in pivot.items():
                rows[r][k] = rows[r].get(k, 0.0) - factor * v
                in_column.setdefault(k, set()).add(r)
            for k, v in pivot_combination.items():
                combination[r][k] = combination[r].get(k, 0.0) - factor * v
        dependent.append(j)
    return dependent, sorted(free), combination


def select_independent(assembly: Assembly) -> Elimination:
    """Choose dependent and independent coordinates from G₀.

    Raises
    ------
    ModelError
        If the constraints are redundant or conflicting (G₀ rank-deficient),
        naming the elements involved, or if no DOF remain.
    """
    G0 = sparse.csr_matrix(assembly.constraint_jacobian(np.zeros(assembly.n), keep_sparse=True))
    priority = _independence_priority(assembly)
    order = [assembly.index[c] for c in reversed(priority)]  # least wanted independent first
    scale = max(float(abs(G0).max()) if G0.nnz else 0.0, 1.0)
    dependent, free_rows, combination = _eliminate(G0, order, PIVOT_TOLERANCE * scale)
    names = assembly.constraint_names()
    if free_rows:
        involved = sorted({names[k] for r in free_rows for k, v in combination[r].items() if abs(v) > 1e-9})
        raise ModelError(
            "redundant or conflicting constraints: the arc-length relations of "
            f"{', '.join(assembly.data.where(n) for n in involved)} are not independent "
            "(a stage is over-constrained)",
            file=assembly.data.file,
        )
    dependent_names = [assembly.coordinates[j] for j in sorted(dependent)]
    chosen = set(dependent_names)
    independent = [c for c in assembly.coordinates if c not in chosen]
    if not independent:
        raise ModelError(
            "the mechanism has no degree of freedom: every coordinate is constrained", file=assembly.data.file
        )
    notes = []
    refused = [c for c in assembly.data.preferred_independent if c in dependent_names]
    if refused:
        notes.append(
            f"could not keep {', '.join(refused)} independent: together with the other choices "
            "they would leave a flexure's axial coordinate undetermined; chose "
            f"{', '.join(independent)}"
        )
    return Elimination(assembly.coordinates, names, len(dependent), independent, dependent_names, notes)


def velocity_map(assembly: Assembly, elimination: Elimination, q: np.ndarray) -> np.ndarray:
    """C (coordinates × independent) with q̇ = C ż at the configuration ``q``.

    Raises
    ------
    ModelError
        If G_D is singular or ill-conditioned at ``q`` (the chosen split is not
        valid there).
    """
    large = assembly.n > SPARSE_FROM
    G = assembly.constraint_jacobian(q, keep_sparse=large)
    dep = [assembly.index[c] for c in elimination.dependent]
    ind = [assembly.index[c] for c in elimination.independent]
    C = np.zeros((assembly.n, len(ind)))
    C[ind, np.arange(len(ind))] = 1.0
    if dep:
        if large:
            G = sparse.csc_matrix(G)
        solve, condition = (_sparse_solver if large else _dense_solver)(G[:, dep])
        if not condition < SINGULAR_CONDITION:
            raise ModelError(
                f"the dependent coordinates {', '.join(elimination.dependent)} cannot be solved for at this "
                f"operating point (cond(G_D) = {condition:.2g}); the deflection is outside the model's range",
                file=assembly.data.file,
            )
        G_I = G[:, ind]
        C[dep] = -solve(G_I.toarray() if sparse.issparse(G_I) else G_I)
    return C


def velocity_maps(assembly: Assembly, elimination: Elimination, G: np.ndarray) -> np.ndarray:
    """:func:`velocity_map` at many configurations at once, from their
    constraint Jacobians ``G`` (count × constraints × coordinates): C (count ×
    coordinates × independent), the same split and the same check of G_D."""
    dep = [assembly.index[c] for c in elimination.dependent]
    ind = [assembly.index[c] for c in elimination.independent]
    C = np.zeros((len(G), assembly.n, len(ind)))
    C[:, ind, np.arange(len(ind))] = 1.0
    if dep:
        G_D = G[:, :, dep]
        condition = np.linalg.cond(G_D)
        if not np.all(condition < SINGULAR_CONDITION):
            worst = float(np.nan_to_num(condition, nan=np.inf).max())
            raise ModelError(
                f"the dependent coordinates {', '.join(elimination.dependent)} cannot be solved for at this "
                f"operating point (cond(G_D) = {worst:.2g}); the deflection is outside the model's range",
                file=assembly.data.file,
            )
        C[:, dep] = -np.linalg.solve(G_D, G[:, :, ind])
    return C


def _dense_solver(G_D: np.ndarray):
    """Solve with G_D and its 2-norm condition number (small mechanisms)."""
    return (lambda rhs: np.linalg.solve(G_D, rhs)), np.linalg.cond(G_D)


def _sparse_solver(G_D: sparse.spmatrix):
    """Solve with a sparse LU of G_D and its estimated 1-norm condition number
    (large mechanisms: G_D has a few entries per row, and the SVD behind the
    2-norm condition number would cost O(m³))."""
    from scipy.sparse.linalg import LinearOperator, onenormest, splu

    matrix = sparse.csc_matrix(G_D)
    try:
        lu = splu(matrix)
    except RuntimeError:  # exactly singular
        return None, np.inf
    inverse = LinearOperator(
        matrix.shape, matvec=lu.solve, rmatvec=lambda b: lu.solve(b, trans="T"), dtype=float
    )
    condition = abs(matrix).sum(axis=0).max() * onenormest(inverse)
    return lu.solve, float(condition)
