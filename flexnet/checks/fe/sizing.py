"""Design statics from beam finite elements: the FE counterparts of the lumped
stresses (:mod:`flexnet.model.stresses`), stage stiffness
(:mod:`flexnet.analysis.stiffness`), buckling (:mod:`flexnet.analysis.buckling`)
and range of motion (:mod:`flexnet.analysis.range_of_motion`).

The FE model is the one of :mod:`flexnet.checks.fe.model`: corotational
elastic beams (32 per beam by default), stages as nodes, an ideal
parallelogram as ONE equivalent beam whose stress is reported per beam.
Every function here builds its own OpenSees model from the mechanism
(:func:`~flexnet.checks.fe.fe_parts`) and wipes it before returning, so none
of them is thread-safe and each leaves no model behind.

* Stresses (:func:`fe_stresses`): σ_max = max over the element ends of
  |N|/A + |M| c/I from the elements' ``basicForce``
  (:func:`~flexnet.checks.fe.beam_forces`) at the operating point.
* Stage compliance (:func:`fe_stage_compliance` of a mechanism,
  :func:`stage_compliance` of FE parts, in the plane or in space): the
  inverse of the condensed tangent
  (:func:`~flexnet.checks.fe.tangent_stiffness`, geometric stiffness
  included) at the operating point, where the holding forces are dead
  loads: the prescribed coordinates are free, as in the lumped Φ.
* Buckling (:func:`fe_buckling_factor`): the prescribed coordinates are held
  at their values by non-homogeneous single-point constraints (``ops.sp``,
  ramped in by load control) under OpenSees's ``Transformation`` constraint
  handler, which removes them from the equations; the file's loads are then
  scaled by s with ``LoadControl`` (the domain time is s).  At each
  equilibrium the FULL tangent over every free DOF (beam interiors too, so a
  leaf buckling between its ends counts) is diagonally scaled,
  D K D with D = diag(K)^(-1/2), and its smallest eigenvalue's sign decides
  stability.  The first sign change is bisected (a bifurcation: the path
  goes on), or, where Newton finds no equilibrium, the last converged s (a
  limit point).
* Range (:func:`fe_range`): the prescribed value of a coordinate at which
  the largest beam stress reaches the strength, by a bracketed secant
  (Illinois) on the stress, one FE solve from the undeformed state per trial.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np

from flexnet.checks.fe.model import ELEMENTS_PER_BEAM, FEModel, _split, build_fe_model, opensees, quiet
from flexnet.checks.fe.parts import fe_parts
from flexnet.checks.fe.statics import (
    LOAD_STEPS,
    FEBeamForces,
    FEState,
    _full_tangent,
    _load,
    _static_analysis,
    beam_forces,
    solve_operating_point,
    tangent_stiffness,
)
from flexnet.errors import ConvergenceError, ModelError
from flexnet.model.fe_description import FEParts
from flexnet.model.quantities import is_rotation

if TYPE_CHECKING:
    from flexnet.model.mechanism import Mechanism

__all__ = [
    "FEBuckling",
    "FERangeLimit",
    "FERange",
    "fe_stresses",
    "fe_stage_compliance",
    "stage_compliance",
    "fe_load_deflection",
    "fe_buckling_factor",
    "fe_range",
]

#: Load-factor steps over ``max_factor`` before a critical point is bracketed.
BUCKLING_STEPS = 32
#: Load pattern and time series tags of the held prescriptions and of the scaled loads.
_HELD, _SCALED = 11, 12
#: The range's first trial, as a fraction of the shortest beam [m] (or in rad).
RANGE_FIRST_STEP = 0.01
#: The range search gives up beyond this many times the longest beam (or rad).
RANGE_REACH = 10.0


@contextlib.contextmanager
def _model(parts: FEParts, elements_per_beam: int) -> Iterator[FEModel]:
    """Build the OpenSees model of ``parts`` and wipe it afterwards."""
    try:
        yield build_fe_model(parts, elements_per_beam)
    finally:
        opensees().wipe()


# --- stresses, compliance, load-deflection -------------------------------------------


def fe_stresses(mech: Mechanism, elements_per_beam: int = ELEMENTS_PER_BEAM) -> dict[str, FEBeamForces]:
    """Every FE beam's axial force [N], largest moment [N m] and largest stress
    [Pa] at the operating point.

    Method: the FE model is pushed to the operating point
    (:func:`~flexnet.checks.fe.solve_operating_point`, 20 steps, Newton to
    10⁻¹² of the shortest beam) and σ_max = max over the element ends of
    |N|/A + |M| c/I is read from the elements' ``basicForce``
    (:func:`~flexnet.checks.fe.beam_forces`).  A beam of a ``model: beams``
    parallelogram ``p`` is ``p.1``, ``p.2`` as in
    :func:`flexnet.model.stresses.element_stresses`; an ideal parallelogram's
    equivalent beam reports the stress of one of its beams (N and M summed
    over them).  The end moments of 32 elements resolve the largest moment of
    a guided beam exactly (it sits at the clamped ends); the lumped beams
    agree to ≲ 0.2 % up to 10 % of L (docs/validation-fe.md, "Design statics").
    """
    with _model(fe_parts(mech), elements_per_beam) as fe:
        solve_operating_point(fe)
        return beam_forces(fe)


def stage_compliance(
    parts: FEParts, stage: str, elements_per_beam: int = ELEMENTS_PER_BEAM, steps: int = LOAD_STEPS
) -> tuple[list[str], np.ndarray, np.ndarray]:
    """The stiffness and compliance of ``stage`` at the operating point of FE parts.

    Method: the model of ``parts`` is pushed to its operating point
    (:func:`~flexnet.checks.fe.solve_operating_point`) and its tangent
    stiffness (geometric stiffness included) condensed onto the stage
    coordinates, K_c (:func:`~flexnet.checks.fe.tangent_stiffness`); then
    C = (K_c⁻¹)_SS, S the rows of ``stage``, and K = C⁻¹: the stage's
    stiffness with every other coordinate free.  The holding forces are dead
    loads, so the prescribed coordinates are free.  The OpenSees model is
    wiped afterwards.

    Parameters
    ----------
    parts
        FE parts, in the plane or in space.
    stage
        The stage's name.
    elements_per_beam, steps
        Corotational elements per beam; load- and displacement-control steps.

    Returns
    -------
    (coordinates, K, C)
        The stage's free coordinates (``S.x``, ``S.y``, ``S.theta``; in space
        ``S.x`` … ``S.rz``; 3×3 and 6×6 when all are free), its stiffness K
        [N/m, N/rad, N m/rad] and compliance C = K⁻¹ [m/N, rad/N, rad/(N m)],
        both symmetric.

    Raises
    ------
    ModelError
        When ``stage`` has no coordinates in the FE model.
    """
    names = [c for c in parts.coordinates if c.rpartition(".")[0] == stage]
    if not names:
        raise ModelError(f"no stage `{stage}` with coordinates in the FE model", file=parts.file)
    rows = [parts.coordinates.index(c) for c in names]
    with _model(parts, elements_per_beam) as fe:
        solve_operating_point(fe, steps)
        K = tangent_stiffness(fe)
    compliance = np.linalg.inv(K)[np.ix_(rows, rows)]
    compliance = 0.5 * (compliance + compliance.T)
    stiffness = np.linalg.inv(compliance)
    return names, 0.5 * (stiffness + stiffness.T), compliance


def fe_stage_compliance(
    mech: Mechanism, stage: str, elements_per_beam: int = ELEMENTS_PER_BEAM
) -> tuple[list[str], np.ndarray]:
    """The compliance of ``stage`` at the operating point from the FE tangent.

    Method: Φ = (K_c⁻¹)_SS, K_c the FE tangent stiffness (geometric stiffness
    included) condensed onto the stage coordinates
    (:func:`~flexnet.checks.fe.tangent_stiffness`) and S the rows of
    ``stage`` (:func:`stage_compliance` of the mechanism's FE parts).  The
    holding forces are dead loads in the FE, so the prescribed coordinates
    are free, as in :func:`flexnet.analysis.stiffness.stage_stiffness`.

    Returns
    -------
    (coordinates, compliance)
        The stage's coordinates (``S.x``, ``S.y``, ``S.theta`` where it
        rotates) and Φ over them [m/N, rad/N, rad/(N m)].

    Raises
    ------
    ModelError
        When ``stage`` has no coordinates in the FE model.
    """
    names, _, compliance = stage_compliance(fe_parts(mech), stage, elements_per_beam)
    return names, compliance


def fe_load_deflection(
    mech: Mechanism,
    parameter: str,
    values: Sequence[float],
    elements_per_beam: int = ELEMENTS_PER_BEAM,
) -> list[FEState]:
    """The FE operating point for each value of a file parameter.

    Method: for every value the mechanism is rebuilt from its file with
    ``parameter`` changed (:meth:`flexnet.Mechanism.with_parameters`) and a
    new FE model is pushed from the undeformed state to its operating point
    (:func:`~flexnet.checks.fe.solve_operating_point`, 20 steps): no
    continuation, so every state is independent of the others and of their
    order (the statics of elastic beams do not depend on the path).

    Returns
    -------
    list of FEState
        One per value: stage displacements [m, rad] and holding forces [N, N m].
    """
    states = []
    for value in values:
        with _model(fe_parts(mech.with_parameters(**{parameter: value})), elements_per_beam) as fe:
            states.append(solve_operating_point(fe))
    return states


# --- buckling --------------------------------------------------------------------------


@dataclass
class FEBuckling:
    """The FE critical factor on a mechanism's loads.

    Attributes
    ----------
    load_factor
        s* [-] on ``operating_point.loads``, prescriptions held; None when the
        tangent stays positive definite up to ``max_factor``.
    kind
        ``"bifurcation"`` (the smallest scaled eigenvalue changes sign on a
        converged path), ``"limit point"`` (no equilibrium beyond s*), or None.
    path
        (s, smallest eigenvalue of D K D [-]) at the converged states, in the
        order visited.
    """

    load_factor: float | None
    kind: str | None
    path: list[tuple[float, float]] = field(default_factory=list)


def _hold_prescriptions(ops, fe: FEModel, steps: int) -> None:
    """Ramp every prescribed coordinate to its value by single-point
    constraints (``ops.sp``) and keep it there; the loads are not applied yet."""
    ops.constraints("Transformation")  # removes the constrained DOFs; Plain ignores sp values
    if not fe.parts.prescriptions:
        return
    ops.timeSeries("Linear", _HELD)
    ops.pattern("Plain", _HELD, _HELD)
    for p in fe.parts.prescriptions:
        stage, dof = _split(p.coordinate)
        ops.sp(fe.stage_nodes[stage], dof, float(p.value))
    ops.integrator("LoadControl", 1.0 / steps)
    ops.analysis("Static")
    for _ in range(steps):
        if not _analyze_quietly(ops):
            raise ConvergenceError(
                "beam finite-element model: Newton did not converge while holding the prescribed "
                "coordinates at their values",
                file=fe.parts.file,
            )
    ops.loadConst("-time", 0.0)


def _analyze_quietly(ops) -> bool:
    with quiet():
        return ops.analyze(1) == 0


def _go_to(ops, s: float) -> bool:
    """Equilibrium at load factor ``s`` from the committed state (the domain
    time is s); False, with the committed state kept, if Newton fails."""
    ops.system("UmfPack")
    ops.integrator("LoadControl", s - ops.getTime())
    ops.analysis("Static")
    return _analyze_quietly(ops)


def _lowest(ops, fe: FEModel) -> float:
    """Smallest eigenvalue of the diagonally scaled full tangent D K D [-]
    (every free DOF; the held prescriptions are not among them)."""
    A = _full_tangent(ops, fe)
    d = 1.0 / np.sqrt(np.abs(np.diag(A)))
    return float(np.linalg.eigvalsh(d[:, None] * A * d[None, :])[0])


def _probe(ops, fe: FEModel, s: float, path: list) -> float | None:
    """The smallest scaled eigenvalue at the equilibrium at ``s``; None when
    Newton finds none, or cannot even re-converge there to form the tangent
    (the tangent is singular to working precision).  The committed state is
    then the last converged one."""
    if not _go_to(ops, s):
        return None
    try:
        value = _lowest(ops, fe)
    except ConvergenceError:
        return None
    path.append((s, value))
    return value


def _bracket(ops, fe: FEModel, max_factor: float, path: list) -> tuple[float, float | None, bool]:
    """March s up in steps of max_factor/BUCKLING_STEPS until the eigenvalue
    is ≤ 0 or there is no equilibrium: (last stable s, the first s past it or
    None, whether that s had an equilibrium)."""
    s, h = 0.0, max_factor / BUCKLING_STEPS
    while s < max_factor:
        target = min(s + h, max_factor)
        value = _probe(ops, fe, target, path)
        if value is None or value <= 0:
            return s, target, value is not None
        s = target
    return s, None, False


def _bisect(ops, fe, stable: float, past: float, converged: bool, tolerance: float, path):
    """Halve [stable, past] to ``tolerance`` relative: (s*, kind).  A negative
    eigenvalue on a converged state makes it a bifurcation, reported at the
    bracket's midpoint; without one a limit point, at the last stable s."""
    seen_negative = converged
    while past - stable > tolerance * past:
        mid = 0.5 * (stable + past)
        value = _probe(ops, fe, mid, path)
        if value is not None and value > 0:
            stable = mid
            continue
        seen_negative = seen_negative or value is not None
        past = mid
    if seen_negative:
        return 0.5 * (stable + past), "bifurcation"
    return stable, "limit point"


def fe_buckling_factor(
    mech: Mechanism,
    max_factor: float = 1000.0,
    tolerance: float = 1e-4,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    steps: int = LOAD_STEPS,
) -> FEBuckling:
    """The FE factor s* on the file's loads at which the tangent with the
    prescriptions held becomes singular.

    Method (module notes): prescriptions held at their values by ``ops.sp``
    under the ``Transformation`` handler (ramped in over ``steps`` steps);
    loads scaled by s in steps of ``max_factor``/32 by ``LoadControl``; at
    each equilibrium the smallest eigenvalue of the diagonally scaled FULL
    tangent over every free DOF (beam interiors included) is taken.  The
    first s where it is ≤ 0 (a bifurcation), or where Newton fails (a limit
    point), is bracketed and bisected to ``tolerance`` relative; a
    bifurcation reports the bracket's midpoint, a limit point the last
    converged s.  Compare the lumped :func:`flexnet.analysis.buckling.buckling`.

    Raises
    ------
    ModelError
        When the file has no loads.
    ConvergenceError
        When the prescriptions cannot be held, or the state without loads is
        not stable.
    """
    parts = fe_parts(mech)
    if not parts.loads:
        raise ModelError("buckling scales the file's loads, and it has none", file=parts.file)
    path: list[tuple[float, float]] = []
    with _model(parts, elements_per_beam) as fe:
        ops = opensees()
        _static_analysis(ops, fe)
        _hold_prescriptions(ops, fe, steps)
        ops.timeSeries("Linear", _SCALED)
        ops.pattern("Plain", _SCALED, _SCALED)
        for ch in parts.loads:
            _load(ops, fe, ch)
        path.append((0.0, _lowest(ops, fe)))
        if not path[0][1] > 0:
            raise ConvergenceError("the FE model is unstable without its loads", file=parts.file)
        stable, past, converged = _bracket(ops, fe, max_factor, path)
        if past is None:
            return FEBuckling(None, None, path)
        factor, kind = _bisect(ops, fe, stable, past, converged, tolerance, path)
    return FEBuckling(factor, kind, path)


# --- range of motion ---------------------------------------------------------------------


@dataclass(frozen=True)
class FERangeLimit:
    """The FE range in one direction.

    Attributes
    ----------
    displacement
        The prescribed value [m or rad, signed] at which the largest beam
        stress reaches the strength; None when none does within the reach.
    element
        The beam that reaches it.
    stress_pa
        Its stress there [Pa].
    holding_force
        The holding force (moment) there [N or N m].
    evaluations
        FE solves taken.
    """

    displacement: float | None
    element: str | None = None
    stress_pa: float | None = None
    holding_force: float | None = None
    evaluations: int = 0


@dataclass(frozen=True)
class FERange:
    """The FE range of a prescribed coordinate each way (:func:`fe_range`)."""

    coordinate: str
    positive: FERangeLimit
    negative: FERangeLimit


class _Stress:
    """Largest beam stress [Pa] as a function of the prescribed value u of one
    coordinate: a new FE model pushed from rest for each u."""

    def __init__(self, parts: FEParts, coordinate: str, elements_per_beam: int):
        self.parts, self.coordinate, self.n = parts, coordinate, elements_per_beam
        self.evaluations = 0
        self.last: tuple[str, float, float] | None = None

    def __call__(self, u: float) -> float:
        prescriptions = tuple(
            replace(p, value=float(u)) if p.coordinate == self.coordinate else p
            for p in self.parts.prescriptions
        )
        self.evaluations += 1
        with _model(replace(self.parts, prescriptions=prescriptions), self.n) as fe:
            state = solve_operating_point(fe)
            forces = beam_forces(fe)
        name = max(forces, key=lambda b: forces[b].max_stress_pa)
        self.last = (name, forces[name].max_stress_pa, state.holding_forces[self.coordinate])
        return forces[name].max_stress_pa


def _root(f, target: float, first: float, reach: float, tolerance: float) -> float | None:
    """The u in [0, reach] with f(u) = target (0 when f(0) ≥ target): steps grow ×4
    by secant until bracketed, then Illinois regula falsi to ``tolerance`` relative."""
    a, fa = 0.0, f(0.0) - target
    if fa >= 0:
        return 0.0
    b, fb = first, f(first) - target
    while fb < 0:
        slope = (fb - fa) / (b - a)
        guess = b - fb / slope if slope > 0 else 4 * b
        a, fa = b, fb
        b = min(max(guess, 1.1 * a), 4 * a, reach)
        fb = f(b) - target
        if fb < 0 and b >= reach:
            return None
    side = 0
    while b - a > tolerance * b:
        c = b - fb * (b - a) / (fb - fa)
        fc = f(c) - target
        if fc < 0:
            a, fa = c, fc
            fb, side = (fb / 2, 1) if side == 1 else (fb, 1)
        else:
            b, fb = c, fc
            fa, side = (fa / 2, -1) if side == -1 else (fa, -1)
        if abs(fc) <= 1e-12 * target:
            return c
    return a if abs(fa) < abs(fb) else b


def fe_range(
    mech: Mechanism,
    coordinate: str,
    strength: float,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    tolerance: float = 1e-5,
) -> FERange:
    """The prescribed values of ``coordinate``, each way, at which the largest
    FE beam stress reaches ``strength`` [Pa].

    Method: σ(u) = the largest :func:`~flexnet.checks.fe.beam_forces` stress
    with ``coordinate`` prescribed at u (every other prescription and load as
    in the file), one FE model pushed from rest per trial (20 steps).  From
    u = 0 the trials grow by secant (at most ×4) until σ(u) ≥ ``strength``,
    then an Illinois regula falsi locates the root to ``tolerance`` relative
    in u.  Units: u in m (rad for a rotation).  Compare
    :func:`flexnet.analysis.range_of_motion.range_of_motion`.

    Raises
    ------
    ModelError
        When ``coordinate`` is not prescribed in the file, ``strength`` is not
        positive, or no beam has a known stress.
    """
    parts = fe_parts(mech)
    if coordinate not in {p.coordinate for p in parts.prescriptions}:
        raise ModelError(f"`{coordinate}` is not prescribed in the file", file=parts.file)
    if not (math.isfinite(strength) and strength > 0):
        raise ModelError(f"the strength must be a positive stress in Pa, got {strength:g}", file=parts.file)
    if not any(b.stress_per_moment is not None for b in parts.beams):
        raise ModelError("no beam of the FE model has a known section (stress)", file=parts.file)
    rotation = is_rotation(coordinate)
    lengths = [b.length for b in parts.beams]
    first = RANGE_FIRST_STEP * (1.0 if rotation else min(lengths))
    reach = 2 * math.pi if rotation else RANGE_REACH * max(lengths)
    limits = []
    for sign in (1.0, -1.0):
        stress = _Stress(parts, coordinate, elements_per_beam)
        u = _root(lambda v, s=stress, k=sign: s(k * v), strength, first, reach, tolerance)
        if u is None:
            limits.append(FERangeLimit(None, evaluations=stress.evaluations))
            continue
        stress(sign * u)  # the state at the root, for its element and holding force
        name, sigma, holding = stress.last
        limits.append(FERangeLimit(sign * u, name, sigma, holding, stress.evaluations))
    return FERange(coordinate, *limits)
