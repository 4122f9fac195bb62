"""Beam finite-element model of a flexure mechanism (OpenSeesPy): an
independent check of the lumped model.

The lumped model (docs/theory.md §1-5) replaces every parallelogram by the
3/5 arc-length constraint d·r = -(3/5) t²/L and the energy ½ k t².  Here
the same mechanism is rebuilt from corotational elastic beam elements,
pushed to its operating point by a nonlinear static analysis, and its
tangent eigenvalues and transfer-function zeros are computed: the
arc-length law, the load stiffening and the elimination of constraints are
all replaced by plain (geometrically exact) beam mechanics.

The model is built from a neutral :class:`flexnet.fedata.FEParts` (stages,
beams, springs, rotation ties, prescriptions, loads, channels) and from
nothing else; :func:`fe_parts` is the one adapter from a
:class:`flexnet.Mechanism`.  Every function after it works on parts, so a
mechanism no file can describe yet (a stage on two real beams) can be built
by hand.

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

For a :class:`flexnet.Mechanism` (:func:`fe_parts`) every parallelogram is
ONE equivalent beam of bending stiffness E'·(count·I): two beams whose ends
cannot rotate deform identically, so the pair acts exactly as one beam with
the summed second moment of area (the same transverse stiffness 24 E' I/L³,
the same deflected shape and arc-length shortening, the same geometric
stiffness under the summed axial force).  Without a ``section`` the bending
stiffness comes from the transverse stiffness: E'·(count·I) = k L³/12.  Its
beams' mass, when given (``beam_mass``), is spread along it, and when a
stage at either end rotates a tie holds their relative rotation.  The beams
are nearly inextensible: EA/L = :data:`AXIAL_STIFFNESS_RATIO` (10⁶) × 12 EI/L³
(the Table 3 beams have L²/T² ≈ 5800); from 10⁶ to 10⁸ the frequencies move
by less than 3·10⁻⁶ (docs/validation-fe.md).  What axial compliance remains
in a bent beam is the elastokinematic one of its curvature — beam physics
the rigid 3/5 constraint leaves out, and which this check includes.

Why several elements per beam: a single corotational element keeps its
chord length, so its end moves on a circle and shortens by t²/(2L) instead
of the 3/5 law's 3t²/(5L); the bowing of the elastic curve is recovered as
the beam is subdivided, with an error of about (1/1.2)(1/n)² in the
shortening: 0.08 % at the default n = 32.

Operating point, modes and zeros
--------------------------------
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
and the full pencil (K_t, M) over every free DOF is used.  Frequencies come
from the symmetric-definite eigenproblem — in the full case solved as
M φ = (1/ω²) K_t φ, because the element-level modes (ω² up to ~10¹⁶ s⁻²)
would otherwise swamp the low ones with roundoff.  The zeros of a channel
are the finite eigenvalues u = s² of the structured pencil
[[K_t + u M, Q], [c, 0]] (:func:`flexnet.analysis.pencil_zeros`, never
polynomial coefficients; Q the input's unit force on its stage node, c the
output's reading of its stage node), condensed or full as above; the
condensation is exact for the zeros too, since the condensed DOFs have
neither mass nor input nor output.

OpenSees holds one global model: these functions are not thread-safe, and
each :func:`build_fe_model` wipes the previous model.

Examples
--------
>>> import flexnet
>>> from flexnet.fe import compare_frequencies
>>> result = compare_frequencies(flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.05))  # doctest: +SKIP
>>> [f"{d:+.3%}" for d in result.relative_difference]  # doctest: +SKIP
['-0.000%', '+0.096%', '+0.097%', '+0.097%']
"""

from __future__ import annotations

import contextlib
import itertools
import os
import sys
import time
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from . import analysis
from .elements import ARC_LENGTH_COEFFICIENT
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
    "FEZeros",
    "FrequencyComparison",
    "ZeroComparison",
    "ShiftPoint",
    "opensees",
    "fe_parts",
    "build_fe_model",
    "solve_operating_point",
    "tangent_stiffness",
    "mass_matrix",
    "consistent_beam_mass",
    "linearize",
    "fe_frequencies",
    "fe_zeros",
    "compare_frequencies",
    "compare_zeros",
    "FECnmpMap",
    "fe_cnmp_map",
    "fe_point_zeros",
    "cnmp_bands",
    "dpfm_axial_shift",
    "ELEMENTS_PER_BEAM",
    "AXIAL_STIFFNESS_RATIO",
    "TIE_STIFFNESS_RATIO",
    "LOAD_STEPS",
    "BAND_FACTOR",
    "INTERNAL_ZERO_LIMIT",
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
#: Zeros count as "in the band" of the lumped model below this factor times
#: its highest natural frequency [-].
BAND_FACTOR = 2.0
#: FE zeros beyond the band are listed up to this factor times the band edge
#: [-]; further out they are those of single elements and of the artificial
#: axial stiffness, and are only counted.
INTERNAL_ZERO_LIMIT = 100.0
#: Newton tolerance on the displacement increment, relative to the shortest beam.
_TOLERANCE = 1e-12
_MAX_ITERATIONS = 50
#: Accepted error of a prescribed displacement (several prescriptions), relative to the shortest beam.
_OUTER_TOLERANCE = 1e-10
#: Relative frequency gap below which FE modes count as one repeated mode (for the MAC).
_REPEATED = 1e-6
#: A zero u within this relative distance of an FE pole -ω² cancels it (the
#: mode is uncontrollable or unobservable); exact cancellations of a
#: mirror-symmetric mesh come out at ~1e-10.
_CANCELLED = 1e-8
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
        with _quiet():
            import openseespy.opensees as ops
    except Exception as exc:  # ImportError, or RuntimeError from a missing BLAS/LAPACK
        raise FEUnavailableError(
            "the beam finite-element check needs OpenSeesPy: `pip install 'flexnet[fe]'` and, on "
            "Debian/Ubuntu, `apt-get install libblas3 liblapack3 libquadmath0` "
            f"({type(exc).__name__}: {exc})"
        ) from exc
    return ops


@contextlib.contextmanager
def _quiet():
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
    inertia = getattr(stage, "inertia", None)
    return FEStage(
        stage.name,
        float(stage.mass),
        None if inertia is None else float(inertia),
        (float(position[0]), float(position[1])),
        tuple(stage.fixed),
    )


def fe_parts(
    mech: Mechanism,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    tie_stiffness_ratio: float = TIE_STIFFNESS_RATIO,
) -> FEParts:
    """The FE parts of a mechanism: the only place that looks at element types.

    Every element describes itself (``Element.fe_parts``, the elements
    declaring ``"fe"`` in their ``supports``): an ideal parallelogram is its
    equivalent beam (see the module notes) with EA/L = ``axial_stiffness_ratio``
    × 12 EI/L³ and ``mass_per_length = beam_mass / L``, plus a rotation tie of
    ``tie_stiffness_ratio`` × 12 EI/L [N m/rad] when a stage at either end
    rotates; a beam is itself; a spring an :class:`FESpring`.  Each stage is
    an :class:`FEStage` (its ``inertia`` if it has one, its position or the
    origin).

    Raises
    ------
    FEUnsupportedError
        For an element other than a parallelogram or a spring.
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


# --- results -------------------------------------------------------------------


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
        for k, (old, new) in enumerate(zip(_coordinate_masses(self.parts), _coordinate_masses(parts))):
            M[rows[k], rows[k]] += new - old
        return FELinear(self.K, M, self.coordinates, self.index, self.condensed, parts)


@dataclass
class FEZeros:
    """Zeros of one FE channel, split at the edge of the lumped model's band.

    Zeros in s [rad/s] come as ±√u of each zero u = s²; Hz arrays hold s/2π.

    Attributes
    ----------
    input, output
        Channel names.
    u
        Every finite zero in u = s² [rad²/s²], ascending |u|.
    band_edge_hz
        Zeros with |s|/2π below it are "in the band" [Hz].
    zeros_hz, classes, labels
        The in-band zeros s/2π [Hz], their class counts (a CNMP quartet
        gives ``CNMP: 2``, see :func:`flexnet.analysis.classify_u`) and one
        label per in-band u.
    internal_zeros_hz, internal_classes
        The zeros beyond the band, up to ``limit_hz`` (beam-internal), and
        their class counts.
    beyond_limit
        How many zeros u lie beyond ``limit_hz`` (counted, not listed).
    cancelled_hz
        Zeros s/2π [Hz] that coincide with an FE pole (among the lowest
        ``n_coordinates`` modes): pole-zero cancellations of a mode the
        input does not excite or the output does not see; left out of the
        lists and counts above, as the lumped model leaves the mode out.
    condensed
        Whether the pencil was condensed onto the stage coordinates.
    """

    input: str
    output: str
    u: np.ndarray
    band_edge_hz: float
    zeros_hz: np.ndarray
    classes: dict[str, int]
    labels: list[str]
    internal_zeros_hz: np.ndarray
    internal_classes: dict[str, int]
    limit_hz: float
    beyond_limit: int
    cancelled_hz: np.ndarray
    condensed: bool

    @property
    def cnmp(self) -> int:
        """Number of CNMP zeros in the band."""
        return self.classes["CNMP"]


@dataclass
class ZeroComparison:
    """Lumped against FE zeros of one channel at the operating point.

    Attributes
    ----------
    input, output
        Channel names.
    lumped_zeros_hz, lumped_classes
        The lumped model's zeros s/2π [Hz] and class counts.
    fe
        The FE zeros (:class:`FEZeros`), band edge = :data:`BAND_FACTOR` ×
        the lumped model's highest natural frequency.
    """

    input: str
    output: str
    lumped_zeros_hz: np.ndarray
    lumped_classes: dict[str, int]
    fe: FEZeros

    def as_dict(self) -> dict:
        """Plain values for JSON (zeros in Hz)."""
        fe = self.fe
        return {
            "input": self.input,
            "output": self.output,
            "band_edge_hz": fe.band_edge_hz,
            "lumped_cnmp": self.lumped_classes["CNMP"],
            "fe_cnmp": fe.cnmp,
            "lumped_classes": self.lumped_classes,
            "fe_classes": fe.classes,
            "lumped_zeros_hz": self.lumped_zeros_hz,
            "fe_zeros_hz": fe.zeros_hz,
            "fe_beam_internal_zeros_hz": fe.internal_zeros_hz,
            "fe_beam_internal_classes": fe.internal_classes,
            "fe_beam_internal_limit_hz": fe.limit_hz,
            "fe_zeros_beyond_limit": fe.beyond_limit,
            "fe_cancelled_zeros_hz": fe.cancelled_hz,
            "fe_condensed": fe.condensed,
        }


@dataclass
class FrequencyComparison:
    """Lumped against FE natural frequencies at the operating point.

    Attributes
    ----------
    mechanism
        Mechanism name.
    lumped_hz, fe_hz
        Natural frequencies [Hz], ascending; ``fe_hz`` holds the lowest
        ``dof`` FE modes.
    relative_difference
        (fe - lumped) / lumped [-], mode by mode.
    mac
        Mass-weighted modal assurance criterion of each lumped mode against
        the FE mode of the same rank [-] (1 = same shape); for a repeated FE
        frequency, against the span of the repeated modes.
    next_fe_hz
        The lowest FE frequency beyond the lumped model's DOF [Hz]: an axial
        or beam-internal mode, outside the lumped model.
    displacement_difference
        Largest |FE - lumped| stage displacement at the operating point [m].
    lumped_state, fe_state
        The two operating points (coordinate → m).
    lumped_holding, fe_holding
        Holding forces of the prescriptions (coordinate → N).
    elements_per_beam, axial_stiffness_ratio, steps
        The FE settings used.
    beam_mass
        Total beam mass of the FE model [kg] (0: massless beams, condensed model).
    zeros
        The channel's zeros when an input and an output were given.
    """

    mechanism: str
    lumped_hz: np.ndarray
    fe_hz: np.ndarray
    relative_difference: np.ndarray
    mac: np.ndarray
    next_fe_hz: float
    displacement_difference: float
    lumped_state: dict[str, float]
    fe_state: dict[str, float]
    lumped_holding: dict[str, float]
    fe_holding: dict[str, float]
    elements_per_beam: int
    axial_stiffness_ratio: float
    steps: int
    parameters: dict[str, float] = field(default_factory=dict)
    beam_mass: float = 0.0
    zeros: ZeroComparison | None = None

    def as_dict(self) -> dict:
        """Plain values for JSON (frequencies in Hz, displacements in m, forces in N)."""
        data = {
            "mechanism": self.mechanism,
            "lumped_hz": self.lumped_hz,
            "fe_hz": self.fe_hz,
            "relative_difference": self.relative_difference,
            "mac": self.mac,
            "next_fe_hz": self.next_fe_hz,
            "displacement_difference_m": self.displacement_difference,
            "lumped_operating_point_m": self.lumped_state,
            "fe_operating_point_m": self.fe_state,
            "lumped_holding_forces_n": self.lumped_holding,
            "fe_holding_forces_n": self.fe_holding,
            "elements_per_beam": self.elements_per_beam,
            "axial_stiffness_ratio": self.axial_stiffness_ratio,
            "steps": self.steps,
            "beam_mass_kg": self.beam_mass,
            "parameters": self.parameters,
        }
        if self.zeros is not None:
            data.update(self.zeros.as_dict())
        return data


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
        with _quiet():  # OpenSees warns when the two stage nodes are not coincident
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
        with _quiet():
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


# --- dynamics -----------------------------------------------------------------------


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
    return np.array(
        [ops.nodeDOFs(fe.stage_nodes[s])[dof - 1] for s, dof in map(_split, fe.parts.coordinates)], int
    )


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


def _coordinate_masses(parts: FEParts) -> np.ndarray:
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
    M[rows, rows] += _coordinate_masses(fe.parts)
    for e in fe.elements:
        if e.mass_per_length <= 0:
            continue
        Me, eq = _element_mass(ops, e)
        keep = [k for k, q in enumerate(eq) if q >= 0]
        M[np.ix_([eq[k] for k in keep], [eq[k] for k in keep])] += Me[np.ix_(keep, keep)]
    return 0.5 * (M + M.T)


def linearize(fe: FEModel) -> FELinear:
    """The FE model linearized at its current (operating) state.

    Massless beams: K condensed onto the stage coordinates
    (:func:`tangent_stiffness`) with the diagonal stage masses.  Beams with
    mass: the full tangent and :func:`mass_matrix` over every free DOF.
    """
    ops = opensees()
    coordinates = list(fe.parts.coordinates)
    if not fe.parts.has_beam_mass:
        K = tangent_stiffness(fe)
        index = np.arange(len(coordinates))
        return FELinear(K, np.diag(_coordinate_masses(fe.parts)), coordinates, index, True, fe.parts)
    K = _full_tangent(ops, fe)
    return FELinear(K, mass_matrix(fe), coordinates, _coordinate_equations(ops, fe), False, fe.parts)


def _not_positive(fe_or_parts, detail: str) -> ModelError:
    parts = getattr(fe_or_parts, "parts", fe_or_parts)
    return ModelError(
        f"the FE tangent stiffness is not positive definite at the operating point ({detail})",
        file=parts.file,
    )


def _lowest_modes(lin: FELinear, count: int) -> tuple[np.ndarray, np.ndarray]:
    """ω² [1/s²] and M-normalized shapes (all DOFs) of the ``count`` lowest modes.

    Condensed: K φ = ω² M φ directly.  Full: M φ = μ K φ, μ = 1/ω², keeping
    the largest μ — Cholesky of the well-conditioned-in-this-sense K, so the
    low modes keep their relative accuracy next to element-level modes of
    ω² ~ 10¹⁶ s⁻² (solving with M's Cholesky loses ~10⁻⁴ on them).
    """
    n = lin.K.shape[0]
    count = min(count, n)
    if lin.condensed:
        w2, shapes = scipy.linalg.eigh(lin.K, lin.M)
        if not np.all(w2 > 0):
            raise _not_positive(lin.parts, f"eigenvalues {w2} 1/s²")
        return w2[:count], shapes[:, :count]
    try:
        mu, shapes = scipy.linalg.eigh(lin.M, lin.K, subset_by_index=[n - count, n - 1])
    except np.linalg.LinAlgError as exc:
        raise _not_positive(lin.parts, "its Cholesky factorization fails") from exc
    if not np.all(mu > 0):
        raise ModelError("fewer FE modes with mass than requested", file=lin.parts.file)
    mu, shapes = mu[::-1], shapes[:, ::-1]
    shapes = shapes / np.sqrt(np.einsum("ik,ij,jk->k", shapes, lin.M, shapes))
    return 1.0 / mu, shapes


def fe_frequencies(
    fe: FEModel, method: str | None = None, count: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Tangent natural frequencies of the current FE state.

    Parameters
    ----------
    fe
        The model, at its operating point.
    method
        ``"condensed"``: :func:`tangent_stiffness` with the stage masses
        (massless beams only).  ``"full"``: :func:`linearize`'s full pencil
        (K_t, M) over every DOF.  ``"opensees"``: OpenSees's
        ``eigen -fullGenLapack`` on the full model (dense; a check).
        Default: condensed for massless beams, full otherwise.  OpenSees's
        default ARPACK solver fails on massless beams: the mass matrix then
        has rank ``n_coordinates``.
    count
        Number of modes (default: the number of coordinates).

    Returns
    -------
    frequencies : ndarray, shape (count,)
        Ascending natural frequencies [Hz].
    shapes : ndarray, shape (n_coordinates, count)
        Mode shapes over the coordinates: the rows of the mass-normalized
        FE modes (ΦᵀMΦ = I over every DOF of the pencil used).
    """
    coordinates = list(fe.parts.coordinates)
    count = count or len(coordinates)
    method = method or ("full" if fe.parts.has_beam_mass else "condensed")
    if method == "opensees":
        return _opensees_frequencies(fe, count)
    if method not in ("condensed", "full"):
        raise ValueError(f"method must be 'condensed', 'full' or 'opensees', got {method!r}")
    if method == "condensed" and fe.parts.has_beam_mass:
        raise ModelError("beams with mass cannot be condensed out; use the full model", file=fe.parts.file)
    lin = linearize(fe) if method == "condensed" or fe.parts.has_beam_mass else _full_linear(fe)
    w2, shapes = _lowest_modes(lin, count)
    return np.sqrt(w2) / (2 * np.pi), shapes[lin.index]


def _full_linear(fe: FEModel) -> FELinear:
    """The full pencil even for massless beams (a check of the condensation)."""
    ops = opensees()
    K = _full_tangent(ops, fe)
    return FELinear(
        K, mass_matrix(fe), list(fe.parts.coordinates), _coordinate_equations(ops, fe), False, fe.parts
    )


def _opensees_frequencies(fe: FEModel, count: int) -> tuple[np.ndarray, np.ndarray]:
    ops = opensees()
    with _quiet():
        eigenvalues = np.asarray(ops.eigen("-fullGenLapack", count), dtype=float)
    if not np.all(eigenvalues > 0):
        raise _not_positive(fe, f"eigenvalues {eigenvalues} 1/s²")
    dofs = [(fe.stage_nodes[s], dof) for s, dof in map(_split, fe.parts.coordinates)]
    shapes = np.array([[ops.nodeEigenvector(n, k + 1, dof) for k in range(count)] for n, dof in dofs])
    if not fe.parts.has_beam_mass:
        masses = _coordinate_masses(fe.parts)
        shapes = shapes / np.sqrt(np.einsum("ik,i,ik->k", shapes, masses, shapes))
    order = np.argsort(eigenvalues)
    return np.sqrt(eigenvalues[order]) / (2 * np.pi), shapes[:, order]


def _s_hz(u: np.ndarray) -> np.ndarray:
    """Both roots ±√u of each zero u, as s/2π [Hz], sorted by real then imaginary part."""
    root = np.sqrt(u.astype(complex))
    s = np.concatenate([root, -root]) / (2 * np.pi)
    return s[np.lexsort((s.imag, s.real))]


def fe_zeros(
    lin: FELinear, input: str, output: str, band_edge_hz: float, limit: float = INTERNAL_ZERO_LIMIT
) -> FEZeros:
    """Zeros of the FE channel ``input`` → ``output`` of a linearization.

    The finite eigenvalues u = s² of [[K + u M, Q], [c, 0]]
    (:func:`flexnet.analysis.pencil_zeros`), condensed or full as
    ``lin`` is, split at ``band_edge_hz`` and classified with
    :func:`flexnet.analysis.classify_u` (scale: the band edge's ω²).

    Parameters
    ----------
    lin
        From :func:`linearize`.
    input, output
        Channel names in ``lin.parts``.
    band_edge_hz
        Edge of the band the lumped model describes [Hz] (> 0).
    limit
        Zeros beyond the band are listed up to ``limit`` × the edge and only
        counted further out.
    """
    if not band_edge_hz > 0:
        raise ModelError(f"the band edge must be positive, got {band_edge_hz:g} Hz", file=lin.parts.file)
    u = analysis.pencil_zeros(lin.K, -lin.M, lin.input_vector(input), lin.output_row(output))
    u = u[np.argsort(np.abs(u))]
    poles = -_lowest_modes(lin, len(lin.coordinates))[0]
    cancelled = np.array([np.abs(poles - z).min() <= _CANCELLED * abs(z) for z in u], bool).reshape(u.shape)
    size = np.sqrt(np.abs(u)) / (2 * np.pi)
    band = (size < band_edge_hz) & ~cancelled
    internal = (size >= band_edge_hz) & (size < limit * band_edge_hz) & ~cancelled
    scale = (2 * np.pi * band_edge_hz) ** 2
    classes, labels = analysis.classify_u(u[band], scale)
    internal_classes, _ = analysis.classify_u(u[internal], scale)
    return FEZeros(
        input,
        output,
        u,
        float(band_edge_hz),
        _s_hz(u[band]),
        classes,
        labels,
        _s_hz(u[internal]),
        internal_classes,
        float(limit * band_edge_hz),
        int(np.count_nonzero((size >= limit * band_edge_hz) & ~cancelled)),
        _s_hz(u[cancelled]),
        lin.condensed,
    )


# --- against the lumped model ---------------------------------------------------------


def _lumped_modes(mech: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [Hz] and mass-normalized shapes over all coordinates."""
    model = mech.linearize()
    eigenvalues, vectors = scipy.linalg.eigh(model.K, model.M)
    return np.sqrt(np.clip(eigenvalues, 0, None)) / (2 * np.pi), model.C @ vectors


def _mac(lumped: np.ndarray, fe_shapes: np.ndarray, fe_hz: np.ndarray, k: int, masses: np.ndarray) -> float:
    """MAC of lumped mode ``k`` against the span of FE mode ``k`` and the FE
    modes repeated with it, weighted by the stage masses:
    lᵀW S (SᵀW S)⁻¹ SᵀW l / lᵀW l with W = diag(masses)."""
    repeated = np.abs(fe_hz - fe_hz[k]) <= _REPEATED * fe_hz[k]
    S, wl = fe_shapes[:, repeated], masses * lumped[:, k]
    projections = S.T @ wl
    return float(
        projections @ np.linalg.solve(S.T @ (masses[:, None] * S), projections) / (lumped[:, k] @ wl)
    )


def _band_edge(lumped_hz: np.ndarray) -> float:
    return BAND_FACTOR * float(np.max(lumped_hz))


def _zero_comparison(mech: Mechanism, lin: FELinear, input: str, output: str, lumped_hz) -> ZeroComparison:
    lumped = analysis.zeros(mech.linearize(), input, output)
    fe = fe_zeros(lin, input, output, _band_edge(lumped_hz))
    return ZeroComparison(input, output, lumped.zeros_hz, dict(lumped.classes), fe)


def compare_frequencies(
    mech: Mechanism,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
    input: str | None = None,
    output: str | None = None,
) -> FrequencyComparison:
    """Lumped (flexnet) against beam-FE natural frequencies at the operating point.

    Parameters
    ----------
    mech
        A mechanism of parallelograms, springs and bearings.
    elements_per_beam, axial_stiffness_ratio
        FE discretization (see :func:`build_fe_model`, :func:`fe_parts`).
    steps
        Load- and displacement-control steps to the operating point.
    input, output
        Also compare the zeros of this channel (both or neither; see
        :func:`compare_zeros`).

    Returns
    -------
    FrequencyComparison

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    if (input is None) != (output is None):
        raise ModelError("give both an input and an output to compare zeros", file=mech.data.file)
    lumped_hz, lumped_shapes = _lumped_modes(mech)
    lumped_op = mech.operating_point()
    parts = fe_parts(mech, axial_stiffness_ratio)
    fe = build_fe_model(parts, elements_per_beam)
    try:
        state = solve_operating_point(fe, steps)
        lin = linearize(fe)
        w2, shapes = _lowest_modes(lin, len(parts.coordinates))
    finally:
        opensees().wipe()
    fe_hz = np.sqrt(w2) / (2 * np.pi)
    rows = lin.index[[parts.coordinates.index(c) for c in mech.coordinates]]
    fe_shapes = shapes[rows]
    n, masses = mech.dof, np.array([mech.stages[c.rpartition(".")[0]].mass for c in mech.coordinates])
    lumped_state = lumped_op.displacements
    return FrequencyComparison(
        mechanism=mech.name,
        lumped_hz=lumped_hz,
        fe_hz=fe_hz[:n],
        relative_difference=fe_hz[:n] / lumped_hz - 1,
        mac=np.array([_mac(lumped_shapes, fe_shapes, fe_hz, k, masses) for k in range(n)]),
        next_fe_hz=float(fe_hz[n]) if fe_hz.size > n else float("nan"),
        displacement_difference=max(abs(state.displacements[c] - lumped_state[c]) for c in mech.coordinates),
        lumped_state=lumped_state,
        fe_state=state.displacements,
        lumped_holding=dict(lumped_op.holding_forces),
        fe_holding=state.holding_forces,
        elements_per_beam=elements_per_beam,
        axial_stiffness_ratio=axial_stiffness_ratio,
        steps=steps,
        parameters=dict(mech.parameters),
        beam_mass=float(sum(b.mass for b in parts.beams)),
        zeros=None if input is None else _zero_comparison(mech, lin, input, output, lumped_hz),
    )


def compare_zeros(
    mech: Mechanism,
    input: str,
    output: str,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
) -> ZeroComparison:
    """Lumped against FE zeros of the channel ``input`` → ``output``.

    The lumped zeros come from :func:`flexnet.analysis.zeros`; the FE zeros
    from :func:`fe_zeros`, in the band |s|/2π < :data:`BAND_FACTOR` × the
    lumped model's highest natural frequency, and beyond it (beam-internal).

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    lumped_hz = analysis.modes(mech.linearize()).frequencies_hz
    fe = build_fe_model(fe_parts(mech, axial_stiffness_ratio), elements_per_beam)
    try:
        solve_operating_point(fe, steps)
        lin = linearize(fe)
    finally:
        opensees().wipe()
    return _zero_comparison(mech, lin, input, output, lumped_hz)


# --- CNMP maps -------------------------------------------------------------------------


@dataclass
class FECnmpMap:
    """FE CNMP zeros of a channel over a parameter grid.

    Attributes
    ----------
    axes
        Parameter → values (grid order; the last axis varies fastest).
    cnmp
        FE CNMP zeros in the band at each point (grid shape).
    band_edge_hz
        The band edge at each point: :data:`BAND_FACTOR` × the lumped
        model's highest natural frequency [Hz] (grid shape).
    zeros_hz
        The FE zeros s/2π [Hz] in the band, one array per point (flat grid order).
    elapsed_s
        Wall time [s].
    """

    axes: dict[str, np.ndarray]
    cnmp: np.ndarray
    band_edge_hz: np.ndarray
    zeros_hz: list[np.ndarray]
    elapsed_s: float


class _PointZeros:
    """FE zeros at parameter points of one mechanism, reusing the operating
    point and K of the previous point when only stage masses changed."""

    def __init__(self, mech, input, output, beam_mass, elements_per_beam, axial_stiffness_ratio, steps):
        self.mech, self.input, self.output, self.beam_mass = mech, input, output, beam_mass
        self.settings = (elements_per_beam, axial_stiffness_ratio, steps)
        self.last: tuple[FEParts, FELinear] | None = None

    def mechanism(self, point: dict[str, float]) -> Mechanism:
        mech = self.mech.with_parameters(**point)
        if self.beam_mass is not None:
            raise ModelError("give the beam mass through the file (beam_mass, or the shipped files' rho)")
        return mech

    def __call__(self, point: dict[str, float]) -> FEZeros:
        mech = self.mechanism(point)
        elements, ratio, steps = self.settings
        parts = fe_parts(mech, ratio)
        key = parts.with_unit_stage_masses()
        if self.last is not None and self.last[0] == key:
            lin = self.last[1].with_stage_masses(parts)
        else:
            fe = build_fe_model(parts, elements)
            try:
                solve_operating_point(fe, steps)
                lin = linearize(fe)
            finally:
                opensees().wipe()
            self.last = (key, lin)
        edge = _band_edge(analysis.modes(mech.linearize()).frequencies_hz)
        return fe_zeros(lin, self.input, self.output, edge)


def fe_point_zeros(
    mech: Mechanism,
    input: str,
    output: str,
    point: dict[str, float],
    beam_mass: float | None = None,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
) -> FEZeros:
    """The FE zeros of one point of :func:`fe_cnmp_map` (same arguments)."""
    return _PointZeros(mech, input, output, beam_mass, elements_per_beam, axial_stiffness_ratio, steps)(point)


def fe_cnmp_map(
    mech: Mechanism,
    input: str,
    output: str,
    grid: dict[str, Iterable[float]],
    beam_mass: float | None = None,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
    progress=None,
) -> FECnmpMap:
    """FE CNMP zero counts of ``input`` → ``output`` over a parameter grid.

    Each point is ``mech.with_parameters(**point)`` (with every
    parallelogram's ``beam_mass`` set to ``beam_mass`` [kg] when given),
    solved by the beam FE model and its zeros found by :func:`fe_zeros` in
    the band of the lumped model at that point.  Consecutive points that
    differ only in stage masses share the FE operating point and tangent.

    Parameters
    ----------
    progress
        Called as ``progress(done, total)`` after each point.
    """
    t0 = time.perf_counter()
    axes = {k: np.asarray(list(v), float) for k, v in grid.items()}
    points = [dict(zip(axes, map(float, values))) for values in itertools.product(*axes.values())]
    at = _PointZeros(mech, input, output, beam_mass, elements_per_beam, axial_stiffness_ratio, steps)
    results = []
    for k, point in enumerate(points, start=1):
        results.append(at(point))
        if progress is not None:
            progress(k, len(points))
    shape = tuple(v.size for v in axes.values())
    return FECnmpMap(
        axes,
        np.array([z.cnmp for z in results]).reshape(shape),
        np.array([z.band_edge_hz for z in results]).reshape(shape),
        [z.zeros_hz for z in results],
        time.perf_counter() - t0,
    )


def cnmp_bands(values, counts, count_at, tolerance: float) -> list[tuple[float, float]]:
    """Intervals of a parameter where a channel has CNMP zeros, edges refined.

    Parameters
    ----------
    values, counts
        Sampled parameter values (ascending) and the CNMP count at each.
    count_at
        ``count_at(value)`` → the CNMP count at any value.
    tolerance
        Each edge between two samples of different state is bisected until
        its bracket is narrower than ``tolerance``; an edge at the ends of
        ``values`` is reported there unrefined.

    Returns
    -------
    list of (low, high)
        The bands, each edge the middle of its final bracket.
    """
    inside = np.asarray(counts) > 0
    values = np.asarray(values, float)
    bands: list[tuple[float, float]] = []
    k = 0
    while k < values.size:
        if not inside[k]:
            k += 1
            continue
        end = k
        while end + 1 < values.size and inside[end + 1]:
            end += 1
        low = values[0] if k == 0 else _edge(values[k - 1], values[k], count_at, tolerance)
        high = (
            values[-1] if end == values.size - 1 else _edge(values[end + 1], values[end], count_at, tolerance)
        )
        bands.append((float(low), float(high)))
        k = end + 1
    return bands


def _edge(outside: float, inside: float, count_at, tolerance: float) -> float:
    """Bisect between a value without and one with CNMP zeros."""
    while abs(inside - outside) > tolerance:
        middle = 0.5 * (inside + outside)
        if count_at(middle) > 0:
            inside = middle
        else:
            outside = middle
    return 0.5 * (inside + outside)


# --- the 3/5 arc-length law in a single DPFM -----------------------------------------

_DPFM = """
name: dpfm
parameters:
  L: {length!r}
  k: {stiffness!r}
  push: 0.0
stages:
  P: {{mass: 1.0, label: primary}}
  S: {{mass: 1.0, label: secondary}}
elements:
  - {{type: dpfm, name: m, primary: P, secondary: S, reference: ground, direction: +x, length: L, stiffness: k}}
operating_point:
  prescribed:
    - {{coordinate: P.y, value: push}}
"""


@dataclass(frozen=True)
class ShiftPoint:
    """The secondary stage's axial shift at one transverse push of a DPFM.

    Attributes
    ----------
    push
        Transverse (Y) displacement of the primary stage [m].
    transverse
        FE transverse displacement of the secondary stage, the t of its
        parallelogram to ground [m] (≈ push / 2).
    fe_shift
        FE axial (X) displacement of the secondary stage [m] (negative:
        toward ground).
    law_shift
        The 3/5 law for that parallelogram, -(3/5) t² / L with the FE's t [m].
    lumped_shift
        flexnet's operating point for the secondary stage's X [m].
    """

    push: float
    transverse: float
    fe_shift: float
    law_shift: float
    lumped_shift: float

    @property
    def relative_error(self) -> float:
        """fe_shift / law_shift - 1 [-]: how far beam mechanics departs from the 3/5 law."""
        return self.fe_shift / self.law_shift - 1


def dpfm_axial_shift(
    push_fractions: Iterable[float],
    length: float = 0.0475,
    stiffness: float = 8826.0,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    steps: int = LOAD_STEPS,
) -> list[ShiftPoint]:
    """Axial (X) shift of a DPFM's secondary stage under a Y push of its primary.

    The DPFM runs primary P → secondary S along +x and S → ground along -x
    (docs/theory.md §2); P is pushed to Y = push by displacement control with
    its X free, and the 3/5 law of the S → ground parallelogram predicts
    X_S = -(3/5) t²/L with t = Y_S.

    Parameters
    ----------
    push_fractions
        Pushes of the primary stage as fractions of L [-], each > 0.
    length
        Beam length L [m] (Table 3: 47.5 mm).
    stiffness
        Transverse stiffness of each parallelogram [N/m] (Table 3 with the
        plate modulus: 8826 N/m).
    elements_per_beam, steps
        FE discretization and displacement-control steps.

    Returns
    -------
    list of ShiftPoint
    """
    from .mechanism import loads

    base = loads(_DPFM.format(length=float(length), stiffness=float(stiffness)), name="dpfm")
    points = []
    for fraction in push_fractions:
        mech = base.with_parameters(push=float(fraction) * length)
        fe = build_fe_model(fe_parts(mech), elements_per_beam)
        try:
            state = solve_operating_point(fe, steps).displacements
        finally:
            opensees().wipe()
        t = state["S.y"]
        law = -ARC_LENGTH_COEFFICIENT * t * t / length
        lumped = mech.operating_point().displacements["S.x"]
        points.append(ShiftPoint(float(fraction) * length, t, state["S.x"], law, lumped))
    return points
