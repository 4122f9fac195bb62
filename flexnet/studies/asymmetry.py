"""The intentional mass offset that keeps the probability of CNMP zeros below a
target over an operating range (the paper's design insight: an asymmetric
design avoids CNMP zeros).

Parameters are in the file's units (SI, or fractions such as Y1o = Y/L).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.mechanism import Mechanism
from flexnet.studies.monte_carlo import (
    Tolerance,
    ToleranceOptions,
    _cnmp_counts,
    _draws,
    _method_notes,
    tolerance,
    wilson_interval,
)
from flexnet.studies.sweep import (
    stage_masses,
)

__all__ = ["AsymmetryDesign", "design_asymmetry"]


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


@dataclass
class _Search:
    """What every candidate offset is judged against: the channel, the operating
    range, the target and the one set of random deviations all candidates share."""

    mech: Mechanism
    input: str
    output: str
    operating_param: str
    values: np.ndarray
    options: ToleranceOptions
    target: float
    mass_dev: np.ndarray
    factors: np.ndarray | None

    def worst_upper(self, offsets: Mapping[str, np.ndarray]) -> np.ndarray:
        """Worst (over the operating values) upper bound of P(CNMP) per offset point (flat)."""
        return _worst_upper(self, offsets)

    def checked(self, candidate: dict[str, float]) -> Tolerance:
        """A fresh-seed tolerance study of the design ``candidate``."""
        at = self.mech.with_parameters(**candidate)
        return tolerance(
            at, self.input, self.output, self.operating_param, self.values, self.options.reseeded()
        )


def _worst_upper(search: _Search, offsets: Mapping[str, np.ndarray]) -> np.ndarray:
    """Worst upper CI bound over the operating values for each offset point (flat)."""
    mech, input, output = search.mech, search.input, search.output
    mass_dev, factors = search.mass_dev, search.factors
    names = list(offsets)
    points = {k: v.ravel() for k, v in zip(names, np.meshgrid(*offsets.values(), indexing="ij"))}
    total = next(iter(points.values())).size
    from flexnet.studies.sweep import mass_only_parameters

    mass_only = set(names) <= mass_only_parameters(mech)
    worst = np.zeros(total)
    n = mass_dev.shape[0]
    for value in search.values:
        at = mech.with_parameters(**{search.operating_param: float(value)})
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
        worst = np.maximum(worst, wilson_interval(counts, n, search.options.confidence)[1])
    return worst


def _offset_grid(mech: Mechanism, offsets: Mapping[str, Sequence[float]]) -> dict[str, np.ndarray]:
    grid = {k: np.asarray(list(v), float) for k, v in offsets.items()}
    if not grid:
        raise ModelError("give at least one offset parameter")
    for name in grid:
        if name not in mech.parameters:
            raise ModelError(f"no parameter `{name}` (declared: {', '.join(sorted(mech.parameters))})")
    return grid


def _choose(
    search: _Search, grid: dict[str, np.ndarray], feasible: np.ndarray, notes: list[str]
) -> tuple[dict[str, float] | None, tuple | None, Tolerance | None]:
    """The feasible candidate nearest the nominal offset that passes the fresh-seed
    check: (candidate, its grid index, the check), or Nones."""
    mesh = np.stack(np.meshgrid(*grid.values(), indexing="ij"), axis=-1)  # shape × names
    norms = np.where(feasible, np.linalg.norm(mesh, axis=-1), np.inf)
    for flat in np.argsort(norms, axis=None, kind="stable"):
        index = np.unravel_index(flat, feasible.shape)
        if not feasible[index]:
            break
        candidate = {k: float(mesh[index][a]) for a, k in enumerate(grid)}
        check = search.checked(candidate)
        if check.upper.max() < search.target:
            return candidate, index, check
        notes.append(
            f"candidate {candidate} passed the search but not the fresh-seed check "
            f"(upper bound {check.upper.max():.3g}): moved further from the boundary"
        )
    return None, None, None


def _refined_boundary(
    search: _Search, name: str, axis: np.ndarray, feasible: np.ndarray, good: float, tolerance: float
) -> float:
    """Bisect between the chosen offset and the nearest infeasible candidate of a
    one-parameter search, to ``tolerance``: the feasibility boundary."""
    bad = min(axis[~feasible.ravel()], key=lambda x: abs(x - good))
    a, b = good, bad
    while abs(b - a) > tolerance:
        mid = 0.5 * (a + b)
        if search.worst_upper({name: np.array([mid])})[0] < search.target:
            a = mid
        else:
            b = mid
    return 0.5 * (a + b)


def design_asymmetry(
    mech: Mechanism,
    input: str,
    output: str,
    offsets: Mapping[str, Sequence[float]],
    operating_param: str,
    operating_values: Sequence[float],
    options: ToleranceOptions,
    target: float = 0.01,
    refine_tolerance: float = 1e-3,
) -> AsymmetryDesign:
    """Find the intentional offset(s) that keep P(CNMP) below ``target``.

    A candidate is feasible when the upper confidence bound of P(CNMP) stays
    below ``target`` at every operating value, for the tolerance ``options``
    (as in :func:`~flexnet.studies.monte_carlo.tolerance`, with the same random
    deviations for every candidate).  The chosen design is the feasible
    candidate nearest the nominal (zero) offset — the smallest intentional
    asymmetry — that also passes a fresh-seed tolerance check (the ``check``;
    candidates failing it are skipped, see ``notes``); with one offset
    parameter the feasibility boundary next to it is refined by bisection to
    ``refine_tolerance``.  The margin is the distance from the chosen offset
    to that boundary (the nearest infeasible candidate otherwise).

    Parameters
    ----------
    offsets
        Offset parameter → candidate values (e.g. ``{"dm23": np.linspace(-0.2, 0, 21)}``).
    operating_param, operating_values
        The operating range (e.g. ``Y1o``, a fraction of L).
    options
        The tolerance and its sampling (:class:`~flexnet.studies.monte_carlo.ToleranceOptions`).

    Examples
    --------
    >>> import flexnet, numpy as np
    >>> from flexnet.studies import ToleranceOptions, design_asymmetry
    >>> d = design_asymmetry(flexnet.load("mechanisms/sr4dof.yaml"), "P", "X1",
    ...     {"dm23": np.linspace(-0.2, 0.0, 11)}, "Y1o", np.linspace(0, 0.1, 6),
    ...     ToleranceOptions(mass_sigma=0.01, samples=400))
    >>> d.chosen["dm23"] < 0
    True
    """
    t0 = time.perf_counter()
    grid = _offset_grid(mech, offsets)
    values = np.asarray(list(operating_values), float)
    search = _Search(mech, input, output, operating_param, values, options, target, *_draws(mech, options))
    shape = tuple(v.size for v in grid.values())
    worst_upper = search.worst_upper(grid).reshape(shape)
    feasible = worst_upper < target
    notes = _method_notes(options)
    chosen, index, check = _choose(search, grid, feasible, notes) if np.any(feasible) else (None, None, None)
    boundary = margin = None
    if chosen is None:
        notes.append(
            "no candidate offset keeps P(CNMP) below the target (and passes the check): widen the search"
        )
    elif not np.all(feasible):
        mesh = np.stack(np.meshgrid(*grid.values(), indexing="ij"), axis=-1)
        margin = float(np.linalg.norm(mesh[~feasible] - mesh[index], axis=-1).min())
        if len(grid) == 1:
            ((name, axis),) = grid.items()
            boundary = {name: _refined_boundary(search, name, axis, feasible, chosen[name], refine_tolerance)}
            margin = abs(chosen[name] - boundary[name])
    return AsymmetryDesign(
        offsets=grid,
        operating_param=operating_param,
        operating_values=values,
        target=target,
        worst_upper=worst_upper,
        feasible=feasible,
        chosen=chosen,
        boundary=boundary,
        margin=margin,
        check=check,
        elapsed_s=time.perf_counter() - t0,
        notes=notes,
    )
