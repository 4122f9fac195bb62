"""The paper's published numbers, as data (evaluated against the model in
:mod:`flexnet.studies` and the tests).

Source: L. Cui, C. Okwudire, S. Awtar, "Modeling Complex Nonminimum Phase
Zeros in Flexure Mechanisms", J. Dyn. Sys., Meas., Control 139, 101001
(2017).  Every constant below cites the table, figure or passage it comes
from; values are as printed (rounded as printed), never tuned.  Fractions of
the beam length L are stored as fractions (0.05 for 5 % of L), mass
deviations as fractions (0.05 for +5 %).

These numbers are what the model is compared against (``tests/``,
``docs/paper-comparison.md``); the model itself never reads them.

Examples
--------
>>> from flexnet import paper
>>> paper.TABLE1[0.05].frequencies_hz
(18.2, 27.6, 150.1, 153.9)
>>> [row.phase_drop_deg for row in paper.TABLE2]
[0.0, 360.0, 720.0]
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "TABLE1_Y1O",
    "TABLE1_COORDINATES",
    "Table1Case",
    "TABLE1",
    "Table2Row",
    "TABLE2",
    "SECONDARY_STAGES",
    "TABLE3",
    "FIG1B_PHASE_DROPS",
    "FIG5_Y1O",
    "FIG5_DM23",
    "FIG5_PHASE_DROP_DEG",
    "FIG5_VALLEY_HZ",
    "FIG6_CNMP_ONLY_FOR_POSITIVE_DM23",
    "FIG7_CROSSING_Y1O",
    "FIG7_CROSSING_HZ",
    "FIG7_MODE3_AT_ORIGIN",
]


# ------------------------------------------------------------------ Table 1
#: Table 1 caption: "Eigenvectors of the SR4DOF mechanism at operating point
#: Y1o = 5 % of L".
TABLE1_Y1O = 0.05
#: Rows of Table 1: the components of each eigenvector.
TABLE1_COORDINATES = ("x1", "y1", "y2", "y3")


@dataclass(frozen=True)
class Table1Case:
    """One half of Table 1: natural frequencies and eigenvectors at one Δm23.

    Attributes
    ----------
    dm23
        Mass asymmetry Δm23 = m2/m3 - 1 (fraction).
    frequencies_hz
        f1..f4 [Hz] as printed (one decimal).
    shapes
        Eigenvectors as printed: ``shapes[i][j]`` is component
        ``TABLE1_COORDINATES[i]`` of mode j+1 (rows x1, y1, y2, y3; columns
        modes 1-4), unit norm to the printed four decimals.
    """

    dm23: float
    frequencies_hz: tuple[float, float, float, float]
    shapes: tuple[tuple[float, ...], ...]

    def shape_matrix(self) -> np.ndarray:
        """``shapes`` as a 4 × 4 array (rows x1, y1, y2, y3; columns modes)."""
        return np.array(self.shapes, dtype=float)


#: Table 1, keyed by Δm23.  Transcribed row by row from the table (the
#: text's minus signs are a special character there; "-0.0000" is kept as 0).
#: Note: in the Δm23 = 5 % half, mode 1's y2 and y3 carry the opposite signs
#: of the Δm23 = 0 half (-0.0068, +0.0068 against +0.0068, -0.0068) while
#: x1 keeps its sign; with them as printed mode 1 is not stiffness-orthogonal
#: to modes 3 and 4 (cosines ≈ 0.02 against ≤ 2e-4 for every other pair), so
#: those two signs look like a slip in the table.  They are kept as printed.
TABLE1: dict[float, Table1Case] = {
    0.0: Table1Case(
        dm23=0.0,
        frequencies_hz=(18.2, 27.6, 153.2, 154.3),
        shapes=(
            (0.9999, 0.0, -0.0231, 0.0),  # x1
            (0.0, 0.8075, 0.0, 0.0481),  # y1
            (0.0068, 0.4171, -0.7069, -0.7063),  # y2
            (-0.0068, 0.4171, 0.7069, -0.7063),  # y3
        ),
    ),
    0.05: Table1Case(
        dm23=0.05,
        frequencies_hz=(18.2, 27.6, 150.1, 153.9),
        shapes=(
            (0.9999, 0.0, -0.0189, -0.0139),  # x1
            (0.0, 0.8073, 0.0294, -0.0387),  # y1
            (-0.0068, 0.4176, -0.9845, 0.1384),  # y2
            (0.0068, 0.4169, 0.1718, 0.9895),  # y3
        ),
    ),
}


# ------------------------------------------------------------------ Table 2
#: The eight secondary stages of the XY stage (Sec. 4.3, Fig. 1(a)).  Which
#: physical DPFM each letter names is the paper's Fig. 1(a), which is not in
#: its text; ``mechanisms/xy_stage.yaml`` uses this project's labelling
#: (docs/theory.md, section 11, XY stage).
SECONDARY_STAGES = ("a", "b", "c", "d", "e", "f", "g", "h")


@dataclass(frozen=True)
class Table2Row:
    """One row of Table 2, "Deviations of masses that cause different phase drops".

    Attributes
    ----------
    phase_drop_deg
        The phase drop the paper's model predicts for the row [deg].
    Ymso
        Operating point Y of the motion stage, as a fraction of L (the
        table gives % of L).
    deviations
        Secondary-mass deviations a..h as fractions (the table gives %).
    """

    phase_drop_deg: float
    Ymso: float
    deviations: dict[str, float] = field(default_factory=dict)

    def parameters(self) -> dict[str, float]:
        """Parameters of ``mechanisms/xy_stage.yaml`` for this row (``Ymso``, ``dma``..``dmh``)."""
        return {"Ymso": self.Ymso, **{f"dm{s}": self.deviations[s] for s in SECONDARY_STAGES}}


def _row(phase_drop_deg: float, ymso_percent: float, percents: tuple[float, ...]) -> Table2Row:
    # round(…, 10): 4.88 % is stored as 0.0488, not 0.048799999999999996
    return Table2Row(
        phase_drop_deg,
        round(ymso_percent / 100, 10),
        {s: round(p / 100, 10) for s, p in zip(SECONDARY_STAGES, percents, strict=True)},
    )


#: Table 2: phase drop [deg], Yms [% of L], deviations of ma..mh [%].
TABLE2: tuple[Table2Row, ...] = (
    _row(0.0, 0.0, (0, 0, 0, 0, 0, 0, 0, 0)),
    _row(360.0, 4.88, (-8.16, 13.10, 8.57, -13.21, -13.24, 0.66, -4.80, -13.12)),
    _row(720.0, 9.54, (8.47, 12.08, -14.19, -12.78, 6.59, -2.42, 14.97, 5.14)),
)


# ------------------------------------------------------------------ Table 3
#: Table 3 "Dimensions and physical parameters" (SI units).  E is the
#: tabulated Young's modulus; docs/theory.md (section 2, the bending modulus)
#: explains why the model uses the plate modulus E/(1 - ν²) for these wide beams.
TABLE3: dict[str, float] = {
    "L": 47.5e-3,  # beam length [m]
    "H": 25e-3,  # beam height [m]
    "T": 0.625e-3,  # beam thickness [m]
    "E": 6.9e10,  # Young's modulus, aluminium [N/m²]
    "I": 0.509e-12,  # second moment of area [m⁴]
    "nu": 0.33,  # Poisson's ratio
    "m1": 0.284,  # motion stage mass [kg]
    "m2": 0.018,  # secondary stage masses m2, m3 [kg]
    "m4": 0.177,  # intermediate stage masses m4, m5 [kg]
    "k4": 4.4e3,  # spring stiffness k4, k5 [N/m]
}


# ------------------------------------------------------- quoted figure values
#: Fig. 1(b) and Sec. 1: measured Fx → Xms response of the XY stage; extra
#: phase drop near 150 Hz [deg] at Yms = 0, 1.5 and 3 mm (keys in m).
FIG1B_PHASE_DROPS: dict[float, float] = {0.0: 0.0, 1.5e-3: 360.0, 3.0e-3: 720.0}

#: Fig. 5: G(s) = X1/P of the SR4DOF for Y1o = 0 .. 5 % of L ...
FIG5_Y1O = (0.0, 0.01, 0.02, 0.03, 0.04, 0.05)
#: ... in two panels, Δm23 = 0 and 5 %.
FIG5_DM23 = (0.0, 0.05)
#: Sec. 4.1, observation (3) on Fig. 5: "A 360 deg phase drop is observed at
#: around 150 Hz in the asymmetric case (Δm23 = 5 %) when Y1o = 5 % but not
#: in a symmetric case".  The text names no other curve with a drop, so the
#: others are recorded as 0 (read from the text, not from the figure).
FIG5_PHASE_DROP_DEG: dict[tuple[float, float], float] = {
    (y, dm): (360.0 if (y, dm) == (0.05, 0.05) else 0.0) for dm in FIG5_DM23 for y in FIG5_Y1O
}
#: Sec. 4.1: the valley (complex zeros) of Fig. 5 lies "in this frequency
#: region (≈153 Hz)".
FIG5_VALLEY_HZ = 153.0

#: Sec. 4.2 on Fig. 6 (contour map of D): CNMP zeros (D < 0) arise in
#: ranges of Y1o when m2 > m3, "if m2 < m3, then the entire operating range
#: is free of CNMP zeros".
FIG6_CNMP_ONLY_FOR_POSITIVE_DM23 = True

#: Sec. 5 on Fig. 7(a): with Δm23 = 0 the loci of modes 3 and 4 "intersect
#: with each other at a frequency of 153 Hz and Y1o = 6.6 %".
FIG7_CROSSING_Y1O = 0.066
FIG7_CROSSING_HZ = 153.0
#: Sec. 5 on Fig. 7(b): "When Δm23 = 0 and Y1o = 0, y2 is 0.7 and y3 is
#: -0.7" in the third mode.
FIG7_MODE3_AT_ORIGIN: dict[str, float] = {"y2": 0.7, "y3": -0.7}
