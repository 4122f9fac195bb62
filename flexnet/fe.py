"""Beam finite-element model of a flexure mechanism (OpenSeesPy): an
independent check of the lumped model.

The lumped model (MODEL.md §1-2) replaces every parallelogram by the 3/5
arc-length constraint d·r = -(3/5) t²/L and the energy ½ k t².  Here the same
mechanism is rebuilt from corotational elastic beam elements, pushed to its
operating point by a nonlinear static analysis, and its tangent eigenvalues
are computed: the arc-length law, the load stiffening and the elimination
of constraints are all replaced by plain (geometrically exact) beam
mechanics.

The FE model (:func:`build_fe_model`)
-------------------------------------
* Every stage is a node carrying its lumped mass in X and Y; its rotation is
  held (stages translate, MODEL.md §1); a bearing fixes the coordinate.
  ``ground`` is one fixed node.
* Every parallelogram is ONE equivalent beam of length L along its
  direction d, split into ``elements_per_beam`` corotational
  ``elasticBeamColumn`` elements of bending stiffness E'·(count·I), clamped
  in rotation at both ends (the stages do not rotate).  Two beams whose
  ends cannot rotate deform identically, so the pair acts exactly as one
  beam with the summed second moment of area: the same transverse stiffness
  24 E' I / L³, the same deflected shape and hence the same arc-length
  shortening, and the same geometric stiffness under the summed axial
  force.  Modelling both beams would double the element count and add
  nothing.  Without a ``section`` the bending stiffness comes from the
  transverse stiffness: E'·(count·I) = k L³ / 12.
* The beam starts at stage a's node and reaches stage b's node through a
  rigid joint offset L·d of its last element (``geomTransf Corotational
  -jntOffset``).  A rigid, non-rotating stage moves every point alike, so
  all stage nodes sit at the origin and each beam keeps its own straight
  geometry; where it attaches does not matter.  Offsets need no multi-point
  constraints.  ``equalDOF`` ties would need OpenSees's Transformation
  handler, which (OpenSeesPy 3.7) reported wrong displacements for tied
  stage nodes that also carry fixities, under imposed displacements and
  after the load patterns changed between analyses.
* The beams are massless (as in the lumped model) and nearly inextensible:
  the axial stiffness EA/L of a beam is :data:`AXIAL_STIFFNESS_RATIO` (10⁶)
  times its transverse stiffness 12 EI/L³.  The Table 3 beams have a ratio
  of L²/T² ≈ 5800; from 10⁶ to 10⁸ the frequencies move by less than
  3·10⁻⁶ (docs/validation-fe.md), while Newton and the condensation stay
  well conditioned.  What axial compliance remains in a bent beam is the
  elastokinematic one of its curvature — beam physics the rigid 3/5
  constraint leaves out, and which this check therefore includes.
* A spring is a ``zeroLength`` element along its axis between its two
  (coincident) stage nodes.

Why several elements per beam: a single corotational element keeps its
chord length, so its end moves on a circle and shortens by t²/(2L) instead
of the 3/5 law's 3t²/(5L); the bowing of the elastic curve is recovered as
the beam is subdivided, with an error of about (1/1.2)(1/n)² in the
shortening: 0.08 % at the default n = 32.

Operating point and frequencies
-------------------------------
Constant loads are applied first (load control).  One prescribed
coordinate is then pushed by OpenSees's ``DisplacementControl``: the
holding force is the load factor of the holder's unit pattern (the named
actuator, or the coordinate itself), exactly as the lumped statics holds a
prescription, and it stays a dead load, so the coordinate is free in the
dynamics.  Several prescriptions are pushed together by a Newton iteration
on their holding forces (:func:`solve_operating_point`).  At that state the
tangent stiffness (which for corotational elements includes the geometric
stiffness of the axial forces) is condensed onto the stage coordinates and
the eigenvalues with the stage masses give the frequencies; OpenSees's own
``eigen`` gives the same numbers to its ~10⁻⁶ accuracy and is kept as a
check.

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
import os
import sys
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg

from .elements import ARC_LENGTH_COEFFICIENT, Parallelogram, Spring
from .errors import ConvergenceError, FlexnetError, ModelError
from .graph import AXES, coordinate_name

if TYPE_CHECKING:
    from .mechanism import Mechanism

__all__ = [
    "FEUnavailableError",
    "FEUnsupportedError",
    "FEModel",
    "FEState",
    "FrequencyComparison",
    "ShiftPoint",
    "opensees",
    "bending_stiffness",
    "build_fe_model",
    "solve_operating_point",
    "tangent_stiffness",
    "fe_frequencies",
    "compare_frequencies",
    "dpfm_axial_shift",
    "ELEMENTS_PER_BEAM",
    "AXIAL_STIFFNESS_RATIO",
    "LOAD_STEPS",
]

#: Corotational elements per beam (shortening discretization error ≈ 0.08 %).
ELEMENTS_PER_BEAM = 32
#: Axial stiffness EA/L of a beam over its transverse stiffness 12 EI/L³ [-].
AXIAL_STIFFNESS_RATIO = 1e6
#: Load- and displacement-control steps from the undeformed state.
LOAD_STEPS = 20
#: Newton tolerance on the displacement increment, relative to the shortest beam.
_TOLERANCE = 1e-12
_MAX_ITERATIONS = 50
#: Accepted error of a prescribed displacement (several prescriptions), relative to the shortest beam.
_OUTER_TOLERANCE = 1e-10
#: Relative frequency gap below which FE modes count as one repeated mode (for the MAC).
_REPEATED = 1e-6
_GROUND = "ground"
_DOF = {"x": 1, "y": 2}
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


# --- results -------------------------------------------------------------------


@dataclass
class FEModel:
    """Tags of the OpenSees model built from a mechanism.

    Attributes
    ----------
    mechanism
        The :class:`flexnet.Mechanism` it was built from.
    stage_nodes
        Stage name → node tag (mass on X and Y, rotation held).
    beam_nodes
        Parallelogram name → node tags along its equivalent beam (first and
        last are the stage or ground nodes).
    elements_per_beam
        Corotational elements per beam.
    axial_stiffness_ratio
        EA/L over 12 EI/L³ of every beam [-].
    """

    mechanism: Mechanism
    stage_nodes: dict[str, int]
    beam_nodes: dict[str, list[int]]
    elements_per_beam: int
    axial_stiffness_ratio: float


@dataclass
class FEState:
    """An FE static equilibrium.

    Attributes
    ----------
    displacements
        Coordinate name → displacement [m] (the mechanism's coordinate names).
    holding_forces
        Prescribed coordinate → holding force [N] along its holder.
    steps
        Load/displacement-control steps taken.
    """

    displacements: dict[str, float]
    holding_forces: dict[str, float]
    steps: int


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
        mode, far above ``fe_hz`` if the beams are stiff enough axially.
    displacement_difference
        Largest |FE - lumped| stage displacement at the operating point [m].
    lumped_state, fe_state
        The two operating points (coordinate → m).
    lumped_holding, fe_holding
        Holding forces of the prescriptions (coordinate → N).
    elements_per_beam, axial_stiffness_ratio, steps
        The FE settings used.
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

    def as_dict(self) -> dict:
        """Plain values for JSON (frequencies in Hz, displacements in m, forces in N)."""
        return {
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
            "parameters": self.parameters,
        }


# --- model -----------------------------------------------------------------------


def _check_supported(mech: Mechanism) -> None:
    unsupported = [e for e in mech.elements if not isinstance(e, Parallelogram | Spring)]
    if unsupported:
        names = ", ".join(f"`{e.name}` ({type(e).__name__})" for e in unsupported)
        raise FEUnsupportedError(
            f"the beam finite-element model handles parallelograms, springs and bearings only; cannot model {names}",
            file=mech.data.file,
        )


def bending_stiffness(p: Parallelogram) -> float:
    """E'·(count·I) [N·m²] of the equivalent beam of parallelogram ``p``.

    From the section when the file gave beam geometry; otherwise from the
    transverse stiffness k = 12 E'(count·I) / L³ (= 24 E' I / L³ for a pair).

    Examples
    --------
    >>> p = Parallelogram("p", "A", "B", length=0.0475, stiffness=8826.0)
    >>> round(bending_stiffness(p), 5)
    0.07882
    """
    if p.section is not None:
        modulus, inertia, count = p.section
        return modulus * count * inertia
    return p.stiffness * p.length**3 / 12.0


class _Builder:
    """Adds nodes and elements to the global OpenSees model, keeping tags.

    Every stage node, and the single fixed ``ground`` node, sits at the
    origin (see the module notes), so springs are true zero-length elements.
    """

    def __init__(self, ops):
        self.ops = ops
        self.next_node = 1
        self.next_element = 1
        self.next_transf = 1
        self.next_material = 1
        self.stage_nodes: dict[str, int] = {}
        self.ground = self.node(0.0, 0.0)
        ops.fix(self.ground, 1, 1, 1)

    def node(self, x: float, y: float) -> int:
        tag = self.next_node
        self.next_node += 1
        self.ops.node(tag, float(x), float(y))
        return tag

    def stage(self, stage) -> int:
        """A node with the stage's mass in X and Y, rotation held, bearings fixed."""
        tag = self.node(0.0, 0.0)
        fixed = [int(axis in stage.fixed) for axis in ("x", "y")]
        self.ops.fix(tag, *fixed, 1)
        self.ops.mass(tag, stage.mass, stage.mass, 0.0)
        self.stage_nodes[stage.name] = tag
        return tag

    def node_of(self, stage: str) -> int:
        return self.ground if stage == _GROUND else self.stage_nodes[stage]

    def parallelogram(self, p: Parallelogram, n: int, ratio: float) -> list[int]:
        """The equivalent beam of ``p``: n corotational elements from the
        origin along d, the last reaching stage b's node through a rigid
        joint offset L·d."""
        EI = bending_stiffness(p)
        EA = ratio * 12.0 * EI / p.length**2
        pitch = p.direction * p.length / n
        nodes = [self.node_of(p.a), *(self.node(*(pitch * i)) for i in range(1, n)), self.node_of(p.b)]
        plain, offset = self.next_transf, self.next_transf + 1
        self.next_transf += 2
        end = p.direction * p.length
        self.ops.geomTransf("Corotational", plain)
        self.ops.geomTransf("Corotational", offset, "-jntOffset", 0.0, 0.0, float(end[0]), float(end[1]))
        for k, (i, j) in enumerate(zip(nodes[:-1], nodes[1:])):
            transf = offset if k == n - 1 else plain
            # elasticBeamColumn tag i j A E Iz transf, given as A = EA, E = 1, Iz = EI.
            self.ops.element("elasticBeamColumn", self.next_element, i, j, EA, 1.0, EI, transf)
            self.next_element += 1
        return nodes

    def spring(self, s: Spring) -> None:
        """A zeroLength element of stiffness k [N/m] along the spring's axis."""
        material = self.next_material
        self.next_material += 1
        self.ops.uniaxialMaterial("Elastic", material, float(s.stiffness))
        axis = [float(s.axis[0]), float(s.axis[1]), 0.0]
        normal = [-axis[1], axis[0], 0.0]
        ends = (self.node_of(s.a), self.node_of(s.b))
        self.ops.element(
            "zeroLength", self.next_element, *ends, "-mat", material, "-dir", 1, "-orient", *axis, *normal
        )
        self.next_element += 1


def build_fe_model(
    mech: Mechanism,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
) -> FEModel:
    """Build the OpenSees model of ``mech`` (wiping any previous model).

    Parameters
    ----------
    mech
        A mechanism made of parallelograms, springs and bearings.
    elements_per_beam
        Corotational elements per equivalent beam (≥ 1).
    axial_stiffness_ratio
        EA/L of each beam over its transverse stiffness 12 EI/L³ [-].

    Returns
    -------
    FEModel
        The tags of the stage and beam nodes.

    Raises
    ------
    FEUnavailableError
        If OpenSeesPy cannot be imported.
    FEUnsupportedError
        If the mechanism has an element other than a parallelogram or a spring.
    """
    _check_supported(mech)
    if elements_per_beam < 1:
        raise ModelError(f"elements per beam must be at least 1, got {elements_per_beam}")
    if not axial_stiffness_ratio > 0:
        raise ModelError(f"the axial stiffness ratio must be positive, got {axial_stiffness_ratio:g}")
    ops = opensees()
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    build = _Builder(ops)
    for stage in mech.stages.values():
        build.stage(stage)
    beams = {}
    for e in mech.elements:
        if isinstance(e, Parallelogram):
            beams[e.name] = build.parallelogram(e, elements_per_beam, axial_stiffness_ratio)
        else:
            build.spring(e)
    return FEModel(mech, build.stage_nodes, beams, elements_per_beam, axial_stiffness_ratio)


# --- statics -----------------------------------------------------------------------


def _split(coordinate: str) -> tuple[str, int]:
    """``STAGE.x`` → (stage, OpenSees DOF 1); ``STAGE.y`` → (stage, 2)."""
    stage, _, axis = coordinate.rpartition(".")
    return stage, _DOF[axis]


def _shortest_beam(fe: FEModel) -> float:
    lengths = [e.length for e in fe.mechanism.elements if isinstance(e, Parallelogram)]
    return min(lengths, default=1.0)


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
                file=fe.mechanism.data.file,
            )


def _stage_displacements(ops, fe: FEModel) -> dict[str, float]:
    return {
        c: float(ops.nodeDisp(fe.stage_nodes[s], dof))
        for c, (s, dof) in ((c, _split(c)) for c in fe.mechanism.coordinates)
    }


def _apply_loads(ops, fe: FEModel, steps: int) -> None:
    """Ramp the constant loads [N] by load control, then hold them."""
    loads = fe.mechanism.data.loads
    if not loads:
        return
    ops.timeSeries("Linear", 1)
    ops.pattern("Plain", 1, 1)
    for ch in loads:
        ops.load(fe.stage_nodes[ch.stage], float(ch.direction[0]), float(ch.direction[1]), 0.0)
    ops.integrator("LoadControl", 1.0 / steps)
    ops.analysis("Static")
    _analyze(ops, fe, steps, "applying the constant loads")
    ops.loadConst("-time", 0.0)


def _push_one(ops, fe: FEModel, prescription, steps: int) -> dict[str, float]:
    """DisplacementControl of one coordinate; the load factor of the holder's
    unit pattern is the holding force [N]."""
    stage, dof = _split(prescription.coordinate)
    node = fe.stage_nodes[stage]
    holder = prescription.holder
    ops.timeSeries("Linear", _HOLDERS)
    ops.pattern("Plain", _HOLDERS, _HOLDERS)
    ops.load(fe.stage_nodes[holder.stage], float(holder.direction[0]), float(holder.direction[1]), 0.0)
    increment = (prescription.value - ops.nodeDisp(node, dof)) / steps
    ops.integrator("DisplacementControl", node, dof, increment)
    ops.analysis("Static")
    _analyze(ops, fe, steps, f"pushing {prescription.coordinate}")
    return {prescription.coordinate: float(ops.getLoadFactor(_HOLDERS))}


def _holder_matrix(fe: FEModel, prescriptions) -> np.ndarray:
    """Unit holding-force patterns over the mechanism's coordinates, one column each."""
    index = {c: i for i, c in enumerate(fe.mechanism.coordinates)}
    H = np.zeros((len(index), len(prescriptions)))
    for k, p in enumerate(prescriptions):
        for axis, component in zip(AXES, p.holder.direction):
            row = index.get(coordinate_name(p.holder.stage, axis))
            if row is not None:  # a component on a bearing goes into the bearing
                H[row, k] = component
    return H


def _set_holding_forces(ops, fe: FEModel, prescriptions, forces: np.ndarray) -> None:
    """Replace the holders' load pattern by the forces [N] (dead loads)."""
    ops.remove("loadPattern", _HOLDERS)
    ops.pattern("Plain", _HOLDERS, _HOLDERS)
    for p, force in zip(prescriptions, forces):
        f = p.holder.direction * force
        ops.load(fe.stage_nodes[p.holder.stage], float(f[0]), float(f[1]), 0.0)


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
    coordinates = fe.mechanism.coordinates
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
                file=fe.mechanism.data.file,
            )
    return {p.coordinate: float(f) for p, f in zip(prescriptions, forces)}


def solve_operating_point(fe: FEModel, steps: int = LOAD_STEPS) -> FEState:
    """Push the FE model to the mechanism's operating point.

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
        Stage displacements [m] and holding forces [N].

    Raises
    ------
    ConvergenceError
        If Newton's method fails in a step (never ignored).
    """
    if steps < 1:
        raise ModelError(f"steps must be at least 1, got {steps}")
    ops = opensees()
    _static_analysis(ops, fe)
    _apply_loads(ops, fe, steps)
    prescribed = fe.mechanism.data.prescribed
    holding: dict[str, float] = {}
    if len(prescribed) == 1:
        holding = _push_one(ops, fe, prescribed[0], steps)
    elif prescribed:
        holding = _push_several(ops, fe, prescribed, steps)
    return FEState(_stage_displacements(ops, fe), holding, steps)


# --- dynamics -----------------------------------------------------------------------


def tangent_stiffness(fe: FEModel) -> np.ndarray:
    """The FE tangent stiffness at the current state, condensed onto the
    stage coordinates [N/m].

    One Newton iteration with zero load increment forms the tangent at the
    converged state (corotational, so including the geometric stiffness of
    the axial forces); the massless beam-interior DOFs are then condensed
    out, K_c = K_ss - K_sr K_rr⁻¹ K_rs, which is exact for the eigenvalue
    problem because those DOFs carry no mass.

    Returns
    -------
    ndarray, shape (n_coordinates, n_coordinates)
        Symmetric, over ``fe.mechanism.coordinates``.
    """
    ops = opensees()
    ops.system("FullGeneral")
    ops.integrator("LoadControl", 0.0)
    ops.analysis("Static")
    _analyze(ops, fe, 1, "forming the tangent stiffness")
    size = ops.systemSize()
    A = np.array(ops.printA("-ret"), dtype=float).reshape(size, size)
    stage = [ops.nodeDOFs(fe.stage_nodes[s])[dof - 1] for s, dof in map(_split, fe.mechanism.coordinates)]
    rest = np.setdiff1d(np.arange(size), stage)
    K_ss, K_sr, K_rr = A[np.ix_(stage, stage)], A[np.ix_(stage, rest)], A[np.ix_(rest, rest)]
    K = K_ss - K_sr @ np.linalg.solve(K_rr, K_sr.T)
    return 0.5 * (K + K.T)


def _stage_masses(mech: Mechanism) -> np.ndarray:
    """Mass [kg] of each coordinate's stage."""
    return np.array([mech.stages[_split(c)[0]].mass for c in mech.coordinates])


def fe_frequencies(fe: FEModel, method: str = "condensed") -> tuple[np.ndarray, np.ndarray]:
    """Tangent natural frequencies of the current FE state.

    Parameters
    ----------
    fe
        The model, at its operating point.
    method
        ``"condensed"``: :func:`tangent_stiffness` with the stage masses,
        solved by :func:`scipy.linalg.eigh` (fast).  ``"opensees"``:
        OpenSees's ``eigen -fullGenLapack`` on the full model (dense and
        slow for large models; a check of the condensation).  OpenSees's
        default ARPACK solver fails here: the massless beam DOFs leave the
        mass matrix with rank ``n_coordinates``.

    Returns
    -------
    frequencies : ndarray, shape (n_coordinates,)
        Ascending natural frequencies [Hz].
    shapes : ndarray, shape (n_coordinates, n_coordinates)
        Mass-normalized mode shapes over the mechanism's coordinates (columns).
    """
    ops = opensees()
    coordinates = fe.mechanism.coordinates
    masses = _stage_masses(fe.mechanism)
    if method == "condensed":
        eigenvalues, shapes = scipy.linalg.eigh(tangent_stiffness(fe), np.diag(masses))
    elif method == "opensees":
        with _quiet():
            eigenvalues = np.asarray(ops.eigen("-fullGenLapack", len(coordinates)), dtype=float)
        dofs = [(fe.stage_nodes[s], dof) for s, dof in map(_split, coordinates)]
        shapes = np.array(
            [[ops.nodeEigenvector(n, k + 1, dof) for k in range(len(coordinates))] for n, dof in dofs]
        )
        shapes = shapes / np.sqrt(np.einsum("ik,i,ik->k", shapes, masses, shapes))
    else:
        raise ValueError(f"method must be 'condensed' or 'opensees', got {method!r}")
    if not np.all(eigenvalues > 0):
        raise ModelError(
            f"the FE tangent stiffness is not positive definite at the operating point (eigenvalues {eigenvalues} 1/s²)",
            file=fe.mechanism.data.file,
        )
    order = np.argsort(eigenvalues)
    return np.sqrt(eigenvalues[order]) / (2 * np.pi), shapes[:, order]


def _lumped_modes(mech: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies [Hz] and mass-normalized shapes over all coordinates."""
    model = mech.linearize()
    eigenvalues, vectors = scipy.linalg.eigh(model.K, model.M)
    return np.sqrt(np.clip(eigenvalues, 0, None)) / (2 * np.pi), model.C @ vectors


def _mac(lumped: np.ndarray, fe_shapes: np.ndarray, fe_hz: np.ndarray, k: int, masses: np.ndarray) -> float:
    """MAC of lumped mode ``k`` against FE mode ``k``, or against the span of
    the FE modes repeated with it; both sets mass-normalized."""
    repeated = np.abs(fe_hz - fe_hz[k]) <= _REPEATED * fe_hz[k]
    projections = fe_shapes[:, repeated].T @ (masses * lumped[:, k])
    return float(projections @ projections / (lumped[:, k] @ (masses * lumped[:, k])))


def compare_frequencies(
    mech: Mechanism,
    elements_per_beam: int = ELEMENTS_PER_BEAM,
    axial_stiffness_ratio: float = AXIAL_STIFFNESS_RATIO,
    steps: int = LOAD_STEPS,
) -> FrequencyComparison:
    """Lumped (flexnet) against beam-FE natural frequencies at the operating point.

    Parameters
    ----------
    mech
        A mechanism of parallelograms, springs and bearings.
    elements_per_beam, axial_stiffness_ratio
        FE discretization (see :func:`build_fe_model`).
    steps
        Load- and displacement-control steps to the operating point.

    Returns
    -------
    FrequencyComparison

    Raises
    ------
    FEUnavailableError, FEUnsupportedError, ConvergenceError
    """
    lumped_hz, lumped_shapes = _lumped_modes(mech)
    lumped_op = mech.operating_point()
    fe = build_fe_model(mech, elements_per_beam, axial_stiffness_ratio)
    try:
        state = solve_operating_point(fe, steps)
        fe_hz, fe_shapes = fe_frequencies(fe)
    finally:
        opensees().wipe()
    n, masses = mech.dof, _stage_masses(mech)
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
    )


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
    (MODEL.md §1); P is pushed to Y = push by displacement control with its
    X free, and the 3/5 law of the S → ground parallelogram predicts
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
        fe = build_fe_model(mech, elements_per_beam)
        try:
            state = solve_operating_point(fe, steps).displacements
        finally:
            opensees().wipe()
        t = state["S.y"]
        law = -ARC_LENGTH_COEFFICIENT * t * t / length
        lumped = mech.operating_point().displacements["S.x"]
        points.append(ShiftPoint(float(fraction) * length, t, state["S.x"], law, lumped))
    return points
