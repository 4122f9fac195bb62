"""Range of motion: how far a coordinate can be pushed, each way, before the
first element reaches its strength.

The coordinate is prescribed (if the file does not prescribe it already, it
is held by a force along itself) and its value u is driven from 0 in each
direction along the equilibrium path (:class:`~flexnet.model.paths.EquilibriumPath`),
every other prescription and load kept as the file gives them.  At each state
the utilization

    r(u) = max over elements of σ_max,e(u) / S_e

(σ_max the element's largest stress, :mod:`flexnet.model.stresses`; S its
strength) is evaluated; the range in that direction is the first u with
r(u) = 1, located by the march's step halving to
:data:`~flexnet.model.paths.STEP_TOLERANCE` of u on the branch followed (the
state reported lies just below it).
Only stable states count: where the mechanism buckles first (ω₁² of the held
tangent problem reaches zero, :mod:`flexnet.analysis.buckling`), the range
ends there, and the limit says so.  Elements whose stress or strength is not known do not
count.  Units: u in m (a translation) or rad (a rotation), stresses in Pa.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from flexnet.errors import ConvergenceError, ModelError
from flexnet.model.graph import AXES, Channel, Prescription
from flexnet.model.paths import FOLD_FRACTION, EquilibriumPath, PathState, march
from flexnet.model.quantities import coordinate_unit, is_rotation
from flexnet.model.statics import Affine, load_vector
from flexnet.model.stresses import ElementStress, element_stresses

__all__ = ["RangeLimit", "RangeOfMotion", "range_of_motion", "utilization"]

#: The first step, as a fraction of the shortest element length (translations) or in rad.
FIRST_STEP = 0.005
#: How far the search goes without reaching the strength: this many times the
#: longest element (translations) or one turn (rotations).
MAX_REACH = 10.0


@dataclass(frozen=True)
class RangeLimit:
    """The limit in one direction.

    Attributes
    ----------
    displacement
        u at which the first element reaches its strength [m or rad, signed];
        None when none does within the model's reach (``note`` says why).
    element
        That element's name.
    stress_pa, strength_pa
        Its stress there and its strength [Pa].
    holding_force
        The force (moment) that holds the coordinate there [N or N m].
    limit
        What ends the range: ``"strength"``, ``"buckling"``, or None.
    note
        Why there is no limit, if there is none, or what ends it.
    """

    displacement: float | None
    limit: str | None = "strength"
    element: str | None = None
    stress_pa: float | None = None
    strength_pa: float | None = None
    holding_force: float | None = None
    note: str | None = None


@dataclass
class RangeOfMotion:
    """The range of a coordinate, each way (module notes).

    Attributes
    ----------
    coordinate, unit
        The coordinate and the unit of its displacement (``m`` or ``rad``).
    holding_unit
        The unit of the holding force: ``N``, or ``N m`` where a moment holds it.
    positive, negative
        The limits in the + and - directions.
    prescribed_by_file
        False when the file does not prescribe the coordinate (it was held by a
        force along itself for the search).
    evaluations
        Residual evaluations of the statics.
    """

    coordinate: str
    unit: str
    positive: RangeLimit
    negative: RangeLimit
    holding_unit: str = "N"
    prescribed_by_file: bool = True
    evaluations: int = 0
    notes: list[str] = field(default_factory=list)

    def record(self) -> dict[str, dict]:
        """Both limits with keys that name their units (``displacement_m`` or
        ``rotation_rad``, ``holding_force_n`` or ``holding_moment_n_m``): the JSON of
        ``flexnet range`` and of the report."""
        key = "rotation_rad" if self.unit == "rad" else "displacement_m"
        force = "holding_moment_n_m" if self.holding_unit == "N m" else "holding_force_n"

        def one(limit: RangeLimit) -> dict:
            return {
                key: limit.displacement,
                "limit": limit.limit,
                "element": limit.element,
                "stress_pa": limit.stress_pa,
                "strength_pa": limit.strength_pa,
                force: limit.holding_force,
                "note": limit.note,
            }

        return {"positive": one(self.positive), "negative": one(self.negative)}


def utilization(stresses: dict[str, ElementStress]) -> tuple[float, str | None]:
    """(max σ/S, that element) over elements whose stress and strength are known; (0, None) if none."""
    best, name = 0.0, None
    for s in stresses.values():
        if s.known and s.strength_pa:
            r = s.max_stress_pa / s.strength_pa
            if name is None or r > best:
                best, name = r, s.name
    return best, name


def _prescriptions(mech, coordinate: str) -> tuple[list[Prescription], int, bool]:
    """The prescriptions with ``coordinate`` among them, its index, and whether the file had it."""
    prescribed = list(mech.data.prescribed)
    for k, p in enumerate(prescribed):
        if p.coordinate == coordinate:
            return prescribed, k, True
    if coordinate not in mech.assembly.index:
        raise ModelError(
            f"`{coordinate}` is not a coordinate (coordinates: {', '.join(mech.assembly.coordinates)})",
            file=mech.data.file,
        )
    stage, _, axis = coordinate.rpartition(".")
    own = Channel(coordinate, stage, np.eye(3)[AXES.index(axis)])
    return [*prescribed, Prescription(coordinate, 0.0, own)], len(prescribed), False


def range_of_motion(mech, coordinate: str, strength: float | None = None) -> RangeOfMotion:
    """The range of ``coordinate`` each way (module notes).

    Parameters
    ----------
    mech
        The mechanism.
    coordinate
        ``STAGE.x``, ``STAGE.y`` or ``STAGE.theta``.
    strength
        The allowed stress [Pa] for every element; default: each element's own
        (``strength``), else the file's parameter ``strength``.

    Raises
    ------
    ModelError
        When no element has both a known stress and a strength, or
        ``coordinate`` is not a coordinate.
    ConvergenceError
        When the state at u = 0 has no equilibrium.
    """
    if strength is not None and not (math.isfinite(strength) and strength > 0):
        raise ModelError(
            f"the strength must be a positive stress in Pa, got {strength:g}", file=mech.data.file
        )
    prescriptions, k, in_file = _prescriptions(mech, coordinate)
    base = np.array([p.value for p in prescriptions])
    base[k] = 0.0
    slope = np.zeros_like(base)
    slope[k] = 1.0
    loads = Affine(load_vector(mech.assembly, mech.data.loads), np.zeros(mech.assembly.n))
    scale = _scale(mech, coordinate)
    limits, evaluations = [], 0
    for sign in (1.0, -1.0):
        path = EquilibriumPath(
            mech.assembly, mech.elimination, prescriptions, Affine(base, sign * slope), loads
        )
        limits.append(_limit(path, sign, scale, strength, mech, k))
        evaluations += path.evaluations
    notes = (
        []
        if in_file
        else [f"`{coordinate}` is not prescribed in the file: it was held by a force along itself"]
    )
    holding = "N m" if prescriptions[k].holder.rotational else "N"
    return RangeOfMotion(
        coordinate, coordinate_unit(coordinate), *limits, holding, in_file, evaluations, notes
    )


def _scale(mech, coordinate: str) -> tuple[float, float]:
    """(first step, farthest u): in rad for a rotation, else from the element lengths [m]."""
    if is_rotation(coordinate):
        return FIRST_STEP, 2 * math.pi
    lengths = [e.length_scale for e in mech.assembly.elements if e.length_scale] or [1.0]
    return FIRST_STEP * min(lengths), MAX_REACH * max(lengths)


def _ratio(path: EquilibriumPath, state: PathState, strength) -> tuple[float, str | None]:
    return utilization(element_stresses(path.assembly, state.operating_point, strength))


def _limit(path: EquilibriumPath, sign: float, scale, strength, mech, k: int) -> RangeLimit:
    """March u from 0 (:func:`~flexnet.model.paths.march`, stable states only) until
    the utilization reaches 1."""
    first, reach = scale
    rest = path.start(0.0)
    if rest is None:
        raise ConvergenceError("no static equilibrium at zero displacement", file=mech.data.file)
    r0, name = _ratio(path, rest, strength)
    if name is None:
        raise ModelError(
            "no element has both a known stress and a strength: give --strength, an element's "
            "`strength`, or a parameter `strength`",
            file=mech.data.file,
        )
    if r0 >= 1:
        return _at(rest, path, strength, k, sign, note="the strength is reached already at zero displacement")
    end = march(path, rest, reach, first, stop=lambda state: _ratio(path, state, strength)[0] >= 1)
    where = f"{sign * end.last.s:.4g} {coordinate_unit(path.prescriptions[k].coordinate)}"
    if end.reason == "stopped":
        return _at(end.last, path, strength, k, sign)
    if end.reason == "unstable":
        how = f"buckles at {where}{f' ({end.detail})' if end.detail else ''}"
        return _buckled(end.last, path, k, sign, how)
    if end.reason == "no equilibrium" and end.last.omega2 < FOLD_FRACTION * rest.omega2:
        return _buckled(end.last, path, k, sign, f"loses its stiffness at {where} (a limit point)")
    if end.reason == "beyond model":
        why = f"no element reaches its strength within the model's reach ({end.detail})"
    elif end.reason == "no equilibrium":
        why = f"the path could not be followed beyond {where}"
    else:
        why = f"no element reaches its strength up to {sign * reach:.4g}"
    return RangeLimit(None, None, note=why)


def _buckled(state: PathState, path: EquilibriumPath, k: int, sign: float, how: str) -> RangeLimit:
    """The range ends where the mechanism loses its stability."""
    return RangeLimit(
        sign * state.s,
        limit="buckling",
        holding_force=state.operating_point.holding_forces[path.prescriptions[k].coordinate],
        note=f"the mechanism {how}, before any element reaches its strength",
    )


def _at(state: PathState, path: EquilibriumPath, strength, k: int, sign: float, note=None) -> RangeLimit:
    stresses = element_stresses(path.assembly, state.operating_point, strength)
    _, name = utilization(stresses)
    holding = state.operating_point.holding_forces[path.prescriptions[k].coordinate]
    return RangeLimit(
        displacement=sign * state.s,
        element=name,
        stress_pa=stresses[name].max_stress_pa,
        strength_pa=stresses[name].strength_pa,
        holding_force=holding,
        note=note,
    )
