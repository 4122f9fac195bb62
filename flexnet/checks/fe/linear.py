"""The FE model linearized at its operating point.

At that state the tangent stiffness K_t (for corotational elements it
includes the geometric stiffness of the axial forces) is read from OpenSees
(:func:`linearize`).  With massless beams the beam-interior DOFs carry no
mass and no force and are condensed out exactly, leaving K over the stage
coordinates with the diagonal stage masses; with beam mass they cannot be,
and the full pencil (K_t, M) over every free DOF is used.

In space the stage masses are 6×6 blocks, mass on x, y, z and the full 3×3
inertia on the rotations (:func:`coordinate_mass_matrix`), and a beam's
consistent mass is that of a spatial Bernoulli beam with torsional rotary
inertia (:func:`flexnet.checks.fe.spatial.element_mass`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from flexnet.errors import ModelError
from flexnet.model.fe_description import (
    FEChannel,
    FEParts,
)

if TYPE_CHECKING:
    pass
from flexnet.checks.fe import spatial
from flexnet.checks.fe.model import ELEMENTS_PER_BEAM, FEModel, _BeamElement, build_fe_model, opensees
from flexnet.checks.fe.statics import (
    LOAD_STEPS,
    FEState,
    _coordinate_equations,
    _full_tangent,
    solve_operating_point,
    tangent_stiffness,
)

__all__ = [
    "FELinear",
    "mass_matrix",
    "consistent_beam_mass",
    "coordinate_masses",
    "coordinate_mass_matrix",
    "linearize",
    "solve",
]


@dataclass
class FELinear:
    """The FE model linearized at its operating point: M ẍ + K x = Q f, y = c x.

    Attributes
    ----------
    K
        Tangent stiffness [N/m, N/rad, N m/rad] (symmetric).
    M
        Mass matrix [kg, kg m, kg m²].
    coordinates
        Names of the stage coordinates.
    index
        Row of each coordinate in ``K`` and ``M``.
    condensed
        True: K is condensed onto the coordinates (massless beams) and
        ``index`` is 0…n-1; False: K and M span every free DOF of the model.
    parts
        What the model was built from (its channels).
    """

    K: np.ndarray
    M: np.ndarray
    coordinates: list[str]
    index: np.ndarray
    condensed: bool
    parts: FEParts

    def _vector(self, ch: FEChannel) -> np.ndarray:
        v = np.zeros(self.K.shape[0])
        for axis, component in zip(self.parts.axes, ch.direction):
            name = f"{ch.stage}.{axis}"
            if component and name in self.coordinates:  # a component on a bearing goes into it
                v[self.index[self.coordinates.index(name)]] = component
        return v

    def input_vector(self, name: str) -> np.ndarray:
        """Q of input ``name``: its unit force [N] and moment [N m] (in space:
        forces and moments) on the stage node."""
        return self._vector(self.parts.channel("input", name))

    def output_row(self, name: str) -> np.ndarray:
        """c of output ``name``: direction · (x, y, θ) of its stage node (in
        space: · (x, y, z, rx, ry, rz))."""
        return self._vector(self.parts.channel("output", name))

    def with_stage_masses(self, parts: FEParts) -> FELinear:
        """The same linearization for ``parts`` that differ from this one's
        only in stage masses and inertias (the operating point, K and the
        beam mass do not depend on them): M gains the differences."""
        if parts.with_unit_stage_masses() != self.parts.with_unit_stage_masses():
            raise ModelError("the parts differ in more than stage masses", file=parts.file)
        M = self.M.copy()
        rows = self.index
        change = coordinate_mass_matrix(parts) - coordinate_mass_matrix(self.parts)
        for i, j in zip(*np.nonzero(change)):
            M[rows[i], rows[j]] += change[i, j]
        return FELinear(
            K=self.K,
            M=M,
            coordinates=self.coordinates,
            index=self.index,
            condensed=self.condensed,
            parts=parts,
        )


def _stage_axes(parts: FEParts) -> list[tuple[str, int]]:
    """(stage, index of the suffix in ``parts.axes``) of each coordinate."""
    out = []
    for c in parts.coordinates:
        stage, _, axis = c.rpartition(".")
        out.append((stage, parts.axes.index(axis)))
    return out


def coordinate_mass_matrix(parts: FEParts) -> np.ndarray:
    """The stage mass matrix over the coordinates [kg, kg m²]: each stage's
    :meth:`~flexnet.model.fe_description.FEStage.mass_matrix` (diagonal in
    the plane; in space the full 3×3 inertia on the rotations), zero between
    stages."""
    blocks = {s.name: s.mass_matrix(parts.space) for s in parts.stages}
    where = _stage_axes(parts)
    M = np.zeros((len(where), len(where)))
    for i, (stage_i, a) in enumerate(where):
        for j, (stage_j, b) in enumerate(where):
            if stage_i == stage_j:
                M[i, j] = blocks[stage_i][a, b]
    return M


def coordinate_masses(parts: FEParts) -> np.ndarray:
    """Mass [kg] (or inertia [kg m²] for a rotation; in space the diagonal
    of the inertia matrix) of each coordinate's stage: the diagonal of
    :func:`coordinate_mass_matrix`."""
    return np.diag(coordinate_mass_matrix(parts)).copy()


def consistent_beam_mass(mass_per_length: float, length: float) -> np.ndarray:
    """The consistent mass matrix of a Bernoulli beam element [kg, kg m, kg m²].

    Local DOFs (u₁, v₁, θ₁, u₂, v₂, θ₂) (axial, transverse, rotation); linear
    axial and cubic Hermite transverse shape functions, no rotary inertia:
    M = ρAℓ/420 · [[140, 0, 0, 70, 0, 0], [0, 156, 22ℓ, 0, 54, -13ℓ],
    [0, 22ℓ, 4ℓ², 0, 13ℓ, -3ℓ²], …] (symmetric).

    Examples
    --------
    >>> m = consistent_beam_mass(2.0, 0.5)
    >>> round(float(m[[0, 3]][:, [0, 3]].sum()), 12), round(float(m[[1, 4]][:, [1, 4]].sum()), 12)
    (1.0, 1.0)
    """
    m, ell = mass_per_length * length / 420.0, length
    M = np.zeros((6, 6))
    M[0, 0] = M[3, 3] = 140.0
    M[0, 3] = 70.0
    M[1, 1] = M[4, 4] = 156.0
    M[1, 4] = 54.0
    M[2, 2] = M[5, 5] = 4.0 * ell**2
    M[2, 5] = -3.0 * ell**2
    M[1, 2] = 22.0 * ell
    M[4, 5] = -22.0 * ell
    M[1, 5] = -13.0 * ell
    M[2, 4] = 13.0 * ell
    return m * (M + np.triu(M, 1).T)


def _offset_map(offset) -> np.ndarray:
    """Node (u, v, θ) → element end (u, v, θ) through a rigid offset r [m],
    to first order in θ as OpenSees's corotational transformation has it."""
    return np.array([[1.0, 0.0, -offset[1]], [0.0, 1.0, offset[0]], [0.0, 0.0, 1.0]])


def _element_mass(ops, e: _BeamElement) -> tuple[np.ndarray, list[int]]:
    """Global mass matrix of element ``e`` over its two nodes, and their equations."""
    if len(e.offset_i) == 3:
        ends = [
            (ops.nodeCoord(node), ops.nodeDisp(node), np.asarray(offset, float))
            for node, offset in ((e.i, e.offset_i), (e.j, e.offset_j))
        ]
        M = spatial.element_mass(ends, e.mass_per_length, e.polar_mass_per_length, e.length)
        return M, [*ops.nodeDOFs(e.i), *ops.nodeDOFs(e.j)]
    ends = []
    for node, offset in ((e.i, e.offset_i), (e.j, e.offset_j)):
        u = np.array(ops.nodeDisp(node), float)
        T = _offset_map(offset)
        ends.append(np.array(ops.nodeCoord(node), float) + offset + (T @ u)[:2])
    c, s = (ends[1] - ends[0]) / np.linalg.norm(ends[1] - ends[0])  # current chord frame
    R = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    B = scipy.linalg.block_diag(R @ _offset_map(e.offset_i), R @ _offset_map(e.offset_j))
    M = B.T @ consistent_beam_mass(e.mass_per_length, e.length) @ B
    return M, [*ops.nodeDOFs(e.i), *ops.nodeDOFs(e.j)]


def mass_matrix(fe: FEModel) -> np.ndarray:
    """The mass matrix over every free DOF at the current state [kg, kg m, kg m²].

    Stage masses on their nodes' X and Y (in space X, Y, Z) and inertias on
    their rotations (:func:`coordinate_mass_matrix`),
    plus, for every beam element with mass, the consistent mass
    (:func:`consistent_beam_mass`) in the element's current chord frame,
    mapped to the nodes through the rigid offsets.  Assembled here rather
    than taken from OpenSees (whose ``-cMass`` uses the rest frame and
    ignores the offsets), so that a rotating stage feels the mass at its
    beams' attachment points; where no offset rotates and the beams are
    straight the two are the same matrix (tests/test_fe_beam_mass.py).
    Call after :func:`tangent_stiffness` or :func:`linearize`, which number
    the equations.  In space the beam mass is that of
    :func:`flexnet.checks.fe.spatial.element_mass`, mapped through the rigid
    links onto the stage nodes.
    """
    ops = opensees()
    size = ops.systemSize()
    M = np.zeros((size, size))
    rows = _coordinate_equations(ops, fe)
    M[np.ix_(rows, rows)] += coordinate_mass_matrix(fe.parts)
    for e in fe.elements:
        if e.mass_per_length <= 0:
            continue
        Me, eq = _element_mass(ops, e)
        keep = [k for k, q in enumerate(eq) if q >= 0]
        M[np.ix_([eq[k] for k in keep], [eq[k] for k in keep])] += Me[np.ix_(keep, keep)]
    return 0.5 * (M + M.T)


def linearize(fe: FEModel, full: bool | None = None) -> FELinear:
    """The FE model linearized at its current (operating) state.

    Parameters
    ----------
    fe
        The model, at its operating point.
    full
        False: K condensed onto the stage coordinates
        (:func:`tangent_stiffness`) with the stage masses
        (:func:`coordinate_mass_matrix`), exact for massless beams only.  True: the full tangent and :func:`mass_matrix`
        over every free DOF.  Default: condensed for massless beams, full
        when beams have mass.

    Raises
    ------
    ModelError
        ``full=False`` for beams with mass (their interior cannot be condensed).
    """
    ops = opensees()
    coordinates = list(fe.parts.coordinates)
    full = fe.parts.has_beam_mass if full is None else full
    if not full:
        if fe.parts.has_beam_mass:
            raise ModelError(
                "beams with mass cannot be condensed out; use the full model", file=fe.parts.file
            )
        K = tangent_stiffness(fe)
        index = np.arange(len(coordinates))
        return FELinear(
            K=K,
            M=coordinate_mass_matrix(fe.parts),
            coordinates=coordinates,
            index=index,
            condensed=True,
            parts=fe.parts,
        )
    K = _full_tangent(ops, fe)
    return FELinear(
        K=K,
        M=mass_matrix(fe),
        coordinates=coordinates,
        index=_coordinate_equations(ops, fe),
        condensed=False,
        parts=fe.parts,
    )


def solve(
    parts: FEParts,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    steps: int = LOAD_STEPS,
    full: bool | None = None,
) -> tuple[FEState, FELinear]:
    """Build the model of ``parts``, push it to its operating point and
    linearize it there (:func:`build_fe_model`, :func:`solve_operating_point`,
    :func:`linearize`); the OpenSees model is wiped afterwards.

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    fe = build_fe_model(parts, elements_per_beam)
    try:
        state = solve_operating_point(fe, steps)
        return state, linearize(fe, full)
    finally:
        opensees().wipe()
