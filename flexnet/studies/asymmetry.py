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


def _worst_upper(mech, input, output, offsets, operating_param, values, mass_dev, factors, confidence):
    """Worst upper CI bound over the operating values for each offset point (flat)."""
    names = list(offsets)
    points = {k: v.ravel() for k, v in zip(names, np.meshgrid(*offsets.values(), indexing="ij"))}
    total = next(iter(points.values())).size
    from flexnet.studies.sweep import mass_only_parameters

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
