"""``flexnet reproduce``: the paper's results (DOF counts, Table 1, Fig. 4-7,
Table 2) recomputed from ``mechanisms/sr4dof.yaml`` and ``xy_stage.yaml``, each
beside the paper's numbers with a note on what agrees and why the rest does
not, followed by the sections beyond the paper (:mod:`flexnet.paper.beyond`).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from flexnet import analysis
from flexnet.format.library import resolve
from flexnet.model.mechanism import load
from flexnet.studies.findings import Figure, Findings, Section, Table
from flexnet.studies.mechanism_report import dof_section, phase_text

__all__ = ["reproduce", "beyond_the_paper", "FIG6_GRID", "KIND"]

#: The kind of report ``reproduce`` makes (a folder holds one kind).
KIND = "the paper reproduction"


#: The grid of the paper's Fig. 6: Y1o ∈ [0, 10 %] × Δm23 ∈ [−5 %, 5 %], 201 × 201 points.
FIG6_GRID = {"Y1o": np.linspace(0, 0.10, 201), "dm23": np.linspace(-0.05, 0.05, 201)}


def bode_cases_section(
    path: Path,
    cases: dict[str, list[float]],
    fixed: str,
    panels: list[float],
    input: str,
    output: str,
    window=(100.0, 200.0),
    progress: Callable[[str], None] | None = None,
    key: str = "fig5",
    title: str = "Fig. 5 — transfer functions",
) -> Section:
    """Transfer functions for a family of operating points, one panel per value of ``fixed``."""
    ((param, values),) = cases.items()
    rows, data, drawn = [], [], []
    for level in panels:
        curves = []
        for v in values:
            model = load(path, **{param: v, fixed: level}).linearize()
            fr = analysis.frequency_response(model, input, output)
            z = analysis.zeros(model, input, output)
            measured = analysis.measured_phase_drop(fr)
            curves.append((f"{param} = {v:.0%}", fr))
            rows.append(
                [
                    f"{fixed} = {level:.0%}",
                    f"{v:.0%}",
                    z.classes["CNMP"],
                    z.phase_drop_deg,
                    phase_text(measured),
                ]
            )
            data.append(
                {
                    fixed: level,
                    param: v,
                    "cnmp": z.classes["CNMP"],
                    "phase_drop_deg": z.phase_drop_deg,
                    "phase_drop_measured_deg": measured,
                }
            )
        drawn.append((f"{fixed} = {level:.0%}", curves))
        if progress:
            progress(f"{key}: {fixed} = {level:.0%}")
    body = [
        Figure(
            "bode_panels",
            (drawn, window),
            alt=title,
            caption=f"{input} → {output}, modal damping ζ from the file",
        ),
        Table([fixed, param, "CNMP zeros", "phase drop from zeros [deg]", "measured [deg]"], rows, left=2),
    ]
    return Section(key, title, body, "", {"cases": data})


def table1_section(path: Path) -> Section:
    """Table 1: frequencies and eigenvectors at Y1o = 5 %, the project's beside the paper's."""
    from flexnet.paper import published as paper

    body, data = [], {}
    for dm23, case in paper.TABLE1.items():
        model = load(path, Y1o=paper.TABLE1_Y1O, dm23=dm23).linearize()
        m = analysis.modes(model)
        ours = m.shapes_unit
        theirs = case.shape_matrix()
        signs = np.sign(np.sum(ours * theirs, axis=0))
        signs[signs == 0] = 1
        ours = ours * signs
        header = ["", *[f"mode {k + 1}" for k in range(4)]]
        rows = [
            ["f, flexnet [Hz]", *map(float, m.frequencies_hz)],
            ["f, paper [Hz]", *case.frequencies_hz],
            [
                "difference [%]",
                *[f"{100 * (a / b - 1):+.2f}" for a, b in zip(m.frequencies_hz, case.frequencies_hz)],
            ],
        ]
        for i, name in enumerate(paper.TABLE1_COORDINATES):
            rows.append(
                [f"{name}: flexnet / paper", *[f"{ours[i, k]:+.4f} / {theirs[i, k]:+.4f}" for k in range(4)]]
            )
        body += [f"<h3>Δm23 = {dm23:.0%}</h3>", Table(header, rows)]
        data[f"dm23={dm23}"] = {
            "frequencies_hz": m.frequencies_hz,
            "paper_frequencies_hz": case.frequencies_hz,
            "shapes": ours,
            "paper_shapes": theirs,
            "max_shape_difference": float(np.abs(ours - theirs).max()),
        }
    low = max(
        abs(d["frequencies_hz"][k] / d["paper_frequencies_hz"][k] - 1) for d in data.values() for k in (0, 1)
    )
    high = [d["frequencies_hz"][k] / d["paper_frequencies_hz"][k] - 1 for d in data.values() for k in (2, 3)]
    shape_diff = {key: d["max_shape_difference"] for key, d in data.items()}
    note = (
        f"f1 and f2 are within {100 * low:.2f} % of the paper. f3 and f4 differ by {100 * min(high):+.1f} to "
        f"{100 * max(high):+.1f} %: the paper's numbers correspond to secondary masses of about 18.6 g rather than "
        "Table 3's 18 g (docs/paper-comparison.md, Table 1); nothing is tuned to the paper. Largest eigenvector-component difference: "
        + ", ".join(f"{v:.3f} at {k}" for k, v in shape_diff.items())
        + " (near veering, at Δm23 = 5 %, modes 3 and 4 are sensitive)."
    )
    return Section("table1", "Table 1 — modes of the SR4DOF at Y1o = 5 %", body, note, data)


def mode_shapes_section(path: Path, modes_shown=(2, 3, 4)) -> Section:
    """Fig. 4: mode shapes drawn on the mechanism."""
    mech = load(path)
    model = mech.linearize()
    f = analysis.modes(model).frequencies_hz
    body = [
        Figure(
            "mode_shapes",
            (mech, model, tuple(modes_shown)),
            alt="mode shapes",
            caption=f"Modes {', '.join(map(str, modes_shown))} of the SR4DOF at the file's "
            "operating point (arrows: relative stage motion)",
        )
    ]
    note = (
        "As in the paper's Fig. 4: mode 2 is the in-phase Y motion of stages 1, 2 and 3; modes 3 and 4 are the "
        "secondary stages moving in opposite and in the same direction."
    )
    return Section(
        "fig4", "Fig. 4 — mode shapes", body, note, {"frequencies_hz": f, "modes": list(modes_shown)}
    )


def cnmp_map_section(
    path: Path,
    input: str,
    output: str,
    grid: dict[str, np.ndarray],
    key="fig6",
    title="Fig. 6 — CNMP map",
    study=None,
) -> Section:
    """Fig. 6: D (eq. 8) and the CNMP region over a parameter grid (``study``: the
    :func:`flexnet.studies.cnmp_map` of ``path`` on ``grid`` if already computed)."""
    from flexnet.studies.maps import cnmp_map

    study = study or cnmp_map(load(path), input, output, grid)
    body = [Figure("cnmp_map", (study,), alt=title)]
    names = list(study.axes)
    data = {
        "axes": study.axes,
        "cnmp": study.cnmp,
        "discriminant": study.discriminant,
        "points": study.result.points,
        "elapsed_s": study.result.elapsed_s,
    }
    note = f"{study.result.points} points in {study.result.elapsed_s:.2f} s. "
    if len(names) == 2:
        a, b = (study.axes[n] for n in names)
        region = study.region
        any_at = [float(b[j]) for j in range(b.size) if region[:, j].any()]
        if any_at:
            note += (
                f"CNMP zeros appear only for {names[1]} ≥ {min(any_at):.3g}; none for {names[1]} ≤ 0."
                if min(any_at) > 0
                else ""
            )
            j = int(np.argmin(np.abs(b - b.max())))
            band = a[region[:, j]]
            if band.size:
                note += (
                    f" At {names[1]} = {b[j]:.3g} the band is {names[0]} ≈ {band.min():.3g}–{band.max():.3g}."
                )
        else:
            note += "No CNMP zeros anywhere on the grid."
        if study.discriminant is not None:
            agree = np.mean(((study.discriminant < 0) == study.region)[study.reliable])
            note += (
                f" D < 0 coincides with the zero-pencil classification at {agree:.1%} of the reliable points."
            )
    return Section(key, title, body, note, data)


def veering_section(
    path: Path, parameter: str, values: np.ndarray, levels: dict[str, list[float]]
) -> Section:
    """Fig. 7: eigenvalue loci of modes 3 and 4 along a path, for several asymmetries."""
    from flexnet.studies.mode_tracking import veering

    ((fixed, fixed_values),) = levels.items()
    body, data, rows = [], [], []
    for level in fixed_values:
        study = veering(load(path, **{fixed: level}), parameter, values, (3, 4))
        body.append(
            Figure(
                "veering", (study,), {"title": f"{fixed} = {level:.0%}"}, alt=f"veering at {fixed}={level}"
            )
        )
        rows.append(
            [
                f"{fixed} = {level:.0%}",
                study.kind,
                f"{study.minimum_parameter:.4%}",
                round(study.minimum_frequency_hz, 2),
                f"{study.minimum_gap_hz:.3g}",
            ]
        )
        data.append(
            {
                fixed: level,
                "kind": study.kind,
                "parameter": study.minimum_parameter,
                "frequency_hz": study.minimum_frequency_hz,
                "gap_hz": study.minimum_gap_hz,
            }
        )
    body.insert(0, Table(["case", "kind", f"closest {parameter}", "frequency [Hz]", "gap [Hz]"], rows))
    from flexnet.paper import published as paper

    symmetric = next((d for d in data if d[fixed] == 0), data[0])
    dy = symmetric["parameter"] - paper.FIG7_CROSSING_Y1O
    df = symmetric["frequency_hz"] - paper.FIG7_CROSSING_HZ
    veer = [f"{d[fixed]:.0%}" for d in data if d["kind"] == "veering"]
    note = (
        f"The paper reports a crossing at Y1o = {paper.FIG7_CROSSING_Y1O:.1%} and {paper.FIG7_CROSSING_HZ:.0f} Hz; "
        f"this model's symmetric case is a {symmetric['kind']} at Y1o = {symmetric['parameter']:.2%} "
        f"({100 * dy:+.2f} points of L) and {symmetric['frequency_hz']:.1f} Hz ({df:+.1f} Hz), the same direction "
        "as the f3/f4 offset of Table 1 (docs/paper-comparison.md). "
        + (f"With {fixed} = {', '.join(veer)} the loci veer instead of crossing." if veer else "")
    )
    return Section("fig7", "Fig. 7 — curve veering of modes 3 and 4", body, note, {"cases": data})


def table2_section(path: Path) -> Section:
    """Table 2: XY-stage phase drops for the paper's mass deviations, this project's labelling."""
    from flexnet.paper.published import SECONDARY_STAGES
    from flexnet.paper.table2 import table2_phase_drops

    results = table2_phase_drops(path)
    rows, data = [], []
    for r in results:
        rows.append(
            [
                f"{r.row.Ymso:.2%}",
                *[f"{100 * r.row.deviations[s]:+.2f}" for s in SECONDARY_STAGES],
                r.row.phase_drop_deg,
                r.predicted_deg,
                phase_text(r.measured_deg),
            ]
        )
        data.append(
            {
                "Ymso": r.row.Ymso,
                "deviations": r.row.deviations,
                "paper_deg": r.row.phase_drop_deg,
                "predicted_deg": r.predicted_deg,
                "measured_deg": r.measured_deg,
                "classes": r.classes,
            }
        )
    header = [
        "Yms [% L]",
        *[f"m{s} [%]" for s in SECONDARY_STAGES],
        "paper [deg]",
        "flexnet zeros [deg]",
        "flexnet response [deg]",
    ]
    same = sum(r.reproduces for r in results)
    note = (
        f"{same} of {len(results)} rows give the paper's phase drop. The paper labels the secondary stages a–h "
        "in its Fig. 1(a), which is not in its text; this project's labelling (docs/theory.md, section 11) is an assumption, so "
        "rows may differ without either model being wrong. The predicted drop (from the zeros) and the drop read "
        "off the damped frequency response differ by at most "
        f"{max(abs(r.predicted_deg - r.measured_deg) for r in results):.2f}°."
    )
    return Section("table2", "Table 2 — XY stage phase drops", [Table(header, rows)], note, {"rows": data})


def reproduce(progress: Callable[[str], None] | None = None) -> Findings:
    """The paper's results, recomputed from the shipped ``sr4dof.yaml`` and
    ``xy_stage.yaml`` (:func:`flexnet.viz.report.write` makes the report of them)."""
    from flexnet.paper import published as paper

    step = progress or (lambda message: None)
    sr4dof, xy = resolve("sr4dof"), resolve("xy_stage")  # the shipped files, wherever flexnet is installed
    report = Findings(
        "flexnet — reproduction of Cui, Okwudire & Awtar (2017)",
        "Every number and figure below was computed by flexnet from <code>mechanisms/sr4dof.yaml</code> and "
        "<code>mechanisms/xy_stage.yaml</code> alone (plate modulus, load stiffening on, modal damping ζ = 1e-3). "
        "Each section says what agrees with the paper and what does not, and why.",
        kind=KIND,
    )
    step("degrees of freedom")
    report.sections.append(
        dof_section({"sr4dof": load(sr4dof), "xy_stage": load(xy)}, {"sr4dof": 4, "xy_stage": 10})
    )
    step("Table 1")
    report.sections.append(table1_section(sr4dof))
    step("Fig. 4")
    report.sections.append(mode_shapes_section(sr4dof))
    step("Fig. 5")
    fig5 = bode_cases_section(
        sr4dof, {"Y1o": list(paper.FIG5_Y1O)}, "dm23", list(paper.FIG5_DM23), "P", "X1", progress=step
    )
    drops = {(c["Y1o"], c["dm23"]): c for c in fig5.data["cases"]}
    lost = [k for k, c in drops.items() if c["phase_drop_deg"] > 0]
    worst = max(abs(c["phase_drop_deg"] - c["phase_drop_measured_deg"]) for c in drops.values())
    matches = all(paper.FIG5_PHASE_DROP_DEG[k] == c["phase_drop_deg"] for k, c in drops.items())
    fig5.note = (
        "Extra phase drop near 150 Hz only at "
        + (
            ", ".join(
                f"Y1o = {y:.0%}, Δm23 = {d:.0%} ({drops[(y, d)]['phase_drop_deg']:.0f}°)" for y, d in lost
            )
            or "no case"
        )
        + (
            " — as the paper reports."
            if matches
            else " — the paper reports 360° only at Y1o = 5 %, Δm23 = 5 %."
        )
        + f" The drop predicted from the zeros and the one read off the damped response differ by at most {worst:.2f}°."
    )
    report.sections.append(fig5)
    step("Fig. 6")
    from flexnet.studies.maps import cnmp_map

    fig6 = cnmp_map(load(sr4dof), "P", "X1", FIG6_GRID)
    report.sections.append(cnmp_map_section(sr4dof, "P", "X1", FIG6_GRID, study=fig6))
    step("Fig. 7")
    report.sections.append(
        veering_section(sr4dof, "Y1o", np.linspace(0.0, 0.10, 41), {"dm23": [0.0, 0.02, 0.05]})
    )
    step("Table 2")
    report.sections.append(table2_section(xy))
    report.sections += beyond_the_paper(fig6, step)
    return report


def beyond_the_paper(fig6_study, step: Callable[[str], None]) -> list[Section]:
    """The sections beyond the paper (:mod:`flexnet.paper.beyond`) on the shipped
    mechanisms, the cached out-of-plane study (:mod:`flexnet.paper.out_of_plane`) and
    the cached workspace map of P(CNMP) (:mod:`flexnet.paper.workspace_tolerance`);
    ``fig6_study`` is the paper model's CNMP map on :data:`FIG6_GRID`."""
    from flexnet.paper import beyond
    from flexnet.paper.out_of_plane import out_of_plane_section
    from flexnet.paper.workspace_tolerance import workspace_tolerance_section

    sr4dof, xy = resolve("sr4dof"), resolve("xy_stage")
    xy_beams = resolve("xy_stage_beams")
    return [
        beyond.beam_mass_section(sr4dof, FIG6_GRID, fig6_study, step),
        beyond.rotating_beams_section(
            sr4dof,
            resolve("sr4dof_beams"),
            xy,
            xy_beams,
            resolve("lever_amplifier"),
            FIG6_GRID,
            fig6_study,
            step,
        ),
        beyond.control_section(sr4dof, xy, xy_beams, FIG6_GRID, step),
        out_of_plane_section(),  # cached (benchmarks/out_of_plane_study.py): read, not recomputed
        workspace_tolerance_section(),  # cached (benchmarks/workspace_tolerance_study.py): read, not recomputed
    ]
