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

with h_p the unit force pattern holding prescription p.  Solved by Newton's
method with the analytic Jacobian

    [[∇²V + Σλᵢ∇²gᵢ,  Gᵀ,  -H],
     [G,              0,    0],
     [E_pᵀ,           0,    0]]

and a backtracking line search on the scaled residual (:func:`newton`): from
rest at the full load, and where that fails, by continuation in the load
factor s ∈ (0, 1] with adaptive steps, each step starting from the secant
extrapolation of the last two equilibria (:func:`continuation`).  MINPACK's
hybrid method (:func:`scipy.optimize.root`) on load steps is the last resort.
Mechanisms above :data:`~flexnet.model.kinematics.SPARSE_FROM` coordinates use
the Jacobian sparse (factored by sparse LU), which keeps the solve about
linear in the size of a chain.

Each call of the residual (with its Jacobian) is one *evaluation*; an
:class:`OperatingPoint` records how many it took and by which method.
"""

from __future__ import annotations

import contextlib
import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy import sparse

from flexnet.errors import BeyondModelError, ConvergenceError
from flexnet.model.kinematics import SPARSE_FROM, Assembly
from flexnet.model.quantities import is_rotation

__all__ = [
    "OperatingPoint",
    "Affine",
    "solve_operating_point",
    "solve_operating_points",
    "static_problem",
    "operating_point_of",
    "load_vector",
    "unknowns_of",
    "newton",
    "continuation",
    "VALIDITY_LIMIT",
    "REACH_LIMIT",
    "RESIDUAL_TOLERANCE",
]

#: Transverse deflection |t|/L above which the 3/5 law loses accuracy: the ideal
#: parallelogram's ``accurate_deflection`` (each element class states its own,
#: and that is what warns).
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
#: ... but only for force residuals below this (relative to the force scale): a larger
#: one is no roundoff floor, even where the correction it asks for is in the
#: constraint forces alone (an axial load at rest moves no coordinate).
FORCE_FLOOR = 1e-6
#: Newton iterations before a solve is given up (quadratic convergence from a
#: good start needs 3 to 6; more means the start is too far: continue instead).
MAX_NEWTON = 25
#: The smallest damping factor of a Newton step.
SMALLEST_STEP = 1.0 / 64
#: Continuation: the first load step, the smallest before giving up, and the
#: Newton iterations a step may take before it is halved.
FIRST_STEP, SMALLEST_LOAD_STEP, STEP_ITERATIONS = 1.0, 1.0 / 1024, 10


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
    iterations, evaluations, method
        Newton iterations (or MINPACK's evaluations), residual evaluations in
        all, and how it was found: ``newton`` (from rest or from ``initial``),
        ``continuation`` (load stepping) or ``minpack`` (the fallback).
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
    evaluations: int = 0
    method: str = "newton"

    @property
    def displacements(self) -> dict[str, float]:
        """Coordinate name → displacement [m]."""
        return dict(zip(self.coordinates, map(float, self.q)))


@dataclass(frozen=True)
class Affine:
    """A vector a + s·b of the load factor s (targets [m, rad] or loads [N, N m])."""

    base: np.ndarray
    slope: np.ndarray

    def __call__(self, s: float) -> np.ndarray:
        return self.base + s * self.slope

    @classmethod
    def scaled(cls, vector: np.ndarray) -> Affine:
        """s·vector: the whole vector ramped by the load factor."""
        return cls(np.zeros_like(vector), vector)


def _system(assembly: Assembly, targets: Affine, patterns, loads: Affine, selector):
    n, m, p = assembly.n, assembly.n_constraints, len(selector)
    if assembly.n > SPARSE_FROM:
        return _sparse_system(assembly, targets, patterns, loads, selector)

    def fun(z, scale):
        q, lam, F = z[:n], z[n : n + m], z[n + m :]
        G = assembly.constraint_jacobian(q)
        force = assembly.energy_gradient(q) - loads(scale) - patterns.T @ F + G.T @ lam
        residual = np.concatenate([force, assembly.constraints(q), selector @ q - targets(scale)])
        J = np.zeros((n + m + p, n + m + p))
        J[:n, :n] = assembly.elastic_stiffness(q) + assembly.constraint_hessian_sum(q, lam)
        J[:n, n : n + m] = G.T
        J[:n, n + m :] = -patterns.T
        J[n : n + m, :n] = G
        J[n + m :, :n] = selector
        return residual, J

    return fun


def _sparse_system(assembly: Assembly, targets: Affine, patterns, loads: Affine, selector):
    """:func:`_system` with the Jacobian as a scipy.sparse matrix (large
    mechanisms: a few entries per row, where the dense one is (n+m+p)²)."""
    n, m = assembly.n, assembly.n_constraints
    H, E = sparse.csr_matrix(patterns), sparse.csr_matrix(selector)

    def fun(z, scale):
        q, lam, F = z[:n], z[n : n + m], z[n + m :]
        G = assembly.constraint_jacobian(q, keep_sparse=True)
        force = assembly.energy_gradient(q) - loads(scale) - H.T @ F + G.T @ lam
        residual = np.concatenate([force, assembly.constraints(q), E @ q - targets(scale)])
        tangent = assembly.elastic_stiffness(q, keep_sparse=True) + assembly.constraint_hessian_sum(
            q, lam, keep_sparse=True
        )
        J = sparse.bmat([[tangent, G.T, -H.T], [G, None, None], [E, None, None]], format="csc")
        return residual, J

    return fun


def _dense_factor(J: np.ndarray):
    """J x = b solved by LU factors kept for several right-hand sides."""
    from scipy.linalg import lu_factor, lu_solve

    if not np.all(np.isfinite(J)):
        raise np.linalg.LinAlgError("Jacobian not finite")
    with np.errstate(all="ignore"), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # an exactly singular J shows as an infinite solution
        factors = lu_factor(J, check_finite=False)
    if not np.all(np.isfinite(factors[0])) or np.any(np.diag(factors[0]) == 0):
        raise np.linalg.LinAlgError("singular Jacobian")
    return lambda b: lu_solve(factors, b, check_finite=False)


def _sparse_factor(J):
    """:func:`_dense_factor` for a sparse J (sparse LU)."""
    from scipy.sparse.linalg import splu

    try:
        lu = splu(sparse.csc_matrix(J))
    except RuntimeError:  # exactly singular
        raise np.linalg.LinAlgError("singular Jacobian") from None
    return lu.solve


@dataclass
class _Solve:
    """The equations of one operating point and how they are judged."""

    fun: object  # (z, load factor) → (residual, Jacobian)
    scaled: object  # (residual, Jacobian) → scaled residual (converged below RESIDUAL_TOLERANCE)
    step_scale: np.ndarray  # coordinates' scale: the shortest flexure L [m], or 1 rad
    factor: object  # Jacobian → a solver of J x = b (LU factors kept)
    evaluations: int = 0
    assembly: Assembly | None = None
    prescriptions: list = field(default_factory=list)
    selector: np.ndarray | None = None  # prescriptions × coordinates: which coordinate each holds
    patterns: np.ndarray | None = None  # prescriptions × coordinates: the force pattern holding it

    @property
    def size_z(self) -> int:
        """The number of unknowns z = [q, λ, F]."""
        return self.assembly.n + self.assembly.n_constraints + len(self.prescriptions)

    def evaluate(self, z: np.ndarray, load: float):
        """(residual, Jacobian) at z, or None where an element cannot follow z (a beam's interior)."""
        self.evaluations += 1
        try:
            r, J = self.fun(z, load)
        except ConvergenceError:
            return None
        return (r, J) if np.all(np.isfinite(r)) else None

    def size(self, correction: np.ndarray) -> float:
        """RMS of the coordinates of a Newton correction, each in units of its scale."""
        q = correction[: self.step_scale.size] / self.step_scale
        return float(np.sqrt(np.mean(q**2))) if q.size else 0.0


def newton(
    problem: _Solve,
    z: np.ndarray,
    load: float = 1.0,
    max_iterations: int = MAX_NEWTON,
    full_first: bool = False,
):
    """Newton's method with an affine-invariant damping at load factor ``load``.

    The step z → z - α Δz, Δz = J(z)⁻¹ r(z), takes the largest α ∈ {1, ½, …,
    1/64} whose simplified correction J(z)⁻¹ r(z - α Δz) is smaller than
    (1 - α/4) Δz (Deuflhard's natural monotonicity test, in the coordinates
    scaled by the shortest flexure): the test does not depend on how forces
    and constraints are scaled against each other, where a residual norm
    would (a beam's axial force grows with EA/L ≈ 10⁷ N/m on a micrometre).
    With ``full_first`` the first step is taken whole wherever the elements
    can follow it: from rest it is the linear solution, a better start than any
    damped fraction of it (measured: 5-13 evaluations instead of 8-17 on a
    parallelogram of real beams deflected up to 30 % of L).  Returns (z,
    scaled residual, iterations); an infinite residual on failure.
    """
    state = problem.evaluate(z, load)
    if state is None:
        return z, np.inf, 0
    r, J = state
    for k in range(max_iterations + 1):
        residual = problem.scaled(r, J)
        if residual < RESIDUAL_TOLERANCE or k == max_iterations:
            return z, residual, k
        try:
            solve = problem.factor(J)
            step = solve(r)
        except np.linalg.LinAlgError:
            return z, np.inf, k
        found = _whole_step(problem, z, step, load) if full_first and k == 0 else None
        found = found or _damped_step(problem, solve, z, step, load)
        if found is None:
            return z, np.inf, k
        z, (r, J) = found
    return z, residual, max_iterations


def _whole_step(problem: _Solve, z, step, load: float):
    """The undamped step, if the elements can follow it."""
    state = problem.evaluate(z - step, load)
    return None if state is None else (z - step, state)


def _damped_step(problem: _Solve, solve, z, step, load: float):
    """The largest step of the monotonicity test (see :func:`newton`), or None."""
    size = problem.size(step)
    alpha = 1.0
    while alpha >= SMALLEST_STEP:
        trial = z - alpha * step
        state = problem.evaluate(trial, load)
        if state is not None and (
            size < STEP_TOLERANCE or problem.size(solve(state[0])) <= (1 - alpha / 4) * size
        ):
            return trial, state
        alpha /= 2
    return None


def continuation(problem: _Solve, z: np.ndarray):
    """The load factor raised from 0 to 1 in adaptive steps, each solved by
    :func:`newton` from the secant extrapolation of the last two equilibria; a
    step that fails is halved (down to 1/1024), one that succeeds quickly is
    doubled.  Returns (z, converged, iterations)."""
    previous, s, ds, used = None, 0.0, FIRST_STEP, 0
    while s < 1.0:
        ds = min(ds, 1.0 - s)
        guess = z if previous is None else z + (z - previous[0]) * ds / (s - previous[1])
        trial, residual, k = newton(problem, guess, s + ds, STEP_ITERATIONS)
        used += k
        if not residual < RESIDUAL_TOLERANCE:
            ds /= 2
            if ds < SMALLEST_LOAD_STEP:
                return z, False, used
            continue
        previous, z, s = (z, s), trial, s + ds
        if k <= 4:
            ds *= 2
    return z, True, used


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


def solve_operating_point(
    assembly: Assembly,
    targets: np.ndarray | None = None,
    loads: list | np.ndarray | None = None,
    initial: OperatingPoint | np.ndarray | None = None,
    method: str = "newton",
) -> OperatingPoint:
    """Solve the static equilibrium of the mechanism's operating point.

    Parameters
    ----------
    targets, loads
        Prescribed displacements [m] and loads (channels whose direction is
        scaled by the force [N], or their generalized force over the
        coordinates [N, N m], :func:`load_vector`) replacing the file's (same
        order as ``data.prescribed``; see :func:`flexnet.model.graph.operating_values`),
        for studies that move the operating point.
    initial
        A nearby equilibrium to start Newton from (continuation along a
        path), or its unknowns z = [q, λ, F] (:func:`unknowns_of`); the solve
        falls back to load stepping from zero.
    method
        ``"newton"`` (Newton, then continuation, then MINPACK) or ``"minpack"``
        (MINPACK's hybrid method on load steps alone, the solver of earlier
        versions; for comparison, benchmarks/bench_statics.py).

    Raises
    ------
    ConvergenceError
        If no equilibrium is found (not reachable, or the mechanism is not
        held), or if it would deflect a flexure by :data:`REACH_LIMIT` of its
        length or more, or beyond the range its element's model is valid in
        (``valid_deflection``).  Deflections beyond the range it is accurate in
        (``accurate_deflection``: 10 % of L for an ideal parallelogram, 20 %
        for a beam) are warned.
    """
    data = assembly.data
    if targets is None:
        targets = np.array([p.value for p in data.prescribed])
    if not isinstance(loads, np.ndarray):  # load channels, not yet a generalized force
        loads = load_vector(assembly, data.loads if loads is None else loads)
    problem = static_problem(assembly, data.prescribed, Affine.scaled(targets), Affine.scaled(loads))
    z = np.zeros(problem.size_z)
    if method == "minpack":
        return _minpack(assembly, problem, z)
    if method != "newton":
        raise ValueError(f"method must be newton or minpack, got {method!r}")
    if initial is not None:  # continuation along a path: Newton from the nearby equilibrium
        start = unknowns_of(initial) if isinstance(initial, OperatingPoint) else np.asarray(initial, float)
        found, residual, k = newton(problem, start)
        if residual < RESIDUAL_TOLERANCE:
            return operating_point_of(problem, found, residual, k, "newton")
    found, residual, k = newton(problem, z, full_first=True)
    if residual < RESIDUAL_TOLERANCE:
        return operating_point_of(problem, found, residual, k, "newton")
    found, converged, k = continuation(problem, z)
    if converged:
        residual = problem.scaled(*problem.fun(found, 1.0))
        return operating_point_of(problem, found, residual, k, "continuation")
    return _minpack(assembly, problem, z)


#: Full Newton steps a stack of equilibria takes together; a point not converged
#: by then is left to :func:`solve_operating_point` (from a prediction one path
#: step away, one or two suffice).
STACKED_ITERATIONS = 4


def solve_operating_points(
    assembly: Assembly, targets: np.ndarray, loads: np.ndarray, initial: np.ndarray
) -> list[OperatingPoint | None]:
    """Many equilibria of one mechanism at once (:meth:`Assembly.stacks`):
    prescriptions at ``targets`` (count × prescriptions) [m, rad] under ``loads``
    (count × coordinates) [N, N m], each point by full Newton steps from its
    row of ``initial`` (count × unknowns, z = [q, λ, F]).

    A point is accepted when its scaled residual (forces against its largest
    load, at least 1 N; constraints against the shortest flexure) is below
    :data:`RESIDUAL_TOLERANCE` within :data:`STACKED_ITERATIONS` steps; the
    others are None, for :func:`solve_operating_point` to take one by one.
    """
    problem = static_problem(
        assembly, assembly.data.prescribed, Affine.scaled(targets[0]), Affine.scaled(loads[0])
    )
    force_scale = np.maximum(1.0, np.abs(loads).max(axis=1, initial=0.0))
    z = np.array(initial, float)
    residual, steps = np.full(len(z), np.inf), np.zeros(len(z), int)
    pending = np.ones(len(z), bool)
    n, length = assembly.n, _length_scale(assembly)
    for step in range(STACKED_ITERATIONS + 1):
        # every point is evaluated at each step (a converged one where it stopped), so
        # the stack keeps its size: elements that solve an interior start it from the
        # last call's state (spatial beams), and that state is the final points' after
        r, J = _stacked_system(assembly, problem, z, targets, loads)
        correction = _stacked_steps(J[pending], r[pending])
        force, geometric = _stacked_residual(n, r[pending], force_scale[pending], length)
        asked = np.abs(correction[:, :n] / problem.step_scale).max(axis=1, initial=0.0)
        residual[pending], steps[pending] = floor_residual(force, geometric, asked), step + 1
        going = ~(residual[pending] < RESIDUAL_TOLERANCE)
        if not going.any() or step == STACKED_ITERATIONS:
            break
        z[np.flatnonzero(pending)[going]] -= correction[going]
        pending[pending] = going
    axial, unstable = assembly.stacked_checks(z[:, : assembly.n])
    out: list[OperatingPoint | None] = []
    for k in range(len(z)):
        problem.evaluations = int(steps[k])
        converged = residual[k] < RESIDUAL_TOLERANCE
        checks = (axial[k], unstable[k])
        out.append(
            operating_point_of(problem, z[k], float(residual[k]), int(steps[k]), "newton", checks)
            if converged
            else None
        )
    return out


def _stacked_system(assembly: Assembly, problem: _Solve, z, targets, loads) -> tuple[np.ndarray, np.ndarray]:
    """Residuals and Jacobians of :func:`_system` at many z (count × unknowns) at once."""
    n, m = assembly.n, assembly.n_constraints
    q, lam, F = z[:, :n], z[:, n : n + m], z[:, n + m :]
    terms = assembly.stacked_static_terms(q, lam)
    selector, patterns = problem.selector, problem.patterns
    G = terms.jacobian
    force = terms.gradient - loads - F @ patterns + np.einsum("pmi,pm->pi", G, lam)
    r = np.concatenate([force, terms.constraints, q @ selector.T - targets], axis=1)
    size = z.shape[1]
    J = np.zeros((len(z), size, size))
    J[:, :n, :n] = terms.elastic + terms.geometric
    J[:, :n, n : n + m] = G.swapaxes(1, 2)
    J[:, :n, n + m :] = -patterns.T
    J[:, n : n + m, :n] = G
    J[:, n + m :, :n] = selector
    return r, J


def _stacked_residual(
    n: int, r: np.ndarray, force_scale: np.ndarray, length: float
) -> tuple[np.ndarray, np.ndarray]:
    """Each point's scaled residual in its parts, |forces|/scale and |constraints|/L
    (NaN where either is not finite: the point fails)."""
    force = np.abs(r[:, :n]).max(axis=1, initial=0.0) / force_scale
    geometric = np.abs(r[:, n:]).max(axis=1, initial=0.0) / length
    bad = ~(np.isfinite(force) & np.isfinite(geometric))
    return np.where(bad, np.nan, force), np.where(bad, np.nan, geometric)


def _stacked_steps(J: np.ndarray, r: np.ndarray) -> np.ndarray:
    """J⁻¹ r for each point; NaN for a point whose J is singular or not finite (it then fails)."""
    try:
        return np.linalg.solve(J, r[..., None])[..., 0]
    except np.linalg.LinAlgError:
        out = np.full_like(r, np.nan)
        for k in range(len(r)):
            with contextlib.suppress(np.linalg.LinAlgError, ValueError):
                out[k] = np.linalg.solve(J[k], r[k])
        return out


def load_vector(assembly: Assembly, loads: list) -> np.ndarray:
    """The generalized force [N, N m] of load channels (direction × force) over the coordinates."""
    return sum((assembly.force_vector(c) for c in loads), np.zeros(assembly.n))


def unknowns_of(op: OperatingPoint) -> np.ndarray:
    """z = [q, λ, F] of an equilibrium (a start for Newton)."""
    return np.concatenate([op.q, op.multipliers, list(op.holding_forces.values())])


def static_problem(assembly: Assembly, prescriptions: list, targets: Affine, loads: Affine) -> _Solve:
    """The equilibrium equations at load factor s (see the module notes) with
    the ``prescriptions`` (:class:`~flexnet.model.graph.Prescription`) held at
    ``targets(s)`` [m, rad] and the generalized force ``loads(s)`` [N, N m]:
    what :func:`newton` and :func:`continuation` solve, ``s`` their ``load``."""
    n = assembly.n
    selector = np.zeros((len(prescriptions), n))
    for k, p in enumerate(prescriptions):
        selector[k, assembly.index[p.coordinate]] = 1.0
    patterns = np.array([assembly.force_vector(p.holder) for p in prescriptions]).reshape(-1, n)
    fun = _system(assembly, targets, patterns, loads, selector)
    scale = np.abs(np.concatenate([loads.base, loads.base + loads.slope])).max(initial=0)
    problem = _problem(assembly, fun, scale)
    problem.assembly, problem.prescriptions = assembly, list(prescriptions)
    problem.selector, problem.patterns = selector, patterns
    return problem


def at_force_floor(force, geometric):
    """Where a scaled residual (forces against their scale, constraints against L;
    arrays or floats) has its constraints met and its forces above
    RESIDUAL_TOLERANCE but within FORCE_FLOOR: their roundoff floor, where the
    Newton correction they still ask for decides (:func:`floor_residual`)."""
    return (geometric < RESIDUAL_TOLERANCE) & (force >= RESIDUAL_TOLERANCE) & (force < FORCE_FLOOR)


def floor_residual(force, geometric, step):
    """The scaled residual Newton accepts: max(force, geometric), and at the forces'
    roundoff floor (:func:`at_force_floor`) the smaller of that and the correction
    they still ask for, ``step`` (the largest in units of its coordinate's scale)
    times RESIDUAL_TOLERANCE/STEP_TOLERANCE."""
    plain = np.maximum(force, geometric)
    asked = np.asarray(step, float) * (RESIDUAL_TOLERANCE / STEP_TOLERANCE)
    return np.where(at_force_floor(force, geometric), np.minimum(plain, asked), plain)


def _length_scale(assembly: Assembly) -> float:
    """The shortest flexure length [m] (1 without one): the scale of constraints and steps."""
    return min([e.length_scale for e in assembly.elements if e.length_scale] or [1.0])


def _problem(assembly: Assembly, fun, load_scale: float) -> _Solve:
    """The equations with their scaling: forces against the largest load (at least
    1 N), constraints and prescriptions against the shortest flexure L."""
    n = assembly.n
    force_scale = max(1.0, float(load_scale))
    length = _length_scale(assembly)
    step_scale = np.array([1.0 if is_rotation(c) else length for c in assembly.coordinates])
    factor = _sparse_factor if assembly.n > SPARSE_FROM else _dense_factor

    def scaled(r, J):
        """Forces against the force scale and constraints against L; where the forces
        sit at their roundoff floor, the Newton correction they still ask for (scaled
        so that STEP_TOLERANCE maps onto RESIDUAL_TOLERANCE)."""
        force = np.abs(r[:n]).max(initial=0) / force_scale
        geometric = np.abs(r[n:]).max(initial=0) / length
        if not at_force_floor(force, geometric):
            return max(force, geometric)
        try:
            step = np.abs(factor(J)(r)[:n] / step_scale).max(initial=0)
        except np.linalg.LinAlgError:
            return max(force, geometric)
        return float(floor_residual(force, geometric, step))

    return _Solve(fun, scaled, step_scale, factor)


def _minpack(assembly: Assembly, problem: _Solve, z: np.ndarray) -> OperatingPoint:
    """The fallback: MINPACK's hybrid method on 1, 4, 16, 64 load steps; the
    operating point, or a ConvergenceError saying why there is none."""

    def dense(v, s):
        problem.evaluations += 1
        r, J = problem.fun(v, s)
        return r, (J.toarray() if sparse.issparse(J) else J)

    def scaled_residual(v):
        return problem.scaled(*problem.fun(v, 1.0))

    z, converged, used = _hybrid_stepping(dense, scaled_residual, z, (1, 4, 16, 64))
    residual = scaled_residual(z)
    if not residual < RESIDUAL_TOLERANCE:
        raise ConvergenceError(
            "no static equilibrium found "
            f"(scaled residual {residual:.2g} after load stepping); the prescribed displacement may be "
            "unreachable, or a coordinate is not held by any stiffness",
            file=assembly.data.file,
            path="operating_point",
        )
    return operating_point_of(problem, z, residual, used, "minpack")


def operating_point_of(
    problem: _Solve,
    z: np.ndarray,
    residual: float,
    iterations: int,
    method: str,
    checks: tuple[dict[str, float], list[str]] | None = None,
) -> OperatingPoint:
    """Package a solved z = [q, λ, F] of ``problem``: deflections, axial forces,
    validity checks (:class:`~flexnet.errors.BeyondModelError` beyond them).
    ``checks`` are the elements' own axial forces and unstable interiors at q,
    when the caller has them (:meth:`~flexnet.model.kinematics.Assembly.stacked_checks`)."""
    assembly = problem.assembly
    n, m = assembly.n, assembly.n_constraints
    q, lam, F = z[:n], z[n : n + m], z[n + m :]
    deflections = assembly.deflections(q)
    own, unstable = checks if checks is not None else (None, assembly.unstable_interiors(q))
    axial = _axial_forces(assembly, q, lam, own)
    warnings = _check_deflections(assembly, deflections) + [
        f"{name} is beyond its own buckling between its ends (compressed past its Euler load, or in space "
        "bent across its height past its lateral-torsional buckling moment): this equilibrium is unstable"
        for name in unstable
    ]
    holding = {p.coordinate: float(F[k]) for k, p in enumerate(problem.prescriptions)}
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
        evaluations=problem.evaluations,
        method=method,
    )


def _axial_forces(
    assembly: Assembly, q: np.ndarray, lam: np.ndarray, own: dict[str, float] | None = None
) -> dict[str, float]:
    """Axial force [N] of each flexure: a parallelogram's arc-length multiplier, or a
    beam's own (``own``, when the caller has them)."""
    axial = dict(own) if own is not None else assembly.element_axial_forces(q)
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
        raise BeyondModelError(
            f"{worst.kind} {data.where(worst.name)} would deflect {worst_ratio:.0%} "
            f"of its length, beyond {limit}; the operating point is beyond the model (are fractions of L "
            "written as fractions, e.g. 0.05 for 5 %?)",
            file=data.file,
            path="operating_point",
        )
    return warnings
