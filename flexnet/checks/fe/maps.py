"""CNMP maps of the beam finite-element model (:mod:`flexnet.checks.fe`) over a
parameter grid, their band edges, and the cached map of the SR4DOF.

Every point of a map is a full FE solution: the mechanism with the point's
parameters (``mech.with_parameters``; beam mass comes from the file, e.g.
the shipped SR4DOF's ``rho``), its operating point, its linearization and
the channel's zeros (:func:`flexnet.checks.fe.modes.fe_zeros`), counted in the band
the lumped model describes at that point
(:func:`flexnet.checks.fe.compare.band_edge`).  Consecutive points that differ only
in stage masses share the FE operating point and tangent.

An FE point costs ~0.5-1 s, so the 21 × 11 map of the SR4DOF takes minutes:
``python benchmarks/fe_cnmp_map.py`` computes it and writes the package data
file read by :func:`cached_cnmp_map`.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from flexnet.checks.fe.compare import band_edge, fe_mode_match, lumped_modes
from flexnet.checks.fe.linear import FELinear, solve
from flexnet.checks.fe.model import AXIAL_STIFFNESS_RATIO, ELEMENTS_PER_BEAM
from flexnet.checks.fe.modes import FEZeros, fe_zeros
from flexnet.checks.fe.parts import fe_parts
from flexnet.checks.fe.statics import LOAD_STEPS
from flexnet.model.fe_description import FEParts

if TYPE_CHECKING:
    from flexnet.model.mechanism import Mechanism

__all__ = [
    "FECnmpMap",
    "fe_point_zeros",
    "fe_cnmp_map",
    "cnmp_bands",
    "cache_versions",
]


@dataclass
class FECnmpMap:
    """FE CNMP zeros of a channel over a parameter grid.

    Attributes
    ----------
    axes
        Parameter → values (grid order; the last axis varies fastest).
    cnmp
        FE CNMP zeros in the band at each point (grid shape).
    band_edge_hz
        The band edge at each point [Hz] (grid shape; see
        :func:`flexnet.checks.fe.compare.band_edge`).
    zeros_hz
        The FE zeros s/2π [Hz] in the band, one array per point (flat grid order).
    elapsed_s
        Wall time [s].
    """

    axes: dict[str, np.ndarray]
    cnmp: np.ndarray
    band_edge_hz: np.ndarray
    zeros_hz: list[np.ndarray]
    elapsed_s: float


class _PointZeros:
    """FE zeros at parameter points of one mechanism, reusing the operating
    point and K of the previous point when only stage masses changed."""

    def __init__(self, mech, input, output, elements_per_beam, axial_stiffness_ratio, steps):
        self.mech, self.input, self.output = mech, input, output
        self.settings = (elements_per_beam, axial_stiffness_ratio, steps)
        self.last: tuple[FEParts, FELinear] | None = None

    def linearization(self, parts: FEParts) -> FELinear:
        key = parts.with_unit_stage_masses()
        if self.last is not None and self.last[0] == key:
            return self.last[1].with_stage_masses(parts)
        elements, _, steps = self.settings
        _, lin = solve(parts, elements, steps)
        self.last = (key, lin)
        return lin

    def __call__(self, point: dict[str, float]) -> FEZeros:
        mech = self.mech.with_parameters(**point)
        lin = self.linearization(fe_parts(mech, self.settings[1]))
        lumped_hz, lumped_shapes = lumped_modes(mech.linearize())
        edge = band_edge(lumped_hz, fe_mode_match(mech, lin, lumped_hz, lumped_shapes))
        return fe_zeros(lin, self.input, self.output, edge)


def fe_point_zeros(
    mech: Mechanism,
    input: str,
    output: str,
    point: dict[str, float],
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
) -> FEZeros:
    """The FE zeros of one point of :func:`fe_cnmp_map` (same arguments)."""
    return _PointZeros(mech, input, output, elements_per_beam, axial_stiffness_ratio, steps)(point)


def fe_cnmp_map(
    mech: Mechanism,
    input: str,
    output: str,
    grid: dict[str, Iterable[float]],
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
    progress: Callable[[int, int], None] | None = None,
) -> FECnmpMap:
    """FE CNMP zero counts of ``input`` → ``output`` over a parameter grid.

    Each point is ``mech.with_parameters(**point)`` (pass fixed parameters,
    such as a beam density, through ``mech``: ``mech.with_parameters(rho=2700)``),
    solved by the beam FE model and its zeros found by
    :func:`flexnet.checks.fe.modes.fe_zeros` in the band of the lumped model at that
    point.  Consecutive points that differ only in stage masses share the FE
    operating point and tangent.

    Parameters
    ----------
    progress
        Called as ``progress(done, total)`` after each point.
    """
    t0 = time.perf_counter()
    axes = {k: np.asarray(list(v), float) for k, v in grid.items()}
    points = [dict(zip(axes, map(float, values))) for values in itertools.product(*axes.values())]
    at = _PointZeros(mech, input, output, elements_per_beam, axial_stiffness_ratio, steps)
    results = []
    for k, point in enumerate(points, start=1):
        results.append(at(point))
        if progress is not None:
            progress(k, len(points))
    shape = tuple(v.size for v in axes.values())
    return FECnmpMap(
        axes=axes,
        cnmp=np.array([z.cnmp for z in results]).reshape(shape),
        band_edge_hz=np.array([z.band_edge_hz for z in results]).reshape(shape),
        zeros_hz=[z.zeros_hz for z in results],
        elapsed_s=time.perf_counter() - t0,
    )


def cnmp_bands(values, counts, count_at, tolerance: float) -> list[tuple[float, float]]:
    """Intervals of a parameter where a channel has CNMP zeros, edges refined.

    Parameters
    ----------
    values, counts
        Sampled parameter values (ascending) and the CNMP count at each.
    count_at
        ``count_at(value)`` → the CNMP count at any value.
    tolerance
        Each edge between two samples of different state is bisected until
        its bracket is narrower than ``tolerance``; an edge at the ends of
        ``values`` is reported there unrefined.

    Returns
    -------
    list of (low, high)
        The bands, each edge the middle of its final bracket.
    """
    inside = np.asarray(counts) > 0
    values = np.asarray(values, float)
    bands: list[tuple[float, float]] = []
    k = 0
    while k < values.size:
        if not inside[k]:
            k += 1
            continue
        end = k
        while end + 1 < values.size and inside[end + 1]:
            end += 1
        low = values[0] if k == 0 else _edge(values[k - 1], values[k], count_at, tolerance)
        high = (
            values[-1] if end == values.size - 1 else _edge(values[end + 1], values[end], count_at, tolerance)
        )
        bands.append((float(low), float(high)))
        k = end + 1
    return bands


def _edge(outside: float, inside: float, count_at, tolerance: float) -> float:
    """Bisect between a value without and one with CNMP zeros."""
    while abs(inside - outside) > tolerance:
        middle = 0.5 * (inside + outside)
        if count_at(middle) > 0:
            inside = middle
        else:
            outside = middle
    return 0.5 * (inside + outside)


def cache_versions() -> dict[str, str]:
    """The versions of Python, flexnet, numpy, scipy and OpenSeesPy, which a cache
    of computed results records beside them ("unknown" for a package not installed)."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    from flexnet import __version__

    out = {"python": platform.python_version(), "flexnet": __version__, "numpy": np.__version__}
    for package in ("openseespy", "scipy"):
        try:
            out[package] = version(package)
        except PackageNotFoundError:
            out[package] = "unknown"
    return out
