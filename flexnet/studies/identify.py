"""Model updating: file parameters and modal damping fitted to measured frequency
responses by weighted least squares with the exact Jacobian.

The model's response of the channel at ω = 2πf, with modal damping ζᵢ, is

    G(jω) = Σᵢ rᵢ / (λᵢ − ω² + 2j ζᵢ ωᵢ ω),   λᵢ = ωᵢ²,  rᵢ = (c φᵢ)(φᵢᵀ Q),

and its derivatives, from the exact modal sensitivities
(:mod:`flexnet.analysis.sensitivity`), are

    ∂G/∂p = Σᵢ dpᵢ/den − rᵢ (dλᵢ + j ζᵢ ω dλᵢ/ωᵢ)/den²,   ∂G/∂ζᵢ = −2j rᵢ ωᵢ ω / den².

Each measured point k contributes the logarithmic error
eₖ = ln(G(jωₖ)/Gₖ) = ln|G/Gₖ| + j arg(G/Gₖ) (its real and imaginary parts,
∂eₖ/∂θ = (∂G/∂θ)/G): the misfit of a Bode plot, magnitude in nepers and phase
in radians, which weighs every frequency alike and, unlike the complex
difference, stays informative where a resonance of the model and of the data
do not yet coincide (the difference then saturates at the size of the peaks).
For small errors it is the relative error (G − Gₖ)/Gₖ.
:func:`scipy.optimize.least_squares` (trust region, bounds 0 ≤ ζ ≤ 1) minimizes
Σ e², through a continuation in smoothing: a lightly damped resonance makes the
misfit's basin about as narrow as its half-power band 2ζf, so the fit first
matches data and model both smoothed by a Poisson kernel (:func:`smoother`, the
response moved off the jω axis, which widens every basin to a few percent of f)
and ends on the data themselves (:data:`SMOOTHING`).  With the residual variance s² = Σe² / (N − n) (N real equations, n
unknowns), the covariance of the estimates is s² (JᵀJ)⁻¹ at the solution, which
gives the standard deviations and the correlation matrix; the singular values of
J with its columns scaled to unit norm give the rank and the condition number
(whether the data determine each unknown).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from flexnet.analysis.modal import modes
from flexnet.analysis.sensitivity import modal_derivative, residue_derivative
from flexnet.errors import FlexnetError, ModelError
from flexnet.model.derivatives import model_derivative

__all__ = [
    "Measurement",
    "Identification",
    "identify",
    "modal_response",
    "sobol_points",
    "RANK_TOLERANCE",
    "WEAK_DIRECTION",
]

#: Singular values of the column-scaled Jacobian below this fraction of the
#: largest are zero: the data carry no information along them (√ε: the
#: Jacobian's own roundoff, amplified by the solve, sits near 1e-8).
RANK_TOLERANCE = 1e-8
#: A direction whose singular value is below this fraction of the largest is
#: weakly determined (its variance is 1e6 times the best one's); an unknown
#: with more than half its weight in such directions is reported undetermined.
WEAK_DIRECTION = 1e-3
#: The misfit of each equation at a trial point the model refuses (nepers: a
#: factor e¹⁰ off everywhere, far above any fit's).
INFEASIBLE = 10.0


@dataclass(frozen=True)
class Measurement:
    """A measured response of the channel at one operating point.

    Attributes
    ----------
    frequency_hz
        Frequencies [Hz], increasing.
    response
        Complex response [SI: m/N, or the channel's units] at those frequencies.
    operating
        Parameter values this measurement was taken at (file parameters; empty:
        the file's own operating point).
    label
        A name for reports (the file, and its operating point).
    """

    frequency_hz: np.ndarray
    response: np.ndarray
    operating: dict = field(default_factory=dict)
    label: str = "measurement"


def _denominators(omega_n: np.ndarray, zeta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """ωᵢ² − ω² + 2j ζᵢ ωᵢ ω, frequencies × modes [rad²/s²]."""
    return (
        omega_n[None, :] ** 2 - omega[:, None] ** 2 + 2j * zeta[None, :] * omega_n[None, :] * omega[:, None]
    )


def modal_response(omega_n: np.ndarray, r: np.ndarray, zeta: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """G(jω) = Σ rᵢ / (ωᵢ² − ω² + 2j ζᵢ ωᵢ ω) [channel units] at ω [rad/s]."""
    return (r[None, :] / _denominators(omega_n, zeta, omega)).sum(axis=1)


def smoother(frequency_hz: np.ndarray, level: float) -> np.ndarray:
    """The row-normalized Poisson (Lorentzian) smoothing matrix of half-width
    σₖ = 2·level·ωₖ over the frequency grid (trapezoid weights).

    For a stable G, the Poisson integral over the jω axis with half-width σ is
    G(σ + jω): smoothing both the data and the model by it moves every pole σ
    further from the axis, as damping 2·level·ω would, so resonances of the model
    and of the data that do not coincide still overlap and the misfit's basin
    widens from the half-power band 2ζf to about 2·level·f.  On a finite grid the
    kernel is truncated at the band's edges; both sides get the same matrix, so the
    smoothed misfit still vanishes at a perfect fit.
    """
    w = 2 * np.pi * np.asarray(frequency_hz, float)
    sigma = 2 * level * w
    dw = np.gradient(w) if w.size > 1 else np.ones(1)
    S = dw[None, :] * sigma[:, None] / (sigma[:, None] ** 2 + (w[:, None] - w[None, :]) ** 2)
    return S / S.sum(axis=1, keepdims=True)


@dataclass
class Identification:
    """A fitted model.

    Attributes
    ----------
    parameters, start, std
        Fitted file parameters, their start values and standard deviations [SI].
    damping, damping_std
        Fitted modal damping ratios ζ (one, or one per mode) and their std [-].
    names
        The unknowns in the order of ``correlation``: the parameters, then
        ``zeta`` or ``zeta1``, ``zeta2``, ….
    correlation
        Correlation matrix of the estimates [-].
    residual_rms
        RMS of |ln(G/Gₖ)| over all points: for small errors the RMS relative
        error |G − Gₖ|/|Gₖ| [-].
    rank, condition, singular_values
        Of the Jacobian with unit-norm columns: how many directions the data determine.
    determined
        Per unknown, whether the data determine it (module docstring).
    fitted
        The model's response at each measurement's frequencies.
    measurements, converged, message, evaluations, notes
    """

    parameters: dict[str, float]
    start: dict[str, float]
    std: dict[str, float]
    damping: list[float]
    damping_std: list[float]
    names: list[str]
    correlation: np.ndarray
    residual_rms: float
    rank: int
    condition: float
    singular_values: np.ndarray
    determined: dict[str, bool]
    fitted: list[np.ndarray]
    measurements: list[Measurement]
    converged: bool
    message: str
    evaluations: int
    notes: list[str] = field(default_factory=list)


class _Problem:
    """Residuals and Jacobian of the fit, evaluated together and kept for the last x."""

    def __init__(self, mech, input, output, fit, measurements, per_mode):
        self.mech, self.input, self.output, self.fit = mech, input, output, list(fit)
        self.measurements, self.per_mode = measurements, per_mode
        self.modes = mech.dof
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray, list] | None = None
        self.evaluations = 0
        self.smoothing = 0.0
        self.rejected: list[str] = []
        self._smoothers: dict[tuple[int, float], np.ndarray] = {}

    def smoothed(self, level: float) -> _Problem:
        """This problem with both responses smoothed at ``level`` (:func:`smoother`)."""
        self.smoothing, self._last = level, None
        return self

    def _smooth(self, k: int, meas: Measurement) -> np.ndarray | None:
        if not self.smoothing:
            return None
        key = (k, self.smoothing)
        if key not in self._smoothers:
            self._smoothers[key] = smoother(meas.frequency_hz, self.smoothing)
        return self._smoothers[key]

    def unknowns(self) -> int:
        return len(self.fit) + (self.modes if self.per_mode else 1)

    def zeta(self, x: np.ndarray) -> np.ndarray:
        z = x[len(self.fit) :]
        return z if self.per_mode else np.full(self.modes, z[0])

    def misfit(self, x: np.ndarray) -> float:
        """Σ e² at x, without the Jacobian (for screening starts)."""
        values = dict(zip(self.fit, map(float, x[: len(self.fit)])))
        return float(
            sum(
                np.sum(np.abs(self._one(k, meas, values, self.zeta(x), jacobian=False)[0]) ** 2)
                for k, meas in enumerate(self.measurements)
            )
        )

    def evaluate(self, x: np.ndarray):
        if self._last is not None and np.array_equal(self._last[0], x):
            return self._last[1:]
        self.evaluations += 1
        values = dict(zip(self.fit, map(float, x[: len(self.fit)])))
        rows, jac, fitted = [], [], []
        try:
            for k, meas in enumerate(self.measurements):
                e, J, G = self._one(k, meas, values, self.zeta(x))
                rows.append(e)
                jac.append(J)
                fitted.append(G)
        except FlexnetError as exc:
            if self.evaluations == 1:  # the start itself: the user's model
                raise
            self.rejected.append(str(exc))
            return self._infeasible(x)
        self._last = (x.copy(), np.concatenate(rows), np.vstack(jac), fitted)
        return self._last[1:]

    def _infeasible(self, x: np.ndarray):
        """A trial point the model refuses (a negative mass, an unreachable operating
        point): a misfit far above any fit's, so the trust region rejects the step
        and shrinks (the Jacobian is never asked for at a rejected point)."""
        N = 2 * sum(meas.frequency_hz.size for meas in self.measurements)
        e = np.full(N, INFEASIBLE)
        self._last = (
            x.copy(),
            e,
            np.zeros((N, x.size)),
            [np.full(m.frequency_hz.size, np.nan) for m in self.measurements],
        )
        return self._last[1:]

    def _one(self, k: int, meas: Measurement, values: dict, zeta: np.ndarray, jacobian: bool = True):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            mech = self.mech.with_parameters(**values, **meas.operating)
        model = mech.linearize()
        m = modes(model)
        Q, c = model.input_vector(self.input), model.output_row(self.output)
        r = (c @ m.shapes) * (m.shapes.T @ Q)
        w = 2 * np.pi * meas.frequency_hz
        den = _denominators(m.omega, zeta, w)
        G = (r[None, :] / den).sum(axis=1)
        S = self._smooth(k, meas)
        data, ours = (meas.response, G) if S is None else (S @ meas.response, S @ G)
        if not jacobian:
            return np.log(ours / data), None, G
        columns = [self._parameter_column(mech, model, m, p, r, zeta, w, den, Q, c) for p in self.fit]
        dz = -2j * r[None, :] * m.omega[None, :] * w[:, None] / den**2
        columns += [dz[:, i] for i in range(self.modes)] if self.per_mode else [dz.sum(axis=1)]
        columns = np.column_stack(columns)
        e = np.log(ours / data)  # ln|G/Gₖ| + j arg(G/Gₖ), principal branch
        J = (columns if S is None else S @ columns) / ours[:, None]
        return np.concatenate([e.real, e.imag]), np.vstack([J.real, J.imag]), G

    def _parameter_column(self, mech, model, m, p, r, zeta, w, den, Q, c):
        d = model_derivative(mech, p, model)
        dm = modal_derivative(m, d)
        if dm.shapes is None:
            groups = "; ".join("/".join(str(i + 1) for i in g) for g in dm.repeated)
            raise ModelError(
                f"modes {groups} repeat at this operating point: the fit's exact Jacobian needs distinct "
                "modes (start from a slightly asymmetric design, e.g. --set on one of the fitted parameters)",
                file=mech.data.file,
            )
        dr = residue_derivative(m, dm, d, Q, c, self.input, self.output)
        dlam = dm.eigenvalues
        d_den = dlam[None, :] + 1j * zeta[None, :] * w[:, None] * dlam[None, :] / m.omega[None, :]
        return (dr[None, :] / den - r[None, :] * d_den / den**2).sum(axis=1)


def _statistics(J: np.ndarray, e: np.ndarray, names: list[str]):
    """Covariance, rank, condition and determinedness from the Jacobian at the solution.

    With J's columns scaled to unit norm, J = U Σ Vᵀ; the covariance of the scaled
    unknowns is s² V Σ⁻² Vᵀ over the directions the data determine (σ above
    :data:`RANK_TOLERANCE`·σ₁).  An unknown with weight in a null direction has no
    finite variance (inf, and NaN correlations) and is undetermined, as is one with
    more than half its weight in weak directions (σ below :data:`WEAK_DIRECTION`·σ₁)."""
    N, n = J.shape
    norms = np.linalg.norm(J, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    _, sv, Vt = np.linalg.svd(J / norms, full_matrices=False)
    top = sv[0] if sv.size and sv[0] > 0 else 1.0
    kept = sv > RANK_TOLERANCE * top
    rank = int(kept.sum())
    condition = float(sv[0] / sv[-1]) if sv.size and sv[-1] > 0 else float("inf")
    s2 = float(e @ e) / max(N - n, 1)
    cov = s2 * ((Vt[kept].T / sv[kept] ** 2) @ Vt[kept]) / np.outer(norms, norms)
    in_null = (Vt[~kept] ** 2).sum(axis=0) > 1e-6
    in_weak = (Vt[sv < WEAK_DIRECTION * top] ** 2).sum(axis=0)
    std = np.where(in_null, np.inf, np.sqrt(np.clip(np.diag(cov), 0.0, None)))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(std, std)
    corr[in_null, :] = np.nan
    corr[:, in_null] = np.nan
    return std, corr, rank, condition, sv, in_null, in_weak


def _determined(names, values, std, in_null, in_weak) -> dict[str, bool]:
    """An unknown is determined when no null direction touches it, less than half its
    weight lies in weak directions, and its standard deviation is below its own size
    (the data fix at least its order of magnitude; a value of 0 is not judged so)."""
    return {
        k: bool(not null and w < 0.5 and (v == 0 or sd <= abs(v)))
        for k, v, sd, null, w in zip(names, values, std, in_null, in_weak)
    }


def sobol_points(box: list[tuple[float, float]], count: int, seed: int) -> np.ndarray:
    """``count`` scrambled Sobol points of the box [(low, high), …] (count × dims)."""
    from scipy.stats import qmc

    if not count:
        return np.zeros((0, len(box)))
    lo, hi = np.array(box, float).T
    with warnings.catch_warnings():  # a count that is not a power of 2 only loses Sobol's balance
        warnings.simplefilter("ignore", UserWarning)
        unit = qmc.Sobol(d=len(box), scramble=True, seed=seed).random(count)
    return qmc.scale(unit, lo, hi)


def _starts(problem: _Problem, x0: np.ndarray, box: list[tuple[float, float]] | None, starts: int, seed: int):
    """x0 and, within ``box``, ``starts`` scrambled Sobol points (damping at x0's),
    ordered by their misfit (best first)."""
    points = [x0]
    if box and starts:
        points += [np.concatenate([row, x0[len(box) :]]) for row in sobol_points(box, starts, seed)]
    problem.smoothed(SMOOTHING[0])
    costs = [problem.misfit(x) for x in points]
    return [points[k] for k in np.argsort(costs, kind="stable")]


#: Smoothing levels of the continuation each local fit runs through (the last, 0,
#: is the fit to the data themselves; :func:`smoother`).
SMOOTHING = (0.03, 0.01, 0.0)


def _local_fit(problem: _Problem, x: np.ndarray, lower, upper, max_evaluations: int):
    """Trust-region least-squares fits from x with the exact Jacobian, through the
    smoothing continuation :data:`SMOOTHING` (each level starts from the last's fit)."""
    solution = None
    for level in SMOOTHING:
        problem.smoothed(level)
        scale = np.where(x != 0, np.abs(x), 1e-2)
        solution = least_squares(
            lambda v: problem.evaluate(v)[0],
            np.clip(x, lower, upper),
            jac=lambda v: problem.evaluate(v)[1],
            bounds=(lower, upper),
            x_scale=scale,
            method="trf",
            max_nfev=max_evaluations,
            xtol=1e-12 if level == 0 else 1e-6,
            ftol=1e-12 if level == 0 else 1e-6,
            gtol=1e-12 if level == 0 else 1e-6,
        )
        x = solution.x
    return solution


def _sign_bound(mech, parameter: str) -> float:
    """The lower bound of a fitted parameter without a box: 0 for a positive parameter
    with a physical unit (a mass, a modulus, a length keeps its sign), −∞ for a
    dimensionless one (a deviation may take either sign)."""
    unit = mech.units.parameter(parameter)
    return 0.0 if unit and float(mech.parameters[parameter]) > 0 else -np.inf


def identify(
    mech,
    input: str,
    output: str,
    fit: list[str],
    measurements: list[Measurement],
    per_mode_damping: bool = False,
    bounds: dict[str, tuple[float, float]] | None = None,
    starts: int = 0,
    local_fits: int = 3,
    seed: int = 0,
    max_evaluations: int = 100,
) -> Identification:
    """Fit the file parameters ``fit`` and modal damping to ``measurements`` of the
    channel ``input`` → ``output`` (module docstring), from ``mech``'s values and its
    file's damping ratio.

    Each local fit runs the smoothing continuation (module docstring), whose basins
    are a few percent of each frequency wide.  With ``bounds`` [SI] for every fitted
    parameter and ``starts`` > 0, the smoothed misfit is first screened at that many
    Sobol points of the box (the file's values among them) and the ``local_fits``
    best are fitted; the lowest final misfit wins.

    Without a box, a positive parameter with a physical unit stays positive
    (:func:`_sign_bound`).

    Raises
    ------
    ModelError
        For a parameter that is not in the file, too few data for the unknowns,
        or repeated modes at a measurement's operating point.
    """
    for p in fit:
        if p not in mech.parameters:
            raise ModelError(
                f"no parameter `{p}` to fit (parameters: {', '.join(mech.parameters)})", file=mech.data.file
            )
    problem = _Problem(mech, input, output, fit, measurements, per_mode_damping)
    n, k = problem.unknowns(), len(fit)
    N = 2 * sum(meas.frequency_hz.size for meas in measurements)
    if N <= n:
        raise ModelError(f"{N} real equations cannot determine {n} unknowns", file=mech.data.file)
    box = [tuple(bounds[p]) for p in fit] if bounds and all(p in bounds for p in fit) else None
    zeta0 = float(mech.data.damping.get("ratio", 1e-3))
    x0 = np.array([float(mech.parameters[p]) for p in fit] + [zeta0] * (n - k))
    lower = np.array([b[0] for b in box] if box else [_sign_bound(mech, p) for p in fit])
    upper = np.array([b[1] for b in box] if box else [np.inf] * k)
    lower, upper = np.concatenate([lower, np.zeros(n - k)]), np.concatenate([upper, np.ones(n - k)])
    fits = [
        _local_fit(problem, x, lower, upper, max_evaluations)
        for x in _starts(problem, x0, box, starts, seed)[:local_fits]
    ]
    best = min(fits, key=lambda f: f.cost)
    return _identification(problem, best, x0, fit, mech.dof, per_mode_damping, len(fits))


def _identification(
    problem: _Problem, solution, x0, fit, dof: int, per_mode: bool, fits: int
) -> Identification:
    """The :class:`Identification` of the best local fit."""
    e, J, fitted = problem.evaluate(solution.x)
    names = list(fit) + ([f"zeta{i + 1}" for i in range(dof)] if per_mode else ["zeta"])
    std, corr, rank, condition, sv, in_null, in_weak = _statistics(J, e, names)
    determined = _determined(names, solution.x, std, in_null, in_weak)
    k, n = len(fit), len(names)
    notes = [] if rank == n else [f"the data determine {rank} of the {n} unknowns (rank-deficient Jacobian)"]
    if fits > 1:
        notes.append(f"best of {fits} local fits from screened starts")
    if problem.rejected:
        notes.append(f"{len(problem.rejected)} trial points the model refused (last: {problem.rejected[-1]})")
    return Identification(
        parameters=dict(zip(fit, map(float, solution.x[:k]))),
        start=dict(zip(fit, map(float, x0[:k]))),
        std=dict(zip(fit, map(float, std[:k]))),
        damping=[float(z) for z in solution.x[k:]],
        damping_std=[float(s) for s in std[k:]],
        names=names,
        correlation=corr,
        residual_rms=float(np.sqrt(np.mean(e**2) * 2)),
        rank=rank,
        condition=condition,
        singular_values=sv,
        determined=determined,
        fitted=fitted,
        measurements=list(problem.measurements),
        converged=bool(solution.success),
        message=str(solution.message),
        evaluations=problem.evaluations,
        notes=notes,
    )
