"""Design studies built on the batched sweep engine (physics only; no printing).

* :func:`cnmp_map` — the discriminant D and the CNMP region over a grid
  (the paper's Fig. 6);
* :func:`veering` — eigenvalue loci along a parameter path, modes tracked by
  the modal assurance criterion, the closest approach of a pair located and
  classified as veering or crossing (Fig. 7);
* :func:`tolerance` — probability of CNMP zeros under random manufacturing
  deviations of stage masses and flexure stiffnesses, with confidence
  intervals;
* :func:`design_asymmetry` — the intentional mass offset that keeps that
  probability below a target over an operating range (the paper's design
  insight: an asymmetric design avoids CNMP zeros).

Parameters are in the file's units (SI, or fractions such as Y1o = Y/L);
frequencies in Hz.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from os import PathLike
from typing import Any

import numpy as np

from . import analysis, paper
from .errors import ModelError
from .mechanism import Mechanism, load
from .sweep import (
    SweepResult,
    _group,
    analyze_chunk,
    analyze_stage_masses,
    fields_from_stage_masses,
    mass_matrices,
    stage_masses,
    sweep,
)

__all__ = [
    "CnmpMap",
    "Veering",
    "Tolerance",
    "AsymmetryDesign",
    "cnmp_map",
    "veering",
    "tolerance",
    "design_asymmetry",
    "mac",
    "wilson_interval",
    "with_flexure_stiffness",
    "toleranced_flexures",
    "Table2Result",
    "table2_phase_drops",
]

#: Relative gap (gap / mean frequency) below which a closest approach is a crossing.
CROSSING_TOLERANCE = 1e-3


# ------------------------------------------------------------- CNMP map
@dataclass
class CnmpMap:
    """D and the CNMP region over a grid.

    Attributes
    ----------
    axes
        Parameter → values (grid order, first axis first).
    discriminant
        Scaled D of eq. (8), shape of the grid; None unless the model has 4 DOF.
    reliable
        Where the sign of D is above roundoff.
    cnmp
        Number of CNMP zeros per point (from the zero pencil).
    region
        ``cnmp > 0``.
    result
        The underlying :class:`~flexnet.sweep.SweepResult`.
    """

    axes: dict[str, np.ndarray]
    discriminant: np.ndarray | None
    reliable: np.ndarray
    cnmp: np.ndarray
    region: np.ndarray
    result: SweepResult


def cnmp_map(
    mech: Mechanism, input: str, output: str, grid: Mapping[str, Iterable[float]], **sweep_options: Any
) -> CnmpMap:
    """The CNMP region of a channel over a parameter grid.

    The region comes from the zero classes of every point, which apply to any
    mechanism and channel; D (eq. 8) is reported where it applies (4 DOF).

    Examples
    --------
    >>> import flexnet, numpy as np
    >>> from flexnet.studies import cnmp_map
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml")
    >>> m = cnmp_map(mech, "P", "X1", {"Y1o": [0.05], "dm23": [-0.05, 0.05]})
    >>> m.region.tolist()
    [[False, True]]
    """
    result = sweep(mech, input, output, grid=grid, **sweep_options)
    disc = result.data["discriminant"]
    cnmp = result.data["cnmp"]
    return CnmpMap(
        dict(result.axes),
        None if np.all(np.isnan(disc)) else disc,
        result.data["discriminant_reliable"].astype(bool),
        cnmp,
        cnmp > 0,
        result,
    )


# ------------------------------------------------------------- veering
def mac(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Modal assurance criterion between the columns of ``a`` and ``b``.

    MAC_ij = |aᵢ·bⱼ|² / ((aᵢ·aᵢ)(bⱼ·bⱼ)), 1 for parallel shapes, 0 for orthogonal.
    """
    num = np.abs(a.T @ b) ** 2
    return num / np.outer(np.sum(a * a, axis=0), np.sum(b * b, axis=0))


@dataclass
class Veering:
    """Eigenvalue loci of a tracked mode pair along a parameter path.

    Attributes
    ----------
    parameter, values
        The path parameter and its values.
    modes
        The tracked pair (1-based, numbered by sorted order at the first value).
    frequencies_hz
        All modes, tracked (column k follows mode k+1 of the first value), (values × n).
    sorted_frequencies_hz
        The same in ascending order at every value.
    sorted_index
        Sorted position (0-based) of each tracked mode, (values × n).
    components
        Unit-norm shapes of the tracked pair over ``independent``,
        (values × n × 2), signs continuous along the path.
    independent
        Coordinate names of the shape components.
    minimum_parameter, minimum_gap_hz, minimum_frequency_hz
        Closest approach of the pair (refined), its gap and mean frequency.
    kind
        ``"crossing"`` (gap ~ 0 and the tracked modes swap sorted order) or
        ``"veering"``.
    swapped
        Whether the tracked modes change sorted order along the path.
    xatol
        Tolerance of the refined minimum in the parameter.
    """

    parameter: str
    values: np.ndarray
    modes: tuple[int, int]
    frequencies_hz: np.ndarray
    sorted_frequencies_hz: np.ndarray
    sorted_index: np.ndarray
    components: np.ndarray
    independent: list[str]
    minimum_parameter: float
    minimum_gap_hz: float
    minimum_frequency_hz: float
    kind: str
    swapped: bool
    xatol: float
    notes: list[str] = field(default_factory=list)

    @property
    def gap_hz(self) -> np.ndarray:
        """|f_i − f_j| of the tracked pair at every value [Hz]."""
        i, j = (m - 1 for m in self.modes)
        return np.abs(self.frequencies_hz[:, j] - self.frequencies_hz[:, i])


def _modes_at(mech: Mechanism, parameter: str, value: float) -> analysis.Modes:
    return analysis.modes(mech.with_parameters(**{parameter: float(value)}).linearize())


def veering(
    mech: Mechanism,
    path_param: str,
    values: Sequence[float],
    modes: tuple[int, int] = (3, 4),
    xatol: float = 1e-5,
) -> Veering:
    """Follow modes along a parameter path and locate the closest approach of a pair.

    At each value the shapes are matched to the previous value's by the
    modal assurance criterion (an optimal one-to-one assignment of the MAC
    matrix), not by sorted order, so a mode keeps its identity through a
    crossing.  The minimum of the gap between the tracked pair is bracketed
    on the grid and refined with a bounded scalar minimizer
    (:func:`scipy.optimize.minimize_scalar`, ``xatol`` in the parameter's
    units; the default 1e-5 resolves the minimum to better than 1e-4).

    Parameters
    ----------
    path_param
        The parameter varied (e.g. ``Y1o`` of SR4DOF, a fraction of L).
    values
        Its values, monotonic; the tracking step.
    modes
        1-based mode numbers of the pair, by sorted order at ``values[0]``.

    Returns
    -------
    Veering
        Crossing when the refined gap is below ``CROSSING_TOLERANCE`` times
        the mean frequency and the tracked modes swap sorted order; else veering.

    Examples
    --------
    >>> import flexnet, numpy as np
    >>> from flexnet.studies import veering
    >>> v = veering(flexnet.load("mechanisms/sr4dof.yaml"), "Y1o", np.linspace(0.04, 0.08, 9))
    >>> v.kind, round(v.minimum_parameter, 3)
    ('crossing', 0.063)
    """
    values = np.asarray(list(values), float)
    if values.size < 3:
        raise ModelError("a veering study needs at least 3 path values")
    if path_param not in mech.parameters:
        raise ModelError(f"no parameter `{path_param}` (declared: {', '.join(sorted(mech.parameters))})")
    n = mech.dof
    i, j = (int(m) - 1 for m in modes)
    if not (0 <= i < n and 0 <= j < n) or i == j:
        raise ModelError(f"modes must be two different numbers in 1..{n}, got {tuple(modes)}")
    from scipy.optimize import linear_sum_assignment

    tracked_f = np.zeros((values.size, n))
    sorted_f = np.zeros((values.size, n))
    position = np.zeros((values.size, n), int)
    shapes = np.zeros((values.size, n, n))
    previous = None
    independent: list[str] = []
    for k, value in enumerate(values):
        m = _modes_at(mech, path_param, value)
        independent = m.independent
        unit = m.shapes_unit
        if previous is None:
            order = np.arange(n)
        else:
            _, order = linear_sum_assignment(-mac(previous, unit))
            unit = unit[:, order]
            signs = np.sign(np.sum(unit * previous, axis=0))
            signs[signs == 0] = 1.0
            unit = unit * signs
        tracked_f[k] = m.frequencies_hz[order]
        sorted_f[k] = m.frequencies_hz
        position[k] = order
        shapes[k] = unit
        previous = unit
    gap = np.abs(tracked_f[:, j] - tracked_f[:, i])
    best = int(np.argmin(gap))
    lo, hi = values[max(best - 1, 0)], values[min(best + 1, values.size - 1)]
    pair = sorted({int(position[best, i]), int(position[best, j])})

    def sorted_gap(p: float) -> float:
        f = _modes_at(mech, path_param, p).frequencies_hz
        return float(abs(f[pair[1]] - f[pair[0]]))

    notes = []
    if abs(pair[1] - pair[0]) != 1:
        notes.append("the tracked modes are not adjacent in sorted order at the closest approach")
    from scipy.optimize import minimize_scalar

    res = minimize_scalar(
        sorted_gap, bounds=(min(lo, hi), max(lo, hi)), method="bounded", options={"xatol": xatol}
    )
    p_min = float(res.x)
    f_min = _modes_at(mech, path_param, p_min).frequencies_hz
    gap_min = float(abs(f_min[pair[1]] - f_min[pair[0]]))
    mean_f = 0.5 * float(f_min[pair[1]] + f_min[pair[0]])
    swapped = bool(np.any(position[:, i] != position[0, i]))
    kind = "crossing" if gap_min <= CROSSING_TOLERANCE * mean_f and swapped else "veering"
    if best in (0, values.size - 1):
        notes.append("the smallest gap is at an end of the path: widen it to bracket the closest approach")
    return Veering(
        path_param,
        values,
        (int(modes[0]), int(modes[1])),
        tracked_f,
        sorted_f,
        position,
        shapes[:, :, [i, j]],
        list(independent),
        p_min,
        gap_min,
        mean_f,
        kind,
        swapped,
        xatol,
        notes,
    )


# ------------------------------------------------------------- tolerance
def wilson_interval(successes: np.ndarray, n: int, confidence: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
    """Wilson score interval of a binomial proportion (lower, upper)."""
    from scipy.stats import norm

    k = np.asarray(successes, float)
    z = norm.ppf(0.5 + confidence / 2)
    denom = n + z**2
    center = (k + z**2 / 2) / denom
    half = z / denom * np.sqrt(k * (n - k) / n + z**2 / 4)
    lower = np.where(k == 0, 0.0, np.clip(center - half, 0.0, 1.0))  # exact ends, no roundoff
    upper = np.where(k == n, 1.0, np.clip(center + half, 0.0, 1.0))
    return lower, upper


def _deviations(rng: np.random.Generator, distribution: str, sigma: float, shape) -> np.ndarray:
    """Relative deviations with standard deviation ``sigma`` (uniform: on ±√3 σ)."""
    if sigma == 0:
        return np.zeros(shape)
    if distribution == "normal":
        return rng.normal(0.0, sigma, shape)
    if distribution == "uniform":
        half = np.sqrt(3.0) * sigma
        return rng.uniform(-half, half, shape)
    raise ModelError(f"unknown distribution `{distribution}`: use normal or uniform")


def toleranced_flexures(mech: Mechanism) -> list[int]:
    """Positions in ``mech.elements`` of the flexures a tolerance study perturbs:
    the elements that declare ``"tolerance"`` (ideal parallelograms, each
    parallelogram of a DPFM and each beam on its own)."""
    return [k for k, e in enumerate(mech.elements) if "tolerance" in e.supports]


def with_flexure_stiffness(mech: Mechanism, factors: Sequence[float]) -> Mechanism:
    """``mech`` with each flexure's transverse stiffness scaled by ``factors``.

    One factor per flexure of :func:`toleranced_flexures`, in ``mech.elements``
    order; each element applies it its own way (``Element.scaled``: an ideal
    parallelogram's stiffness k, a beam's thickness by the cube root, so that
    its bending stiffness EI scales by the factor).  The operating point is
    solved anew for the perturbed mechanism when it is linearized.
    """
    flexures = toleranced_flexures(mech)
    if len(factors) != len(flexures):
        raise ModelError(f"expected {len(flexures)} stiffness factors, got {len(factors)}")
    elements = list(mech.elements)
    for k, factor in zip(flexures, factors):
        elements[k] = elements[k].scaled(float(factor))
    return Mechanism(dataclasses.replace(mech.data, elements=elements), mech.spec)


@dataclass
class Tolerance:
    """P(CNMP) versus operating point under random manufacturing deviations.

    Attributes
    ----------
    operating_param, operating_values
        The operating-point parameter and its values.
    probability, lower, upper
        Estimated P(CNMP) and its confidence interval (Wilson), per value.
    counts
        Samples with CNMP zeros, per value.
    samples, confidence
        Monte Carlo samples per value; confidence level of the interval.
    mass_sigma, stiffness_sigma, distribution
        The tolerance: relative standard deviations of every stage mass and
        every parallelogram stiffness.
    elapsed_s, notes
        Wall time and remarks (method, cost).
    """

    operating_param: str
    operating_values: np.ndarray
    probability: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    counts: np.ndarray
    samples: int
    confidence: float
    mass_sigma: float
    stiffness_sigma: float
    distribution: str
    seed: int | None
    elapsed_s: float
    notes: list[str] = field(default_factory=list)


def _cnmp_counts(
    mech: Mechanism,
    input: str,
    output: str,
    nominal: np.ndarray,
    mass_dev: np.ndarray,
    stiffness_factors: np.ndarray | None,
) -> np.ndarray:
    """Samples with CNMP zeros for each nominal mass row (designs × stages), at ``mech``'s structure."""
    designs, n = nominal.shape[0], mass_dev.shape[0]
    masses = nominal[:, None, :] * (1.0 + mass_dev[None, :, :])  # designs × samples × stages
    if stiffness_factors is None:
        out = analyze_stage_masses(mech, input, output, masses.reshape(designs * n, -1))
        return (out["cnmp"].reshape(designs, n) > 0).sum(axis=1)
    if not np.all(masses > 0):
        raise ModelError("some mass samples are not positive")
    counts = np.zeros(designs, int)
    for s in range(n):  # a structural change: a new operating point, C and K per sample
        group = _group(with_flexure_stiffness(mech, stiffness_factors[s]), input, output)
        M = mass_matrices(group, fields_from_stage_masses(mech, group, masses[:, s]))
        counts += analyze_chunk(group.K, M, group.Q, group.c)["cnmp"] > 0
    return counts


def _draws(mech, samples, mass_sigma, stiffness_sigma, distribution, seed):
    rng = np.random.default_rng(seed)
    mass_dev = _deviations(rng, distribution, mass_sigma, (samples, len(mech.stages)))
    flexures = len(toleranced_flexures(mech))
    factors = None
    if stiffness_sigma:
        factors = 1.0 + _deviations(rng, distribution, stiffness_sigma, (samples, flexures))
        if not np.all(factors > 0):
            raise ModelError("some stiffness samples are not positive: reduce stiffness_sigma")
    return mass_dev, factors


def _method_notes(samples: int, stiffness_sigma: float, distribution: str) -> list[str]:
    notes = [
        f"{samples} samples per operating point; the same deviations at every operating point "
        "(common random numbers)",
        "every stage mass is perturbed independently; uniform deviations span ±√3 σ",
    ]
    if stiffness_sigma:
        notes.append(
            "every flexure's stiffness (a parallelogram's k, a beam's EI through its thickness) is "
            "perturbed independently and the operating point is "
            "solved per sample (one nonlinear solve and linearization per sample and operating point)"
        )
    return notes


def tolerance(
    mech: Mechanism,
    input: str,
    output: str,
    operating_param: str,
    operating_values: Sequence[float],
    mass_sigma: float,
    stiffness_sigma: float = 0.0,
    distribution: str = "normal",
    samples: int = 2000,
    seed: int | None = 0,
    confidence: float = 0.95,
) -> Tolerance:
    """Probability of CNMP zeros under random manufacturing deviations.

    Every stage mass m is drawn as m_nominal·(1 + ε) — the file's masses,
    including any intentional offset, are the nominal — and every
    parallelogram stiffness as k·(1 + η), with ε, η independent, zero-mean,
    standard deviations ``mass_sigma`` and ``stiffness_sigma``.  Mass
    deviations alone are batched through
    :func:`flexnet.sweep.analyze_stage_masses` (one operating point per
    value).  Stiffness deviations are structural: the operating point, C and K
    are solved per sample exactly (cost: one solve per sample and value,
    ~15 ms for SR4DOF), not approximated.

    Parameters
    ----------
    operating_param, operating_values
        The operating point (e.g. ``Y1o``, a fraction of L).
    mass_sigma, stiffness_sigma
        Relative standard deviations [-].
    distribution
        ``"normal"`` or ``"uniform"`` (on ±√3 σ, same standard deviation).
    samples, seed
        Monte Carlo samples per value and the seed of the generator.
    confidence
        Level of the Wilson score interval.

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.studies import tolerance
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml", dm23=-0.2)
    >>> t = tolerance(mech, "P", "X1", "Y1o", [0.06], mass_sigma=0.02, samples=500)
    >>> int(t.counts[0])
    0
    """
    t0 = time.perf_counter()
    values = np.asarray(list(operating_values), float)
    if operating_param not in mech.parameters:
        raise ModelError(f"no parameter `{operating_param}` (declared: {', '.join(sorted(mech.parameters))})")
    if samples < 1:
        raise ModelError("samples must be at least 1")
    if mass_sigma < 0 or stiffness_sigma < 0:
        raise ModelError("tolerances must be non-negative")
    mass_dev, factors = _draws(mech, samples, mass_sigma, stiffness_sigma, distribution, seed)
    counts = np.zeros(values.size, int)
    for k, value in enumerate(values):
        at = mech.with_parameters(**{operating_param: float(value)})
        counts[k] = _cnmp_counts(at, input, output, stage_masses(at), mass_dev, factors)[0]
    lower, upper = wilson_interval(counts, samples, confidence)
    return Tolerance(
        operating_param,
        values,
        counts / samples,
        lower,
        upper,
        counts,
        samples,
        confidence,
        mass_sigma,
        stiffness_sigma,
        distribution,
        seed,
        time.perf_counter() - t0,
        _method_notes(samples, stiffness_sigma, distribution),
    )


# ------------------------------------------------------------- design
@dataclass
class AsymmetryDesign:
    """An intentional offset keeping P(CNMP) below a target.

    Attributes
    ----------
    offsets
        Offset parameter → candidate values searched.
    worst_upper
        Worst (over the operating range) upper confidence bound of P(CNMP)
        per candidate, shape of the candidate grid.
    feasible
        ``worst_upper < target``.
    chosen
        The feasible candidate closest to the nominal (zero) offset that
        passes the check, or None.
    boundary
        Per offset parameter, the refined feasibility boundary next to the
        chosen design (1-D searches), else None.
    margin
        Distance from the chosen offset to the nearest infeasible candidate
        (or to the refined boundary), in the offsets' units.
    check
        An independent tolerance study at the chosen design (fresh seed).
    """

    offsets: dict[str, np.ndarray]
    operating_param: str
    operating_values: np.ndarray
    target: float
    worst_upper: np.ndarray
    feasible: np.ndarray
    chosen: dict[str, float] | None
    boundary: dict[str, float] | None
    margin: float | None
    check: Tolerance | None
    elapsed_s: float
    notes: list[str] = field(default_factory=list)


def _worst_upper(mech, input, output, offsets, operating_param, values, mass_dev, factors, confidence):
    """Worst upper CI bound over the operating values for each offset point (flat)."""
    names = list(offsets)
    points = {k: v.ravel() for k, v in zip(names, np.meshgrid(*offsets.values(), indexing="ij"))}
    total = next(iter(points.values())).size
    from .sweep import mass_only_parameters

    mass_only = set(names) <= mass_only_parameters(mech)
    worst = np.zeros(total)
    n = mass_dev.shape[0]
    for value in values:
        at = mech.with_parameters(**{operating_param: float(value)})
        if mass_only:
            counts = _cnmp_counts(at, input, output, stage_masses(at, points), mass_dev, factors)
        else:
            counts = np.array(
                [
                    _cnmp_counts(
                        d := at.with_parameters(**{k: float(points[k][p]) for k in names}),
                        input,
                        output,
                        stage_masses(d),
                        mass_dev,
                        factors,
                    )[0]
                    for p in range(total)
                ]
            )
        worst = np.maximum(worst, wilson_interval(counts, n, confidence)[1])
    return worst


def design_asymmetry(
    mech: Mechanism,
    input: str,
    output: str,
    offsets: Mapping[str, Sequence[float]],
    operating_param: str,
    operating_values: Sequence[float],
    mass_sigma: float,
    stiffness_sigma: float = 0.0,
    distribution: str = "normal",
    samples: int = 2000,
    seed: int | None = 0,
    target: float = 0.01,
    confidence: float = 0.95,
    refine_tolerance: float = 1e-3,
) -> AsymmetryDesign:
    """Find the intentional offset(s) that keep P(CNMP) below ``target``.

    A candidate is feasible when the upper confidence bound of P(CNMP) stays
    below ``target`` at every operating value, for the tolerance given (as in
    :func:`tolerance`, with the same random deviations for every candidate).
    The chosen design is the feasible candidate nearest the nominal (zero)
    offset — the smallest intentional asymmetry — that also passes a
    fresh-seed :func:`tolerance` check (the ``check``; candidates failing it
    are skipped, see ``notes``); with one offset parameter the
    feasibility boundary next to it is refined by bisection to
    ``refine_tolerance``.  The margin is the distance from the chosen offset
    to that boundary (the nearest infeasible candidate otherwise).

    Parameters
    ----------
    offsets
        Offset parameter → candidate values (e.g. ``{"dm23": np.linspace(-0.2, 0, 21)}``).

    Examples
    --------
    >>> import flexnet, numpy as np
    >>> from flexnet.studies import design_asymmetry
    >>> d = design_asymmetry(flexnet.load("mechanisms/sr4dof.yaml"), "P", "X1",
    ...     {"dm23": np.linspace(-0.2, 0.0, 11)}, "Y1o", np.linspace(0, 0.1, 6),
    ...     mass_sigma=0.01, samples=400)
    >>> d.chosen["dm23"] < 0
    True
    """
    t0 = time.perf_counter()
    grid = {k: np.asarray(list(v), float) for k, v in offsets.items()}
    if not grid:
        raise ModelError("give at least one offset parameter")
    for name in grid:
        if name not in mech.parameters:
            raise ModelError(f"no parameter `{name}` (declared: {', '.join(sorted(mech.parameters))})")
    values = np.asarray(list(operating_values), float)
    mass_dev, factors = _draws(mech, samples, mass_sigma, stiffness_sigma, distribution, seed)

    def worst(points: Mapping[str, np.ndarray]) -> np.ndarray:
        return _worst_upper(
            mech, input, output, points, operating_param, values, mass_dev, factors, confidence
        )

    shape = tuple(v.size for v in grid.values())
    worst_upper = worst(grid).reshape(shape)
    feasible = worst_upper < target
    notes = _method_notes(samples, stiffness_sigma, distribution)
    chosen = boundary = margin = check = None
    mesh = np.stack(np.meshgrid(*grid.values(), indexing="ij"), axis=-1)  # shape × names
    if np.any(feasible):
        norms = np.where(feasible, np.linalg.norm(mesh, axis=-1), np.inf)
        for flat in np.argsort(norms, axis=None, kind="stable"):
            index = np.unravel_index(flat, shape)
            if not feasible[index]:
                break
            candidate = {k: float(mesh[index][a]) for a, k in enumerate(grid)}
            check = tolerance(
                mech.with_parameters(**candidate),
                input,
                output,
                operating_param,
                values,
                mass_sigma,
                stiffness_sigma,
                distribution,
                samples,
                None if seed is None else seed + 1,
                confidence,
            )
            if check.upper.max() < target:
                chosen = candidate
                break
            notes.append(
                f"candidate {candidate} passed the search but not the fresh-seed check "
                f"(upper bound {check.upper.max():.3g}): moved further from the boundary"
            )
            check = None
    if chosen is not None:
        bad = mesh[~feasible]
        if bad.size:
            margin = float(np.linalg.norm(bad - mesh[index], axis=-1).min())
        if len(grid) == 1 and bad.size:
            name = next(iter(grid))
            axis = grid[name]
            good_x = chosen[name]
            # the nearest infeasible candidate on the side of the nominal offset
            side = [x for x in axis[~feasible.ravel()]]
            b = min(side, key=lambda x: abs(x - good_x))
            a = good_x
            while abs(b - a) > refine_tolerance:
                mid = 0.5 * (a + b)
                if worst({name: np.array([mid])})[0] < target:
                    a = mid
                else:
                    b = mid
            boundary = {name: 0.5 * (a + b)}
            margin = abs(good_x - boundary[name])
    else:
        notes.append(
            "no candidate offset keeps P(CNMP) below the target (and passes the check): widen the search"
        )
    return AsymmetryDesign(
        grid,
        operating_param,
        values,
        target,
        worst_upper,
        feasible,
        chosen,
        boundary,
        margin,
        check,
        time.perf_counter() - t0,
        notes,
    )


# ------------------------------------------------------------- Table 2
@dataclass
class Table2Result:
    """One Table 2 row evaluated with this project's XY-stage model.

    Attributes
    ----------
    row
        The paper's row.
    predicted_deg
        Phase drop from the zeros, 180° × right-half-plane zeros [deg].
    measured_deg
        Phase drop read off the damped frequency response [deg].
    classes
        Zero counts per class (see :func:`flexnet.analysis.zeros`).
    cnmp_zeros_hz
        The right-half-plane complex zeros s/2π [Hz].
    """

    row: paper.Table2Row
    predicted_deg: float
    measured_deg: float
    classes: dict[str, int]
    cnmp_zeros_hz: np.ndarray

    @property
    def reproduces(self) -> bool:
        """Whether the predicted drop equals the paper's (to 1°)."""
        return abs(self.predicted_deg - self.row.phase_drop_deg) < 1.0


def table2_phase_drops(
    path: str | PathLike,
    input: str = "Fx",
    output: str = "Xms",
    ratio: float | None = None,
) -> list[Table2Result]:
    """Evaluate the three rows of Table 2 on the XY stage in ``path``.

    Each row's operating point and mass deviations are applied with this
    project's labelling of the secondary stages (docs/theory.md, section 11); the rows need
    not reproduce the paper's phase drops, because the paper's labelling is
    in its Fig. 1(a), which is not in its text.

    Parameters
    ----------
    path
        The XY-stage file (``mechanisms/xy_stage.yaml``), with parameters
        ``Ymso`` and ``dma``..``dmh``.
    input, output
        The channel (the paper's Fx → Xms).
    ratio
        Modal damping ratio of the measured response (default: the file's).

    Returns
    -------
    list of Table2Result
        One per row of :data:`flexnet.paper.TABLE2`, in order.

    Examples
    --------
    >>> from flexnet.studies import table2_phase_drops
    >>> [r.predicted_deg for r in table2_phase_drops("mechanisms/xy_stage.yaml")]
    [0.0, 360.0, 0.0]
    """
    base = load(path)
    results = []
    for row in paper.TABLE2:
        model = base.with_parameters(**row.parameters()).linearize()
        z = analysis.zeros(model, input, output)
        fr = analysis.frequency_response(model, input, output, ratio=ratio)
        rhp = z.zeros_hz[(z.zeros_hz.real > 0) & (z.zeros_hz.imag != 0)]
        results.append(
            Table2Result(row, z.phase_drop_deg, analysis.measured_phase_drop(fr), dict(z.classes), rhp)
        )
    return results
