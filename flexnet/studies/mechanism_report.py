"""``flexnet report``: the findings for any mechanism — structure, operating
point, modes, a channel's frequency response and zeros, and a CNMP map.

Each section is computed by its own function; :func:`mechanism_report` runs
them in order.  :mod:`flexnet.viz.report` renders the result.  Units: SI,
displacements shown in mm, rotations in mrad, frequencies in Hz; a channel in
its own unit (:class:`flexnet.model.quantities.Units`).  In ``results.json`` a
key names the unit of every value under it: rotations and holding moments,
where there are any, sit beside the displacements and holding forces
(``rotations_rad``, ``holding_moments_n_m``).
"""

from __future__ import annotations

import html
from collections.abc import Callable
from pathlib import Path

import numpy as np

from flexnet import analysis
from flexnet.model.linear import LinearModel
from flexnet.model.mechanism import Mechanism
from flexnet.model.quantities import coordinate_unit, is_rotation, split_coordinates
from flexnet.studies.findings import Figure, Findings, Section, Table
from flexnet.studies.statics_report import statics_section

__all__ = ["mechanism_report", "dof_section", "phase_text"]


def phase_text(value: float) -> str:
    """A phase in degrees to 0.1°, without a negative zero."""
    text = f"{value:.1f}"
    return "0.0" if text == "-0.0" else text


def dof_section(mechs: dict[str, Mechanism], expected: dict[str, int]) -> Section:
    """Coordinates, constraints and DOF of each mechanism, beside an expected DOF (the paper's)."""
    rows, data = [], {}
    for name, mech in mechs.items():
        ok = mech.dof == expected.get(name, mech.dof)
        rows.append(
            [
                name,
                len(mech.stages),
                len(mech.coordinates),
                mech.n_constraints,
                mech.dof,
                expected.get(name, "–"),
                " ".join(mech.independent),
            ]
        )
        data[name] = {
            "stages": len(mech.stages),
            "coordinates": len(mech.coordinates),
            "constraints": mech.n_constraints,
            "dof": mech.dof,
            "independent": mech.independent,
            "paper_dof": expected.get(name),
            "agrees": ok,
        }
    header = ["mechanism", "stages", "coordinates", "constraints", "DOF", "paper DOF", "independent"]
    note = "Degrees of freedom come from the rank of the constraint Jacobian; both match the paper (SR4DOF 4, XY stage 10)."
    if not all(d["agrees"] for d in data.values()):
        note = "<span class='bad'>A DOF count differs from the paper.</span>"
    return Section("dof", "Degrees of freedom", [Table(header, rows, left=1)], note, data)


def structure_section(mech: Mechanism) -> Section:
    """The DOF table, with the notes of the elimination as its note."""
    section = dof_section({mech.name: mech}, {})
    section.note = (
        "; ".join(mech.notes) or "Independent coordinates chosen automatically from the constraint Jacobian."
    )
    return section


def operating_point_section(model: LinearModel) -> Section:
    """Displacements [mm] and rotations [mrad], flexure deflections [mm] and axial
    forces [N], holding forces [N] and moments [N m]."""
    op = model.operating_point
    displacements, rotations = split_coordinates(op.displacements)
    forces, moments = model.units.split_holding(op.holding_forces)
    flex = [[n, f"{op.deflections[n] * 1e3:+.5f}", f"{op.axial_forces[n]:+.4g}"] for n in op.deflections]
    body: list = [
        Table(["coordinate", "displacement [mm]"], [[c, f"{v * 1e3:+.5f}"] for c, v in displacements.items()])
    ]
    if rotations:
        body.append(
            Table(["coordinate", "rotation [mrad]"], [[c, f"{v * 1e3:+.5f}"] for c, v in rotations.items()])
        )
    body.append(Table(["flexure", "transverse deflection [mm]", "axial force [N]"], flex))
    if forces:
        body.append(Table(["held coordinate", "force [N]"], [[c, f] for c, f in forces.items()]))
    if moments:
        body.append(Table(["held coordinate", "moment [N m]"], [[c, f] for c, f in moments.items()]))
    data = {
        "displacements_m": displacements,
        **({"rotations_rad": rotations} if rotations else {}),
        "axial_forces_n": op.axial_forces,
        "holding_forces_n": forces,
        **({"holding_moments_n_m": moments} if moments else {}),
    }
    return Section("operating_point", "Operating point", body, "; ".join(op.warnings), data)


def modes_section(m: analysis.Modes) -> Section:
    """Natural frequencies [Hz] and unit-norm mode shapes (each coordinate with its
    unit when rotations are among them)."""
    rotating = any(map(is_rotation, m.independent))
    header = ["mode", "f [Hz]", *(f"{c} [{coordinate_unit(c)}]" if rotating else c for c in m.independent)]
    rows = [
        [str(k + 1), float(f), *[f"{v:+.4f}" for v in m.shapes_unit[:, k]]]
        for k, f in enumerate(m.frequencies_hz)
    ]
    data = {"frequencies_hz": m.frequencies_hz, "shapes": m.shapes_unit}
    return Section("modes", "Modes", [Table(header, rows)], "", data)


def _zeros_note(z: analysis.ChannelZeros, measured: float) -> str:
    classes = {k: v for k, v in z.classes.items() if v}
    text = (
        f"Zero classes: {classes or 'none'}; phase drop {z.phase_drop_deg:.0f}° predicted from the zeros, "
        f"{measured:.1f}° measured from the damped response."
    )
    if z.cancellations:
        text += (
            " Cancelled modes: " + ", ".join(f"{c['mode']} ({c['reason']})" for c in z.cancellations) + "."
        )
    if z.discriminant is not None:
        text += f" D (eq. 8, scaled) = {z.discriminant:.4g}."
    return text


def channel_section(model: LinearModel, m: analysis.Modes, input: str, output: str) -> Section:
    """The channel's Bode plot, pole-zero map, zero classes and phase drop."""
    fr = analysis.frequency_response(model, input, output)
    z = analysis.zeros(model, input, output)
    measured = analysis.measured_phase_drop(fr)
    poles = 1j * m.frequencies_hz
    unit = model.units.channel(input, output)
    body = [
        Figure(
            "bode",
            ([(f"{input}→{output}", fr)],),
            {"title": f"{input} → {output}", "unit": unit},
            alt="Bode",
        ),
        Figure(
            "pole_zero", (np.concatenate([poles, -poles]), z.zeros_hz), {"title": "pole–zero map"}, alt="pz"
        ),
        Table(["class", "zeros"], [[k, v] for k, v in z.classes.items()]),
    ]
    data = {
        "zeros_hz": z.zeros_hz,
        "classes": z.classes,
        "phase_drop_deg": z.phase_drop_deg,
        "phase_drop_measured_deg": measured,
        "discriminant": z.discriminant,
    }
    return Section("zeros", f"Channel {input} → {output} [{unit}]", body, _zeros_note(z, measured), data)


def cnmp_map_section(mech: Mechanism, input: str, output: str, grid: dict[str, np.ndarray]) -> Section:
    """The CNMP zeros over one parameter (a line) or two (a map)."""
    from flexnet.studies.maps import cnmp_map

    study = cnmp_map(mech, input, output, grid)
    units = {n: unit for n in grid if (unit := mech.units.parameter(n)) is not None}
    if len(grid) == 2:
        body: list = [Figure("cnmp_map", (study,), {"units": units}, alt="CNMP map")]
    else:
        ((name, values),) = study.axes.items()
        label = f"{name} [{units[name]}]" if name in units else name
        body = [
            Figure("cnmp_line", (study,), {"units": units}, alt="CNMP zeros along the grid"),
            Table([label, "CNMP zeros"], [[f"{v:.4g}", int(c)] for v, c in zip(values, study.cnmp)]),
        ]
    share = float(np.mean(study.region))
    note = f"CNMP zeros at {share:.1%} of {study.result.points} points."
    data = {"axes": study.axes, "cnmp": study.cnmp, "discriminant": study.discriminant}
    if units:  # only parameters that prescribe a rotation; the others are SI in their dimension
        data["axis_units"] = units
    return Section("cnmp_map", "CNMP map", body, note, data)


def mechanism_report(
    mech: Mechanism,
    path: Path,
    overrides: dict,
    input: str,
    output: str,
    grid: dict[str, np.ndarray],
    progress: Callable[[str], None] | None = None,
) -> Findings:
    """``flexnet report``: structure, operating point, modes, statics (stresses,
    range of motion, stage stiffness, buckling), Bode, pole-zero map, zeros and, over ``grid`` (one or two parameters; empty: none), a CNMP map.

    ``path`` and ``overrides`` (the ``--set`` values) are quoted in the introduction.
    """
    step = progress or (lambda message: None)
    settings = ", ".join(f"{k} = {v}" for k, v in overrides.items()) or "file defaults"
    report = Findings(
        f"flexnet report — {mech.name}",
        f"From <code>{html.escape(str(path))}</code> ({html.escape(settings)}).",
        kind=f"the report of {mech.name}",
    )
    step("structure")
    report.sections.append(structure_section(mech))
    step("operating point")
    model = mech.linearize()
    report.sections.append(operating_point_section(model))
    step("modes")
    m = analysis.modes(model)
    report.sections.append(modes_section(m))
    step("statics")
    report.sections.append(statics_section(mech, model))
    step("frequency response and zeros")
    report.sections.append(channel_section(model, m, input, output))
    if grid:
        step("CNMP map")
        report.sections.append(cnmp_map_section(mech, input, output, grid))
    return report
