"""Neutral drawing primitives that elements declare (numpy only).

An element class that lists ``"drawing"`` in its
:attr:`~flexnet.model.elements.Element.supports` has a method
``drawing(geometry) -> list`` that describes itself with the primitives of
this module, from its own geometry and the stages' displayed poses in
``geometry`` (a :class:`DrawingGeometry`).  :mod:`flexnet.viz.drawing` renders the
primitives and nothing else: it never asks what type an element is.

Units are SI: points [m], rotations [rad] (counterclockwise positive),
thicknesses [m].

The primitives
--------------
* :class:`BeamShape` — a real beam: its attachment points at rest, where its
  ends are drawn now, how far each end has turned, its thickness; its
  centreline is the cubic through the ends with the ends' slopes.
* :class:`GuidedPair` — an ideal parallelogram: two guided beams of length L
  along a direction, with no transverse geometry of their own (the renderer
  places them on the stages' bodies).
* :class:`SpringShape` — a spring between two stages, along an axis, or
  torsional (``axis`` None).

Examples
--------
A beam from ground to a stage that has moved 1 mm up without turning:

>>> shape = BeamShape("b", ("ground", "s"), rest_start=np.zeros(2), rest_end=np.array([0.05, 0.0]),
...                   start=np.zeros(2), end=np.array([0.05, 0.001]), turns=(0.0, 0.0), thickness=6e-4)
>>> [round(float(v), 6) for v in shape.centreline(3)[1]]
[0.025, 0.0005]
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "DrawingGeometry",
    "SpaceGeometry",
    "BeamShape",
    "SpaceBeamShape",
    "GuidedPair",
    "SpringShape",
    "hermite_curve",
    "GROUND",
]

#: The fixed reference (never moves).
GROUND = "ground"
#: The steepest end slope from the chord that a drawn beam takes [rad] (70°).
_STEEPEST = np.radians(70.0)


@dataclass(frozen=True)
class DrawingGeometry:
    """What an element needs to describe itself for a drawing.

    Attributes
    ----------
    positions
        Rest position [m] of each stage's reference point (the file's
        ``position``, or a schematic layout's); absent for ``ground``.
    poses
        Displayed displacement of each stage from rest: x [m], y [m], θ [rad];
        a stage not listed (and ground) is drawn at rest.
    """

    positions: Mapping[str, np.ndarray] = field(default_factory=dict)
    poses: Mapping[str, np.ndarray] = field(default_factory=dict)

    def pose(self, stage: str) -> np.ndarray:
        """(x, y, θ) of ``stage`` [m, m, rad]; zeros at rest and for ground."""
        return np.asarray(self.poses.get(stage, np.zeros(3)), float)

    def moved(self, stage: str, point: np.ndarray, arm: np.ndarray) -> np.ndarray:
        """Where a point fixed to ``stage`` is drawn: X + u + (R(θ) - I) arm.

        ``point`` is the point at rest X [m] and ``arm`` = X minus the stage's
        reference point [m]; both may be arrays of points (…, 2).
        """
        from flexnet.model.elements.base import attachment_motion

        point, arm = np.asarray(point, float), np.asarray(arm, float)
        flat = arm.reshape(-1, 2)
        pose = np.broadcast_to(self.pose(stage), (len(flat), 3))
        d, _, _ = attachment_motion(np.ascontiguousarray(pose), flat)
        return point + d.reshape(arm.shape)


def hermite_curve(
    start: np.ndarray, end: np.ndarray, direction: np.ndarray, turns: tuple[float, float], points: int = 41
) -> np.ndarray:
    """The cubic from ``start`` to ``end`` [m] whose slopes at the ends are the
    rest ``direction`` turned by ``turns`` [rad]: the small-deflection shape
    of a beam clamped at both ends,

        p(ξ) = start + ξ c + l [tan t₀ (ξ - 2ξ² + ξ³) + tan t₁ (ξ³ - ξ²)] n,

    with c the chord, l its length, n its normal and tᵢ each end's slope
    angle from the chord (the tangents make the end slopes exact; angles
    beyond ±70° are drawn as ±70°).  Returns (points, 2).
    """
    start, end = np.asarray(start, float), np.asarray(end, float)
    chord = end - start
    length = float(np.hypot(*chord))
    xi = np.linspace(0.0, 1.0, points)[:, None]
    if length == 0.0:
        return start + 0.0 * xi
    normal = np.array([-chord[1], chord[0]]) / length
    offset = float(np.arctan2(direction[0] * chord[1] - direction[1] * chord[0], direction @ chord))
    t0, t1 = np.tan(np.clip(np.array(turns) - offset, -_STEEPEST, _STEEPEST))
    w = t0 * (xi - 2 * xi**2 + xi**3) + t1 * (xi**3 - xi**2)
    return start + xi * chord + length * w * normal


@dataclass(frozen=True)
class BeamShape:
    """A real beam as drawn.

    Attributes
    ----------
    element
        The element's name.
    stages
        The stages its start and end are clamped to (``ground`` allowed).
    rest_start, rest_end
        Attachment points at rest [m].
    start, end
        Where the ends are drawn now [m].
    turns
        Rotation of each end from rest [rad] (its stage's θ).
    thickness
        In-plane thickness [m].
    """

    element: str
    stages: tuple[str, str]
    rest_start: np.ndarray
    rest_end: np.ndarray
    start: np.ndarray
    end: np.ndarray
    turns: tuple[float, float]
    thickness: float

    @property
    def rest_direction(self) -> np.ndarray:
        """Unit direction from ``rest_start`` to ``rest_end``."""
        span = np.asarray(self.rest_end, float) - np.asarray(self.rest_start, float)
        return span / np.hypot(*span)

    def centreline(self, points: int = 41) -> np.ndarray:
        """Points (points, 2) [m] of the drawn centreline (:func:`hermite_curve`)."""
        return hermite_curve(self.start, self.end, self.rest_direction, self.turns, points)


@dataclass(frozen=True)
class GuidedPair:
    """An ideal parallelogram: two guided beams of ``length`` [m] along unit
    ``direction`` from stage ``stages[0]``'s end to ``stages[1]``'s."""

    element: str
    stages: tuple[str, str]
    direction: np.ndarray
    length: float


@dataclass(frozen=True)
class SpringShape:
    """A spring between two stages: translational along unit ``axis``, or
    torsional when ``axis`` is None."""

    element: str
    stages: tuple[str, str]
    axis: np.ndarray | None


@dataclass(frozen=True)
class SpaceGeometry:
    """What an element of a mechanism in space needs to describe itself: each
    stage's rest position (x, y, z) [m] and displayed pose (x, y, z [m], rotation
    vector rx, ry, rz [rad]); a stage not listed (and ground) is drawn at rest."""

    positions: Mapping[str, np.ndarray] = field(default_factory=dict)
    poses: Mapping[str, np.ndarray] = field(default_factory=dict)

    def pose(self, stage: str) -> np.ndarray:
        """(x, y, z, rx, ry, rz) of ``stage``; zeros at rest and for ground."""
        return np.asarray(self.poses.get(stage, np.zeros(6)), float)

    def rotation(self, stage: str) -> np.ndarray:
        """The stage's displayed rotation R (3 × 3)."""
        from flexnet.model.elements.rotations import rotation_matrix

        return rotation_matrix(self.pose(stage)[3:])

    def moved(self, stage: str, point: np.ndarray, arm: np.ndarray) -> np.ndarray:
        """Where a point fixed to ``stage`` is drawn: X + u + (R - I) arm [m]."""
        point, arm = np.asarray(point, float), np.asarray(arm, float)
        return point + self.pose(stage)[:3] + arm @ self.rotation(stage).T - arm


@dataclass(frozen=True)
class SpaceBeamShape:
    """A real beam in space: its ends at rest and as drawn [m], its rest axis and
    each end's displayed rotation (3 × 3), and its width [m] for the line."""

    name: str
    stages: tuple[str, str]
    rest_start: np.ndarray
    rest_end: np.ndarray
    start: np.ndarray
    end: np.ndarray
    turns: tuple[np.ndarray, np.ndarray]
    width: float

    def centreline(self, points: int = 41) -> np.ndarray:
        """The cubic from ``start`` to ``end`` whose tangents are the rest axis turned
        by each end's rotation (points × 3) [m]."""
        axis = self.rest_end - self.rest_start
        chord = float(np.linalg.norm(self.end - self.start))
        axis = axis / np.linalg.norm(axis)
        t0, t1 = self.turns[0] @ axis, self.turns[1] @ axis
        xi = np.linspace(0.0, 1.0, points)[:, None]
        return (
            (2 * xi**3 - 3 * xi**2 + 1) * self.start
            + (xi**3 - 2 * xi**2 + xi) * chord * t0
            + (-2 * xi**3 + 3 * xi**2) * self.end
            + (xi**3 - xi**2) * chord * t1
        )
