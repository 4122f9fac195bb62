"""The stiffness of one stage at the operating point: the tangent stiffness
condensed onto the stage's coordinates.

With the file's loads and holding forces held constant, a small extra
generalized force δf on stage S's coordinates moves them by δu = Φ δf with
the compliance

    Φ = C_S K⁻¹ C_Sᵀ

(K the tangent stiffness over the independent coordinates, geometric
stiffness included; C_S the rows of the velocity map C for S's coordinates:
every other coordinate is free, the prescribed ones too, because their
holding forces stay constant).  The condensed stiffness is K_S = Φ⁻¹.

Units: entries between translations in m/N (compliance) and N/m
(stiffness); between a translation and a rotation in rad/N and N; between
rotations in rad/(N m) and N m/rad (:func:`flexnet.model.quantities.stiffness_unit`).

A direction along which an ideal (inextensible) flexure holds the stage is
rigid: Φ is singular there and K_S does not exist.  It is detected on the
scaled compliance R = D⁻¹ Φ D⁻¹, D = diag(√Φᵢᵢ), whose eigenvalues do not
depend on the units: an eigenvalue below :data:`RIGID_TOLERANCE` of R's
largest is a rigid direction.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel
from flexnet.model.quantities import stiffness_unit

__all__ = ["StageStiffness", "stage_stiffness", "RIGID_TOLERANCE"]

#: Relative eigenvalue of the scaled compliance below which a direction is rigid.
#: Real beams hold a stage along their axis with EA/L against 12 EI/L³ across it,
#: a ratio L²/T² ≈ 10⁴ … 10⁶ for flexures: far above 1/RIGID_TOLERANCE = 10¹⁰,
#: so only an inextensible (ideal) element makes a direction rigid.
RIGID_TOLERANCE = 1e-10


@dataclass
class StageStiffness:
    """The condensed stiffness and compliance of a stage.

    Attributes
    ----------
    stage
        The stage.
    coordinates
        Its coordinates (``S.x``, ``S.y`` and ``S.theta`` where it rotates).
    compliance
        Φ over ``coordinates`` [m/N, rad/N, rad/(N m)].
    stiffness
        K_S = Φ⁻¹ [N/m, N, N m/rad], or None when a direction is rigid.
    rigid_directions
        Unit vectors over ``coordinates`` along which the stage cannot move (rows).
    stable
        False when the tangent stiffness K is not positive definite (the
        operating point is unstable; Φ is then no compliance a test would measure).
    notes
        What a reader should know about the result.
    """

    stage: str
    coordinates: list[str]
    compliance: np.ndarray
    stiffness: np.ndarray | None
    rigid_directions: np.ndarray
    stable: bool = True
    notes: list[str] = field(default_factory=list)

    def unit(self, i: int, j: int) -> str:
        """The unit of stiffness entry (i, j)."""
        return stiffness_unit(self.coordinates[i], self.coordinates[j])

    def compliance_unit(self, i: int, j: int) -> str:
        """The unit of compliance entry (i, j)."""
        return _inverse_unit(self.unit(i, j))

    @property
    def diagonal_stiffness(self) -> dict[str, float]:
        """1/Φᵢᵢ by coordinate [N/m or N m/rad]: the stiffness of each coordinate with
        every other free (inf along a rigid coordinate)."""
        with np.errstate(divide="ignore"):
            return {c: float(1.0 / self.compliance[i, i]) for i, c in enumerate(self.coordinates)}


def _inverse_unit(unit: str) -> str:
    return {"N/m": "m/N", "N": "rad/N", "N m/rad": "rad/(N m)"}[unit]


def _stage_rows(model: LinearModel, stage: str) -> tuple[list[str], np.ndarray]:
    names = [c for c in model.coordinates if c.rpartition(".")[0] == stage]
    if not names:
        stages = sorted({c.rpartition(".")[0] for c in model.coordinates})
        raise ModelError(f"no stage `{stage}` with coordinates (stages: {', '.join(stages)})")
    index = {c: i for i, c in enumerate(model.coordinates)}
    return names, model.C[[index[c] for c in names]]


def _rigid(compliance: np.ndarray) -> np.ndarray:
    """Unit rows along which Φ vanishes (see the module notes)."""
    diagonal = np.sqrt(np.clip(np.diag(compliance), 0.0, None))
    held = diagonal <= RIGID_TOLERANCE * max(diagonal.max(initial=0.0), 1e-300)
    free = ~held
    rows = [np.eye(len(diagonal))[i] for i in np.flatnonzero(held)]
    if free.any():
        D = diagonal[free]
        R = compliance[np.ix_(free, free)] / np.outer(D, D)
        values, vectors = np.linalg.eigh(R)
        for k in np.flatnonzero(values < RIGID_TOLERANCE * values.max()):
            v = np.zeros(len(diagonal))
            v[free] = vectors[:, k] / D
            rows.append(v / np.linalg.norm(v))
    return np.array(rows).reshape(-1, len(diagonal))


def stage_stiffness(model: LinearModel, stage: str) -> StageStiffness:
    """The tangent stiffness and compliance of ``stage`` at the model's operating
    point, condensed onto its coordinates (see the module notes).

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.analysis.stiffness import stage_stiffness
    >>> s = stage_stiffness(flexnet.load("leaf_guide").linearize(), "stage")
    >>> s.coordinates
    ['stage.x', 'stage.y', 'stage.theta']
    >>> round(s.diagonal_stiffness["stage.y"])  # ≈ 2·12EI/L³ = 8400 N/m
    8400
    """
    names, rows = _stage_rows(model, stage)
    K = model.K
    eigenvalues = np.linalg.eigvalsh(K)
    if eigenvalues[0] == 0 or np.linalg.cond(K) > 1 / np.finfo(float).eps:
        raise ModelError(
            f"the tangent stiffness is singular at the operating point (condition number "
            f"{np.linalg.cond(K):.2g}): the mechanism is at a buckling or limit point, and has no compliance"
        )
    compliance = rows @ np.linalg.solve(K, rows.T)
    compliance = 0.5 * (compliance + compliance.T)
    rigid = _rigid(compliance)
    stable = bool(eigenvalues[0] > 0)
    notes = []
    if not stable:
        notes.append(
            "the tangent stiffness is not positive definite: the operating point is unstable (beyond "
            "buckling), and the stage's compliance is not what a test would measure"
        )
    stiffness = None
    if len(rigid):
        notes.append(
            f"stage {stage} is rigid along {len(rigid)} direction(s) of its coordinates (an ideal, "
            "inextensible flexure holds it): its stiffness there is unbounded; the compliance is exact"
        )
    else:
        stiffness = np.linalg.inv(compliance)
        stiffness = 0.5 * (stiffness + stiffness.T)
    return StageStiffness(stage, names, compliance, stiffness, rigid, stable, notes)
