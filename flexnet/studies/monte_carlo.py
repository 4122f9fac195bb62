"""The probability of CNMP zeros under random manufacturing deviations of stage
masses and flexure stiffnesses, with confidence intervals (Monte Carlo on the
batched sweep engine).

Parameters are in the file's units (SI, or fractions such as Y1o = Y/L).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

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
from flexnet.studies.sweep.batched import _group

__all__ = [
    "ToleranceOptions",
    "Tolerance",
    "tolerance",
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
