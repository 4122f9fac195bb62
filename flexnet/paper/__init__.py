"""The paper (Cui, Okwudire & Awtar, J. Dyn. Sys. Meas. Control 139, 101001, 2017): its published numbers, ``reproduce`` and the sections beyond it.

:mod:`~flexnet.paper.published` holds the paper's numbers as data,
:mod:`~flexnet.paper.table2` its Table 2 evaluated on the model,
:mod:`~flexnet.paper.reproduce` the results of ``flexnet reproduce`` and
:mod:`~flexnet.paper.beyond` its sections beyond the paper,
:mod:`~flexnet.paper.out_of_plane` the cached out-of-plane study,
:mod:`~flexnet.paper.workspace_tolerance` the cached map of P(CNMP) over the XY
stage's workspace; ``cached/``
holds the cached finite-element and study results they quote.
"""

from flexnet.paper.published import (
    FIG1B_PHASE_DROPS,
    FIG5_DM23,
    FIG5_PHASE_DROP_DEG,
    FIG5_VALLEY_HZ,
    FIG5_Y1O,
    FIG6_CNMP_ONLY_FOR_POSITIVE_DM23,
    FIG7_CROSSING_HZ,
    FIG7_CROSSING_Y1O,
    FIG7_MODE3_AT_ORIGIN,
    SECONDARY_STAGES,
    TABLE1,
    TABLE1_COORDINATES,
    TABLE1_Y1O,
    TABLE2,
    TABLE3,
    Table1Case,
    Table2Row,
)

__all__ = [
    "FIG1B_PHASE_DROPS",
    "FIG5_DM23",
    "FIG5_PHASE_DROP_DEG",
    "FIG5_VALLEY_HZ",
    "FIG5_Y1O",
    "FIG6_CNMP_ONLY_FOR_POSITIVE_DM23",
    "FIG7_CROSSING_HZ",
    "FIG7_CROSSING_Y1O",
    "FIG7_MODE3_AT_ORIGIN",
    "SECONDARY_STAGES",
    "TABLE1",
    "TABLE1_COORDINATES",
    "TABLE1_Y1O",
    "TABLE2",
    "TABLE3",
    "Table1Case",
    "Table2Row",
]
