"""Gradient-based design: file parameters chosen within bounds to minimize or
maximize one quantity subject to bounds on others, every gradient exact
(:mod:`flexnet.analysis.sensitivity`, :mod:`flexnet.model.derivatives`).

Quantities (units SI):

- ``added-mass`` [kg]: Σ over stages of m(p) − m(p₀), p₀ the file's values;
- ``frequency:N`` [Hz]: the N-th natural frequency at the file's operating point;
- ``band:MS`` [Hz]: the Freudenberg–Looze band a sensitivity peak MS allows the
  channel (:func:`flexnet.analysis.limits.max_band_hz`; none without
  right-half-plane zeros: the constraint is then met);
- ``stress`` [Pa]: the largest element stress at the operating point;
- ``p-cnmp`` [-]: the probability of CNMP zeros of each channel at each point of
  a workspace grid under independent normal stage-mass deviations of relative σ,
  estimated on fixed samples (common random numbers) with the indicator smoothed
  (below).

**P(CNMP) and its gradient.**  The stage masses are the random variables,
μ ~ N(m(x), (σ m(x))²) independently per stage.  With indicators Iₛ of CNMP
zeros computed once at samples μₛ = m_ref(1 + εₛ) drawn around a reference
design, the importance-sampling estimate

    P̂(x) = (1/N) Σₛ Iₛ wₛ(x),   wₛ = p(μₛ; m(x)) / p(μₛ; m_ref),

is unbiased for P at any x, smooth in x (the indicators stay fixed), and its
gradient is exact: ∂ ln p/∂mⱼ = −1/mⱼ + (μⱼ − mⱼ)/(σ²mⱼ²) + (μⱼ − mⱼ)²/(σ²mⱼ³),
times dm/dx.  The bound is put on its upper confidence limit
P̂ + z√v̂ + z²/N, v̂ = (mean(Iw²) − P̂²)/N (z = 1.96, as the Wilson intervals of
the tolerance studies), so that a design that settles on the bound for one set
of samples does not overshoot it on the next.  (Differentiating the indicator itself would need the zeros'
derivatives through a collision; a margin built from the nearest pair of real
zeros fails on the symmetric XY stage, whose channels keep near-coincident real
zeros that never leave the axis.)  Each step of the sample-average
approximation minimizes within a trust region around m_ref,
‖(m − m_ref)/(σ m_ref)‖ ≤ :data:`TRUST`, where the weights stay well spread,
then resamples at the new design; the steps stop when a design stays put.
Near the bound they dither by the samples' noise; :func:`fixed_sample_optimum`
keeps one set of samples instead and solves that one problem to its
first-order point (:func:`first_order_residual` measures how near).

The optimizer is SLSQP (:func:`scipy.optimize.minimize`) from the file's values
and from ``starts`` Sobol points of the box (with P(CNMP) bounded: the
:data:`LOCAL_RUNS` of them, the file's values among them, whose worst P(CNMP)
is lowest); the best feasible result wins.  A
result is then checked by plain Monte Carlo on fresh samples (:func:`check_cnmp`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import product

import numpy as np
from scipy.optimize import minimize

from flexnet.analysis.modal import modes
from flexnet.analysis.sensitivity import channel_sensitivity, modal_derivative
from flexnet.errors import ModelError
from flexnet.model.derivatives import equilibrium_tangent, model_derivative, parameter_step
from flexnet.studies.identify import sobol_points
from flexnet.studies.monte_carlo import wilson_interval
from flexnet.studies.sweep import (
    analyze_stage_masses,
    mass_only_parameters,
    stage_masses,
)
from flexnet.studies.sweep.batched import _group

__all__ = [
    "Quantity",
    "Goal",
    "Design",
    "optimize",
    "fixed_sample_optimum",
    "settle_round",
    "settle",
    "settle_seed",
    "SettleRound",
    "first_order_residual",
    "monte_carlo_check",
    "check_cnmp",
    "stage_mass_slope",
    "quantity",
    "TRUST",
    "Z_UPPER",
    "MAX_STEPS",
]

#: Radius of the trust region of each sample-average step, in units of σ of the
#: stage masses: ‖(m − m_ref)/(σ m_ref)‖ ≤ TRUST keeps the importance weights'
#: effective sample size near e^(−TRUST²) ≈ 37 % of the samples or more.
TRUST = 1.0
#: z of the upper confidence bound that ``p-cnmp`` constrains (95 %, two-sided,
#: as the Wilson intervals of the tolerance studies).
Z_UPPER = 1.959963984540054
#: Sample-average steps at most (each resamples at the last design).
MAX_STEPS = 40
#: A step whose stage masses move by less than this many σ (norm) has settled: the
#: resampled estimate moves the design by about its own sampling noise.
SETTLE = 0.05
#: A constraint counts as active within this of its bound (its units: P(CNMP) [-],
#: 10⁻⁶ = 10⁻⁴ %; SLSQP keeps an active constraint far tighter, and a margin this
#: small has a negligible multiplier), a variable within BOUND_ACTIVE of a bound.
ACTIVE, BOUND_ACTIVE = 1e-6, 1e-9
#: The trust region counts as binding on a design within this fraction of TRUST² of
#: its edge (SLSQP's own tolerance on a constraint it keeps is far tighter).
TRUST_ACTIVE = 1e-6
#: Rounds of fixed-sample problems :func:`settle` runs at most.
SETTLE_ROUNDS = 5
#: Runs made from the screened starts where P(CNMP) is bounded (the best by
#: their worst P(CNMP); each run is a sequence of sample-average steps).
LOCAL_RUNS = 3


@dataclass
class Quantity:
    """A quantity of the design: ``evaluate(x)`` → (values, gradient) with values an
    array (one or more entries: workspace points × channels) and the gradient
    (entries × variables), x the design variables [SI]."""

    name: str
    unit: str
    evaluate: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class Goal:
    """A constraint ``quantity <= bound`` or ``>=`` (sense ``"<="`` or ``">="``)."""

    quantity: str
    sense: str
    bound: float


class _Designs:
    """The mechanism at design points x, rebuilt once per x (cached)."""

    def __init__(self, mech, variables: list[str]):
        self.base, self.variables = mech, list(variables)
        self._cache: tuple[np.ndarray, object] | None = None

    def at(self, x: np.ndarray):
        if self._cache is None or not np.array_equal(self._cache[0], x):
            values = dict(zip(self.variables, map(float, x)))
            self._cache = (x.copy(), self.base.with_parameters(**values))
        return self._cache[1]


def stage_mass_slope(mech, names: list[str], x: np.ndarray) -> np.ndarray:
    """dm/dx [kg per unit of each variable] of ``mech``'s stage masses (stages ×
    variables) at the values x of ``names``, by central differences: exact where
    the stage masses are affine in them, as mass expressions in flexnet's files are."""
    grad = np.zeros((len(mech.stages), x.size))
    for i in range(x.size):
        h = parameter_step(float(x[i]))
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        grad[:, i] = (
            stage_masses(mech, dict(zip(names, up)))[0] - stage_masses(mech, dict(zip(names, down)))[0]
        ) / (2 * h)
    return grad


def _added_mass(designs: _Designs) -> Quantity:
    base = float(stage_masses(designs.base).sum())

    def evaluate(x):
        total = float(stage_masses(designs.base, dict(zip(designs.variables, x))).sum())
        return np.array([total - base]), stage_mass_slope(designs.base, designs.variables, x).sum(axis=0)[
            None, :
        ]

    return Quantity("added-mass", "kg", evaluate)


def _frequency(designs: _Designs, mode: int) -> Quantity:
    def evaluate(x):
        mech = designs.at(x)
        model = mech.linearize()
        m = modes(model)
        if not 1 <= mode <= m.omega.size:
            raise ModelError(f"frequency:{mode}: the model has {m.omega.size} modes", file=mech.data.file)
        grad = []
        for p in designs.variables:
            dlam = modal_derivative(m, model_derivative(mech, p, model)).eigenvalues[mode - 1]
            grad.append(dlam / (4 * np.pi * m.omega[mode - 1]))
        return np.array([m.frequencies_hz[mode - 1]]), np.array([grad])

    return Quantity(f"frequency:{mode}", "Hz", evaluate)


def _band(designs: _Designs, channel: tuple[str, str], peak: float) -> Quantity:
    """The band; where no right-half-plane zero limits it, a large value (1e9 Hz)
    with zero gradient: a lower bound on it is then met."""

    def evaluate(x):
        s = channel_sensitivity(designs.at(x), *channel, designs.variables, peak=peak)
        if s.band_hz is None:
            return np.array([1e9]), np.zeros((1, x.size))
        return np.array([s.band_hz]), s.d_band_hz[None, :]

    return Quantity(f"band:{peak:g}", "Hz", evaluate)


def _stress(designs: _Designs) -> Quantity:
    def largest(mech, op) -> np.ndarray:
        stresses = mech.assembly.element_stresses(op.q, op.multipliers)
        finite = [v for v in stresses.values() if np.isfinite(v)]
        if not finite:
            raise ModelError("stress: no element of this file reports its stress", file=mech.data.file)
        return np.array([max(finite)])

    def evaluate(x):
        mech = designs.at(x)
        value = largest(mech, mech.operating_point())
        grad = [equilibrium_tangent(mech, p).derivative(largest)[0] for p in designs.variables]
        return value, np.array([grad])

    return Quantity("stress", "Pa", evaluate)


# ------------------------------------------------------------- P(CNMP)
class CnmpProbability:
    """P(CNMP) at every workspace point × channel by importance sampling around a
    reference design (module docstring): indicators of CNMP zeros at fixed samples
    μₛ = m_ref(1 + εₛ), reweighted to the stage masses m(x) of a design x."""

    def __init__(self, designs: _Designs, channels, workspace: dict, sigma: float, samples: int, seed: int):
        masses = mass_only_parameters(designs.base)
        wrong = [p for p in designs.variables if p not in masses]
        if wrong:
            raise ModelError(
                f"p-cnmp: design variable `{wrong[0]}` is not a mass-only parameter (P(CNMP) under mass "
                f"tolerances is estimated with the stage masses as the random variables)",
                file=designs.base.data.file,
            )
        if not sigma > 0:
            raise ModelError(
                f"p-cnmp needs a positive mass sigma, got {sigma:g}", file=designs.base.data.file
            )
        self.designs, self.channels, self.sigma = designs, list(channels), float(sigma)
        names = list(workspace)
        self.points = [
            dict(zip(names, v)) for v in product(*(np.asarray(workspace[n], float) for n in names))
        ]
        self.cases = []
        for point in self.points:
            at = designs.base.with_parameters(**point)
            self.cases += [(at, ch, _group(at, *ch)) for ch in self.channels]
        self.epsilon = sigma * np.random.default_rng(seed).standard_normal(
            (samples, len(designs.base.stages))
        )
        self.reference: np.ndarray | None = None

    @classmethod
    def of(cls, mech, variables: list[str], channels, workspace: dict, sigma: float, samples: int, seed: int):
        """The estimator for designs of ``mech`` over the mass-only parameters
        ``variables`` (the others as in the constructor)."""
        return cls(_Designs(mech, variables), channels, workspace, sigma, samples, seed)

    def masses_and_gradient(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Stage masses m(x) [kg] and dm/dx (stages × variables) by the affine model
        m_ref + G (x − x_ref) of the last :meth:`resample` (exact where stage masses
        are affine in the mass-only parameters, as in flexnet's files; to first order
        otherwise, and the design's own resample then evaluates it exactly)."""
        return self.reference + self.slope @ (x - self.x_ref), self.slope

    def resample(self, x: np.ndarray) -> None:
        """Indicators of CNMP zeros (cases × samples) at the samples around m(x)."""
        self.x_ref = np.asarray(x, float).copy()
        self.reference = stage_masses(self.designs.base, dict(zip(self.designs.variables, self.x_ref)))[0]
        self.slope = stage_mass_slope(self.designs.base, self.designs.variables, self.x_ref)
        self.mu = self.reference[None, :] * (1.0 + self.epsilon)
        self.indicators = np.array(
            [analyze_stage_masses(at, *ch, self.mu, group=group)["cnmp"] > 0 for at, ch, group in self.cases],
            float,
        )

    def _log_weights(self, m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """ln wₛ = ln p(μₛ; m) − ln p(μₛ; m_ref) for μ ~ N(m, (σm)²) per stage, and its
        derivative with respect to m (samples × stages)."""

        def log_p(mm):
            return (
                -np.log(mm)[None, :] - (self.mu - mm[None, :]) ** 2 / (2 * self.sigma**2 * mm[None, :] ** 2)
            ).sum(axis=1)

        d = self.mu - m[None, :]
        dlog = (
            -1.0 / m[None, :]
            + d / (self.sigma**2 * m[None, :] ** 2)
            + d**2 / (self.sigma**2 * m[None, :] ** 3)
        )
        return log_p(m) - log_p(self.reference), dlog

    def estimate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """P̂ and its variance v̂ = (mean(I w²) − P̂²)/N per entry, with their gradients."""
        m, dm_dx = self.masses_and_gradient(x)
        log_w, dlog = self._log_weights(m)
        w = np.exp(log_w)
        n = w.size
        P = self.indicators @ w / n
        dP = (self.indicators * w[None, :]) @ dlog @ dm_dx / n
        second = self.indicators @ w**2 / n
        d_second = (self.indicators * (2 * w**2)[None, :]) @ dlog @ dm_dx / n
        v = np.maximum(second - P**2, 0.0) / n
        dv = (d_second - 2 * P[:, None] * dP) / n
        return P, dP, v, dv

    def evaluate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The upper confidence bound P̂ + z √v̂ + z²/N (z = :data:`Z_UPPER`; the last term
        is the bound of a zero count, as in Wilson's interval) and its gradient: a
        design that meets its bound on one sample set meets it on the next (the plain
        estimate alone would settle on the bound and overshoot it on fresh samples)."""
        P, dP, v, dv = self.estimate(x)
        sd = np.sqrt(v)
        d_sd = np.where(sd[:, None] > 0, dv / (2 * np.where(sd > 0, sd, 1.0)[:, None]), 0.0)
        n = self.epsilon.shape[0]
        return P + Z_UPPER * sd + Z_UPPER**2 / n, dP + Z_UPPER * d_sd

    def trust(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """TRUST² − ‖(m(x) − m_ref)/(σ m_ref)‖² (≥ 0 inside the trust region) and its gradient."""
        m, dm_dx = self.masses_and_gradient(x)
        r = (m - self.reference) / (self.sigma * self.reference)
        return np.array([TRUST**2 - r @ r]), (-2 * (r / (self.sigma * self.reference)) @ dm_dx)[None, :]

    def effective_samples(self, x: np.ndarray) -> float:
        """(Σw)²/Σw²: how many of the samples the reweighted estimate is worth."""
        w = np.exp(self._log_weights(self.masses_and_gradient(x)[0])[0])
        return float(w.sum() ** 2 / (w**2).sum())

    def quantity(self) -> Quantity:
        return Quantity("p-cnmp", "-", self.evaluate)


def check_cnmp(mech, channels, workspace: dict, sigma: float, samples: int, seed: int) -> np.ndarray:
    """The plain Monte Carlo fraction of samples with CNMP zeros (no smoothing) at every
    workspace point (grid order, first parameter slowest) × channel, on samples of
    relative stage-mass σ drawn with ``seed``."""
    names = list(workspace)
    deviations = sigma * np.random.default_rng(seed).standard_normal((samples, len(mech.stages)))
    nominal = stage_masses(mech)[0]
    out = []
    for values in product(*(np.asarray(workspace[n], float) for n in names)):
        at = mech.with_parameters(**dict(zip(names, values)))
        for ch in channels:
            counts = analyze_stage_masses(at, *ch, nominal[None, :] * (1.0 + deviations))["cnmp"]
            out.append(float(np.mean(counts > 0)))
    return np.array(out).reshape(*(len(workspace[n]) for n in names), len(channels))


# ------------------------------------------------------------- the optimizer
#: Objectives and the direction each is optimized in.
OBJECTIVES = {"added-mass": "min", "frequency": "max", "band": "max", "stress": "min"}


def quantity(name: str, designs: _Designs, channel: tuple[str, str] | None = None) -> Quantity:
    """The :class:`Quantity` named ``added-mass``, ``frequency:N``, ``band:MS`` (of
    ``channel``) or ``stress`` (``p-cnmp`` is built by :class:`CnmpProbability`)."""
    kind, _, arg = name.partition(":")
    if kind == "added-mass" and not arg:
        return _added_mass(designs)
    if kind == "stress" and not arg:
        return _stress(designs)
    try:
        if kind == "frequency":
            return _frequency(designs, int(arg))
        if kind == "band":
            if channel is None:
                raise ModelError("band: needs a channel (--channel IN:OUT)")
            return _band(designs, channel, float(arg))
    except ValueError:
        pass
    raise ModelError(
        f"unknown quantity `{name}` (added-mass, frequency:N, band:MS, stress, p-cnmp)",
        file=designs.base.data.file,
    )


@dataclass
class Design:
    """An optimized design.

    Attributes
    ----------
    variables, start
        The design variables' values and where the winning run started [SI].
    objective, objective_value, sense
        The objective, its value at the design and ``min`` or ``max``.
    constraints
        Per goal: its quantity, sense, bound, the values at the design (one per
        workspace point × channel for ``p-cnmp``) and whether it is met.
    feasible, message, steps, starts
        Whether every goal is met, the optimizer's message, sample-average steps of
        the winning run, runs made.
    effective_samples
        Of the importance weights at the design (``p-cnmp`` only).
    check
        ``p-cnmp`` only: the plain Monte Carlo at the design on fresh samples
        (:func:`check_cnmp`): ``samples``, ``seed``, ``probability`` (workspace grid ×
        channels), ``worst``, its 95 % Wilson ``worst_upper`` bound and ``worst_at``.
    notes
    first_order
        :func:`fixed_sample_optimum` only: the first-order residual of its problem at
        the design (:func:`first_order_residual`), 0 at a KKT point.
    """

    variables: dict[str, float]
    start: dict[str, float]
    objective: str
    objective_value: float
    sense: str
    constraints: list[dict]
    feasible: bool
    message: str
    steps: int
    starts: int
    effective_samples: float | None = None
    check: dict | None = None
    notes: list[str] = field(default_factory=list)
    first_order: float | None = None


class _Cached:
    """A quantity's (values, gradient) kept for the last x (SLSQP asks for each twice)."""

    def __init__(self, q: Quantity):
        self.q, self._x, self._v = q, None, None

    def __call__(self, x: np.ndarray):
        if self._x is None or not np.array_equal(self._x, x):
            self._x, self._v = x.copy(), self.q.evaluate(x)
        return self._v


def _slsqp(objective: _Cached, sense: str, goals, cached: dict, x0, bounds, trust=None):
    sign = 1.0 if sense == "min" else -1.0
    cons = []
    for g in goals:
        q = cached[g.quantity]
        s = 1.0 if g.sense == ">=" else -1.0
        cons.append(
            {
                "type": "ineq",
                "fun": lambda x, q=q, s=s, b=g.bound: s * (q(x)[0] - b),
                "jac": lambda x, q=q, s=s: s * q(x)[1],
            }
        )
    if trust is not None:
        cons.append({"type": "ineq", "fun": lambda x: trust(x)[0], "jac": lambda x: trust(x)[1]})
    return minimize(
        lambda x: sign * objective(x)[0][0],
        x0,
        jac=lambda x: sign * objective(x)[1][0],
        bounds=bounds,
        constraints=cons,
        method="SLSQP",
        options={"maxiter": 200, "ftol": 1e-10},
    )


def _worst_case(cnmp: CnmpProbability, x0, bounds):
    """min t over [x, t] subject to t ≥ every P(CNMP) entry, within the trust region:
    the step of a run whose design does not yet meet its P(CNMP) bound."""
    n = len(x0)
    q = _Cached(cnmp.quantity())
    P0 = q(np.asarray(x0, float))[0]
    cons = [
        {
            "type": "ineq",
            "fun": lambda z: z[n] - q(z[:n])[0],
            "jac": lambda z: np.column_stack([-q(z[:n])[1], np.ones(len(P0))]),
        },
        {
            "type": "ineq",
            "fun": lambda z: cnmp.trust(z[:n])[0],
            "jac": lambda z: np.column_stack([cnmp.trust(z[:n])[1], [0.0]]),
        },
    ]
    start = np.append(np.asarray(x0, float), P0.max())
    jac = np.append(np.zeros(n), 1.0)
    result = minimize(
        lambda z: z[n], start, jac=lambda z: jac, bounds=[*bounds, (0.0, 1.0)], constraints=cons,
        method="SLSQP", options={"maxiter": 200, "ftol": 1e-10},
    )  # fmt: skip
    result.x = result.x[:n]
    return result


def _run(objective, sense, goals, cached, x0, bounds, cnmp: CnmpProbability | None):
    """One run from x0: SLSQP, through sample-average steps where P(CNMP) is bounded.
    A step whose design violates the bound minimizes the worst P(CNMP) instead (the
    way into the feasible set); the run ends when a feasible design stays put, and
    returns the best design that met the bound on its own samples (near the bound
    the resampled estimate makes the steps dither by its sampling noise)."""
    if cnmp is None:
        return _slsqp(objective, sense, goals, cached, x0, bounds), 1
    bound = min(g.bound for g in goals if g.quantity == "p-cnmp" and g.sense == "<=")
    sign = 1.0 if sense == "min" else -1.0
    x, result, steps, best = np.asarray(x0, float), None, 0, None
    while steps < MAX_STEPS:
        steps += 1
        cnmp.resample(x)
        cached["p-cnmp"] = _Cached(cnmp.quantity())
        feasible = cached["p-cnmp"](x)[0].max() <= bound
        if feasible and (best is None or sign * objective(x)[0][0] < sign * objective(best)[0][0]):
            best = x.copy()
        result = (
            _slsqp(objective, sense, goals, cached, x, bounds, cnmp.trust)
            if feasible
            else _worst_case(cnmp, x, bounds)
        )
        moved = TRUST**2 - cnmp.trust(result.x)[0][0]  # ‖(m − m_ref)/(σ m_ref)‖² of the step
        x = result.x
        if moved <= SETTLE**2 and feasible:
            break
    if best is not None and steps == MAX_STEPS:
        result.x = best
    cnmp.resample(result.x)  # the design's own samples: its P(CNMP) is then a plain Monte Carlo estimate
    cached["p-cnmp"] = _Cached(cnmp.quantity())
    return result, steps


def optimize(
    mech,
    variables: dict[str, tuple[float, float]],
    objective: str,
    goals: list[Goal],
    channels: list[tuple[str, str]] | None = None,
    workspace: dict | None = None,
    mass_sigma: float = 0.0,
    samples: int = 500,
    seed: int = 0,
    starts: int = 0,
    check_samples: int = 0,
) -> Design:
    """Optimize ``objective`` over ``variables`` (name → (low, high) [SI]) subject to
    ``goals`` (module docstring).  ``channels``, ``workspace`` (parameter → grid
    values), ``mass_sigma`` and ``samples`` define ``p-cnmp``; ``band`` takes the
    first channel.

    Raises
    ------
    ModelError
        For an unknown quantity or parameter, or a ``p-cnmp`` goal without mass-only
        variables, channels or σ.
    """
    names, obj, sense, cached, cnmp, bounds, x0 = _problem(
        mech, variables, objective, goals, channels, workspace, mass_sigma, samples, seed
    )
    candidates = [x0] + list(sobol_points(bounds, starts, seed))
    if cnmp is not None and starts:
        candidates = _screened(cnmp, candidates)[:LOCAL_RUNS]
    runs = []
    for start in candidates:
        result, steps = _run(obj, sense, goals, cached, start, bounds, cnmp)
        runs.append(_design(names, start, objective, sense, obj, goals, cached, result, steps, cnmp))
    best = min(
        runs, key=lambda d: (not d.feasible, d.objective_value if d.sense == "min" else -d.objective_value)
    )
    best.starts = len(runs)
    if best.steps >= MAX_STEPS:
        best.notes.append(
            f"the run stopped at the step limit ({MAX_STEPS}) before its design settled; the design is the "
            "best of its steps that met the bound on its own samples, if any did"
        )
    if cnmp is not None and check_samples:
        best.check = monte_carlo_check(
            mech, best.variables, channels, workspace or {}, mass_sigma, check_samples, seed + 1
        )
    return best


def _problem(mech, variables: dict, objective: str, goals, channels, workspace, mass_sigma, samples, seed):
    """What :func:`optimize` solves: the variables' names, the objective (cached) and
    its sense, the goals' quantities (cached; ``p-cnmp``'s estimator apart, or None),
    the variables' bounds and the file's values clipped to them."""
    names = list(variables)
    designs = _Designs(mech, names)
    kind = objective.partition(":")[0]
    if kind not in OBJECTIVES:
        raise ModelError(
            f"unknown objective `{objective}` ({', '.join(OBJECTIVES)}, with :N or :MS)", file=mech.data.file
        )
    channel = channels[0] if channels else None
    cached = {
        g.quantity: _Cached(quantity(g.quantity, designs, channel)) for g in goals if g.quantity != "p-cnmp"
    }
    cnmp = None
    if any(g.quantity == "p-cnmp" for g in goals):
        if not channels:
            raise ModelError("p-cnmp needs channels (--channel IN:OUT)", file=mech.data.file)
        cnmp = CnmpProbability(designs, channels, workspace or {}, mass_sigma, samples, seed)
    obj = _Cached(quantity(objective, designs, channel))
    bounds = [variables[n] for n in names]
    x0 = np.clip([float(mech.parameters[n]) for n in names], *np.array(bounds).T)
    return names, obj, OBJECTIVES[kind], cached, cnmp, bounds, x0


def fixed_sample_optimum(
    mech,
    variables: dict[str, tuple[float, float]],
    objective: str,
    goals: list[Goal],
    channels: list[tuple[str, str]],
    workspace: dict,
    mass_sigma: float,
    samples: int,
    seed: int,
    check_samples: int = 0,
) -> Design:
    """The optimum of one sample-average problem: ``samples`` drawn once (``seed``)
    around ``mech``'s values of ``variables`` and kept, and SLSQP on that one smooth
    problem to its convergence, within the trust region (arguments as
    :func:`optimize`, which re-centres the samples at each step and so dithers by
    their noise near the bound).  Its ``constraints`` are those of its own samples;
    a note says where the trust region binds (the design then is not a first-order
    point of the problem without it).  Independent sample sets give independent
    optima: their spread is how well ``samples`` samples determine the optimum."""
    names, obj, sense, cached, cnmp, bounds, x0 = _problem(
        mech, variables, objective, goals, channels, workspace, mass_sigma, samples, seed
    )
    if cnmp is None:
        raise ModelError("fixed_sample_optimum needs a p-cnmp goal", file=mech.data.file)
    cnmp.resample(x0)
    cached["p-cnmp"] = _Cached(cnmp.quantity())
    result = _slsqp(obj, sense, goals, cached, x0, bounds, cnmp.trust)
    design = _design(names, x0, objective, sense, obj, goals, cached, result, 1, cnmp)
    x, trust = result.x, cnmp.trust(result.x)
    rows = []
    for g in goals:
        values, gradients = cached[g.quantity](x)
        rows.append((1.0 if g.sense == "<=" else -1.0) * gradients[np.abs(values - g.bound) <= ACTIVE])
    if trust[0][0] <= TRUST_ACTIVE * TRUST**2:
        design.notes.append(
            "the trust region binds: the design is the best within it, not the problem's optimum"
        )
        rows.append(-trust[1])
    gradient = (1.0 if sense == "min" else -1.0) * obj(x)[1][0]
    design.first_order = first_order_residual(gradient, np.vstack(rows), x, bounds)
    if check_samples:
        design.check = monte_carlo_check(
            mech, design.variables, channels, workspace, mass_sigma, check_samples, seed + 1
        )
    return design


@dataclass
class SettleRound:
    """One round of :func:`settle_round`: the pattern it started from, its
    fixed-sample optima (one :class:`Design` per sample set), their mean pattern,
    that mean's plain Monte Carlo check (:func:`monte_carlo_check`) and whether the
    mean was kept (the check's 95 % upper bound within every ``p-cnmp`` bound)."""

    start: dict[str, float]
    optima: list[Design]
    mean: dict[str, float]
    objective_value: float
    check: dict
    kept: bool


def settle_round(
    mech, variables: dict[str, tuple[float, float]], objective: str, goals: list[Goal], channels,
    workspace: dict, mass_sigma: float, samples: int, seed: int, sets: int, check_samples: int,
    base=None,
) -> SettleRound:  # fmt: skip
    """:func:`fixed_sample_optimum` from ``mech``'s values of ``variables`` on ``sets``
    independent sample sets (seeds ``seed``, ``seed`` + 2, …) and the mean of their
    optima, checked by a plain Monte Carlo of ``check_samples`` fresh samples (seed
    ``seed`` - 1).  The mean of several sample sets' optima has less of any one set's
    noise than each of them (whose checks scatter about the bound by it).  The mean's
    objective is evaluated on ``base`` (default ``mech``): added mass counts from its
    values."""
    problem = (variables, objective, goals, channels, workspace, mass_sigma, samples)
    optima = [fixed_sample_optimum(mech, *problem, seed + 2 * k, check_samples) for k in range(sets)]
    mean = {n: float(np.mean([d.variables[n] for d in optima])) for n in variables}
    check = monte_carlo_check(mech, mean, channels, workspace, mass_sigma, check_samples, seed - 1)
    bound = min(g.bound for g in goals if g.quantity == "p-cnmp" and g.sense == "<=")
    start = {n: float(mech.parameters[n]) for n in variables}
    designs = _Designs(mech if base is None else base, list(variables))
    channel = channels[0] if channels else None
    value = float(quantity(objective, designs, channel).evaluate(np.array(list(mean.values())))[0][0])
    return SettleRound(start, optima, mean, value, check, check["worst_upper"] <= bound)


def settle(
    mech, variables: dict[str, tuple[float, float]], objective: str, goals: list[Goal], channels,
    workspace: dict, mass_sigma: float, samples: int, seed: int, sets: int, check_samples: int,
    rounds: int = SETTLE_ROUNDS, base=None,
) -> tuple[SettleRound | None, list[SettleRound]]:  # fmt: skip
    """Rounds of :func:`settle_round` from ``mech``'s values of ``variables`` (round
    r's seeds from :func:`settle_seed`), each from the last kept mean, until a
    round's mean is not kept or ``rounds`` have run: the kept round whose mean has
    the best objective (None where none was kept) and the rounds.  Objectives are
    evaluated on ``base`` (default ``mech``)."""
    done: list[SettleRound] = []
    current = {n: float(mech.parameters[n]) for n in variables}
    problem = (variables, objective, goals, channels, workspace, mass_sigma, samples)
    for r in range(rounds):
        at = mech.with_parameters(**current)
        base_r = mech if base is None else base
        done.append(settle_round(at, *problem, settle_seed(seed, r, sets), sets, check_samples, base=base_r))
        if not done[-1].kept:
            break
        current = done[-1].mean
    kept = [r for r in done if r.kept]
    sign = 1.0 if OBJECTIVES[objective.partition(":")[0]] == "min" else -1.0
    return min(kept, key=lambda r: sign * r.objective_value, default=None), done


def settle_seed(seed: int, round_index: int, sets: int) -> int:
    """The first seed of round ``round_index`` of :func:`settle`: ``seed`` + 100 +
    round·max(20, 2 ``sets`` + 2), so that no two rounds share one (a round uses
    its seed - 1 and the ``sets`` pairs from it)."""
    return seed + 100 + round_index * max(20, 2 * sets + 2)


def first_order_residual(gradient: np.ndarray, active: np.ndarray, x: np.ndarray, bounds) -> float:
    """How far x is from a first-order (KKT) point of minimizing f subject to
    c(x) ≤ 0 and the bounds: ‖∇f + Σ λᵢ∇cᵢ + Σ μⱼ(±eⱼ)‖/‖∇f‖ for the best λ, μ ≥ 0
    (non-negative least squares) over the rows ∇cᵢ of the ``active`` constraints
    (rows × variables) and the variables at their lower (−eⱼ) or upper (+eⱼ) bound:
    0 at a KKT point; where it is large, a direction that lowers f keeps the active
    constraints to first order."""
    from scipy.optimize import nnls

    at_bound = [
        sign * np.eye(len(x))[j]
        for j, (low, high) in enumerate(bounds)
        for sign, on in ((-1.0, x[j] <= low + BOUND_ACTIVE), (1.0, x[j] >= high - BOUND_ACTIVE))
        if on
    ]
    cone = np.vstack([np.asarray(active, float).reshape(-1, len(x)), *at_bound]).T
    norm = float(np.linalg.norm(gradient))
    if cone.shape[1] == 0 or norm == 0:
        return 1.0 if norm else 0.0
    return float(nnls(cone, -gradient)[1] / norm)


def monte_carlo_check(
    mech, variables: dict, channels, workspace: dict, sigma: float, samples: int, seed: int
) -> dict:
    """The independent plain Monte Carlo of a design, ``variables`` of ``mech``
    (:attr:`Design.check`; :func:`check_cnmp` on fresh samples, the worst point with
    its 95 % Wilson upper bound)."""
    P = check_cnmp(mech.with_parameters(**variables), channels, workspace, sigma, samples, seed)
    k = int(np.argmax(P))
    at = np.unravel_index(k, P.shape)
    upper = float(wilson_interval(np.array([round(P.flat[k] * samples)]), samples)[1][0])
    where = {n: float(np.asarray(workspace[n])[i]) for n, i in zip(workspace, at[:-1])}
    return {
        "samples": samples,
        "seed": seed,
        "probability": P.tolist(),
        "worst": float(P.flat[k]),
        "worst_upper": upper,
        "worst_at": {**where, "channel": list(channels[at[-1]])},
    }


def _screened(cnmp: CnmpProbability, candidates: list) -> list:
    """The candidates ordered by the worst upper bound of P(CNMP) on their own samples
    (one resample each: the runs then start where the bound is nearest to met)."""
    worst = []
    for x in candidates:
        cnmp.resample(np.asarray(x, float))
        worst.append(float(cnmp.evaluate(np.asarray(x, float))[0].max()))
    return [candidates[k] for k in np.argsort(worst, kind="stable")]


def _design(names, start, objective, sense, obj, goals, cached, result, steps, cnmp) -> Design:
    x = result.x
    constraints, feasible = [], True
    for g in goals:
        values = cached[g.quantity](x)[0]
        met = bool(np.all(values <= g.bound + 1e-9) if g.sense == "<=" else np.all(values >= g.bound - 1e-9))
        feasible &= met
        constraints.append(
            {
                "quantity": g.quantity,
                "sense": g.sense,
                "bound": g.bound,
                "values": values.tolist(),
                "met": met,
            }
        )
    return Design(
        variables=dict(zip(names, map(float, x))),
        start=dict(zip(names, map(float, start))),
        objective=objective,
        objective_value=float(obj(x)[0][0]),
        sense=sense,
        constraints=constraints,
        feasible=feasible,
        message=str(result.message),
        steps=steps,
        starts=1,
        effective_samples=cnmp.effective_samples(x) if cnmp is not None else None,
    )
