"""The nonlinear operating point: static equilibrium with the constraints
kept nonlinear.

Unknowns: all coordinates q [m, rad], the constraint forces λ (one per scalar
constraint: a parallelogram's axial force [N], tension positive, and the
moment [N m] that holds its relative rotation) and the holding forces F [N or
N m] of the prescribed displacements.  Equations (stationarity of
V(q) - fᵀq + λᵀg(q) with the prescriptions enforced):

    ∇V(q) - f_loads - Σ_p F_p h_p + G(q)ᵀ λ = 0      (force balance)
    g(q) = 0                                         (arc-length relations)
    q_p - value_p = 0                                (prescribed displacements)

with h_p the unit force pattern holding prescription p.  Solved by
:func:`scipy.optimize.root` with the analytic Jacobian

    [[∇²V + Σλᵢ∇²gᵢ,  Gᵀ,  -H],
     [G,              0,    0],
     [E_pᵀ,           0,    0]],

stepping the prescriptions and loads up from zero when a direct solve fails.
Mechanisms above :data:`~flexnet.model.kinematics.SPARSE_FROM` coordinates first
try Newton's method from rest with the Jacobian sparse (factored by sparse
LU), which keeps the solve about linear in the size of a chain.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from flexnet.errors import ConvergenceError
from flexnet.model.kinematics import SPARSE_FROM, Assembly

__all__ = ["OperatingPoint", "solve_operating_point", "VALIDITY_LIMIT", "REACH_LIMIT", "RESIDUAL_TOLERANCE"]

#: Transverse deflection |t|/L above which the 3/5 law loses accuracy (warned);
#: each element class states its own (``accurate_deflection``).
VALIDITY_LIMIT = 0.10
#: Transverse deflection |t|/L at or above which an operating point is refused
#: whatever the element (a guided beam cannot deflect sideways by its own
#: length); each element class states a tighter ``valid_deflection``.
REACH_LIMIT = 1.0
#: Accepted residual, relative: forces against the largest force scale, constraints against L.
RESIDUAL_TOLERANCE = 1e-9
#: Also accepted: a remaining Newton correction below this, relative to L (rotations: in
#: rad), i.e. coordinates within 5 pm of the solution for the Table 3 beams.  Stiff beams
#: leave their forces a roundoff floor of ~ε·EA per beam (1e-10 to 4e-9 N for the SR4DOF
#: of real beams), above RESIDUAL_TOLERANCE N, where the Newton correction stalls at
#: 1e-13 to 1e-12 L.
STEP_TOLERANCE = 1e-10


@dataclass
class OperatingPoint:
    """A static equilibrium.

    Attributes
    ----------
    q
        All coordinates [m], in ``coordinates`` order.
    coordinates
        Coordinate names.
    multipliers
        Constraint forces λ [N], one per constraint (axial force, tension positive).
    holding_forces
        Force [N] that holds each prescribed coordinate, by coordinate name.
    deflections
        Transverse deflection t [m] of each flexure (parallelograms and beams).
    axial_forces
        Axial force [N] by flexure name, tension positive: λ of a
        parallelogram's arc-length constraint, the mean force of a beam.
    residual
        Largest scaled residual of the solved equations.
    warnings
        Remarks such as deflections beyond the model's validity.
    """

    q: np.ndarray
    coordinates: list[str]
    multipliers: np.ndarray
    holding_forces: dict[str, float]
    deflections: dict[str, float]
    axial_forces: dict[str, float]
    residual: float
    iterations: int
    warnings: list[str] = field(default_factory=list)

    @property
    def displacements(self) -> dict[str, float]:
        """Coordinate name → displacement [m]."""
        return dict(zip(self.coordinates, map(float, self.q)))


def _system(assembly: Assembly, targets, patterns, loads, selector):
    n, m, p = assembly.n, assembly.n_constraints, len(targets)
    if assembly.n > SPARSE_FROM:
        return _sparse_system(assembly, targets, patterns, loads, selector)

    def fun(z, scale):
        q, lam, F = z[:n], z[n : n + m], z[n + m :]
        G = assembly.constraint_jacobian(q)
        force = assembly.energy_gradient(q) - scale * loads - patterns.T @ F + G.T @ lam
        residual = np.concatenate([force, assembly.constraints(q), selector @ q - scale * targets])
        J = np.zeros((n + m + p, n + m + p))
        J[:n, :n] = assembly.elastic_stiffness(q) + assembly.constraint_hessian_sum(q, lam)
        J[:n, n : n + m] = G.T
        J[:n, n + m :] = -patterns.T
        J[n : n + m, :n] = G
        J[n + m :, :n] = selector
        return residual, J

    return fun


def _sparse_system(assembly: Assembly, targets, patterns, loads, selector):
    """:func:`_system` with the Jacobian as a scipy.sparse matrix (large
    mechanisms: a few entries per row, where the dense one is (n+m+p)²)."""
    n, m = assembly.n, assembly.n_constraints
    H, E = sparse.csr_matrix(patterns), sparse.csr_matrix(selector)

    def fun(z, scale):
        q, lam, F = z[:n], z[n : n + m], z[n + m :]
        G = assembly.constraint_jacobian(q, keep_sparse=True)
        force = assembly.energy_gradient(q) - scale * loads - H.T @ F + G.T @ lam
        residual = np.concatenate([force, assembly.constraints(q), E @ q - scale * targets])
        tangent = assembly.elastic_stiffness(q, keep_sparse=True) + assembly.constraint_hessian_sum(
            q, lam, keep_sparse=True
        )
        J = sparse.bmat([[tangent, G.T, -H.T], [G, None, None], [E, None, None]], format="csc")
        return residual, J

    return fun


def _sparse_solve(J, r: np.ndarray) -> np.ndarray:
    from scipy.sparse.linalg import splu

    try:
        return splu(sparse.csc_matrix(J)).solve(r)
    except RuntimeError:  # exactly singular
        raise np.linalg.LinAlgError("singular Jacobian") from None


def _newton(fun, scaled, z: np.ndarray, max_iterations: int = 8, solve=np.linalg.solve, load: float = 1.0):
    """Plain Newton steps with the analytic Jacobian from a nearby solution
    (continuation) at load factor ``load``; returns (z, scaled residual at z, iterations)."""
    for k in range(max_iterations + 1):
        try:
            r, J = fun(z, load)
        except ConvergenceError:  # an element cannot follow this trial state (a beam's interior)
            return z, np.inf, k
        residual = scaled(r, J)
        if residual < RESIDUAL_TOLERANCE or k == max_iterations:
            return z, residual, k
        try:
            z = z - solve(J, r)
        except np.linalg.LinAlgError:
            return z, np.inf, k
        if not np.all(np.isfinite(z)):
            return z, np.inf, k
    return z, residual, max_iterations


def _hybrid_stepping(dense, scaled_residual, z: np.ndarray, schedules) -> tuple[np.ndarray, bool, int]:
    """MINPACK's hybrid method on load steps from rest (each schedule a number of
    steps) until one converges; returns (z, converged, evaluations)."""
    from scipy.optimize import root  # imported here: most commands never need it

    used = 0
    for steps in schedules:
        z = np.zeros_like(z)
        ok = True
        for s in np.linspace(0, 1, steps + 1)[1:]:
            try:
                sol = root(lambda v, s=s: dense(v, s), z, jac=True, method="hybr", options={"xtol": 1e-13})
            except ConvergenceError:  # an element cannot follow a trial state (a beam's interior)
                ok = False
                break
            used += int(sol.nfev)
            if not np.all(np.isfinite(sol.x)):
                ok = False
                break
            z = sol.x
        if ok and scaled_residual(z) < RESIDUAL_TOLERANCE:
            return z, True, used
    return z, False, used


def _stepped_newton(fun, scaled, z: np.ndarray, solve):
    """Newton on 1, 4, 16, 64 load steps from rest until one sequence converges."""
    used = 0
    for steps in (1, 4, 16, 64):
        trial = z
        for s in np.linspace(0, 1, steps + 1)[1:]:
            trial, residual, k = _newton(fun, scaled, trial, 12, solve, load=float(s))
            used += k
            if not residual < RESIDUAL_TOLERANCE:
                break
        else:
            return trial, used
    return trial, used


def solve_operating_point(
    assembly: Assembly,
    targets: np.ndarray | None = None,
    loads: list | None = None,
    initial: OperatingPoint | None = None,
) -> OperatingPoint:
    """Solve the static equilibrium of the mechanism's operating point.

    Parameters
    ----------
    targets, loads
        Prescribed displacements [m] and loads (channels whose direction is
        scaled by the force [N]) replacing the file's (same order as
        ``data.prescribed``; see :func:`flexnet.model.graph.operating_values`), for
        studies that move the operating point.
    initial
        A nearby equilibrium to start Newton from (continuation along a
        path); the solve falls back to load stepping from zero.

    Raises
    ------
    ConvergenceError
        If no equilibrium is found (not reachable, or the mechanism is not
        held), or if it would deflect a flexure by :data:`REACH_LIMIT` of its
        length or more.  Deflections above :data:`VALIDITY_LIMIT` are warned.
    """
    data = assembly.data
    n, m = assembly.n, assembly.n_constraints
    selector = np.zeros((len(data.prescribed), n))
    for k, p in enumerate(data.prescribed):
        selector[k, assembly.index[p.coordinate]] = 1.0
    if targets is None:
        targets = np.array([p.value for p in data.prescribed])
    patterns = np.array([assembly.force_vector(p.holder) for p in data.prescribed]).reshape(-1, n)
    loads = sum((assembly.force_vector(c) for c in (data.loads if loads is None else loads)), np.zeros(n))
    fun = _system(assembly, targets, patterns, loads, selector)
    lengths = [e.length_scale for e in assembly.elements if e.length_scale] or [1.0]
    force_scale = max(1.0, float(np.abs(loads).max(initial=0)))

    length = min(lengths)
    step_scale = np.array([1.0 if c.endswith(".theta") else length for c in assembly.coordinates])
    solve = _sparse_solve if assembly.n > SPARSE_FROM else np.linalg.solve

    def scaled(r, J):
        """Forces against the force scale and constraints against L; where the forces
        sit at their roundoff floor, the Newton correction they still ask for (scaled
        so that STEP_TOLERANCE maps onto RESIDUAL_TOLERANCE)."""
        force = np.abs(r[:n]).max(initial=0) / force_scale
        geometric = np.abs(r[n:]).max(initial=0) / length
        if max(force, geometric) < RESIDUAL_TOLERANCE or geometric >= RESIDUAL_TOLERANCE:
            return max(force, geometric)
        try:
            step = np.abs(solve(J, r)[:n] / step_scale).max(initial=0)
        except np.linalg.LinAlgError:
            return max(force, geometric)
        return min(max(force, geometric), step * RESIDUAL_TOLERANCE / STEP_TOLERANCE)

    def scaled_residual(z):
        return scaled(*fun(z, 1.0))

    z = np.zeros(n + m + len(targets))
    iterations = 0
    large = assembly.n > SPARSE_FROM
    if initial is not None or large:
        # continuation from a nearby point; for large mechanisms Newton from
        # rest with sparse LU first (MINPACK's dense QR costs (n+m+p)³ per step)
        start = (
            z
            if initial is None
            else np.concatenate([initial.q, initial.multipliers, list(initial.holding_forces.values())])
        )
        z, residual, used = _newton(fun, scaled, start, 8 if initial is not None else 20, solve)
        iterations += used
        if residual < RESIDUAL_TOLERANCE:
            return _operating_point(assembly, z, residual, iterations)

    def dense(v, s):
        r, J = fun(v, s)
        return r, (J.toarray() if sparse.issparse(J) else J)

    z, converged, used = _hybrid_stepping(dense, scaled_residual, z, (1,))
    iterations += used
    if not converged:
        # MINPACK's trust region scales steps by the Jacobian's columns and can
        # stall when stiffnesses span many decades (beams: EA/L against their
        # bending): Newton on load steps, each from the last, then more hybrid steps
        z, used = _stepped_newton(fun, scaled, np.zeros_like(z), solve)
        iterations += used
        if not scaled_residual(z) < RESIDUAL_TOLERANCE:
            z, converged, used = _hybrid_stepping(dense, scaled_residual, z, (4, 16, 64))
            iterations += used
    residual = scaled_residual(z)
    if not residual < RESIDUAL_TOLERANCE:
        raise ConvergenceError(
            "field `operating_point`: no static equilibrium found "
            f"(scaled residual {residual:.2g} after load stepping); the prescribed displacement may be "
            "unreachable, or a coordinate is not held by any stiffness",
            file=data.file,
        )
    return _operating_point(assembly, z, residual, iterations)


def _operating_point(assembly: Assembly, z: np.ndarray, residual: float, iterations: int) -> OperatingPoint:
    """Package a solved z = [q, λ, F]: deflections, axial forces, validity checks."""
    data = assembly.data
    n, m = assembly.n, assembly.n_constraints
    q, lam, F = z[:n], z[n : n + m], z[n + m :]
    deflections = assembly.deflections(q)
    axial = _axial_forces(assembly, q, lam)
    warnings = _check_deflections(assembly, deflections)
    holding = {p.coordinate: float(F[k]) for k, p in enumerate(data.prescribed)}
    return OperatingPoint(
        q=q,
        coordinates=assembly.coordinates,
        multipliers=lam,
        holding_forces=holding,
        deflections=deflections,
        axial_forces=axial,
        residual=residual,
        iterations=iterations,
        warnings=warnings,
    )


def _axial_forces(assembly: Assembly, q: np.ndarray, lam: np.ndarray) -> dict[str, float]:
    """Axial force [N] of each flexure: a parallelogram's arc-length multiplier, or a beam's own."""
    axial = assembly.element_axial_forces(q)
    for e in assembly.elements:
        if e.name in assembly.constraint_rows and "deflection" in e.supports:
            axial[e.name] = float(lam[assembly.constraint_rows[e.name]][0])
    return axial


def _check_deflections(assembly: Assembly, deflections: dict[str, float]) -> list[str]:
    """Warnings between an element's accurate and valid deflection; ConvergenceError beyond."""
    data = assembly.data
    warnings: list[str] = []
    worst, worst_ratio = None, 0.0
    for e in assembly.elements:
        if e.name not in deflections:
            continue
        ratio = abs(deflections[e.name]) / e.length_scale
        if ratio > e.valid_deflection or ratio >= REACH_LIMIT:
            if ratio > worst_ratio:
                worst, worst_ratio = e, ratio
        elif ratio > e.accurate_deflection:
            warnings.append(
                f"{e.kind} {e.name} deflects {ratio:.1%} of its length; the {e.kind} model is accurate "
                f"up to {e.accurate_deflection:.0%} and valid up to {e.valid_deflection:.0%} (docs/theory.md)"
            )
    if worst is not None:
        limit = (
            "the reach of a guided beam"
            if worst_ratio >= REACH_LIMIT
            else f"{worst.valid_deflection:.0%}, the validity of the {worst.kind} model (docs/theory.md)"
        )
        raise ConvergenceError(
            f"field `operating_point`: {worst.kind} {data.where(worst.name)} would deflect {worst_ratio:.0%} "
            f"of its length, beyond {limit}; the operating point is beyond the model (are fractions of L "
            "written as fractions, e.g. 0.05 for 5 %?)",
            file=data.file,
        )
    return warnings
