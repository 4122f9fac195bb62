"""Eigenvalue loci along a parameter path: modes tracked by the modal assurance
criterion, the closest approach of a pair located and classified as veering
or crossing (the paper's Fig. 7).

Parameters are in the file's units; frequencies in Hz.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from flexnet import analysis
from flexnet.errors import ModelError
from flexnet.model.mechanism import Mechanism

__all__ = ["Veering", "veering", "mac"]

#: Relative gap (gap / mean frequency) below which a closest approach is a crossing.
CROSSING_TOLERANCE = 1e-3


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
        parameter=path_param,
        values=values,
        modes=(int(modes[0]), int(modes[1])),
        frequencies_hz=tracked_f,
        sorted_frequencies_hz=sorted_f,
        sorted_index=position,
        components=shapes[:, :, [i, j]],
        independent=list(independent),
        minimum_parameter=p_min,
        minimum_gap_hz=gap_min,
        minimum_frequency_hz=mean_f,
        kind=kind,
        swapped=swapped,
        xatol=xatol,
        notes=notes,
    )
