"""The paper's Table 2 evaluated on the model: the XY stage's phase drops for
the paper's secondary-mass deviations, predicted from the zeros and read off
the damped response.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike

import numpy as np

from flexnet import analysis
from flexnet.model.mechanism import load
from flexnet.paper import published as paper

__all__ = ["Table2Result", "table2_phase_drops"]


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
        One per row of :data:`flexnet.paper.published.TABLE2`, in order.

    Examples
    --------
    >>> from flexnet.paper.table2 import table2_phase_drops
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
