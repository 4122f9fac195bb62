"""The inverse of the paper's Table 2: the smallest mass deviations that reproduce
observed phase drops at given operating points.

An observation is an operating point and the extra phase lost by the channel
there, 180° × (RNMP + CNMP zeros).  The unknowns are mass-only parameters δ
(dimensionless: each relative to its value, or the parameter itself where the
file's value is 0, as for the XY stage's fractional deviations dma…dmh).  The
drops are piecewise constant in δ, so the set of patterns that reproduce them
is a union of regions; the question is its point nearest to δ = 0.

Masses move no operating point, so each observation's K, Q and c are computed
once and every trial pattern is one more mass matrix in a batched evaluation
(:func:`flexnet.studies.sweep.analyze_stage_masses`).  The search:

1. along ``directions`` random rays δ = t·d (|d| = 1) the first radius t*(d) at
   which the observations are reproduced: a grid of :data:`RAY_STEPS` radii up
   to the largest deviation, then bisection to :data:`RADIUS_TOLERANCE`;
2. from the best rays, the local minima of t*(d) over the sphere by a batched
   (1 + λ) search (t* is piecewise smooth in d: no gradient is needed);
3. minima closer than :data:`SAME_PATTERN` (relative) are one pattern.

Every pattern returned is checked once more on its own (unbatched)
:func:`flexnet.analysis.zeros`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import ModelError
from flexnet.studies.sweep import analyze_stage_masses, mass_only_parameters, stage_masses

__all__ = [
    "Observation",
    "DropPattern",
    "PhaseDropFit",
    "explain_phase_drops",
    "RAY_STEPS",
    "RADIUS_TOLERANCE",
    "SAME_PATTERN",
]

#: Radii on each ray's first, coarse pass (a region thinner than max/RAY_STEPS
#: along a ray can be stepped over; the local search then finds it from a neighbour).
RAY_STEPS = 48
#: Directions tried per round of the local search, and the radii of their coarse pass.
CANDIDATES = 24
REFINE_STEPS = 8
#: Bisection stops when the bracket of t* is this narrow (absolute, in δ's units).
RADIUS_TOLERANCE = 1e-5
#: Two local minima are one pattern when they differ by less than this fraction
#: of the smaller norm: the local search ends within about 5 % of a minimum
#: (its norm within 1 %), and distinct minima of the XY stage differ by ~100 %.
SAME_PATTERN = 0.25


@dataclass(frozen=True)
class Observation:
    """An observed phase drop [deg] at an operating point (file parameter values)."""

    operating: dict
    drop_deg: float


@dataclass
class DropPattern:
    """Deviations reproducing the observations: ``deviations`` (by parameter,
    dimensionless, module docstring), their Euclidean ``norm`` and the drops
    [deg] they give at each observation (checked unbatched)."""

    deviations: dict[str, float]
    norm: float
    drops_deg: list[float]


@dataclass
class PhaseDropFit:
    """The result of :func:`explain_phase_drops`.

    Attributes
    ----------
    parameters, observations
        The unknowns and what they must reproduce.
    patterns
        Distinct local minima of the norm over the reproducing set, ascending; the
        first is the smallest found.
    rays, reproducing_rays
        Rays searched and how many of them meet a reproducing pattern within
        ``max_deviation``.
    max_deviation
        Largest |δ| searched.
    notes
        Remarks (nothing found, the nominal already reproduces).
    """

    parameters: list[str]
    observations: list[Observation]
    patterns: list[DropPattern]
    rays: int
    reproducing_rays: int
    max_deviation: float
    notes: list[str] = field(default_factory=list)

    @property
    def best(self) -> DropPattern | None:
        return self.patterns[0] if self.patterns else None


class _Predicate:
    """Whether batches of patterns δ reproduce every observation."""

    def __init__(self, mech, input, output, parameters, observations):
        self.input, self.output, self.parameters = input, output, list(parameters)
        self.nominal = np.array([float(mech.parameters[p]) for p in parameters])
        self.scale = np.where(self.nominal != 0, np.abs(self.nominal), 1.0)
        self.cases = [(mech.with_parameters(**obs.operating), obs.drop_deg) for obs in observations]
        self.evaluations = 0

    def values(self, delta: np.ndarray) -> dict[str, np.ndarray]:
        """Parameter values [SI] of patterns δ (points × parameters)."""
        return {p: self.nominal[i] + self.scale[i] * delta[:, i] for i, p in enumerate(self.parameters)}

    def drops(self, delta: np.ndarray) -> np.ndarray:
        """Phase drops [deg] (points × observations); NaN where a mass is not positive."""
        delta = np.atleast_2d(delta)
        self.evaluations += delta.shape[0]
        out = np.full((delta.shape[0], len(self.cases)), np.nan)
        for k, (mech, _) in enumerate(self.cases):
            masses = stage_masses_or_none(mech, self.values(delta))
            ok = np.all(masses > 0, axis=1)
            if ok.any():
                out[ok, k] = analyze_stage_masses(mech, self.input, self.output, masses[ok])["phase_drop_deg"]
        return out

    def __call__(self, delta: np.ndarray) -> np.ndarray:
        target = np.array([d for _, d in self.cases])
        return np.all(np.abs(self.drops(delta) - target) < 1.0, axis=1)


def stage_masses_or_none(mech, values: dict) -> np.ndarray:
    """Stage masses [kg] of many points, rows with a non-positive mass set to 0."""
    try:
        return stage_masses(mech, values)
    except ModelError:  # some rows non-positive: evaluate them one by one
        rows = []
        count = len(next(iter(values.values())))
        for i in range(count):
            try:
                rows.append(stage_masses(mech, {k: v[i : i + 1] for k, v in values.items()})[0])
            except ModelError:
                rows.append(np.zeros(len(mech.stages)))
        return np.array(rows)


def _first_radius(ok, directions: np.ndarray, t_max: float, steps: int = RAY_STEPS) -> np.ndarray:
    """t*(d) for each direction (NaN: none within t_max): a coarse grid of ``steps``
    radii, then multisection (7 interior radii a round: the bracket shrinks 8-fold
    per batched call)."""
    radii = np.linspace(t_max / steps, t_max, steps)
    D, n = directions.shape
    grid = ok((directions[:, None, :] * radii[None, :, None]).reshape(-1, n)).reshape(D, steps)
    hit = grid.any(axis=1)
    first = np.argmax(grid, axis=1)
    hi = np.where(hit, radii[first], np.nan)
    lo = np.where(first > 0, radii[np.maximum(first - 1, 0)], 0.0)
    rows = np.flatnonzero(hit)
    fractions = np.arange(1, 8) / 8.0
    while rows.size and np.max(hi[rows] - lo[rows]) > RADIUS_TOLERANCE:
        trial = lo[rows, None] + (hi[rows] - lo[rows])[:, None] * fractions[None, :]
        inside = ok((directions[rows, None, :] * trial[:, :, None]).reshape(-1, n)).reshape(rows.size, 7)
        k = np.where(inside.any(axis=1), np.argmax(inside, axis=1), 7)  # first inside, 7: none
        new_hi = np.where(k < 7, trial[np.arange(rows.size), np.minimum(k, 6)], hi[rows])
        new_lo = np.where(k > 0, trial[np.arange(rows.size), np.maximum(k - 1, 0)], lo[rows])
        hi[rows], lo[rows] = new_hi, new_lo
    return hi


def _refine(ok, d: np.ndarray, t: float, rng: np.random.Generator) -> tuple[np.ndarray, float]:
    """A local minimum of t*(d) over the sphere from direction d with t*(d) = t: a
    batched (1 + λ) search, :data:`CANDIDATES` perturbed directions a round, the step
    halved when none improves (t* is piecewise smooth in d: no gradient is needed)."""
    step = 0.2
    while step > 1e-3:
        cand = d[None, :] + step * rng.standard_normal((CANDIDATES, d.size))
        cand /= np.linalg.norm(cand, axis=1, keepdims=True)
        tc = _first_radius(ok, cand, t, steps=REFINE_STEPS)
        k = int(np.nanargmin(tc)) if np.isfinite(tc).any() else -1
        if k >= 0 and tc[k] < t - RADIUS_TOLERANCE:
            d, t = cand[k], float(tc[k])
        else:
            step *= 0.5
    return d, t


def _distinct(points: list[np.ndarray]) -> list[np.ndarray]:
    """The points, ascending in norm, without repeats (:data:`SAME_PATTERN`)."""
    kept: list[np.ndarray] = []
    for p in sorted(points, key=np.linalg.norm):
        if all(
            np.linalg.norm(p - q) > SAME_PATTERN * min(np.linalg.norm(p), np.linalg.norm(q)) for q in kept
        ):
            kept.append(p)
    return kept


def explain_phase_drops(
    mech,
    input: str,
    output: str,
    parameters: list[str],
    observations: list[Observation],
    rays: int = 400,
    refine: int = 8,
    max_deviation: float = 0.3,
    seed: int = 0,
) -> PhaseDropFit:
    """The smallest deviations of the mass-only ``parameters`` reproducing the
    ``observations`` (module docstring), from ``rays`` random rays and the
    ``refine`` best of them refined.

    Raises
    ------
    ModelError
        If a parameter is not a mass-only parameter of the file, or a drop is not a
        multiple of 180°.
    """
    _check(mech, parameters, observations)
    ok = _Predicate(mech, input, output, parameters, observations)
    zero = np.zeros((1, len(parameters)))
    if ok(zero)[0]:
        pattern = _pattern(ok, zero[0], mech, observations)
        return PhaseDropFit(
            list(parameters),
            list(observations),
            [pattern],
            0,
            0,
            max_deviation,
            ["the nominal design already reproduces the observations"],
        )
    rng = np.random.default_rng(seed)
    directions = rng.standard_normal((rays, len(parameters)))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    t = _first_radius(ok, directions, max_deviation)
    found = np.flatnonzero(np.isfinite(t))
    best = found[np.argsort(t[found])][:refine]
    minima = [d * r for d, r in (_refine(ok, directions[k], float(t[k]), rng) for k in best)]
    patterns = [_pattern(ok, p, mech, observations) for p in _distinct(minima)]
    notes = [] if patterns else [f"no pattern within |δ| ≤ {max_deviation:g} reproduces the observations"]
    return PhaseDropFit(
        list(parameters), list(observations), patterns, rays, int(found.size), max_deviation, notes
    )


def _check(mech, parameters: list[str], observations: list[Observation]) -> None:
    masses = mass_only_parameters(mech)
    for p in parameters:
        if p not in mech.parameters:
            raise ModelError(
                f"no parameter `{p}` (parameters: {', '.join(mech.parameters)})", file=mech.data.file
            )
        if p not in masses:
            raise ModelError(
                f"`{p}` is not a mass-only parameter: phase drops are fitted with deviations of masses "
                f"(mass-only parameters of this file: {', '.join(sorted(masses)) or 'none'})",
                file=mech.data.file,
            )
    for obs in observations:
        if abs(obs.drop_deg / 180.0 - round(obs.drop_deg / 180.0)) > 1e-9 or obs.drop_deg < 0:
            raise ModelError(
                f"a phase drop is a non-negative multiple of 180°, got {obs.drop_deg:g}", file=mech.data.file
            )


def _pattern(ok: _Predicate, delta: np.ndarray, mech, observations) -> DropPattern:
    """The pattern δ with its drops from the single-point zeros (an independent check of the batch)."""
    from flexnet.analysis import zeros

    values = {p: float(v[0]) for p, v in ok.values(delta[None, :]).items()}
    drops = [
        zeros(mech.with_parameters(**values, **obs.operating).linearize(), ok.input, ok.output).phase_drop_deg
        for obs in observations
    ]
    return DropPattern(
        dict(zip(ok.parameters, map(float, delta))), float(np.linalg.norm(delta)), [float(d) for d in drops]
    )
