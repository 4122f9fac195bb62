"""The probability of CNMP zeros under random manufacturing deviations of stage
masses and flexure stiffnesses, with confidence intervals (Monte Carlo on the
batched sweep engine).

Parameters are in the file's units (SI, or fractions such as Y1o = Y/L).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.mechanism import Mechanism
from flexnet.studies.sweep import (
    analyze_chunk,
    analyze_stage_masses,
    fields_from_stage_masses,
    mass_matrices,
    stage_masses,
)
from flexnet.studies.sweep.batched import _chunk_size, _group
from flexnet.studies.sweep.driver import _Batch, _path_groups, _Runner
from flexnet.studies.sweep.progress import Plan, plan_points, progress_bar
from flexnet.studies.sweep.roles import operating_only_parameters

__all__ = [
    "ToleranceOptions",
    "Tolerance",
    "tolerance",
    "ToleranceGrid",
    "tolerance_grid",
    "wilson_interval",
    "with_flexure_stiffness",
    "toleranced_flexures",
]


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


@dataclass(frozen=True)
class ToleranceOptions:
    """A manufacturing tolerance and how a Monte Carlo study samples it.

    Attributes
    ----------
    mass_sigma, stiffness_sigma
        Relative standard deviations [-] of every stage mass and every
        flexure's transverse stiffness (0: not perturbed).
    distribution
        ``"normal"`` or ``"uniform"`` (on ±√3 σ, the same standard deviation).
    samples, seed
        Monte Carlo samples per operating point and the seed of the generator.
    confidence
        Level of the Wilson score interval of P(CNMP).
    """

    mass_sigma: float
    stiffness_sigma: float = 0.0
    distribution: str = "normal"
    samples: int = 2000
    seed: int | None = 0
    confidence: float = 0.95

    def __post_init__(self):
        if self.samples < 1:
            raise ModelError("samples must be at least 1")
        if self.mass_sigma < 0 or self.stiffness_sigma < 0:
            raise ModelError("tolerances must be non-negative")
        if self.distribution not in ("normal", "uniform"):
            raise ModelError(f"unknown distribution `{self.distribution}`: use normal or uniform")

    def reseeded(self) -> ToleranceOptions:
        """The same tolerance with the next seed (an independent check)."""
        return dataclasses.replace(self, seed=None if self.seed is None else self.seed + 1)


class _Sampled:
    """The sampling of a tolerance result, read from its ``options``."""

    options: ToleranceOptions

    @property
    def samples(self) -> int:
        return self.options.samples

    @property
    def confidence(self) -> float:
        return self.options.confidence

    @property
    def mass_sigma(self) -> float:
        return self.options.mass_sigma

    @property
    def stiffness_sigma(self) -> float:
        return self.options.stiffness_sigma

    @property
    def distribution(self) -> str:
        return self.options.distribution

    @property
    def seed(self) -> int | None:
        return self.options.seed


@dataclass
class Tolerance(_Sampled):
    """P(CNMP) versus operating point under random manufacturing deviations.

    Attributes
    ----------
    operating_param, operating_values
        The operating-point parameter and its values.
    probability, lower, upper
        Estimated P(CNMP) and its confidence interval (Wilson), per value.
    counts
        Samples with CNMP zeros, per value.
    options
        The tolerance and its sampling (samples per value, seed, confidence).
    elapsed_s, notes
        Wall time and remarks (method, cost).
    """

    operating_param: str
    operating_values: np.ndarray
    probability: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    counts: np.ndarray
    options: ToleranceOptions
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


def _draws(mech: Mechanism, options: ToleranceOptions) -> tuple[np.ndarray, np.ndarray | None]:
    """Relative mass deviations (samples × stages) and stiffness factors (samples × flexures, or None)."""
    rng = np.random.default_rng(options.seed)
    shape = (options.samples, len(mech.stages))
    mass_dev = _deviations(rng, options.distribution, options.mass_sigma, shape)
    flexures = len(toleranced_flexures(mech))
    factors = None
    if options.stiffness_sigma:
        size = (options.samples, flexures)
        factors = 1.0 + _deviations(rng, options.distribution, options.stiffness_sigma, size)
        if not np.all(factors > 0):
            raise ModelError("some stiffness samples are not positive: reduce stiffness_sigma")
    return mass_dev, factors


def _method_notes(options: ToleranceOptions) -> list[str]:
    notes = [
        f"{options.samples} samples per operating point; the same deviations at every operating point "
        "(common random numbers)",
        "every stage mass is perturbed independently; uniform deviations span ±√3 σ",
    ]
    if options.stiffness_sigma:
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
    options: ToleranceOptions,
) -> Tolerance:
    """Probability of CNMP zeros under random manufacturing deviations.

    Every stage mass m is drawn as m_nominal·(1 + ε) — the file's masses,
    including any intentional offset, are the nominal — and every
    parallelogram stiffness as k·(1 + η), with ε, η independent, zero-mean,
    standard deviations ``mass_sigma`` and ``stiffness_sigma``.  Mass
    deviations alone are batched through
    :func:`flexnet.studies.sweep.analyze_stage_masses` (one operating point per
    value).  Stiffness deviations are structural: the operating point, C and K
    are solved per sample exactly (cost: one solve per sample and value,
    ~15 ms for SR4DOF), not approximated.

    Parameters
    ----------
    operating_param, operating_values
        The operating point (e.g. ``Y1o``, a fraction of L).
    options
        The tolerance and its sampling (:class:`ToleranceOptions`).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.studies import ToleranceOptions, tolerance
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml", dm23=-0.2)
    >>> t = tolerance(mech, "P", "X1", "Y1o", [0.06], ToleranceOptions(mass_sigma=0.02, samples=500))
    >>> int(t.counts[0])
    0
    """
    t0 = time.perf_counter()
    values = np.asarray(list(operating_values), float)
    if operating_param not in mech.parameters:
        raise ModelError(f"no parameter `{operating_param}` (declared: {', '.join(sorted(mech.parameters))})")
    mass_dev, factors = _draws(mech, options)
    counts = np.zeros(values.size, int)
    for k, value in enumerate(values):
        at = mech.with_parameters(**{operating_param: float(value)})
        counts[k] = _cnmp_counts(at, input, output, stage_masses(at), mass_dev, factors)[0]
    lower, upper = wilson_interval(counts, options.samples, options.confidence)
    return Tolerance(
        operating_param=operating_param,
        operating_values=values,
        probability=counts / options.samples,
        lower=lower,
        upper=upper,
        counts=counts,
        options=options,
        elapsed_s=time.perf_counter() - t0,
        notes=_method_notes(options),
    )


# ------------------------------------------------------------- tolerance over a grid
@dataclass
class ToleranceGrid(_Sampled):
    """P(CNMP) over a grid of operating points under random manufacturing deviations.

    Attributes
    ----------
    operating_params, operating_values
        The operating-point parameters (one grid axis each, first axis first)
        and their values, in the file's units (fractions of L for ``Ymso``).
    probability, lower, upper
        Estimated P(CNMP) [-] and its confidence interval (Wilson), shape
        ``tuple(len(v) for v in operating_values)``.
    counts
        Samples with CNMP zeros, same shape.
    options
        The tolerance and its sampling (samples per point, seed, confidence).
    elapsed_s, notes
        Wall time [s] and remarks (method, batching).
    """

    operating_params: list[str]
    operating_values: list[np.ndarray]
    probability: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    counts: np.ndarray
    options: ToleranceOptions
    elapsed_s: float
    notes: list[str] = field(default_factory=list)

    @property
    def shape(self) -> tuple[int, ...]:
        """The grid's shape: one entry per operating-point parameter, in the order given."""
        return tuple(v.size for v in self.operating_values)

    def line(self) -> Tolerance:
        """A grid of one operating-point parameter as a :class:`Tolerance`."""
        if len(self.operating_params) != 1:
            raise ModelError(f"a grid of {len(self.operating_params)} parameters is not a line")
        return Tolerance(
            operating_param=self.operating_params[0],
            operating_values=self.operating_values[0],
            probability=self.probability,
            lower=self.lower,
            upper=self.upper,
            counts=self.counts,
            options=self.options,
            elapsed_s=self.elapsed_s,
            notes=list(self.notes),
        )


#: Options of the sweep's chunk task: counts only, no shapes or band limit.
_CHUNK_OPTIONS: dict[str, Any] = {"shapes": False, "limit": None}
#: Chunks in flight on Dask at once: each carries its stacked M and K (about
#: 13 MB for the XY stage), so a whole 41 × 41 map submitted at once would
#: hold gigabytes on the client.
DASK_WINDOW = 8


def _check_operating(mech: Mechanism, operating: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    """The grid's axes, each an operating-point parameter of ``mech`` (ModelError otherwise)."""
    if not operating:
        raise ModelError("give at least one operating-point parameter")
    allowed = operating_only_parameters(mech)
    for name in operating:
        if name not in mech.parameters:
            raise ModelError(f"no parameter `{name}` (declared: {', '.join(sorted(mech.parameters))})")
        if name not in allowed:
            raise ModelError(
                f"`{name}` is not an operating-point parameter of {mech.name} (those only the "
                f"operating_point section uses: {', '.join(sorted(allowed)) or 'none'})"
            )
    axes = {name: np.asarray(list(values), float) for name, values in operating.items()}
    if any(v.size == 0 for v in axes.values()):
        raise ModelError("every operating-point parameter needs at least one value")
    return axes


def _grid_counts(
    mech: Mechanism, input: str, output: str, plan: Plan, masses: np.ndarray, runner: _Runner, chunk: int, bar
) -> np.ndarray:
    """Samples with CNMP zeros at each grid point (flat), mass deviations only.

    The equilibria come from the sweep's path (:func:`_path_groups`: solved once,
    stacked in blocks); each point's ``masses`` (samples × stages [kg]) give
    its mass matrices, and the sweep's :class:`_Batch` packs the models of
    several points into chunks of at most ``chunk`` models for the runner.
    """
    samples = masses.shape[0]
    counts = np.zeros(plan.total, int)
    batch, pending = _Batch(), []

    def store(idx: np.ndarray, part: dict) -> None:
        np.add.at(counts, idx // samples, part["cnmp"] > 0)
        if bar is not None:
            bar.update(idx.size)

    def submit() -> None:
        idx, handle = batch.submit(runner, _CHUNK_OPTIONS)
        if runner.local:
            return store(idx, handle)
        pending.append((idx, handle))
        if len(pending) >= DASK_WINDOW:
            for done in runner.gather(pending):
                store(*done)
            pending.clear()

    for index, at, group in _path_groups(mech, input, output, plan, np.zeros(plan.total, bool)):
        M = mass_matrices(group, fields_from_stage_masses(at, group, masses))
        for point in index:
            start = 0
            while start < samples:
                stop = min(samples, start + chunk - batch.size)
                batch.add(point * samples + np.arange(start, stop), group, M[start:stop])
                start = stop
                if batch.size >= chunk:
                    submit()
    if batch.size:
        submit()
    for done in runner.gather(pending):
        store(*done)
    return counts


def _structural_counts(
    mech: Mechanism, input: str, output: str, plan: Plan, mass_dev: np.ndarray, factors: np.ndarray, bar
) -> np.ndarray:
    """Samples with CNMP zeros at each grid point (flat) with stiffness deviations:
    each sample is a new structure, solved point by point as :func:`tolerance` does."""
    counts = np.zeros(plan.total, int)
    for p in range(plan.total):
        at = mech.with_parameters(**{k: float(v[p]) for k, v in plan.points.items()})
        counts[p] = _cnmp_counts(at, input, output, stage_masses(at), mass_dev, factors)[0]
        if bar is not None:
            bar.update(mass_dev.shape[0])
    return counts


def _grid_notes(options: ToleranceOptions, plan: Plan, backend: str, chunk: int) -> list[str]:
    notes = _method_notes(options)
    if not options.stiffness_sigma:
        notes.append(
            f"the {plan.total} equilibria are solved once, along the grid in stacked blocks; the zeros of "
            f"the {plan.total * options.samples} sampled models are computed in batched chunks of up to "
            f"{chunk} ({backend} backend)"
        )
    return notes


def tolerance_grid(
    mech: Mechanism,
    input: str,
    output: str,
    operating: Mapping[str, Sequence[float]],
    options: ToleranceOptions,
    backend: str = "local",
    scheduler: str | None = None,
    client: Any = None,
    progress: bool | None = False,
    chunk_size: int | None = None,
) -> ToleranceGrid:
    """P(CNMP) over a grid of operating points, e.g. ``{"Xmso": …, "Ymso": …}``.

    The tolerance model and its draws are those of :func:`tolerance` (the
    same deviations at every point, so each grid point's counts equal
    ``tolerance`` at that operating point with the same seed, up to the
    solver's tolerance on the equilibrium).  Every parameter must be an
    operating-point parameter (:func:`flexnet.studies.sweep.operating_only_parameters`):
    then the mechanism is built once, its equilibria are solved once along
    the grid (stacked where the assembly stacks), and mass deviations are
    batched over samples and points in the sweep's chunks, run in-process or
    on Dask (``backend``, ``scheduler``, ``client`` as in
    :func:`flexnet.studies.sweep.sweep`).  Stiffness deviations are
    structural: solved per sample and point, in-process only.  ``chunk_size``
    bounds the models per chunk (default: the sweep's memory budget).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.studies import ToleranceOptions, tolerance_grid
    >>> mech = flexnet.load("mechanisms/xy_stage.yaml")
    >>> grid = {"Xmso": [0.0, 0.05], "Ymso": [0.0, 0.05]}
    >>> t = tolerance_grid(mech, "Fx", "Xms", grid, ToleranceOptions(mass_sigma=0.02, samples=50))
    >>> t.probability.shape
    (2, 2)
    """
    t0 = time.perf_counter()
    axes = _check_operating(mech, operating)
    plan = plan_points(mech, axes, None)
    mass_dev, factors = _draws(mech, options)
    if factors is not None and backend != "local":
        raise ModelError("stiffness deviations are solved per sample in-process: use the local backend")
    chunk = chunk_size or _chunk_size(mech.dof)
    bar = progress_bar(plan.total * options.samples, progress)
    try:
        if factors is not None:
            counts = _structural_counts(mech, input, output, plan, mass_dev, factors, bar)
        else:
            masses = stage_masses(mech) * (1.0 + mass_dev)
            if not np.all(masses > 0):
                raise ModelError("some mass samples are not positive")
            runner = _Runner(backend, scheduler, client)
            try:
                counts = _grid_counts(mech, input, output, plan, masses, runner, chunk, bar)
            finally:
                runner.close()
    finally:
        if bar is not None:
            bar.close()
    counts = counts.reshape(plan.shape)
    lower, upper = wilson_interval(counts, options.samples, options.confidence)
    return ToleranceGrid(
        operating_params=list(axes),
        operating_values=list(axes.values()),
        probability=counts / options.samples,
        lower=lower,
        upper=upper,
        counts=counts,
        options=options,
        elapsed_s=time.perf_counter() - t0,
        notes=_grid_notes(options, plan, backend, chunk),
    )
