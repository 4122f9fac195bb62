"""CNMP maps: the discriminant D and the CNMP region of a channel over a
parameter grid (the paper's Fig. 6), on the batched sweep engine.

Parameters are in the file's units (SI, or fractions such as Y1o = Y/L).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from flexnet.model.mechanism import Mechanism
from flexnet.studies.sweep import (
    SweepResult,
    sweep,
)

__all__ = ["CnmpMap", "cnmp_map"]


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
        The underlying :class:`~flexnet.studies.sweep.SweepResult`.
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
        axes=dict(result.axes),
        discriminant=None if np.all(np.isnan(disc)) else disc,
        reliable=result.data["discriminant_reliable"].astype(bool),
        cnmp=cnmp,
        region=cnmp > 0,
        result=result,
    )
