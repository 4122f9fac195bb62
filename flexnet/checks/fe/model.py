"""Beam finite-element model of a flexure mechanism (OpenSeesPy): an
independent check of the lumped model.

The lumped model (docs/theory.md §1-5) replaces every parallelogram by the
3/5 arc-length constraint d·r = -(3/5) t²/L and the energy ½ k t², and a
``beam`` element by a condensed chain of shallow-arch sub-elements.  Here
the same mechanism is rebuilt from corotational elastic beam elements,
pushed to its operating point by a nonlinear static analysis and
linearized there: the arc-length law, the load stiffening, the condensed
beams and the elimination of constraints are all replaced by plain
(geometrically exact) beam mechanics.  This module builds the model, solves
its statics and linearizes it; :mod:`flexnet.checks.fe.modes` takes its
frequencies and zeros, :mod:`flexnet.checks.fe.compare` compares them with the
lumped model and :mod:`flexnet.checks.fe.maps` makes CNMP maps of them.

The model is built from a neutral :class:`flexnet.model.fe_description.FEParts` (stages,
beams, springs, rotation ties, prescriptions, loads, channels) and from
nothing else; :func:`fe_parts` is the one adapter from a
:class:`flexnet.Mechanism`.  Every function after it works on parts, so a
mechanism no file can describe can still be built by hand.

The FE model (:func:`build_fe_model`)
-------------------------------------
* Every stage is ONE node at its position carrying its mass in X and Y and,
  when it has an inertia, its inertia on the node's rotation (a rigid body);
  otherwise the rotation is held.  Bearings fix coordinates.  Ground ends are
  fixed nodes.
* Every beam is split into ``elements_per_beam`` corotational
  ``elasticBeamColumn`` elements along its straight rest geometry and is
  clamped to the stage nodes at its real attachment points through rigid
  joint offsets (``geomTransf Corotational -jntOffset``).  In OpenSeesPy 3.7
  those offsets move with the node to first order in its rotation (the
  offset end moves by u + θ ẑ × r); that is exact here to
  O(θ² r) ≈ 10⁻¹⁰ m, and a stiff corotational arm in its place converges to
  the same frequencies (docs/validation-fe.md).  The offset always sits at
  the element's end I: at end J the transformation's stiffness is wrong in
  the rows of the node's rotation (harmless only where that rotation is
  held), so a beam of one element between two rotating stages is refused.
* With ``mass_per_length`` > 0 a beam carries the standard consistent mass
  of a Bernoulli beam (translations and rotations, no rotary inertia),
  assembled here in each element's current chord frame and through the
  same offset map as the stiffness (:func:`mass_matrix`); OpenSees is given
  the same mass (``-mass … -cMass``) for its own eigen-solver, which uses the
  rest frame and ignores offsets — the same matrix where no offset rotates.
* A spring is a ``zeroLength`` element between the two stage nodes, along
  its axis or on the relative rotation; a rotation tie (:class:`FETie`) is a
  stiff rotational one.

In space (``FEParts.space`` 3; :mod:`flexnet.checks.fe.spatial` holds the
geometry and mass of spatial beams):

* The model is ``-ndm 3 -ndf 6``; every stage is ONE node at its position
  with its mass on x, y, z and the diagonal of its 3×3 inertia on the
  rotations (OpenSees's ``mass`` takes no products of inertia; flexnet's own
  mass matrices carry the full 3×3 inertia, and that is what the
  frequencies use; OpenSees's eigen-solver,
  ``fe_frequencies(method="opensees")``, is refused for a stage whose
  inertia is not diagonal).  A stage without inertia has its three
  rotations held.
* Every beam is ``elements_per_beam`` corotational ``elasticBeamColumn``
  elements with the transformation vector vecxz = its height axis, so that
  OpenSees's Iz carries EI (bending across the thickness), Iy carries
  EI_height and G·J the torsional stiffness GJ, with E = 1 and A = EA
  (:func:`flexnet.checks.fe.spatial.elastic_section`).  OpenSeesPy 3.7's 3-D
  corotational transformation has no joint offsets, so a beam end away from
  its stage's position is an extra node tied to the stage node by a rigid
  link (``rigidLink beam``, a linear multi-point constraint: the end moves
  by u + θ × r, to first order in the stage rotations like the planar
  offsets), enforced by the ``Transformation`` constraint handler, which
  eliminates the end node from the equations.  Stiff corotational arms in
  its place converge to the same frequencies at rest (2·10⁻⁷) and to
  within 7·10⁻⁵ at 10 % stroke of the parallel leaf-spring guide, where
  the linear link lacks the geometric stiffness of the rotating offset
  (docs/validation-fe.md, "Three-dimensional beam FE").
* With mass, a beam carries the consistent mass of a spatial Bernoulli
  beam, its torsional rotary inertia ``polar_mass_per_length`` consistent
  too (:func:`flexnet.checks.fe.spatial.spatial_beam_mass`), assembled by
  :func:`mass_matrix` in each element's current frame and through the rigid
  links onto the stage nodes; OpenSees gets the same ``-mass … -cMass``.
* A spring is a ``zeroLength`` element along its axis, or a rotational one
  about its ``rotation_axis``; a tie holds all three relative rotations.

For a :class:`flexnet.Mechanism` (:func:`fe_parts`) every element describes
itself (``Element.fe_parts``).  An ideal parallelogram is ONE equivalent
beam of bending stiffness E'·(count·I): two beams whose ends cannot rotate
deform identically, so the pair acts exactly as one beam with the summed
second moment of area (the same transverse stiffness 24 E' I/L³, the same
deflected shape and arc-length shortening, the same geometric stiffness
under the summed axial force).  Without a ``section`` the bending stiffness
comes from the transverse stiffness: E'·(count·I) = k L³/12.  Its beams'
mass (``beam_mass``) is spread along it, and when a stage at either end
rotates a tie holds their relative rotation.  The beams are nearly
inextensible: EA/L = :data:`AXIAL_STIFFNESS_RATIO` (10⁶) × 12 EI/L³ (the
Table 3 beams have L²/T² ≈ 5800); from 10⁶ to 10⁸ the frequencies move by
less than 3·10⁻⁶ (docs/validation-fe.md).  What axial compliance remains in
a bent beam is the elastokinematic one of its curvature — beam physics the
rigid 3/5 constraint leaves out, and which this check includes.  A ``beam``
element (and a parallelogram of ``model: beams``) is its real beam, with its
own EA, EI and density.

Why several elements per beam: a single corotational element keeps its
chord length, so its end moves on a circle and shortens by t²/(2L) instead
of the 3/5 law's 3t²/(5L); the bowing of the elastic curve is recovered as
the beam is subdivided, with an error of about (1/1.2)(1/n)² in the
shortening: 0.08 % at the default n = 32.

OpenSees holds one global model: these functions are not thread-safe, and
each :func:`build_fe_model` wipes the previous model; :func:`solve` builds,
solves, linearizes and wipes in one call.

Examples
--------
>>> import flexnet
>>> from flexnet.checks.fe import fe_parts, solve
>>> state, lin = solve(fe_parts(flexnet.load("sr4dof", Y1o=0.05)))  # doctest: +SKIP
>>> round(state.holding_forces["1.y"], 3), lin.condensed  # doctest: +SKIP
(20.96, True)
"""

from __future__ import annotations

import contextlib
import os
import sys
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from flexnet.checks.fe import spatial
from flexnet.errors import FlexnetError, ModelError
from flexnet.model.fe_description import (
    AXES_3D,
    GROUND,
    FEBeam,
    FEParts,
    FEStage,
)

if TYPE_CHECKING:
    pass

__all__ = [
    "FEUnavailableError",
    "FEUnsupportedError",
    "FEModel",
    "opensees",
    "quiet",
    "build_fe_model",
    "ELEMENTS_PER_BEAM",
    "AXIAL_STIFFNESS_RATIO",
    "TIE_STIFFNESS_RATIO",
]

#: Corotational elements per beam (shortening discretization error ≈ 0.08 %).
ELEMENTS_PER_BEAM = 32
#: Axial stiffness EA/L of a beam over its transverse stiffness 12 EI/L³ [-].
AXIAL_STIFFNESS_RATIO = 1e6
#: Stiffness of a parallelogram's rotation tie over 12 EI/L of its beam [-]
#: (a real pair of beams a distance w apart resists rotation with
#: ≈ 6 (w/T)² EI/L, some 10⁴ EI/L: the tie is ~10³ times stiffer).
TIE_STIFFNESS_RATIO = 1e6
#: OpenSees DOF of each coordinate suffix (plane: x, y, theta; space: x … rz).
_DOF = {"x": 1, "y": 2, "theta": 3, "z": 3, "rx": 4, "ry": 5, "rz": 6}


class FEUnavailableError(FlexnetError, ImportError):
    """OpenSeesPy (or a system library it needs) cannot be imported."""


class FEUnsupportedError(ModelError):
    """The mechanism contains something the beam model cannot represent."""


def opensees():
    """Import and return ``openseespy.opensees``.

    Raises
    ------
    FEUnavailableError
        If OpenSeesPy is missing or cannot load its shared libraries
        (openseespy raises RuntimeError, not ImportError, in that case).
    """
    try:
        with quiet():
            import openseespy.opensees as ops
    except Exception as exc:  # ImportError, or RuntimeError from a missing BLAS/LAPACK
        raise FEUnavailableError(
            "the beam finite-element check needs OpenSeesPy: `pip install 'flexnet[fe]'` and, on "
            "Debian/Ubuntu, `apt-get install libblas3 liblapack3 libquadmath0` "
            f"({type(exc).__name__}: {exc})"
        ) from exc
    return ops


@contextlib.contextmanager
def quiet():
    """Silence OpenSees's banner and warnings (written by C++ to fd 1 and 2)."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(1), os.dup(2)]
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), 1)
            os.dup2(null.fileno(), 2)
            yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in saved:
            os.close(fd)


# --- the model and its results --------------------------------------------------


@dataclass(frozen=True)
class _BeamElement:
    """One beam element as the mass assembly needs it: end nodes, rigid
    offsets from the nodes to the element ends at rest [m], rest length [m]
    and mass per length [kg/m]; and, for its forces, its OpenSees tag and the
    name of the beam it belongs to.  In space the nodes are the stage nodes
    a rigid link ties the element's end to, the offsets are 3-vectors, and
    ``polar_mass_per_length`` [kg m] is the torsional rotary mass."""

    i: int
    j: int
    offset_i: tuple[float, ...]
    offset_j: tuple[float, ...]
    length: float
    mass_per_length: float
    tag: int = 0
    beam: str = ""
    polar_mass_per_length: float = 0.0


@dataclass
class FEModel:
    """Tags of the OpenSees model built from FE parts.

    Attributes
    ----------
    parts
        The :class:`~flexnet.model.fe_description.FEParts` it was built from.
    stage_nodes
        Stage name → node tag.
    beam_nodes
        Beam name → node tags along it, from ``start`` to ``end`` (first and
        last are the stage or ground nodes).
    elements_per_beam
        Corotational elements per beam.
    elements
        Every beam element (nodes, offsets, length, mass), for :func:`mass_matrix`.
    """

    parts: FEParts
    stage_nodes: dict[str, int]
    beam_nodes: dict[str, list[int]]
    elements_per_beam: int
    elements: list[_BeamElement] = field(default_factory=list)

    def coordinate_dofs(self) -> list[tuple[int, int]]:
        """(node tag, OpenSees DOF 1-3, in space 1-6) of each coordinate of ``parts``."""
        return [(self.stage_nodes[s], dof) for s, dof in map(_split, self.parts.coordinates)]


# --- model -----------------------------------------------------------------------


def _offset(point, stage: FEStage) -> tuple[float, float]:
    return (float(point[0] - stage.position[0]), float(point[1] - stage.position[1]))


class _Builder:
    """Adds nodes and elements to the global OpenSees model, keeping tags."""

    def __init__(self, ops, parts: FEParts):
        self._start(ops, parts, first_transf=2)  # 1: the plain corotational transformation
        ops.geomTransf("Corotational", 1)

    def _start(self, ops, parts: FEParts, first_transf: int) -> None:
        """The tag counters and records every builder starts from."""
        self.ops = ops
        self.parts = parts
        self.stages = {s.name: s for s in parts.stages}
        self.next_node = 1
        self.next_element = 1
        self.next_transf = first_transf
        self.next_material = 1
        self.stage_nodes: dict[str, int] = {}
        self.elements: list[_BeamElement] = []

    def node(self, x: float, y: float) -> int:
        tag = self.next_node
        self.next_node += 1
        self.ops.node(tag, float(x), float(y))
        return tag

    def ground_node(self, point) -> int:
        """A fixed node at ``point``."""
        tag = self.node(*point)
        self.ops.fix(tag, 1, 1, 1)
        return tag

    def stage(self, stage: FEStage) -> int:
        """A node with the stage's mass on X and Y and its inertia (or a held rotation)."""
        tag = self.node(*stage.position)
        fixed = [int(axis in stage.fixed) for axis in ("x", "y")] + [int(not stage.rotates)]
        self.ops.fix(tag, *fixed)
        self.ops.mass(tag, stage.mass, stage.mass, stage.inertia or 0.0)
        self.stage_nodes[stage.name] = tag
        return tag

    def end(self, name: str, point) -> tuple[int, tuple[float, float], bool]:
        """Node, rigid offset [m] and free rotation of a beam end at ``point`` on stage ``name``."""
        if name == GROUND:
            return self.ground_node(point), (0.0, 0.0), False
        stage = self.stages[name]
        return self.stage_nodes[name], _offset(point, stage), stage.rotates

    def beam(self, b: FEBeam, n: int) -> list[int]:
        """``n`` corotational elements along ``b``, clamped to its end nodes
        through rigid offsets, each offset at an element's end I."""
        start, end = np.asarray(b.start, float), np.asarray(b.end, float)
        (na, oa, ra), (nb, ob, rb) = self.end(b.a, start), self.end(b.b, end)
        if n == 1 and any(oa) and any(ob) and ra and rb:
            raise FEUnsupportedError(
                f"beam `{b.name}` joins two rotating stages through offsets at both ends: give it at "
                "least 2 elements (OpenSees's corotational offsets are wrong at an element's end J "
                "where the node rotates)",
                file=self.parts.file,
            )
        interior = [self.node(*(start + (end - start) * k / n)) for k in range(1, n)]
        nodes = [na, *interior, nb]
        for k in range(n):
            ends = [
                (nodes[k], oa if k == 0 else (0.0, 0.0)),
                (nodes[k + 1], ob if k == n - 1 else (0.0, 0.0)),
            ]
            if any(ends[1][1]) and (not any(ends[0][1]) or rb):
                ends.reverse()  # offsets at end I (or, with two, the rotating end's at I)
            self.beam_element(b, ends, b.length / n)
        return nodes

    def beam_element(self, b: FEBeam, ends, length: float) -> None:
        (i, oi), (j, oj) = ends
        transf = 1
        if any(oi) or any(oj):
            transf = self.next_transf
            self.next_transf += 1
            self.ops.geomTransf("Corotational", transf, "-jntOffset", *oi, *oj)
        mass = ["-mass", float(b.mass_per_length), "-cMass"] if b.mass_per_length > 0 else []
        # elasticBeamColumn tag i j A E Iz transf, given as A = EA, E = 1, Iz = EI.
        self.ops.element("elasticBeamColumn", self.next_element, i, j, b.EA, 1.0, b.EI, transf, *mass)
        self.elements.append(
            _BeamElement(i, j, oi, oj, length, b.mass_per_length, tag=self.next_element, beam=b.name)
        )
        self.next_element += 1

    def spring_ends(self, a: str, b: str) -> tuple[int, int]:
        """The stage nodes of a spring; a ground end is a fixed node at the other stage's position."""
        other = self.stages[b if a == GROUND else a]
        return tuple(self.ground_node(other.position) if s == GROUND else self.stage_nodes[s] for s in (a, b))

    def tie(self, name: str, a: str, b: str, stiffness: float) -> None:
        """A stiff rotational spring [N m/rad] on the relative rotation."""
        self.spring(name, a, b, None, stiffness)

    def spring(self, name: str, a: str, b: str, axis, stiffness: float, rotation_axis=None) -> None:
        """A zeroLength element of stiffness [N/m] along ``axis``, or [N m/rad]
        on the rotation (``rotation_axis`` is for space only)."""
        material = self.next_material
        self.next_material += 1
        self.ops.uniaxialMaterial("Elastic", material, float(stiffness))
        if axis is None:
            direction, along = 3, (1.0, 0.0)
        else:
            direction, along = 1, (float(axis[0]), float(axis[1]))
        orient = [along[0], along[1], 0.0, -along[1], along[0], 0.0]
        self.zero_length(self.spring_ends(a, b), material, direction, orient)

    def zero_length(self, ends, material: int, direction: int, orient) -> None:
        """A ``zeroLength`` element of ``material`` along local ``direction`` between two nodes."""
        with quiet():  # OpenSees warns when the two stage nodes are not coincident
            self.ops.element(
                "zeroLength",
                self.next_element,
                *ends,
                "-mat",
                material,
                "-dir",
                direction,
                "-orient",
                *orient,
            )
        self.next_element += 1


class _SpatialBuilder(_Builder):
    """The builder in space (``-ndm 3 -ndf 6``): rigid links in place of joint offsets."""

    def __init__(self, ops, parts: FEParts):
        self._start(ops, parts, first_transf=1)  # every spatial beam gets its own (its vecxz)

    def node(self, x: float, y: float, z: float) -> int:
        tag = self.next_node
        self.next_node += 1
        self.ops.node(tag, float(x), float(y), float(z))
        return tag

    def ground_node(self, point) -> int:
        """A fixed node at ``point``."""
        tag = self.node(*point)
        self.ops.fix(tag, 1, 1, 1, 1, 1, 1)
        return tag

    def stage(self, stage: FEStage) -> int:
        """A node with the stage's mass and the diagonal of its inertia (or held rotations)."""
        tag = self.node(*stage.position)
        self.ops.fix(tag, *(int(stage.holds(axis)) for axis in AXES_3D))
        self.ops.mass(tag, *spatial.opensees_stage_mass(stage))
        self.stage_nodes[stage.name] = tag
        return tag

    def end(self, name: str, point) -> tuple[int, int, tuple[float, ...]]:
        """(node the element ends at, node it moves with, offset [m] between
        them at rest): a beam end away from its stage's position is a node
        rigidly linked to the stage node."""
        if name == GROUND:
            tag = self.ground_node(point)
            return tag, tag, (0.0, 0.0, 0.0)
        stage = self.stages[name]
        master = self.stage_nodes[name]
        offset = tuple(float(p - q) for p, q in zip(point, stage.position))
        if not any(offset):
            return master, master, offset
        tag = self.node(*point)
        self.ops.rigidLink("beam", master, tag)
        return tag, master, offset

    def beam(self, b: FEBeam, n: int) -> list[int]:
        """``n`` corotational elements along ``b`` (vecxz = its height axis),
        their end nodes rigidly linked to the stage nodes."""
        start, end = np.asarray(b.start, float), np.asarray(b.end, float)
        (ea, ma, oa), (eb, mb, ob) = self.end(b.a, start), self.end(b.b, end)
        transf = self.next_transf
        self.next_transf += 1
        self.ops.geomTransf("Corotational", transf, *(float(v) for v in spatial.section_axes(b)[2]))
        interior = [self.node(*(start + (end - start) * k / n)) for k in range(1, n)]
        nodes = [ea, *interior, eb]
        moves_with = [ma, *interior, mb]
        zero = (0.0, 0.0, 0.0)
        offsets = [oa, *[zero] * (n - 1), ob]
        mass = ["-mass", float(b.mass_per_length), "-cMass"] if b.mass_per_length > 0 else []
        for k in range(n):
            tag = self.next_element
            self.next_element += 1
            self.ops.element(
                "elasticBeamColumn", tag, nodes[k], nodes[k + 1], *spatial.elastic_section(b), transf, *mass
            )
            self.elements.append(
                _BeamElement(
                    moves_with[k],
                    moves_with[k + 1],
                    offsets[k],
                    offsets[k + 1],
                    b.length / n,
                    b.mass_per_length,
                    tag=tag,
                    beam=b.name,
                    polar_mass_per_length=b.polar_mass_per_length or 0.0,
                )
            )
        return moves_with

    def tie(self, name: str, a: str, b: str, stiffness: float) -> None:
        """Three stiff rotational springs [N m/rad] on the relative rotations about x, y and z."""
        material = self.next_material
        self.next_material += 1
        self.ops.uniaxialMaterial("Elastic", material, float(stiffness))
        ends = self.spring_ends(a, b)
        with quiet():  # OpenSees warns when the two stage nodes are not coincident
            self.ops.element("zeroLength", self.next_element, *ends, "-mat", *[material] * 3, "-dir", 4, 5, 6)
        self.next_element += 1

    def spring(self, name: str, a: str, b: str, axis, stiffness: float, rotation_axis=None) -> None:
        """A zeroLength element of stiffness [N/m] along ``axis``, or [N m/rad]
        on the relative rotation about ``rotation_axis``."""
        material = self.next_material
        self.next_material += 1
        self.ops.uniaxialMaterial("Elastic", material, float(stiffness))
        along = np.asarray(rotation_axis if axis is None else axis, float)
        across = np.cross(along, np.eye(3)[int(np.argmin(np.abs(along)))])
        orient = [float(v) for v in (*along, *(across / np.linalg.norm(across)))]
        direction = 4 if axis is None else 1
        self.zero_length(self.spring_ends(a, b), material, direction, orient)


def build_fe_model(parts: FEParts, elements_per_beam: int = ELEMENTS_PER_BEAM) -> FEModel:
    """Build the OpenSees model of ``parts`` (wiping any previous model).

    Parameters
    ----------
    parts
        The FE description (:func:`fe_parts` makes one from a mechanism),
        in the plane or in space (``parts.space``).
    elements_per_beam
        Corotational elements per beam (≥ 1).

    Returns
    -------
    FEModel
        The tags of the stage and beam nodes.

    Raises
    ------
    FEUnavailableError
        If OpenSeesPy cannot be imported.
    FEUnsupportedError
        For a one-element beam between two rotating stages with offsets (plane).
    """
    if not isinstance(parts, FEParts):
        raise TypeError(f"build_fe_model takes FEParts (see fe_parts), got {type(parts).__name__}")
    if elements_per_beam < 1:
        raise ModelError(f"elements per beam must be at least 1, got {elements_per_beam}", file=parts.file)
    ops = opensees()
    ops.wipe()
    if parts.space == 3:
        ops.model("basic", "-ndm", 3, "-ndf", 6)
        build = _SpatialBuilder(ops, parts)
    else:
        ops.model("basic", "-ndm", 2, "-ndf", 3)
        build = _Builder(ops, parts)
    for stage in parts.stages:
        build.stage(stage)
    beams = {b.name: build.beam(b, elements_per_beam) for b in parts.beams}
    for s in parts.springs:
        build.spring(s.name, s.a, s.b, s.axis, s.stiffness, s.rotation_axis)
    for t in parts.ties:
        build.tie(t.name, t.a, t.b, t.stiffness)
    return FEModel(
        parts=parts,
        stage_nodes=build.stage_nodes,
        beam_nodes=beams,
        elements_per_beam=elements_per_beam,
        elements=build.elements,
    )


# --- statics -----------------------------------------------------------------------


def _split(coordinate: str) -> tuple[str, int]:
    """``STAGE.x`` → (stage, OpenSees DOF 1); ``.y`` → 2; ``.theta`` → 3."""
    stage, _, axis = coordinate.rpartition(".")
    return stage, _DOF[axis]
