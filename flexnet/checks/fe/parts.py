"""A :class:`flexnet.Mechanism` as FE parts (:class:`flexnet.model.fe_description.FEParts`): the one adapter
from the lumped model to the beam finite-element model.

Every element describes itself (``Element.fe_parts``); this module gathers
the stages, channels, prescriptions and loads around them.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from flexnet.errors import ModelError
from flexnet.model.fe_description import (
    FEBeam,
    FEChannel,
    FEContext,
    FEParts,
    FEPrescription,
    FESpring,
    FEStage,
    FETie,
)

if TYPE_CHECKING:
    from flexnet.model.mechanism import Mechanism
from flexnet.checks.fe.model import AXIAL_STIFFNESS_RATIO, TIE_STIFFNESS_RATIO, FEUnsupportedError

__all__ = ["fe_parts"]


# --- the adapter from a Mechanism ------------------------------------------------


def _wrench(direction) -> tuple[float, ...]:
    """A direction over a pose as a force pattern: (fx, fy, moment) in the plane,
    (fx, fy, fz, mx, my, mz) in space."""
    values = [float(v) for v in direction]
    if len(values) == 6:
        return tuple(values)
    return (values[0], values[1], values[2] if len(values) > 2 else 0.0)


def _fe_channel(ch) -> FEChannel:
    return FEChannel(ch.name, ch.stage, _wrench(ch.direction))


def _fe_stage(stage) -> FEStage:
    dim = stage.space.dim
    position = stage.position if stage.position is not None else (0.0,) * dim
    if stage.inertia is None or dim == 2:
        inertia = None if stage.inertia is None else float(stage.inertia)
    else:
        inertia = tuple(tuple(float(v) for v in row) for row in stage.inertia)
    return FEStage(
        stage.name, float(stage.mass), inertia, tuple(float(v) for v in position), tuple(stage.fixed)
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
    data = mech.data
    thetas = ()
    if data.space.pose == 3:
        thetas = tuple(f"{s}.theta" for s in sorted(rotating) if f"{s}.theta" not in mech.coordinates)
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
        space=data.space.dim,
    )
