"""The FE model at its operating point, and its tangent stiffness there.

Operating point and linearization
---------------------------------
Constant loads are applied first (load control).  One prescribed
coordinate is then pushed by OpenSees's ``DisplacementControl``: the
holding force is the load factor of the holder's unit pattern, exactly as
the lumped statics holds a prescription, and it stays a dead load, so the
coordinate is free in the dynamics.  Several prescriptions are pushed
together by a Newton iteration on their holding forces
(:func:`solve_operating_point`).

The tangent stiffness K_t (for corotational elements it includes the
geometric stiffness of the axial forces) is read from OpenSees at that state
(:func:`tangent_stiffness`, condensed onto the stage coordinates).

In space the same functions apply: the coordinates are a stage node's six
(x, y, z, rx, ry, rz), the holders and loads have six components, and the
``Transformation`` constraint handler enforces the rigid links of the beam
ends (:mod:`flexnet.checks.fe.model`), eliminating the linked end nodes from
the equations and so from the tangent.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from flexnet.errors import ConvergenceError, ModelError
from flexnet.model.fe_description import (
    FEChannel,
    FEPrescription,
)

if TYPE_CHECKING:
    pass
from flexnet.checks.fe.model import FEModel, _split, opensees, quiet

__all__ = [
    "FEState",
    "FEBeamForces",
    "solve_operating_point",
    "beam_forces",
    "tangent_stiffness",
    "LOAD_STEPS",
]
#: Load- and displacement-control steps from the undeformed state.
LOAD_STEPS = 20
#: Newton tolerance on the displacement increment, relative to the shortest beam.
_TOLERANCE = 1e-12
_MAX_ITERATIONS = 50
#: Accepted error of a prescribed displacement (several prescriptions), relative to the shortest beam.
_OUTER_TOLERANCE = 1e-10
_HOLDERS = 2  # load pattern (and time series) tag of the holding forces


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


def _shortest_beam(fe: FEModel) -> float:
    return min((b.length for b in fe.parts.beams), default=1.0)


def _static_analysis(ops, fe: FEModel) -> None:
    ops.constraints("Transformation" if fe.parts.space == 3 else "Plain")  # space: the rigid links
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
        for axis, component in zip(fe.parts.axes, p.holder.direction):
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


@dataclass(frozen=True)
class FEBeamForces:
    """A beam's forces at an FE state.

    Attributes
    ----------
    axial_force_n
        Mean axial force of its elements [N], tension positive.
    max_moment_n_m
        The largest |M| at any element end [N m]; in space the moment across
        the thickness (of ``EI``).
    max_stress_pa
        max over the element ends of |N|/A + |M| c/I [Pa]; NaN when the beam's
        section is not known (:class:`~flexnet.model.fe_description.FEBeam`).
        In space M is the moment across the thickness only: the moment across
        the height and the torque are reported apart and are not in it.
    max_height_moment_n_m
        Space only (0 in the plane): the largest |M| across the height [N m].
    max_torque_n_m
        Space only (0 in the plane): the largest |T| [N m].
    """

    axial_force_n: float
    max_moment_n_m: float
    max_stress_pa: float
    max_height_moment_n_m: float = 0.0
    max_torque_n_m: float = 0.0


def beam_forces(fe: FEModel) -> dict[str, FEBeamForces]:
    """Every beam's axial force, largest moment and largest stress at the
    current state, from its corotational elements' end forces (OpenSees's
    ``basicForce``: N, Mᵢ, Mⱼ in each element's chord frame; in space N,
    Mzᵢ, Mzⱼ, Myᵢ, Myⱼ, T, with z the section's height so that Mz bends
    across the thickness).  An ideal parallelogram's equivalent beam
    reports the sums over its beams."""
    ops = opensees()
    by_beam: dict[str, list[np.ndarray]] = {}
    for element in fe.elements:
        by_beam.setdefault(element.beam, []).append(np.asarray(ops.eleResponse(element.tag, "basicForce")))
    beams = {b.name: b for b in fe.parts.beams}
    out = {}
    for name, forces in by_beam.items():
        forces = np.asarray(forces)
        N, Mi, Mj = forces[:, :3].T
        moment = np.maximum(np.abs(Mi), np.abs(Mj))
        b = beams[name]
        if b.stress_per_force is None or b.stress_per_moment is None:
            stress = np.nan
        else:
            stress = float(np.max(np.abs(N) * b.stress_per_force + moment * b.stress_per_moment))
        spatial = {}
        if fe.parts.space == 3:
            spatial = {
                "max_height_moment_n_m": float(np.abs(forces[:, 3:5]).max()),
                "max_torque_n_m": float(np.abs(forces[:, 5]).max()),
            }
        out[name] = FEBeamForces(float(N.mean()), float(moment.max()), stress, **spatial)
    return out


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
