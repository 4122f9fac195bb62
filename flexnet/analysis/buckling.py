"""Buckling: the factor on the file's loads at which the mechanism loses its
stiffness along the nonlinear load path.

The loads of ``operating_point.loads`` are scaled by a factor s ≥ 0 while the
prescribed displacements keep their values (an actuator holding a stage in
position holds it in buckling too).  Along the equilibria q(s)
(:class:`~flexnet.model.paths.EquilibriumPath`) the tangent stiffness with
the prescriptions held, K_h(s), is followed through the lowest eigenvalue
μ(s) = ω₁² of (K_h, M_h) (M_h the stages' inertia: μ is the square of the
lowest natural frequency with the prescriptions held [rad²/s²], independent
of the coordinates' units).  The first s at which μ reaches zero is the
critical load factor s*:

* a **bifurcation** when μ changes sign and the path goes on: the buckling
  mode φ does no work against the loads, φᵀf = 0, and a second branch
  crosses the first (the sway of a straight parallelogram under axial
  compression);
* a **limit point** when the path turns back: φᵀf ≠ 0, and no equilibrium
  exists just above s* (the snap-through of a deflected mechanism).

The two are told apart by the work of the mode against the load,
w = |φᵀ f| / (‖φ‖_M ‖f‖_M⁻¹) ∈ [0, 1]: below :data:`BIFURCATION_TOLERANCE`
a bifurcation, above it a limit point.

The *linearized estimate* at the operating point (s = 1) extrapolates ω₁²
linearly along the path, s_lin = 1 - ω₁²/(dω₁²/ds): exact where the
stiffness falls linearly with the load (an ideal parallelogram under axial
load: 20 EI/L² for the pair, the cubic shape's Rayleigh value, 1.3 % above
Euler's 2π² EI/L²), and for real beams, whose interior is condensed out,
close to that same value; the path's answer is the accurate one.

Reference: two fixed-guided beams of a parallelogram under axial
compression sway together at s f = 2π² E I/L² (π² E I/L² each).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import BeyondModelError, ConvergenceError, ModelError
from flexnet.model.paths import FOLD_FRACTION, EquilibriumPath, Held, PathState, march
from flexnet.model.statics import Affine, load_vector

__all__ = ["Buckling", "buckling", "BIFURCATION_TOLERANCE", "MAX_FACTOR", "FACTOR_TOLERANCE"]

#: The work w of the mode against the load below which a critical point is a
#: bifurcation: w is roundoff (1e-12) where symmetry makes the mode orthogonal to
#: the load, and of order 0.1-1 at a limit point; an imperfection of relative
#: size ε gives w ~ ε, so a deliberately imperfect model (ε > 1e-4) is a limit point.
BIFURCATION_TOLERANCE = 1e-4
#: The largest load factor searched by default.
MAX_FACTOR = 1000.0
#: The critical factor is located to this relative accuracy.
FACTOR_TOLERANCE = 1e-7
#: The path's first step, as a fraction of the linearized estimate (when there is one).
FIRST_STEP_FRACTION = 1 / 8
#: The relative step along s of the finite difference for dK_h/ds (truncation ~1e-5,
#: roundoff ~1e-11 relative in the estimate).
DERIVATIVE_STEP = 1e-5


@dataclass
class Buckling:
    """The critical load factor of a mechanism's loads.

    Attributes
    ----------
    load_factor
        s* [-], the factor on ``operating_point.loads`` at which the tangent
        stiffness becomes singular; None when it stays regular up to
        ``max_factor`` (or the path leaves the model first: ``notes``).
    kind
        ``"bifurcation"`` or ``"limit point"`` (None without a critical point).
    mode
        The buckling mode over every coordinate [m, rad], scaled so that its
        largest entry is 1.
    linear_estimate
        The linearized estimate at the operating point (None: the loads do not
        lower the stiffness there).
    load_work
        w = |φᵀf| / (‖φ‖_M ‖f‖_M⁻¹) at s* [-] (module notes).
    path
        (s, ω₁² [rad²/s²]) at the equilibria followed.
    evaluations
        Residual evaluations of the statics.
    notes
        What the reader should know.
    """

    load_factor: float | None
    kind: str | None
    mode: dict[str, float]
    linear_estimate: float | None
    load_work: float | None = None
    path: list[tuple[float, float]] = field(default_factory=list)
    evaluations: int = 0
    notes: list[str] = field(default_factory=list)


def _load_work(held: Held, phi: np.ndarray) -> float:
    """w = |φᵀf| / (√(φᵀMφ) √(fᵀM⁻¹f)) ∈ [0, 1] (Cauchy-Schwarz in the M metric)."""
    f = held.load
    norm_f = math.sqrt(max(float(f @ np.linalg.solve(held.M, f)), 0.0))
    norm_phi = math.sqrt(max(float(phi @ held.M @ phi), 0.0))
    if norm_f == 0 or norm_phi == 0:
        return 0.0
    return abs(float(phi @ f)) / (norm_f * norm_phi)


def _mode(held: Held, phi: np.ndarray, coordinates: list[str]) -> dict[str, float]:
    shape = held.motion @ phi
    big = shape[np.argmax(np.abs(shape))] if shape.size else 1.0
    return dict(zip(coordinates, map(float, shape / big if big else shape)))


def linearized_estimate(path: EquilibriumPath, at: PathState) -> float | None:
    """The first s at which ω₁² or an element's interior margin, each extrapolated
    linearly from ``at`` along the path, reaches zero: s - m/(dm/ds), the
    derivatives by a forward difference over :data:`DERIVATIVE_STEP`; None where
    none falls with s."""
    h = DERIVATIVE_STEP * max(1.0, abs(at.s))
    ahead = path.step(at.s + h)
    if ahead is None:
        return None
    path.states.remove(ahead)
    here, there = _margins(path, at), _margins(path, ahead)
    crossings = [at.s - m / ((there[k] - m) / h) for k, m in here.items() if m > 0 and there[k] < m]
    return min(crossings) if crossings else None


def _margins(path: EquilibriumPath, state: PathState) -> dict[str, float]:
    """ω₁² of the held problem and every element's interior margin, by name."""
    return {"": path.lowest(state)[0], **path.assembly.interior_margins(state.operating_point.q)}


def buckling(mech, max_factor: float = MAX_FACTOR) -> Buckling:
    """The critical factor on the loads of ``mech``'s ``operating_point`` (module notes).

    Raises
    ------
    ModelError
        When the file has no loads to scale.
    ConvergenceError
        When the unloaded state (s = 0) has no equilibrium, or is unstable.
    """
    data = mech.data
    if not data.loads:
        raise ModelError(
            "buckling scales the file's loads, and it has none: give `operating_point.loads`",
            file=data.file,
            path="operating_point.loads",
        )
    assembly = mech.assembly
    loads = load_vector(assembly, data.loads)
    if not np.any(loads):
        raise ModelError(
            "buckling scales the file's loads, and they are all zero here: give them a value",
            file=data.file,
            path="operating_point.loads",
        )
    targets = np.array([p.value for p in data.prescribed])
    path = EquilibriumPath(
        assembly,
        mech.elimination,
        list(data.prescribed),
        Affine(targets, np.zeros_like(targets)),
        Affine.scaled(loads),
    )
    rest = path.start(0.0)
    if rest is None:
        raise ConvergenceError(
            "no static equilibrium without the loads (s = 0)", file=data.file, path="operating_point"
        )
    mu0, _ = path.lowest(rest)
    if not mu0 > 0:
        raise ConvergenceError(
            "the mechanism is unstable already without its loads (its held tangent stiffness is not "
            "positive definite at s = 0)",
            file=data.file,
            path="operating_point",
        )
    estimate = _estimate_at_operating_point(path, rest)
    return _march(path, rest, mu0, estimate, max_factor)


def _estimate_at_operating_point(path: EquilibriumPath, rest: PathState) -> float | None:
    """The linearized estimate at s = 1, reached along the path from rest."""
    state = path.step(1.0)
    if state is None:
        state = _reach(path, rest, 1.0)
    if state is None:
        return None
    estimate = linearized_estimate(path, state)
    path.states = [rest]
    return estimate


def _reach(path: EquilibriumPath, start: PathState, target: float) -> PathState | None:
    """Step from ``start`` to ``target`` with halving steps; None if the path ends first."""
    path.states = [start]
    s, h = start.s, target - start.s
    while s < target:
        try:
            state = path.step(min(s + h, target))
        except BeyondModelError:
            return None
        if state is None:
            h /= 2
            if h < FACTOR_TOLERANCE * max(1.0, target):
                return None
            continue
        s = state.s
    return path.states[-1]


def _march(path: EquilibriumPath, rest: PathState, mu0: float, estimate, max_factor) -> Buckling:
    """Follow s from 0 while the equilibria stay stable (:func:`~flexnet.model.paths.march`):
    the stable branch ends at a critical point, at the edge of the model's
    validity, or not before ``max_factor``."""
    first = estimate * FIRST_STEP_FRACTION if estimate and estimate < max_factor else min(0.25, max_factor)
    end = march(path, rest, max_factor, first)
    history = [(st.s, st.omega2) for st in path.states]  # the accepted states, from rest
    notes: list[str] = []
    if end.reason == "reached":
        notes.append(f"the tangent stiffness stays positive definite up to a load factor of {max_factor:g}")
    elif end.reason == "beyond model":
        notes.append(
            f"the load path leaves the model's valid range before buckling, at s = {end.last.s:.4g} ({end.detail})"
        )
    if end.reason in ("reached", "beyond model"):
        notes.extend(_softest(history))
        return Buckling(None, None, {}, estimate, None, history, path.evaluations, notes)
    if end.reason == "unstable" and end.detail:  # within a beam: its own mode, the stages stay
        notes.append(
            f"{end.detail}: the beam's interior stiffness becomes singular, in a mode of its own that "
            "moves no stage"
        )
        return Buckling(end.last.s, "bifurcation", {}, estimate, None, history, path.evaluations, notes)
    if end.reason == "no equilibrium" and end.last.omega2 > FOLD_FRACTION * mu0:
        raise ConvergenceError(
            f"the load path could not be followed beyond s = {end.last.s:.6g}, where the tangent "
            f"stiffness is still regular (ω₁² at {end.last.omega2 / mu0:.2g} of its value at rest)",
            file=path.assembly.data.file,
            path="operating_point.loads",
        )
    return _critical(path, end.last, estimate, history, notes)


def _softest(history: list[tuple[float, float]]) -> list[str]:
    """A note on how far ω₁² fell along the path (an imperfect mechanism softens
    near its buckling load without a singular point)."""
    s, mu = min(history, key=lambda p: p[1])
    ratio = mu / history[0][1]
    if ratio >= 0.5:
        return []
    return [
        f"ω₁ with the prescriptions held falls to {math.sqrt(ratio):.1%} of its value at rest at s = {s:.4g}"
    ]


def _critical(path: EquilibriumPath, state: PathState, estimate, history, notes) -> Buckling:
    """The critical point just past ``state``: its kind by the mode's work against the load."""
    held = path.held(state)
    _, phi = path.lowest(state)
    work = _load_work(held, phi)
    kind = "bifurcation" if work < BIFURCATION_TOLERANCE else "limit point"
    mode = _mode(held, phi, path.assembly.coordinates)
    return Buckling(state.s, kind, mode, estimate, work, history, path.evaluations, notes)
