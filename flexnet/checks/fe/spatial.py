"""The geometry and mass of spatial beams for the FE model (numpy only).

:mod:`flexnet.checks.fe.model` builds a mechanism in space (``FEParts.space``
3) from these pieces, and :mod:`flexnet.checks.fe.linear` assembles its mass
matrix with them; nothing here calls OpenSees.

Section axes
------------
A beam's local frame is (axis, thickness, height): the unit axis from
``start`` to ``end``, the height direction (``height_axis`` less its
component along the axis) and the thickness direction height × axis.  It is
right-handed, and it is OpenSees's local frame (x, y, z) for the
transformation vector vecxz = height: local y = vecxz × x = the thickness
direction, local z = x × y = the height.  OpenSees's ``Iz`` bends the beam in
its local x–y plane, across the thickness, so ``Iz`` carries ``EI`` and
``Iy`` carries ``EI_height`` (:func:`elastic_section`).

Mass
----
The consistent mass of a spatial Bernoulli beam element
(:func:`spatial_beam_mass`): linear axial and torsional, cubic Hermite
transverse shape functions in both planes, no rotary inertia of bending;
the torsional rotary inertia ρ(I_y + I_z) is consistent too,
ρI_p ℓ/6 · [[2, 1], [1, 2]] — what OpenSees's ``-cMass`` uses, with ρ I_p
given as ρA·J/A (see :func:`elastic_section`).  The bending blocks are the
same in both planes, so the matrix does not change under a rotation about
the element's axis: only the axis of the current chord enters its global
form (:func:`element_mass`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from flexnet.model.fe_description import FEBeam, FEStage

__all__ = [
    "section_axes",
    "elastic_section",
    "offset_map",
    "spatial_beam_mass",
    "element_mass",
    "opensees_stage_mass",
    "has_diagonal_inertia",
]


def section_axes(beam: FEBeam) -> np.ndarray:
    """Rows: the beam's unit axis, thickness and height directions at rest (global) [-].

    Examples
    --------
    >>> b = FEBeam("b", "ground", "s", (0, 0, 0), (1, 0, 0), 1, 1, EI_height=1, GJ=1, height_axis=(0, 0, 1))
    >>> section_axes(b).tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    """
    axis = np.subtract(beam.end, beam.start) / beam.length
    height = np.asarray(beam.height_axis, float)
    height = height - (height @ axis) * axis
    height /= np.linalg.norm(height)
    return np.array([axis, np.cross(height, axis), height])


def elastic_section(beam: FEBeam) -> tuple[float, float, float, float, float, float]:
    """(A, E, G, J, Iy, Iz) for OpenSees's 3-D ``elasticBeamColumn``.

    E = 1 and A = EA [N], Iz = EI, Iy = EI_height [N m²], so that E·A, E·Iz
    and E·Iy are the beam's own; J [-] is chosen so that OpenSees's
    consistent torsional mass ρA·J/A equals ``polar_mass_per_length`` when
    both masses are positive (otherwise J = 1), and G = GJ/J [N m²], so that
    G·J is ``GJ`` (to roundoff).
    """
    polar = beam.polar_mass_per_length or 0.0
    J = polar * beam.EA / beam.mass_per_length if polar > 0 and beam.mass_per_length > 0 else 1.0
    return (float(beam.EA), 1.0, float(beam.GJ) / J, J, float(beam.EI_height), float(beam.EI))


def _cross_matrix(r) -> np.ndarray:
    """[r×]: the matrix with [r×] v = r × v."""
    x, y, z = (float(v) for v in r)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def offset_map(offset) -> np.ndarray:
    """Node (u, θ) → end (u + θ × r, θ) of a rigid offset r [m], to first order in θ (6×6)."""
    T = np.eye(6)
    T[:3, 3:] = -_cross_matrix(offset)
    return T


def _hermite_mass(ell: float) -> np.ndarray:
    """(v₁, θ₁, v₂, θ₂) block of the consistent mass of a Bernoulli beam, times 420/(ρAℓ)."""
    return np.array(
        [
            [156.0, 22.0 * ell, 54.0, -13.0 * ell],
            [22.0 * ell, 4.0 * ell**2, 13.0 * ell, -3.0 * ell**2],
            [54.0, 13.0 * ell, 156.0, -22.0 * ell],
            [-13.0 * ell, -3.0 * ell**2, -22.0 * ell, 4.0 * ell**2],
        ]
    )


def spatial_beam_mass(mass_per_length: float, polar_mass_per_length: float, length: float) -> np.ndarray:
    """The consistent mass matrix of a spatial Bernoulli beam element [kg, kg m, kg m²].

    Local DOFs (u, v, w, θx, θy, θz) at each end (x the axis): axial and
    torsion linear, bending in the x–y plane (v, θz) and the x–z plane
    (w, -θy, since w' = -θy) cubic Hermite, as in the module notes.

    Examples
    --------
    >>> m = spatial_beam_mass(2.0, 0.0, 0.5)
    >>> [round(float(m[np.ix_(k, k)].sum()), 12) for k in ([0, 6], [1, 7], [2, 8])]
    [1.0, 1.0, 1.0]
    """
    a = mass_per_length * length / 420.0
    H = a * _hermite_mass(length)
    flip = np.diag([1.0, -1.0, 1.0, -1.0])
    M = np.zeros((12, 12))
    M[np.ix_([0, 6], [0, 6])] = a * np.array([[140.0, 70.0], [70.0, 140.0]])
    M[np.ix_([1, 5, 7, 11], [1, 5, 7, 11])] = H
    M[np.ix_([2, 4, 8, 10], [2, 4, 8, 10])] = flip @ H @ flip
    M[np.ix_([3, 9], [3, 9])] = polar_mass_per_length * length / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return M


def _frame(axis: np.ndarray) -> np.ndarray:
    """Rows: ``axis`` and two unit vectors completing a right-handed frame."""
    helper = np.eye(3)[int(np.argmin(np.abs(axis)))]
    second = np.cross(axis, helper)
    second /= np.linalg.norm(second)
    return np.array([axis, second, np.cross(axis, second)])


def element_mass(ends, mass_per_length: float, polar_mass_per_length: float, length: float) -> np.ndarray:
    """Global mass matrix of a spatial beam element over its two nodes (12×12).

    Parameters
    ----------
    ends
        For each end: (node coordinates at rest [m], node displacement
        (u, θ) [m, rad], rigid offset from the node to the end at rest [m]).
    mass_per_length, polar_mass_per_length, length
        ρA [kg/m], ρI_p [kg m] and the rest length ℓ [m].

    Notes
    -----
    The local mass (:func:`spatial_beam_mass`) is turned into the frame of
    the current chord, whose ends move by u + θ × r (:func:`offset_map`), and
    mapped to the nodes through the same offsets.
    """
    maps = [offset_map(r) for _, _, r in ends]
    points = [np.asarray(x, float) + r + (T @ np.asarray(u, float))[:3] for (x, u, r), T in zip(ends, maps)]
    chord = points[1] - points[0]
    R = scipy.linalg.block_diag(*[_frame(chord / np.linalg.norm(chord))] * 2)
    B = scipy.linalg.block_diag(R @ maps[0], R @ maps[1])
    return B.T @ spatial_beam_mass(mass_per_length, polar_mass_per_length, length) @ B


def has_diagonal_inertia(stage: FEStage) -> bool:
    """Whether a stage's 3×3 inertia (or its absence) is diagonal in global axes."""
    if stage.inertia is None:
        return True
    J = np.asarray(stage.inertia, float)
    return bool(np.all(J == np.diag(np.diag(J))))


def opensees_stage_mass(stage: FEStage) -> tuple[float, ...]:
    """The node mass OpenSees is given for a stage in space: m on x, y, z and
    the diagonal of the inertia on the rotations [kg, kg m²] (OpenSees's
    ``mass`` takes no products of inertia; flexnet's own mass matrices carry
    the full inertia, :func:`has_diagonal_inertia`)."""
    inertia = np.zeros(3) if stage.inertia is None else np.diag(np.asarray(stage.inertia, float))
    return (float(stage.mass),) * 3 + tuple(float(v) for v in inertia)
