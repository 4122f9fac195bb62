"""Equilibrium paths: the static states of a mechanism along one parameter,
and the tangent stiffness with its prescribed coordinates held.

A path varies the prescribed displacements and the loads affinely in a
parameter s (:class:`~flexnet.model.statics.Affine`): s scales the file's
loads for buckling, or is the value of one prescribed coordinate for a range
of motion.  Each state is found by :func:`~flexnet.model.statics.newton` from
the secant extrapolation of the last two, with at most
:data:`PATH_ITERATIONS` iterations: a step that needs more, or none that
converges, is taken as leaving the branch (beyond a limit point, Newton from
the prediction finds no equilibrium or jumps to another branch), and the
caller shortens it.

The tangent stiffness *with the prescriptions held*,

    K_h(s) = Nᵀ Cᵀ (∇²V + Σ λᵢ ∇²gᵢ) C N,

(C the velocity map onto the independent coordinates, N an orthonormal
basis of the motions that leave every prescribed coordinate where it is),
is what becomes singular where the path buckles; the holding forces do
work on nothing in it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import eigh, null_space

from flexnet.errors import BeyondModelError
from flexnet.model.elimination import velocity_map
from flexnet.model.statics import (
    RESIDUAL_TOLERANCE,
    Affine,
    OperatingPoint,
    newton,
    operating_point_of,
    static_problem,
    unknowns_of,
)

__all__ = [
    "EquilibriumPath",
    "PathState",
    "Held",
    "MarchEnd",
    "held_system",
    "march",
    "PATH_ITERATIONS",
    "STEP_TOLERANCE",
    "FOLD_FRACTION",
]

#: Newton iterations a path step may take from its prediction (a converging step
#: from a good prediction needs 2-4; more means the step left the branch).
PATH_ITERATIONS = 8
#: A march stops halving its step below this fraction of s (or of the first
#: step, near s = 0): the end of the branch is then located to that accuracy.
STEP_TOLERANCE = 1e-7


@dataclass
class PathState:
    """One equilibrium of a path: the parameter s, the unknowns z = [q, λ, F],
    the packaged operating point and, once asked for, ω₁² [rad²/s²] of the
    held tangent problem (:meth:`EquilibriumPath.lowest`)."""

    s: float
    z: np.ndarray
    operating_point: OperatingPoint
    omega2: float | None = None


@dataclass
class EquilibriumPath:
    """The equilibria of ``assembly`` along s (see the module notes).

    Parameters
    ----------
    assembly
        The mechanism's coordinates and elements.
    elimination
        Its independent coordinates (for :func:`held_tangent`).
    prescriptions
        The prescribed coordinates (:class:`~flexnet.model.graph.Prescription`).
    targets, loads
        Their values [m, rad] and the generalized load [N, N m] as affine
        functions of s.
    """

    assembly: object
    elimination: object
    prescriptions: list
    targets: Affine
    loads: Affine
    states: list[PathState] = field(default_factory=list)

    def __post_init__(self):
        self.problem = static_problem(self.assembly, self.prescriptions, self.targets, self.loads)

    @property
    def evaluations(self) -> int:
        """Residual evaluations so far."""
        return self.problem.evaluations

    def start(self, s: float, initial: OperatingPoint | None = None) -> PathState | None:
        """The first state, at s, by Newton from ``initial`` (or from rest, the first
        step whole), or None when Newton does not converge.

        Raises
        ------
        BeyondModelError
            When the state deflects an element beyond its model's validity.
        """
        z0 = unknowns_of(initial) if initial is not None else np.zeros(self.problem.size_z)
        found, residual, k = newton(self.problem, z0, s, full_first=initial is None)
        if not residual < RESIDUAL_TOLERANCE:
            return None
        return self._keep(s, found, residual, k)

    def step(self, s: float) -> PathState | None:
        """The state at s from the last ones (secant prediction), or None when
        Newton does not converge from the prediction within :data:`PATH_ITERATIONS`.

        Raises
        ------
        BeyondModelError
            When the state at s deflects an element beyond its model's validity.
        """
        found, residual, k = newton(self.problem, self._predict(s), s, PATH_ITERATIONS)
        if not residual < RESIDUAL_TOLERANCE:
            return None
        return self._keep(s, found, residual, k)

    def _predict(self, s: float) -> np.ndarray:
        last = self.states[-1]
        if len(self.states) < 2 or self.states[-2].s == last.s:
            return last.z
        before = self.states[-2]
        return last.z + (last.z - before.z) * (s - last.s) / (last.s - before.s)

    def _keep(self, s: float, z: np.ndarray, residual: float, k: int) -> PathState:
        op = operating_point_of(self.problem, z, residual, k, "path")
        state = PathState(s, z, op)
        self.states.append(state)
        return state

    def lowest(self, state: PathState) -> tuple[float, np.ndarray]:
        """ω₁² [rad²/s²] and the M_h-normalized mode of (K_h, M_h) at ``state``:
        the lowest natural frequency squared with the prescriptions held, which
        reaches zero where the path loses its stability."""
        held = self.held(state)
        if held.K.shape[0] == 0:
            state.omega2 = math.inf
            return math.inf, np.zeros(0)
        values, vectors = eigh(held.K, held.M, subset_by_index=[0, 0])
        state.omega2 = float(values[0])
        return state.omega2, vectors[:, 0]

    def held(self, state: PathState, basis_of: PathState | None = None) -> Held:
        """K_h, M_h and the load's rate at ``state``, over the held basis of
        ``basis_of`` (default: the state's own; see the module notes)."""
        return held_system(
            self.assembly,
            self.elimination,
            self.prescriptions,
            state.operating_point,
            self.loads.slope,
            basis_of=None if basis_of is None else basis_of.operating_point,
        )


#: At a fold ω₁² falls as √(s* - s): within STEP_TOLERANCE of it, below this
#: fraction of its value at rest.  A path that ends with ω₁² above it ended for
#: another reason (Newton failed with the stiffness regular).
FOLD_FRACTION = 0.05
#: How much ω₁² may change in one accepted step (a factor up or down): a larger
#: change means the step jumped to another branch (a beam's interior can snap
#: between a straight and a buckled equilibrium), and it is halved.
OMEGA2_CHANGE = 1.5


@dataclass
class MarchEnd:
    """Where a :func:`march` stopped.

    Attributes
    ----------
    reason
        ``"reached"`` (the end of the range), or why the branch ends just past
        ``last``: ``"stopped"`` (the stop condition holds beyond it),
        ``"unstable"`` (ω₁² reaches zero, or an element's interior loses its
        stability), ``"no equilibrium"`` (none is found, or the states jump) or
        ``"beyond model"`` (the next states leave an element's validity).
    last
        The last state accepted.
    detail
        The message of the error behind ``"beyond model"``, or for
        ``"unstable"`` the elements that buckle between their ends (empty when
        the mechanism as a whole does).
    """

    reason: str
    last: PathState
    detail: str = ""


def march(
    path: EquilibriumPath,
    start: PathState,
    end: float,
    first_step: float,
    stop: Callable[[PathState], bool] | None = None,
    stable: bool = True,
) -> MarchEnd:
    """Follow the path from ``start`` toward s = ``end`` (> start.s).

    Steps double after a quick Newton solve (at most 3 iterations).  A trial
    state is rejected, and the step halved from the last accepted state, when
    Newton cannot reach it from its prediction, when it lies beyond the
    model's validity, when ``stop(state)`` holds, or (with ``stable``) when its
    ω₁² is not positive, an element's interior is unstable, or ω₁² changed by
    more than :data:`OMEGA2_CHANGE`.  Once the step is below
    :data:`STEP_TOLERANCE` of s, the branch ends within that step and the
    reason of the last rejection is returned; so a stop condition is located
    to that accuracy too, on the branch followed.
    """
    path.states = [start]
    if stable and start.omega2 is None:
        path.lowest(start)
    s, h = start.s, first_step
    while s < end:
        trial, why, detail = _trial(path, min(s + h, end), stable, stop)
        if trial is None:
            h /= 2
            if h < STEP_TOLERANCE * max(abs(s), first_step):
                return MarchEnd(why, path.states[-1], detail)
            continue
        s = trial.s
        if trial.operating_point.iterations <= 3:
            h *= 2
    return MarchEnd("reached", path.states[-1])


def _trial(path: EquilibriumPath, s: float, stable: bool, stop) -> tuple[PathState | None, str, str]:
    """The state at s if acceptable (kept on the path), else (None, why not, detail)."""
    last = path.states[-1]
    try:
        state = path.step(s)
    except BeyondModelError as exc:
        return None, "beyond model", str(exc)
    if state is None:
        return None, "no equilibrium", ""
    why, detail = "", ""
    if stable:
        omega2, _ = path.lowest(state)
        inside = path.assembly.unstable_interiors(state.operating_point.q)
        if omega2 <= 0 or inside:
            why = "unstable"
            detail = ", ".join(f"{name} buckles between its ends" for name in inside)
        elif math.isfinite(omega2) and not 1 / OMEGA2_CHANGE <= omega2 / last.omega2 <= OMEGA2_CHANGE:
            why = "no equilibrium"
    if not why and stop is not None and stop(state):
        why = "stopped"
    if why:
        path.states.pop()
        return None, why, detail
    return state, "", ""


@dataclass(frozen=True)
class Held:
    """The tangent problem of a state with its prescriptions held.

    Attributes
    ----------
    K, M
        K_h [N/m, N, N m/rad] and M_h [kg, kg m, kg m²] over the held basis.
    load
        Nᵀ Cᵀ ∂f/∂s, the load's rate over the held basis [N, N m per unit s].
    motion
        C N: the coordinates' motion per unit of each basis vector (coordinates × basis).
    """

    K: np.ndarray
    M: np.ndarray
    load: np.ndarray
    motion: np.ndarray


def _held_basis(assembly, elimination, prescriptions, op: OperatingPoint):
    """(C, N): the velocity map and an orthonormal basis of the independent motions
    that keep every prescribed coordinate fixed."""
    C = velocity_map(assembly, elimination, op.q)
    rows = [assembly.index[p.coordinate] for p in prescriptions]
    N = null_space(C[rows]) if rows else np.eye(C.shape[1])
    return C, N


def held_system(
    assembly, elimination, prescriptions, op: OperatingPoint, load_rate: np.ndarray, basis_of=None
) -> Held:
    """K_h = Nᵀ Cᵀ (∇²V + Σλ∇²g) C N and M_h = Nᵀ Cᵀ diag(m) C N at ``op`` (module
    notes), with C and N taken at ``basis_of`` (default ``op``).  M_h, the
    stages' inertia on the held basis, is the metric of K_h: the eigenvalues ω²
    of (K_h, M_h) depend neither on the basis nor on the units of the coordinates."""
    C, N = _held_basis(assembly, elimination, prescriptions, op if basis_of is None else basis_of)
    CN = C @ N
    K = CN.T @ (assembly.elastic_stiffness(op.q) + assembly.constraint_hessian_sum(op.q, op.multipliers)) @ CN
    M = assembly.stage_mass_product(CN)
    return Held(0.5 * (K + K.T), 0.5 * (M + M.T), CN.T @ load_rate, CN)
