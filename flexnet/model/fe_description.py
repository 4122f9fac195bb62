"""A neutral description of a beam finite-element model (numpy only).

:mod:`flexnet.checks.fe` builds its OpenSees model from an :class:`FEParts` and
from nothing else, so a mechanism can be described here directly — a stage
on two real beams, say, which no mechanism file can express yet — or
converted from a :class:`flexnet.Mechanism` by :func:`flexnet.checks.fe.fe_parts`.
Nothing in this module imports OpenSees.

Units are SI: positions [m], masses [kg], inertias [kg m²], axial
stiffness EA [N], bending and torsional stiffness EI, GJ [N m²],
distributed mass [kg/m], rotary mass per length [kg m], spring stiffness
[N/m] or [N m/rad], prescribed values [m] or [rad], forces [N] and moments
[N m].  Rotations θ are counterclockwise positive.

Plane and space
---------------
``FEParts.space`` is 2 (the default: the plane, coordinates ``x``, ``y``,
``theta``, :data:`AXES`) or 3 (space: ``x``, ``y``, ``z``, ``rx``, ``ry``,
``rz``, :data:`AXES_3D`, the rotations about the global axes [rad], right-
handed).  In space, positions and beam ends are 3-tuples, a stage's inertia
is its 3×3 inertia matrix about its position in global axes, force patterns
are (fx, fy, fz, mx, my, mz), and a beam also has a bending stiffness across
its height ``EI_height``, a torsional stiffness ``GJ`` and the direction of
its section's height ``height_axis``.

The parts
---------
* :class:`FEStage` — a rigid stage: ONE node at ``position`` carrying its
  mass on the translations and, when ``inertia`` is given, its inertia on
  the node's rotations (otherwise the rotations are held).
* :class:`FEBeam` — a slender elastic beam clamped at ``start`` to stage
  ``a`` and at ``end`` to stage ``b`` (``"ground"`` allowed), attached to the
  stage nodes through rigid offsets; with ``mass_per_length`` > 0 it carries
  consistent distributed mass.
* :class:`FESpring` — a translational spring along ``axis`` [N/m], or a
  rotational one [N m/rad] when ``axis`` is None, between the stage nodes.
* :class:`FETie` — a rigid tie of the relative rotation (in space: all
  three) of two stages (what an ideal parallelogram does), modelled as a
  very stiff rotational spring.
* :class:`FEChannel`, :class:`FEPrescription` — force patterns
  (fx [N], fy [N], moment [N m]; in space six components) on a stage node:
  inputs, constant loads, and the holders of prescribed coordinates.

Coordinates are named ``STAGE.x``, ``STAGE.y`` and ``STAGE.theta`` (in
space ``STAGE.x`` … ``STAGE.rz``): the displacements [m] and rotations [rad]
of a stage's node.

Examples
--------
A stage held by one massless beam from ground, pushed 1 mm across it:

>>> parts = FEParts(
...     name="cantilever",
...     stages=(FEStage("s", mass=0.1, position=(0.05, 0.0)),),
...     beams=(FEBeam("b", "ground", "s", start=(0.0, 0.0), end=(0.05, 0.0), EA=1e6, EI=0.03),),
...     prescriptions=(FEPrescription("s.y", 0.001, FEChannel("s.y", "s", (0.0, 1.0, 0.0))),),
... )
>>> parts.coordinates
('s.x', 's.y')
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from flexnet.errors import ModelError

__all__ = [
    "GROUND",
    "AXES",
    "AXES_3D",
    "coordinate_axes",
    "FEStage",
    "FEBeam",
    "FESpring",
    "FETie",
    "FEChannel",
    "FEPrescription",
    "FEParts",
    "FEContext",
    "free_coordinates",
]

#: The fixed reference every stage is ultimately held from.
GROUND = "ground"
#: Coordinate suffixes of a stage node: X and Y displacement [m], rotation [rad].
AXES = ("x", "y", "theta")
#: Coordinate suffixes of a stage node in space: X, Y, Z displacement [m] and
#: rotation about X, Y, Z [rad].
AXES_3D = ("x", "y", "z", "rx", "ry", "rz")
#: The rotation suffixes (plane and space).
_ROTATIONS = frozenset({"theta", "rx", "ry", "rz"})

#: A point (x, y) or, in space, (x, y, z) [m].
Point = tuple[float, ...]
#: A force pattern on a node: (fx [N], fy [N], moment [N m]), or in space
#: (fx, fy, fz [N], mx, my, mz [N m]).
Wrench = tuple[float, ...]
#: A stage's inertia: a moment of inertia [kg m²] in the plane, a 3×3
#: inertia matrix (tuple of rows) in space.
Inertia = float | tuple[tuple[float, float, float], ...]


def coordinate_axes(space: int) -> tuple[str, ...]:
    """The coordinate suffixes of a node: :data:`AXES` (space 2) or :data:`AXES_3D` (3)."""
    return AXES_3D if space == 3 else AXES


def _floats(value: object) -> object:
    """A sequence (nested or not) as tuples of floats; None and scalars as given."""
    if value is None or np.ndim(value) == 0:
        return value
    return tuple(_floats(v) if np.ndim(v) else float(v) for v in value)


def _normalize(obj: object, *names: str) -> None:
    """Store the named sequence fields of a frozen dataclass as tuples of floats
    (so that numpy arrays compare and hash like tuples)."""
    for name in names:
        object.__setattr__(obj, name, _floats(getattr(obj, name)))


@dataclass(frozen=True)
class FEStage:
    """A rigid stage, one node of the FE model.

    Attributes
    ----------
    name
        Stage name (no dot; not ``ground``).
    mass
        Mass [kg], lumped on the node's translations.
    inertia
        Moment of inertia about ``position`` [kg m²] on the node's rotation;
        in space the 3×3 inertia matrix about ``position`` in global axes
        [kg m²] (symmetric, positive definite; tuple of rows).  None holds
        the rotations (a stage that only translates).
    position
        The node's place at rest (x, y) [m], in space (x, y, z).
    fixed
        Held coordinates of the node: any of ``"x"``, ``"y"``, ``"theta"``
        (in space any of :data:`AXES_3D`).
    """

    name: str
    mass: float
    inertia: Inertia | None = None
    position: Point = (0.0, 0.0)
    fixed: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        _normalize(self, "inertia", "position")

    @property
    def rotates(self) -> bool:
        """Whether a rotation of the node is a free coordinate."""
        rotations = ("rx", "ry", "rz") if len(self.position) == 3 else ("theta",)
        return self.inertia is not None and any(r not in self.fixed for r in rotations)

    def holds(self, axis: str) -> bool:
        """Whether the node's coordinate ``axis`` is held: fixed, or a
        rotation of a stage without inertia."""
        return axis in self.fixed or (axis in _ROTATIONS and self.inertia is None)

    def mass_matrix(self, space: int = 2) -> np.ndarray:
        """The stage's mass matrix over :func:`coordinate_axes` of ``space``
        [kg; kg m² on the rotations; zero rotations without inertia]."""
        if space == 3:
            M = np.zeros((6, 6))
            M[:3, :3] = self.mass * np.eye(3)
            if self.inertia is not None:
                M[3:, 3:] = np.asarray(self.inertia, float)
            return M
        return np.diag([self.mass, self.mass, self.inertia or 0.0])


@dataclass(frozen=True)
class FEBeam:
    """A slender elastic beam between two stages (or a stage and ground).

    The beam is straight at rest from ``start`` to ``end`` (global
    coordinates [m]); it is clamped there to the nodes of stages ``a`` and
    ``b`` through rigid offsets from the stage positions.

    In space the section has a thickness T and a height H: ``height_axis``
    is the direction of H, and the thickness direction is
    ``height_axis`` × (the beam's axis, ``start`` → ``end``).  ``EI`` bends
    the beam across its thickness (curvature in the plane of the axis and
    the thickness direction, E·H·T³/12 for a rectangle), ``EI_height``
    across its height (E·T·H³/12), ``GJ`` twists it (Saint-Venant).

    Attributes
    ----------
    name, a, b
        Beam name and the stages at ``start`` and ``end`` (``"ground"`` allowed).
    start, end
        End points at rest (x, y) [m], in space (x, y, z).
    EA
        Axial stiffness E·A [N].
    EI
        Bending stiffness E·I [N m²] (in space: across the thickness).
    mass_per_length
        Distributed mass ρ·A [kg/m]; 0 for a massless beam.
    stress_per_force, stress_per_moment
        The outer fibre's stress per axial force, 1/A [1/m²], and per bending
        moment, c/I [1/m³], so that σ = |N|/A + |M| c/I; None when the
        beam's section is not known.  In space M is the moment across the
        thickness (of ``EI``).
    EI_height
        Space only: bending stiffness across the height [N m²].
    GJ
        Space only: torsional stiffness G·J [N m²].
    height_axis
        Space only: unit direction (x, y, z) of the section's height, not
        parallel to the beam (its component across the beam is used).
    polar_mass_per_length
        Space only: rotary mass per length for torsion, ρ·(I_y + I_z) [kg m];
        None or 0 for none.
    """

    name: str
    a: str
    b: str
    start: Point
    end: Point
    EA: float
    EI: float
    mass_per_length: float = 0.0
    stress_per_force: float | None = None
    stress_per_moment: float | None = None
    EI_height: float | None = None
    GJ: float | None = None
    height_axis: Point | None = None
    polar_mass_per_length: float | None = None

    def __post_init__(self) -> None:
        _normalize(self, "start", "end", "height_axis")

    @property
    def length(self) -> float:
        """Length at rest [m]."""
        return math.hypot(*(e - s for s, e in zip(self.start, self.end)))

    @property
    def mass(self) -> float:
        """Total mass [kg]."""
        return self.mass_per_length * self.length


@dataclass(frozen=True)
class FESpring:
    """A linear spring between the nodes of stages ``a`` and ``b``.

    Attributes
    ----------
    name, a, b
        Spring name and its two stages (``"ground"`` allowed).
    axis
        Unit direction (x, y) — in space (x, y, z) — of a translational
        spring; None for a rotational spring acting on the relative rotation.
    stiffness
        [N/m] along ``axis``, or [N m/rad] when ``axis`` is None.
    rotation_axis
        Space only, for a rotational spring: the unit axis (x, y, z) of the
        relative rotation it acts on.
    """

    name: str
    a: str
    b: str
    axis: Point | None
    stiffness: float
    rotation_axis: Point | None = None

    def __post_init__(self) -> None:
        _normalize(self, "axis", "rotation_axis")


@dataclass(frozen=True)
class FETie:
    """A rigid tie of the relative rotation of stages ``a`` and ``b`` (in
    space: of all three relative rotations).

    An ideal parallelogram keeps its two stages parallel.  The tie is a
    rotational spring of ``stiffness`` [N m/rad], chosen far above every
    rotational stiffness of the mechanism (:func:`flexnet.checks.fe.fe_parts` uses
    :data:`flexnet.checks.fe.TIE_STIFFNESS_RATIO` × 12 EI/L of the equivalent beam).
    """

    name: str
    a: str
    b: str
    stiffness: float


@dataclass(frozen=True)
class FEContext:
    """What an element needs to describe itself in the FE model
    (``Element.fe_parts``): every stage's position [m] (the origin when the
    file gives none), the stages that rotate, and the stiffness ratios of the
    idealizations (an equivalent beam's EA/L over its 12 EI/L³; a rotation
    tie's stiffness over 12 EI/L)."""

    positions: dict
    rotating: frozenset
    axial_ratio: float
    tie_ratio: float


@dataclass(frozen=True)
class FEChannel:
    """A force pattern on a stage node.

    Attributes
    ----------
    name
        Channel name (an input, a load, or a holder).
    stage
        The stage whose node it acts on.
    direction
        (fx, fy, moment): a unit pattern for inputs, outputs and holders
        [-]; the force [N] and moment [N m] themselves for constant loads.
        An output reads direction · (x, y, θ) of the node.  In space
        (fx, fy, fz, mx, my, mz), read against (x, y, z, rx, ry, rz).
    """

    name: str
    stage: str
    direction: Wrench

    def __post_init__(self) -> None:
        _normalize(self, "direction")


@dataclass(frozen=True)
class FEPrescription:
    """A prescribed coordinate [m or rad] held by a force along ``holder``.

    The holding force is a dead load, so the coordinate stays free in the
    dynamics (as in the lumped statics).
    """

    coordinate: str
    value: float
    holder: FEChannel


def free_coordinates(stages: tuple[FEStage, ...], space: int = 2) -> tuple[str, ...]:
    """``STAGE.x``, ``STAGE.y`` (and ``STAGE.theta`` for stages that rotate)
    of every stage, in stage order, leaving out held ones; in space (``space``
    3) ``STAGE.x`` … ``STAGE.rz`` (:data:`AXES_3D`), the rotations held for
    a stage without inertia."""
    names = []
    for stage in stages:
        for axis in coordinate_axes(space):
            if not stage.holds(axis):
                names.append(f"{stage.name}.{axis}")
    return tuple(names)


@dataclass(frozen=True)
class FEParts:
    """Everything the FE model is built from.

    Attributes
    ----------
    name
        Model name, for messages.
    stages, beams, springs, ties
        The parts (see the module notes).
    coordinates
        Names of the free stage coordinates, in the order results use
        (the mechanism's order); empty to take :func:`free_coordinates`.
    prescriptions
        Prescribed coordinates with their holders.
    loads
        Constant loads (direction = force [N] and moment [N m]).
    inputs, outputs
        Channels for transfer functions: unit force patterns, and unit
        readings of a node's (x, y, θ).
    file
        The mechanism file, for messages.
    space
        2 (the plane) or 3 (space; see the module notes).
    """

    name: str
    stages: tuple[FEStage, ...]
    beams: tuple[FEBeam, ...] = ()
    springs: tuple[FESpring, ...] = ()
    ties: tuple[FETie, ...] = ()
    coordinates: tuple[str, ...] = ()
    prescriptions: tuple[FEPrescription, ...] = ()
    loads: tuple[FEChannel, ...] = ()
    inputs: tuple[FEChannel, ...] = ()
    outputs: tuple[FEChannel, ...] = ()
    file: str | None = field(default=None, compare=False)
    space: int = 2

    def __post_init__(self) -> None:
        if not self.coordinates:
            object.__setattr__(self, "coordinates", free_coordinates(self.stages, self.space))
        _check(self)

    @property
    def axes(self) -> tuple[str, ...]:
        """The coordinate suffixes of a node (:func:`coordinate_axes`)."""
        return coordinate_axes(self.space)

    def stage(self, name: str) -> FEStage:
        """The stage called ``name``."""
        return next(s for s in self.stages if s.name == name)

    def channel(self, kind: str, name: str) -> FEChannel:
        """Input or output ``name`` (``kind`` is ``"input"`` or ``"output"``)."""
        channels = self.inputs if kind == "input" else self.outputs
        for ch in channels:
            if ch.name == name:
                return ch
        declared = ", ".join(ch.name for ch in channels) or "none"
        raise ModelError(f"no {kind} `{name}` (declared: {declared})", file=self.file)

    @property
    def has_beam_mass(self) -> bool:
        """Whether any beam carries distributed mass (or, in space, torsional rotary inertia)."""
        return any(b.mass_per_length > 0 or (b.polar_mass_per_length or 0.0) > 0 for b in self.beams)

    def with_unit_stage_masses(self) -> FEParts:
        """The same parts with every stage mass, and every given inertia, set
        to 1: what the operating point, the tangent stiffness and the beam
        mass matrix depend on.  Two models with equal
        ``with_unit_stage_masses()`` differ only in their stage masses.  In
        space a given inertia becomes the identity matrix."""
        unit = tuple(tuple(float(i == j) for j in range(3)) for i in range(3)) if self.space == 3 else 1.0
        stages = tuple(replace(s, mass=1.0, inertia=None if s.inertia is None else unit) for s in self.stages)
        return replace(self, stages=stages)


def _check(parts: FEParts) -> None:
    """ModelError for the first impossible part (names, values, coordinates)."""
    problems = _problems(parts)
    if problems:
        raise ModelError(f"FE model `{parts.name}`: {problems[0]}", file=parts.file)


def _problems(parts: FEParts) -> list[str]:
    if parts.space not in (2, 3):
        return [f"space must be 2 (the plane) or 3, got {parts.space!r}"]
    names = [s.name for s in parts.stages]
    known = set(names) | {GROUND}
    problems = [f"stage `{n}` is declared twice" for n in sorted({n for n in names if names.count(n) > 1})]
    problems += [p for s in parts.stages for p in _stage_problems(s, parts.space)]
    for part in (*parts.beams, *parts.springs, *parts.ties):
        problems += [f"`{part.name}` joins unknown stage `{s}`" for s in (part.a, part.b) if s not in known]
        if part.a == part.b:
            problems.append(f"`{part.name}` joins stage `{part.a}` to itself")
    problems += [p for b in parts.beams for p in _beam_problems(b, parts.space)]
    problems += [p for s in parts.springs for p in _spring_problems(s, parts.space)]
    for spring in (*parts.springs, *parts.ties):
        if not (spring.stiffness > 0 and math.isfinite(spring.stiffness)):
            problems.append(f"`{spring.name}` needs a positive stiffness, got {spring.stiffness:g}")
    free = set(free_coordinates(parts.stages, parts.space))
    if set(parts.coordinates) != free or len(parts.coordinates) != len(free):
        problems.append(
            f"coordinates {list(parts.coordinates)} are not the free stage coordinates {sorted(free)}"
        )
    for p in parts.prescriptions:
        if p.coordinate not in free:
            problems.append(f"prescribed coordinate `{p.coordinate}` is not a free coordinate")
    for ch in (*(p.holder for p in parts.prescriptions), *parts.loads, *parts.inputs, *parts.outputs):
        if ch.stage not in names:
            problems.append(f"channel `{ch.name}` acts on unknown stage `{ch.stage}`")
        if len(ch.direction) != len(parts.axes):
            problems.append(
                f"channel `{ch.name}` needs {len(parts.axes)} components, got {len(ch.direction)}"
            )
    return problems


def _stage_problems(s: FEStage, space: int) -> list[str]:
    problems = []
    if s.name == GROUND or "." in s.name:
        problems.append(f"stage name `{s.name}` is reserved or contains a dot")
    if not (s.mass > 0 and math.isfinite(s.mass)):
        problems.append(f"stage `{s.name}` needs a positive mass [kg], got {s.mass:g}")
    if len(s.position) != space:
        problems.append(f"stage `{s.name}` needs a position of {space} coordinates, got {len(s.position)}")
    if s.inertia is not None:
        problems += _inertia_problems(s, space)
    allowed = coordinate_axes(space)
    bad = sorted(set(s.fixed) - set(allowed))
    if bad:
        problems.append(f"stage `{s.name}` fixes unknown coordinates {bad} (allowed: {', '.join(allowed)})")
    return problems


def _inertia_problems(s: FEStage, space: int) -> list[str]:
    """A positive moment of inertia (plane), or a symmetric positive definite 3×3 matrix (space)."""
    if space == 2:
        if np.ndim(s.inertia) == 0 and s.inertia > 0 and math.isfinite(s.inertia):
            return []
        return [f"stage `{s.name}` needs a positive inertia [kg m^2] or none, got {s.inertia}"]
    J = np.asarray(s.inertia, float)
    if J.shape != (3, 3) or not np.all(np.isfinite(J)):
        return [f"stage `{s.name}` needs a 3x3 inertia matrix [kg m^2] in space, got {s.inertia}"]
    if not np.allclose(J, J.T, rtol=0.0, atol=1e-12 * np.abs(J).max()):
        return [f"stage `{s.name}` has an inertia matrix that is not symmetric"]
    if not np.all(np.linalg.eigvalsh(0.5 * (J + J.T)) > 0):
        return [f"stage `{s.name}` has an inertia matrix that is not positive definite"]
    return []


def _beam_problems(b: FEBeam, space: int) -> list[str]:
    problems = []
    if len(b.start) != space or len(b.end) != space:
        return [f"beam `{b.name}` needs ends of {space} coordinates"]
    if not b.length > 0:
        problems.append(f"beam `{b.name}` has zero length")
    stiffnesses = [("EA", b.EA), ("EI", b.EI)]
    if space == 3:
        stiffnesses += [("EI_height", b.EI_height), ("GJ", b.GJ)]
    for label, value in stiffnesses:
        if value is None or not (value > 0 and math.isfinite(value)):
            problems.append(f"beam `{b.name}` needs a positive {label}, got {value}")
    if not (b.mass_per_length >= 0 and math.isfinite(b.mass_per_length)):
        problems.append(f"beam `{b.name}` needs a mass per length >= 0 [kg/m], got {b.mass_per_length:g}")
    if space == 3:
        polar = b.polar_mass_per_length or 0.0
        if not (polar >= 0 and math.isfinite(polar)):
            problems.append(f"beam `{b.name}` needs a polar mass per length >= 0 [kg m], got {polar:g}")
        if b.length > 0:
            axis = np.subtract(b.end, b.start) / b.length
            problems += _axis_problems(f"beam `{b.name}`", "height_axis", b.height_axis, axis)
    return problems


def _axis_problems(owner: str, label: str, vector, across=None) -> list[str]:
    """A unit 3-vector (tolerance 1e-9), not parallel to ``across`` when given."""
    if vector is None or len(vector) != 3 or not np.all(np.isfinite(vector)):
        return [f"{owner} needs a {label}: a unit vector (x, y, z), got {vector}"]
    if abs(math.hypot(*vector) - 1.0) > 1e-9:
        return [f"{owner} needs a unit {label}, got length {math.hypot(*vector):.12g}"]
    if across is not None and np.linalg.norm(np.cross(vector, across)) < 1e-6:
        return [f"{owner} has a {label} parallel to the beam"]
    return []


def _spring_problems(s: FESpring, space: int) -> list[str]:
    if s.axis is not None and len(s.axis) != space:
        return [f"spring `{s.name}` needs an axis of {space} components"]
    if space == 3 and s.axis is None:
        return _axis_problems(f"rotational spring `{s.name}`", "rotation_axis", s.rotation_axis)
    if space == 3:
        return _axis_problems(f"spring `{s.name}`", "axis", s.axis)
    return []
