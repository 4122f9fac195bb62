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
its statics and linearizes it; :mod:`flexnet.fe_modes` takes its
frequencies and zeros, :mod:`flexnet.fe_compare` compares them with the
lumped model and :mod:`flexnet.fe_maps` makes CNMP maps of them.

The model is built from a neutral :class:`flexnet.fedata.FEParts` (stages,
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

Operating point and linearization
---------------------------------
Constant loads are applied first (load control).  One prescribed
coordinate is then pushed by OpenSees's ``DisplacementControl``: the
holding force is the load factor of the holder's unit pattern, exactly as
the lumped statics holds a prescription, and it stays a dead load, so the
coordinate is free in the dynamics.  Several prescriptions are pushed
together by a Newton iteration on their holding forces
(:func:`solve_operating_point`).

At that state the tangent stiffness K_t (for corotational elements it
includes the geometric stiffness of the axial forces) is read from OpenSees
(:func:`linearize`).  With massless beams the beam-interior DOFs carry no
mass and no force and are condensed out exactly, leaving K over the stage
coordinates with the diagonal stage masses; with beam mass they cannot be,
and the full pencil (K_t, M) over every free DOF is used.

OpenSees holds one global model: these functions are not thread-safe, and
each :func:`build_fe_model` wipes the previous model; :func:`solve` builds,
solves, linearizes and wipes in one call.

Examples
--------
>>> import flexnet
>>> from flexnet.fe import fe_parts, solve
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
import scipy.linalg

from .errors import ConvergenceError, FlexnetError, ModelError
from .fedata import GROUND, FEBeam, FEChannel, FEContext, FEParts, FEPrescription, FESpring, FEStage, FETie

if TYPE_CHECKING:
    from .mechanism import Mechanism

__all__ = [
    "FEUnavailableError",
    "FEUnsupportedError",
    "FEModel",
    "FEState",
    "FELinear",
    "opensees",
    "quiet",
    "fe_parts",
    "build_fe_model",
    "solve_operating_point",
    "tangent_stiffness",
    "mass_matrix",
    "consistent_beam_mass",
    "coordinate_masses",
    "linearize",
    "solve",
    "ELEMENTS_PER_BEAM",
    "AXIAL_STIFFNESS_RATIO",
    "TIE_STIFFNESS_RATIO",
    "LOAD_STEPS",
]

#: Corotational elements per beam (shortening discretization error ≈ 0.08 %).
ELEMENTS_PER_BEAM = 32
#: Axial stiffness EA/L of a beam over its transverse stiffness 12 EI/L³ [-].
AXIAL_STIFFNESS_RATIO = 1e6
#: Stiffness of a parallelogram's rotation tie over 12 EI/L of its beam [-]
#: (a real pair of beams a distance w apart resists rotation with
#: ≈ 6 (w/T)² EI/L, some 10⁴ EI/L: the tie is ~10³ times stiffer).
TIE_STIFFNESS_RATIO = 1e6
#: Load- and displacement-control steps from the undeformed state.
LOAD_STEPS = 20
#: Newton tolerance on the displacement increment, relative to the shortest beam.
_TOLERANCE = 1e-12
_MAX_ITERATIONS = 50
#: Accepted error of a prescribed displacement (several prescriptions), relative to the shortest beam.
_OUTER_TOLERANCE = 1e-10
_DOF = {"x": 1, "y": 2, "theta": 3}
_HOLDERS = 2  # load pattern (and time series) tag of the holding forces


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


# --- the adapter from a Mechanism ------------------------------------------------


def _wrench(direction) -> tuple[float, float, float]:
    """A 2- or 3-component direction as (fx, fy, moment)."""
    values = [float(v) for v in direction]
    return (values[0], values[1], values[2] if len(values) > 2 else 0.0)


def _fe_channel(ch) -> FEChannel:
    return FEChannel(ch.name, ch.stage, _wrench(ch.direction))


def _fe_stage(stage) -> FEStage:
    position = stage.position if stage.position is not None else (0.0, 0.0)
    return FEStage(
        stage.name,
        float(stage.mass),
        None if stage.inertia is None else float(stage.inertia),
        (float(position[0]), float(position[1])),
        tuple(stage.fixed),
    )


def fe_parts(
    mech: Mechanism,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    tie_stiffness_ratio: float = TIE_STIFFNESS_RATIO,
) -> FEParts:
    """The FE parts of a mechanism, the one adapter from a :class:`flexnet.Mechanism`.

    Every element describes itself (``Element.fe_parts``, the elements
    declaring ``"fe"`` in their ``supports``): an ideal parallelogram is its
    equivalent beam (see the module notes) with EA/L = ``axial_stiffness_ratio``
    × 12 EI/L³ and ``mass_per_length = beam_mass / L``, plus a rotation tie of
    ``tie_stiffness_ratio`` × 12 EI/L [N m/rad] when a stage at either end
    rotates; a beam (and each beam of ``model: beams``) is itself, with its
    density; a spring an :class:`FESpring`.  Each stage is an
    :class:`FEStage` (its ``inertia`` if it has one, its position or the
    origin).

    Raises
    ------
    FEUnsupportedError
        For an element without a finite-element description.
    ModelError
        For non-positive stiffness ratios.
    """
    if not (axial_stiffness_ratio > 0 and tie_stiffness_ratio > 0):
        raise ModelError(
            f"the axial and tie stiffness ratios must be positive, got {axial_stiffness_ratio:g} "
            f"and {tie_stiffness_ratio:g}",
            file=mech.data.file,
        )
    unsupported = [e for e in mech.elements if "fe" not in e.supports]
    if unsupported:
        names = ", ".join(f"`{e.name}` ({e.kind})" for e in unsupported)
        raise FEUnsupportedError(
            f"the beam finite-element model has no description of {names}", file=mech.data.file
        )
    stages = tuple(_fe_stage(s) for s in mech.stages.values())
    context = FEContext(
        {s.name: s.position for s in stages},
        frozenset(s.name for s in stages if s.rotates),
        axial_stiffness_ratio,
        tie_stiffness_ratio,
    )
    rotating = context.rotating
    pieces = [part for e in mech.elements for part in e.fe_parts(context)]
    beams, springs, ties = ([p for p in pieces if isinstance(p, kind)] for kind in (FEBeam, FESpring, FETie))
    thetas = tuple(f"{s}.theta" for s in sorted(rotating) if f"{s}.theta" not in mech.coordinates)
    data = mech.data
    return FEParts(
        name=mech.name,
        stages=stages,
        beams=tuple(beams),
        springs=tuple(springs),
        ties=tuple(ties),
        coordinates=(*mech.coordinates, *thetas),
        prescriptions=tuple(
            FEPrescription(p.coordinate, float(p.value), _fe_channel(p.holder)) for p in data.prescribed
        ),
        loads=tuple(_fe_channel(ch) for ch in data.loads),
        inputs=tuple(_fe_channel(ch) for ch in data.inputs.values()),
        outputs=tuple(_fe_channel(ch) for ch in data.outputs.values()),
        file=data.file,
    )


# --- the model and its results --------------------------------------------------


@dataclass(frozen=True)
class _BeamElement:
    """One beam element as the mass assembly needs it: end nodes, rigid
    offsets from the nodes to the element ends at rest [m], rest length [m]
    and mass per length [kg/m]."""

    i: int
    j: int
    offset_i: tuple[float, float]
    offset_j: tuple[float, float]
    length: float
    mass_per_length: float


@dataclass
class FEModel:
    """Tags of the OpenSees model built from FE parts.

    Attributes
    ----------
    parts
        The :class:`~flexnet.fedata.FEParts` it was built from.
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
        """(node tag, OpenSees DOF 1-3) of each coordinate of ``parts``."""
        return [(self.stage_nodes[s], dof) for s, dof in map(_split, self.parts.coordinates)]


@dataclass
class FEState:
    """An FE static equilibrium.

    Attributes
    ----------
    displacements
        Coordinate name → displacement [m] or rotation [rad].
    holding_forces
        Prescribed coordinate → holding force [N] (or moment [N m]) along its holder.
    steps
        Load/displacement-control steps taken.
    """

    displacements: dict[str, float]
    holding_forces: dict[str, float]
    steps: int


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
        for axis, component in zip(("x", "y", "theta"), ch.direction):
            name = f"{ch.stage}.{axis}"
            if component and name in self.coordinates:  # a component on a bearing goes into it
                v[self.index[self.coordinates.index(name)]] = component
        return v

    def input_vector(self, name: str) -> np.ndarray:
        """Q of input ``name``: its unit force [N] and moment [N m] on the stage node."""
        return self._vector(self.parts.channel("input", name))

    def output_row(self, name: str) -> np.ndarray:
        """c of output ``name``: direction · (x, y, θ) of its stage node."""
        return self._vector(self.parts.channel("output", name))

    def with_stage_masses(self, parts: FEParts) -> FELinear:
        """The same linearization for ``parts`` that differ from this one's
        only in stage masses and inertias (the operating point, K and the
        beam mass do not depend on them): M gains the differences."""
        if parts.with_unit_stage_masses() != self.parts.with_unit_stage_masses():
            raise ModelError("the parts differ in more than stage masses", file=parts.file)
        M = self.M.copy()
        rows = self.index
        for k, (old, new) in enumerate(zip(coordinate_masses(self.parts), coordinate_masses(parts))):
            M[rows[k], rows[k]] += new - old
        return FELinear(self.K, M, self.coordinates, self.index, self.condensed, parts)


# --- model -----------------------------------------------------------------------


def _offset(point, stage: FEStage) -> tuple[float, float]:
    return (float(point[0] - stage.position[0]), float(point[1] - stage.position[1]))


class _Builder:
    """Adds nodes and elements to the global OpenSees model, keeping tags."""

    def __init__(self, ops, parts: FEParts):
        self.ops = ops
        self.parts = parts
        self.stages = {s.name: s for s in parts.stages}
        self.next_node = 1
        self.next_element = 1
        self.next_transf = 2  # 1: the plain corotational transformation
        self.next_material = 1
        self.stage_nodes: dict[str, int] = {}
        self.elements: list[_BeamElement] = []
        ops.geomTransf("Corotational", 1)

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
        self.next_element += 1
        self.elements.append(_BeamElement(i, j, oi, oj, length, b.mass_per_length))

    def spring_ends(self, a: str, b: str) -> tuple[int, int]:
        """The stage nodes of a spring; a ground end is a fixed node at the other stage's position."""
        other = self.stages[b if a == GROUND else a]
        return tuple(self.ground_node(other.position) if s == GROUND else self.stage_nodes[s] for s in (a, b))

    def spring(self, name: str, a: str, b: str, axis, stiffness: float) -> None:
        """A zeroLength element of stiffness [N/m] along ``axis``, or [N m/rad] on the rotation."""
        material = self.next_material
        self.next_material += 1
        self.ops.uniaxialMaterial("Elastic", material, float(stiffness))
        if axis is None:
            direction, along = 3, (1.0, 0.0)
        else:
            direction, along = 1, (float(axis[0]), float(axis[1]))
        orient = [along[0], along[1], 0.0, -along[1], along[0], 0.0]
        with quiet():  # OpenSees warns when the two stage nodes are not coincident
            self.ops.element(
                "zeroLength",
                self.next_element,
                *self.spring_ends(a, b),
                "-mat",
                material,
                "-dir",
                direction,
                "-orient",
                *orient,
            )
        self.next_element += 1


def build_fe_model(parts: FEParts, elements_per_beam: int = ELEMENTS_PER_BEAM) -> FEModel:
    """Build the OpenSees model of ``parts`` (wiping any previous model).

    Parameters
    ----------
    parts
        The FE description (:func:`fe_parts` makes one from a mechanism).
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
        For a one-element beam between two rotating stages with offsets.
    """
    if not isinstance(parts, FEParts):
        raise TypeError(f"build_fe_model takes FEParts (see fe_parts), got {type(parts).__name__}")
    if elements_per_beam < 1:
        raise ModelError(f"elements per beam must be at least 1, got {elements_per_beam}", file=parts.file)
    ops = opensees()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    build = _Builder(ops, parts)
    for stage in parts.stages:
        build.stage(stage)
    beams = {b.name: build.beam(b, elements_per_beam) for b in parts.beams}
    for s in parts.springs:
        build.spring(s.name, s.a, s.b, s.axis, s.stiffness)
    for t in parts.ties:
        build.spring(t.name, t.a, t.b, None, t.stiffness)
    return FEModel(parts, build.stage_nodes, beams, elements_per_beam, build.elements)


# --- statics -----------------------------------------------------------------------


def _split(coordinate: str) -> tuple[str, int]:
    """``STAGE.x`` → (stage, OpenSees DOF 1); ``.y`` → 2; ``.theta`` → 3."""
    stage, _, axis = coordinate.rpartition(".")
    return stage, _DOF[axis]


def _shortest_beam(fe: FEModel) -> float:
    return min((b.length for b in fe.parts.beams), default=1.0)


def _static_analysis(ops, fe: FEModel) -> None:
    ops.constraints("Plain")
    ops.numberer("RCM")
    ops.system("UmfPack")
    ops.test("NormDispIncr", _TOLERANCE * _shortest_beam(fe), _MAX_ITERATIONS)
    ops.algorithm("Newton")


def _analyze(ops, fe: FEModel, steps: int, what: str) -> None:
    """``steps`` analysis steps; ConvergenceError at the first that fails."""
    for step in range(steps):
        with quiet():
            status = ops.analyze(1)
        if status != 0:
            raise ConvergenceError(
                f"beam finite-element model: Newton did not converge in step {step + 1} of {steps} "
                f"while {what}; try more steps (--steps)",
                file=fe.parts.file,
            )


def _stage_displacements(ops, fe: FEModel) -> dict[str, float]:
    return {
        c: float(ops.nodeDisp(fe.stage_nodes[s], dof))
        for c, (s, dof) in ((c, _split(c)) for c in fe.parts.coordinates)
    }


def _load(ops, fe: FEModel, ch: FEChannel, scale: float = 1.0) -> None:
    ops.load(fe.stage_nodes[ch.stage], *(float(scale * v) for v in ch.direction))


def _apply_loads(ops, fe: FEModel, steps: int) -> None:
    """Ramp the constant loads [N, N m] by load control, then hold them."""
    if not fe.parts.loads:
        return
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for ch in fe.parts.loads:
        _load(ops, fe, ch)
    ops.integrator("LoadControl", 1.0 / steps)
    ops.analysis("Static")
    _analyze(ops, fe, steps, "applying the constant loads")
    ops.loadConst("-time", 0.0)


def _push_one(ops, fe: FEModel, prescription: FEPrescription, steps: int) -> dict[str, float]:
    """DisplacementControl of one coordinate; the load factor of the holder's
    unit pattern is the holding force [N] (or moment [N m])."""
    stage, dof = _split(prescription.coordinate)
    node = fe.stage_nodes[stage]
    ops.timeSeries("Linear", _HOLDERS)
    ops.pattern("Plain", _HOLDERS, _HOLDERS)
    _load(ops, fe, prescription.holder)
    increment = (prescription.value - ops.nodeDisp(node, dof)) / steps
    ops.integrator("DisplacementControl", node, dof, increment)
    ops.analysis("Static")
    _analyze(ops, fe, steps, f"pushing {prescription.coordinate}")
    return {prescription.coordinate: float(ops.getLoadFactor(_HOLDERS))}


def _holder_matrix(fe: FEModel, prescriptions) -> np.ndarray:
    """Unit holding-force patterns over the coordinates, one column each."""
    index = {c: i for i, c in enumerate(fe.parts.coordinates)}
    H = np.zeros((len(index), len(prescriptions)))
    for k, p in enumerate(prescriptions):
        for axis, component in zip(_DOF, p.holder.direction):
            row = index.get(f"{p.holder.stage}.{axis}")
            if row is not None:  # a component on a bearing goes into the bearing
                H[row, k] = component
    return H


def _set_holding_forces(ops, fe: FEModel, prescriptions, forces: np.ndarray) -> None:
    """Replace the holders' load pattern by the forces [N] (dead loads)."""
    ops.remove("loadPattern", _HOLDERS)
    ops.pattern("Plain", _HOLDERS, _HOLDERS)
    for p, force in zip(prescriptions, forces):
        _load(ops, fe, p.holder, force)


def _equilibrium(ops, fe: FEModel) -> None:
    """Static equilibrium under the current loads (zero load increment)."""
    ops.system("UmfPack")
    ops.integrator("LoadControl", 0.0)
    ops.analysis("Static")
    _analyze(ops, fe, 1, "solving for the holding forces")


def _push_several(ops, fe: FEModel, prescriptions, steps: int) -> dict[str, float]:
    """Displacement control of several coordinates at once.

    DisplacementControl controls a single DOF, so the holding forces F [N]
    are found by a chord Newton method on the residual u_p(F) - target: in
    each step the FE equilibrium under the current F is solved and F is
    corrected with the compliance J = S K_c⁻¹ H (S selects the prescribed
    coordinates, the columns of H are the holders' unit patterns, K_c is
    :func:`tangent_stiffness`), refreshed when the residual stops falling
    fast.  The holding forces stay dead loads, as in the lumped statics.
    """
    coordinates = list(fe.parts.coordinates)
    selected = [coordinates.index(p.coordinate) for p in prescriptions]
    H = _holder_matrix(fe, prescriptions)
    tolerance = _OUTER_TOLERANCE * _shortest_beam(fe)
    ops.timeSeries("Constant", _HOLDERS)
    ops.pattern("Plain", _HOLDERS, _HOLDERS)
    start = np.array([_stage_displacements(ops, fe)[p.coordinate] for p in prescriptions])
    values = np.array([p.value for p in prescriptions])
    forces = np.zeros(len(prescriptions))
    J = None
    for step in range(1, steps + 1):
        target = start + (values - start) * step / steps
        previous = np.inf
        for _ in range(_MAX_ITERATIONS):
            _set_holding_forces(ops, fe, prescriptions, forces)
            _equilibrium(ops, fe)
            state = _stage_displacements(ops, fe)
            residual = np.array([state[p.coordinate] for p in prescriptions]) - target
            size = float(np.abs(residual).max())
            if size < tolerance:
                break
            if J is None or size > 0.25 * previous:
                J = np.linalg.solve(tangent_stiffness(fe), H)[selected]
            previous = size
            forces = forces - np.linalg.solve(J, residual)
        else:
            raise ConvergenceError(
                f"beam finite-element model: the holding forces did not converge in step {step} of {steps} "
                "while pushing the prescribed coordinates; try more steps (--steps)",
                file=fe.parts.file,
            )
    return {p.coordinate: float(f) for p, f in zip(prescriptions, forces)}


def solve_operating_point(fe: FEModel, steps: int = LOAD_STEPS) -> FEState:
    """Push the FE model to its operating point.

    Constant loads are ramped first; then one prescription is pushed by
    DisplacementControl, several by a Newton iteration on their holding
    forces.  Each holding force stays a dead load, so the prescribed
    coordinates are free in the eigenvalue analysis, as in the lumped model.

    Parameters
    ----------
    fe
        A model from :func:`build_fe_model` (the current OpenSees model).
    steps
        Load- and displacement-control steps (≥ 1).

    Returns
    -------
    FEState
        Stage displacements [m] and rotations [rad], holding forces [N].

    Raises
    ------
    ConvergenceError
        If Newton's method fails in a step (never ignored).
    """
    if steps < 1:
        raise ModelError(f"steps must be at least 1, got {steps}", file=fe.parts.file)
    ops = opensees()
    _static_analysis(ops, fe)
    _apply_loads(ops, fe, steps)
    prescribed = fe.parts.prescriptions
    holding: dict[str, float] = {}
    if len(prescribed) == 1:
        holding = _push_one(ops, fe, prescribed[0], steps)
    elif prescribed:
        holding = _push_several(ops, fe, prescribed, steps)
    return FEState(_stage_displacements(ops, fe), holding, steps)


# --- linearization -------------------------------------------------------------------


def _full_tangent(ops, fe: FEModel) -> np.ndarray:
    """The tangent stiffness over every free DOF at the current state.

    One Newton iteration with zero load increment forms the tangent at the
    converged state (corotational, so including the geometric stiffness of
    the axial forces); OpenSees numbers the equations.
    """
    ops.system("FullGeneral")
    ops.integrator("LoadControl", 0.0)
    ops.analysis("Static")
    _analyze(ops, fe, 1, "forming the tangent stiffness")
    size = ops.systemSize()
    A = np.array(ops.printA("-ret"), dtype=float).reshape(size, size)
    return 0.5 * (A + A.T)


def _coordinate_equations(ops, fe: FEModel) -> np.ndarray:
    """Equation number of each coordinate (valid after an analysis was set up)."""
    return np.array([ops.nodeDOFs(node)[dof - 1] for node, dof in fe.coordinate_dofs()], int)


def tangent_stiffness(fe: FEModel) -> np.ndarray:
    """The FE tangent stiffness at the current state, condensed onto the
    stage coordinates [N/m; N/rad and N m/rad for rotations].

    The beam-interior DOFs are condensed out, K_c = K_ss - K_sr K_rr⁻¹ K_rs;
    that is exact for the dynamics only where those DOFs carry no mass
    (massless beams).

    Returns
    -------
    ndarray, shape (n_coordinates, n_coordinates)
        Symmetric, over ``fe.parts.coordinates``.
    """
    ops = opensees()
    A = _full_tangent(ops, fe)
    stage = _coordinate_equations(ops, fe)
    rest = np.setdiff1d(np.arange(A.shape[0]), stage)
    K_ss, K_sr, K_rr = A[np.ix_(stage, stage)], A[np.ix_(stage, rest)], A[np.ix_(rest, rest)]
    K = K_ss - K_sr @ np.linalg.solve(K_rr, K_sr.T)
    return 0.5 * (K + K.T)


def coordinate_masses(parts: FEParts) -> np.ndarray:
    """Mass [kg] (or inertia [kg m²] for a rotation) of each coordinate's stage."""
    out = []
    for c in parts.coordinates:
        stage, dof = _split(c)
        s = parts.stage(stage)
        out.append(s.inertia if dof == 3 else s.mass)
    return np.array(out, float)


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

    Stage masses on their nodes' X and Y and inertias on their rotations,
    plus, for every beam element with mass, the consistent mass
    (:func:`consistent_beam_mass`) in the element's current chord frame,
    mapped to the nodes through the rigid offsets.  Assembled here rather
    than taken from OpenSees (whose ``-cMass`` uses the rest frame and
    ignores the offsets), so that a rotating stage feels the mass at its
    beams' attachment points; where no offset rotates and the beams are
    straight the two are the same matrix (tests/test_fe_beam_mass.py).
    Call after :func:`tangent_stiffness` or :func:`linearize`, which number
    the equations.
    """
    ops = opensees()
    size = ops.systemSize()
    M = np.zeros((size, size))
    rows = _coordinate_equations(ops, fe)
    M[rows, rows] += coordinate_masses(fe.parts)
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
        (:func:`tangent_stiffness`) with the diagonal stage masses, exact for
        massless beams only.  True: the full tangent and :func:`mass_matrix`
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
        return FELinear(K, np.diag(coordinate_masses(fe.parts)), coordinates, index, True, fe.parts)
    K = _full_tangent(ops, fe)
    return FELinear(K, mass_matrix(fe), coordinates, _coordinate_equations(ops, fe), False, fe.parts)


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
