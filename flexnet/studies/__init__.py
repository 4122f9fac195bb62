"""Studies over many parameter points: batched sweeps and their backends, CNMP maps, veering, tolerance, asymmetry design, the onset study.

:mod:`~flexnet.studies.sweep` is the batched engine; each study has its module:
:mod:`~flexnet.studies.maps` (CNMP maps), :mod:`~flexnet.studies.mode_tracking`
(veering), :mod:`~flexnet.studies.monte_carlo` (tolerance, over one operating
parameter or a grid of them),
:mod:`~flexnet.studies.asymmetry` (asymmetry design),
:mod:`~flexnet.studies.onset` (does CNMP onset coincide with veering?) and
:mod:`~flexnet.studies.out_of_plane` (is out-of-plane motion negligible?).
"""

from flexnet.studies.asymmetry import AsymmetryDesign, design_asymmetry
from flexnet.studies.maps import CnmpMap, cnmp_map
from flexnet.studies.mode_tracking import Veering, mac, veering
from flexnet.studies.monte_carlo import (
    Tolerance,
    ToleranceGrid,
    ToleranceOptions,
    tolerance,
    tolerance_grid,
    toleranced_flexures,
    wilson_interval,
    with_flexure_stiffness,
)

__all__ = [
    "ToleranceOptions",
    "AsymmetryDesign",
    "design_asymmetry",
    "CnmpMap",
    "cnmp_map",
    "Tolerance",
    "tolerance",
    "ToleranceGrid",
    "tolerance_grid",
    "toleranced_flexures",
    "wilson_interval",
    "with_flexure_stiffness",
    "Veering",
    "mac",
    "veering",
]


def __getattr__(name: str):
    # Names that moved out of this package (deprecated paths, flexnet._compat).
    from flexnet import _compat

    return _compat.moved_attribute(__name__, name)
