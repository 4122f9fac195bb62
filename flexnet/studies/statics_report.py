"""The statics section of ``flexnet report``: what a designer sizes at the
operating point — every element's axial force and largest stress with its
safety factor, the range of motion of the prescribed coordinates, the stage
stiffness of the stages that carry inputs or outputs, and the buckling factor
of the file's loads.  Units: forces in N, stresses shown in MPa, stiffness in
N/m (N m/rad on a rotation), displacements in mm (rotations in mrad).

A part that cannot be computed (no strength given, no loads to scale, a path
that cannot be followed) says why in its place; it never fails the report.
"""

from __future__ import annotations

import math

from flexnet.analysis.buckling import buckling
from flexnet.analysis.range_of_motion import range_of_motion
from flexnet.analysis.stiffness import stage_stiffness
from flexnet.errors import ModelError
from flexnet.model.linear import LinearModel
from flexnet.model.mechanism import Mechanism
from flexnet.model.quantities import is_rotation
from flexnet.model.stresses import element_stresses, smallest_safety_factor
from flexnet.studies.findings import Section, Table

__all__ = ["statics_section"]


def _mpa(value: float | None) -> str:
    return "not known" if value is None or not math.isfinite(value) else f"{value / 1e6:.4g}"


def _stress_table(stresses) -> Table:
    rows = []
    for s in stresses.values():
        rows.append(
            [
                s.name,
                s.kind,
                f"{s.axial_force_n:+.4g}" if math.isfinite(s.axial_force_n) else "–",
                _mpa(s.max_stress_pa) if s.stressed else "–",
                _mpa(s.strength_pa) if s.strength_pa else "–",
                f"{s.safety_factor:.3g}" if s.safety_factor is not None else "–",
            ]
        )
    header = ["element", "kind", "axial force [N]", "largest stress [MPa]", "strength [MPa]", "safety factor"]
    return Table(header, rows, left=2)


def _shown(coordinate: str, value: float) -> str:
    return f"{value * 1e3:+.4g} {'mrad' if is_rotation(coordinate) else 'mm'}"


def _range_rows(mech: Mechanism) -> tuple[list[list[str]], dict, list[str]]:
    rows, data, notes = [], {}, []
    for p in mech.data.prescribed:
        try:
            r = range_of_motion(mech, p.coordinate)
        except ModelError as exc:
            notes.append(f"range of {p.coordinate} not computed: {exc}")
            continue
        for side, limit in (("+", r.positive), ("−", r.negative)):
            if limit.displacement is None:
                rows.append([p.coordinate, side, "none found", limit.note or ""])
            elif limit.limit == "buckling":
                rows.append([p.coordinate, side, _shown(p.coordinate, limit.displacement), "buckling"])
            else:
                rows.append([p.coordinate, side, _shown(p.coordinate, limit.displacement), limit.element])
        data[p.coordinate] = r.record()
    return rows, data, notes


def _stiffness_rows(mech: Mechanism, model: LinearModel) -> tuple[list[list[str]], dict]:
    stages = dict.fromkeys(ch.stage for ch in [*mech.data.inputs.values(), *mech.data.outputs.values()])
    rows, data = [], {}
    for stage in stages:
        result = stage_stiffness(model, stage)
        for i, (c, k) in enumerate(result.diagonal_stiffness.items()):
            rows.append([stage, c, f"{k:.4g}" if math.isfinite(k) else "rigid", result.unit(i, i)])
        data[stage] = {"coordinates": result.coordinates, "diagonal_stiffness": result.diagonal_stiffness}
    return rows, data


def _buckling_line(mech: Mechanism) -> tuple[str, dict]:
    if not mech.data.loads:
        return "Buckling: the file has no <code>operating_point.loads</code> to scale.", {}
    try:
        b = buckling(mech)
    except ModelError as exc:
        return f"Buckling not computed: {exc}", {}
    data = {"load_factor": b.load_factor, "kind": b.kind, "linear_estimate": b.linear_estimate}
    if b.load_factor is None:
        return "Buckling: none found (" + "; ".join(b.notes) + ").", data
    return f"Buckling: the file's loads times {b.load_factor:.4g} ({b.kind}).", data


def statics_section(mech: Mechanism, model: LinearModel) -> Section:
    """The statics section (module notes) at the operating point of ``model``."""
    stresses = element_stresses(mech.assembly, model.operating_point)
    smallest = smallest_safety_factor(stresses)
    range_rows, ranges, notes = _range_rows(mech) if smallest else ([], {}, [])
    stiffness_rows, stiffness = _stiffness_rows(mech, model)
    buckling_text, buckled = _buckling_line(mech)
    body: list = [_stress_table(stresses)]
    if range_rows:
        body += ["<p>Range of motion of the prescribed coordinates, each way, from zero:</p>"]
        body.append(Table(["coordinate", "way", "limit", "limiting element"], range_rows, left=2))
    if stiffness_rows:
        body += [
            "<p>Stage stiffness (each coordinate with the others free, loads and holding forces constant):</p>"
        ]
        body.append(Table(["stage", "coordinate", "stiffness", "unit"], stiffness_rows, left=2))
    body.append(f"<p>{buckling_text}</p>")
    if smallest:
        note = f"Smallest safety factor {smallest[0]:.3g} ({smallest[1]})."
    elif any(s.known for s in stresses.values() if s.stressed):
        note = "No strength given (an element's <code>strength</code>, or a parameter <code>strength</code>)."
    else:
        note = "No element's stress is known: the file gives no beam section."
    note = " ".join([note, *notes])
    data = {
        "elements": {
            s.name: {
                "axial_force_n": s.axial_force_n,
                "max_stress_pa": s.max_stress_pa,
                "strength_pa": s.strength_pa,
            }
            for s in stresses.values()
        },
        "smallest_safety_factor": smallest[0] if smallest else None,
        "range_of_motion": ranges,
        "stage_stiffness": stiffness,
        "buckling": buckled,
    }
    return Section("statics", "Statics: stresses, range, stiffness, buckling", body, note, data)
