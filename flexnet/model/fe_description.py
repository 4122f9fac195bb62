"""A neutral description of a beam finite-element model (numpy only).

:mod:`flexnet.checks.fe` builds its OpenSees model from an :class:`FEParts` and
from nothing else, so a mechanism can be described here directly — a stage
on two real beams, say, which no mechanism file can express yet — or
converted from a :class:`flexnet.Mechanism` by :func:`flexnet.checks.fe.fe_parts`.
Nothing in this module imports OpenSees.

Units are SI: positions [m], masses [kg], inertias [kg m²], axial
stiffness EA [N], bending stiffness EI [N m²], distributed mass [kg/m],
spring stiffness [N/m] or [N m/rad], prescribed values [m] or [rad], forces
[N] and moments [N m].  Rotations θ are counterclockwise positive.

The parts
---------
* :class:`FEStage` — a rigid stage: ONE node at ``position`` carrying its
  mass on X and Y and, when ``inertia`` is given, its inertia on the node's
  rotation (otherwise the rotation is held).
* :class:`FEBeam` — a slender elastic beam clamped at ``start`` to stage
  ``a`` and at ``end`` to stage ``b`` (``"ground"`` allowed), attached to the
  stage nodes through rigid offsets; with ``mass_per_length`` > 0 it carries
  consistent distributed mass.
* :class:`FESpring` — a translational spring along ``axis`` [N/m], or a
  rotational one [N m/rad] when ``axis`` is None, between the stage nodes.
* :class:`FETie` — a rigid tie of the relative rotation of two stages (what
  an ideal parallelogram does), modelled as a very stiff rotational spring.
* :class:`FEChannel`, :class:`FEPrescription` — force patterns
  (fx [N], fy [N], moment [N m]) on a stage node: inputs, constant loads,
  and the holders of prescribed coordinates.

Coordinates are named ``STAGE.x``, ``STAGE.y`` and ``STAGE.theta``: the
displacements [m] and rotation [rad] of a stage's node.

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

from flexnet.errors import ModelError

__all__ = [
    "GROUND",
    "AXES",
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

Point = tuple[float, float]
#: A force pattern on a node: (fx [N], fy [N], moment [N m]).
Wrench = tuple[float, float, float]


@dataclass(frozen=True)
class FEStage:
    """A rigid stage, one node of the FE model.

    Attributes
    ----------
    name
        Stage name (no dot; not ``ground``).
    mass
        Mass [kg], lumped on the node's X and Y.
    inertia
        Moment of inertia about ``position`` [kg m²] on the node's rotation;
        None holds the rotation (a stage that only translates).
    position
        The node's place at rest (x, y) [m].
    fixed
        Held coordinates of the node: any of ``"x"``, ``"y"``, ``"theta"``.
    """

    name: str
    mass: float
    inertia: float | None = None
    position: Point = (0.0, 0.0)
    fixed: tuple[str, ...] = ()

    @property
    def rotates(self) -> bool:
        """Whether the node's rotation is a free coordinate."""
        return self.inertia is not None and "theta" not in self.fixed


@dataclass(frozen=True)
class FEBeam:
    """A slender elastic beam between two stages (or a stage and ground).

    The beam is straight at rest from ``start`` to ``end`` (global
    coordinates [m]); it is clamped there to the nodes of stages ``a`` and
    ``b`` through rigid offsets from the stage positions.

    Attributes
    ----------
    name, a, b
        Beam name and the stages at ``start`` and ``end`` (``"ground"`` allowed).
    start, end
        End points at rest (x, y) [m].
    EA
        Axial stiffness E·A [N].
    EI
        Bending stiffness E·I [N m²].
    mass_per_length
        Distributed mass ρ·A [kg/m]; 0 for a massless beam.
    stress_per_force, stress_per_moment
        The outer fibre's stress per axial force, 1/A [1/m²], and per bending
        moment, c/I [1/m³], so that σ = |N|/A + |M| c/I; None when the
        beam's section is not known.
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

    @property
    def length(self) -> float:
        """Length at rest [m]."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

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
        Unit direction (x, y) of a translational spring; None for a
        rotational spring acting on the relative rotation.
    stiffness
        [N/m] along ``axis``, or [N m/rad] when ``axis`` is None.
    """

    name: str
    a: str
    b: str
    axis: Point | None
    stiffness: float


@dataclass(frozen=True)
class FETie:
    """A rigid tie of the relative rotation of stages ``a`` and ``b``.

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
        An output reads direction · (x, y, θ) of the node.
    """

    name: str
    stage: str
    direction: Wrench


@dataclass(frozen=True)
class FEPrescription:
    """A prescribed coordinate [m or rad] held by a force along ``holder``.

    The holding force is a dead load, so the coordinate stays free in the
    dynamics (as in the lumped statics).
    """

    coordinate: str
    value: float
    holder: FEChannel


def free_coordinates(stages: tuple[FEStage, ...]) -> tuple[str, ...]:
    """``STAGE.x``, ``STAGE.y`` (and ``STAGE.theta`` for stages that rotate)
    of every stage, in stage order, leaving out held ones."""
    names = []
    for stage in stages:
        for axis in AXES:
            held = axis in stage.fixed or (axis == "theta" and not stage.rotates)
            if not held:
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

    def __post_init__(self) -> None:
        if not self.coordinates:
            object.__setattr__(self, "coordinates", free_coordinates(self.stages))
        _check(self)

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
        """Whether any beam carries distributed mass."""
        return any(b.mass_per_length > 0 for b in self.beams)

    def with_unit_stage_masses(self) -> FEParts:
        """The same parts with every stage mass, and every given inertia, set
        to 1: what the operating point, the tangent stiffness and the beam
        mass matrix depend on.  Two models with equal
        ``with_unit_stage_masses()`` differ only in their stage masses."""
        stages = tuple(replace(s, mass=1.0, inertia=None if s.inertia is None else 1.0) for s in self.stages)
        return replace(self, stages=stages)


def _check(parts: FEParts) -> None:
    """ModelError for the first impossible part (names, values, coordinates)."""
    problems = _problems(parts)
    if problems:
        raise ModelError(f"FE model `{parts.name}`: {problems[0]}", file=parts.file)


def _problems(parts: FEParts) -> list[str]:
    names = [s.name for s in parts.stages]
    known = set(names) | {GROUND}
    problems = [f"stage `{n}` is declared twice" for n in sorted({n for n in names if names.count(n) > 1})]
    problems += [p for s in parts.stages for p in _stage_problems(s)]
    for part in (*parts.beams, *parts.springs, *parts.ties):
        problems += [f"`{part.name}` joins unknown stage `{s}`" for s in (part.a, part.b) if s not in known]
        if part.a == part.b:
            problems.append(f"`{part.name}` joins stage `{part.a}` to itself")
    problems += [p for b in parts.beams for p in _beam_problems(b)]
    for spring in (*parts.springs, *parts.ties):
        if not (spring.stiffness > 0 and math.isfinite(spring.stiffness)):
            problems.append(f"`{spring.name}` needs a positive stiffness, got {spring.stiffness:g}")
    free = set(free_coordinates(parts.stages))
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
    return problems


def _stage_problems(s: FEStage) -> list[str]:
    problems = []
    if s.name == GROUND or "." in s.name:
        problems.append(f"stage name `{s.name}` is reserved or contains a dot")
    if not (s.mass > 0 and math.isfinite(s.mass)):
        problems.append(f"stage `{s.name}` needs a positive mass [kg], got {s.mass:g}")
    if s.inertia is not None and not (s.inertia > 0 and math.isfinite(s.inertia)):
        problems.append(f"stage `{s.name}` needs a positive inertia [kg m^2] or none, got {s.inertia:g}")
    bad = sorted(set(s.fixed) - set(AXES))
    if bad:
        problems.append(f"stage `{s.name}` fixes unknown coordinates {bad} (allowed: x, y, theta)")
    return problems


def _beam_problems(b: FEBeam) -> list[str]:
    problems = []
    if not b.length > 0:
        problems.append(f"beam `{b.name}` has zero length")
    for label, value in (("EA", b.EA), ("EI", b.EI)):
        if not (value > 0 and math.isfinite(value)):
            problems.append(f"beam `{b.name}` needs a positive {label}, got {value:g}")
    if not (b.mass_per_length >= 0 and math.isfinite(b.mass_per_length)):
        problems.append(f"beam `{b.name}` needs a mass per length >= 0 [kg/m], got {b.mass_per_length:g}")
    return problems
