"""Reports: ``flexnet reproduce`` (the paper's results from the YAML files)
and ``flexnet report`` (the same kind of page for any mechanism).

Presentation only: every number comes from :mod:`flexnet.analysis`,
:mod:`flexnet.sweep` and :mod:`flexnet.studies`; this module arranges them
as HTML (figures embedded as PNG) and JSON.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from . import analysis
from .errors import FlexnetError
from .jsonable import to_jsonable
from .library import resolve
from .mechanism import Mechanism, load

__all__ = ["Section", "Report", "check_folder", "plain_text", "beyond_the_paper", "FIG6_GRID"]

#: ``<meta name=...>`` of report.html naming which report a folder holds.
_MARKER = "flexnet-report"
_MARKER_PATTERN = re.compile(rf"<meta name='{_MARKER}' content='([^']*)'>")


class ReportFolderError(FlexnetError):
    """The output folder holds another report (exit 2 unless --force)."""


def _kind_in(page: Path) -> str | None:
    try:
        head = page.read_text(encoding="utf-8", errors="replace")[:2000]
    except OSError:
        return None
    match = _MARKER_PATTERN.search(head)
    return html.unescape(match.group(1)) if match else None


def check_folder(out: Path, kind: str, force: bool = False) -> None:
    """Refuse to overwrite a folder whose report.html is another report.

    The same report (same ``kind``: "the paper reproduction", or "the report of NAME" for one
    mechanism) is simply updated; anything else needs ``force``.

    Raises
    ------
    ReportFolderError
        When ``out/report.html`` exists, is not a ``kind`` report and ``force`` is false.
    """
    page = out / "report.html"
    if force or not page.exists():
        return
    found = _kind_in(page)
    if found != kind:
        held = found or "a report.html flexnet did not write"
        raise ReportFolderError(
            f"{out} holds {held}; choose another --out or add --force to replace it", file=str(out)
        )


@dataclass
class Section:
    """One result: a title, HTML body, a note on agreement, and JSON data.

    ``figures`` keeps the matplotlib figures embedded in the body, by name,
    for scripts that also save them as files (benchmarks/beyond_the_paper.py).
    """

    key: str
    title: str
    body: list[str] = field(default_factory=list)
    note: str = ""
    data: dict[str, Any] = field(default_factory=dict)
    figures: dict[str, Any] = field(default_factory=dict)


@dataclass
class Report:
    """An ordered list of sections rendered to ``report.html`` and ``results.json``."""

    title: str
    intro: str
    sections: list[Section] = field(default_factory=list)
    kind: str = "report"

    def write(self, out: Path, force: bool = False) -> tuple[Path, Path]:
        """Write ``report.html`` and ``results.json`` into ``out`` (see :func:`check_folder`)."""
        check_folder(out, self.kind, force)
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise FlexnetError(f"cannot create the folder {out} ({exc.strerror})") from None
        page = out / "report.html"
        page.write_text(self.html(), encoding="utf-8")
        results = out / "results.json"
        results.write_text(
            json.dumps(to_jsonable({s.key: s.data for s in self.sections}), indent=1), encoding="utf-8"
        )
        return page, results

    def html(self) -> str:
        toc = "".join(f'<li><a href="#{s.key}">{html.escape(s.title)}</a></li>' for s in self.sections)
        parts = [
            "<!doctype html><html><head><meta charset='utf-8'>",
            f"<meta name='{_MARKER}' content='{html.escape(self.kind, quote=True)}'>",
            f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head><body>",
            f"<h1>{html.escape(self.title)}</h1><p>{self.intro}</p><ol class='toc'>{toc}</ol>",
        ]
        for s in self.sections:
            parts.append(f"<section id='{s.key}'><h2>{html.escape(s.title)}</h2>")
            parts.extend(s.body)
            if s.note:
                parts.append(f"<p class='note'>{s.note}</p>")
            parts.append("</section>")
        parts.append("</body></html>")
        return "\n".join(parts)


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Helvetica,Arial,sans-serif;max-width:62rem;margin:2rem auto;
padding:0 1rem;color:#222;line-height:1.45}
h1{font-size:1.7rem}h2{font-size:1.3rem;border-bottom:1px solid #ccc;padding-bottom:.2rem;margin-top:2.2rem}
table{border-collapse:collapse;margin:.6rem 0;font-variant-numeric:tabular-nums}
td,th{border:1px solid #ccc;padding:.2rem .55rem;text-align:right}th{background:#f3f3f3}
td.l,th.l{text-align:left}img{max-width:100%;height:auto;border:1px solid #eee}
.note{background:#f6f8fa;border-left:4px solid #4a7;padding:.5rem .8rem}.toc{columns:2}
.bad{color:#b00}.good{color:#070}
"""


def figure_html(fig, alt: str, caption: str = "") -> str:
    """A matplotlib figure as an embedded PNG ``<figure>``."""
    from .figures import save

    buf = io.BytesIO()
    save(fig, buf)
    data = base64.b64encode(buf.getvalue()).decode("ascii")
    cap = f"<figcaption>{caption}</figcaption>" if caption else ""
    return f"<figure><img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'>{cap}</figure>"


def table_html(header: list[str], rows: list[list[Any]], left: int = 1) -> str:
    """An HTML table; the first ``left`` columns are left-aligned labels."""

    def cell(tag, i, v):
        cls = " class='l'" if i < left else ""
        text = v if isinstance(v, str) else f"{v:.4g}" if isinstance(v, float) else str(v)
        return f"<{tag}{cls}>{text}</{tag}>"

    head = "".join(cell("th", i, h) for i, h in enumerate(header))
    body = "".join("<tr>" + "".join(cell("td", i, v) for i, v in enumerate(r)) + "</tr>" for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


#: The grid of the paper's Fig. 6: Y1o ∈ [0, 10 %] × Δm23 ∈ [−5 %, 5 %], 201 × 201 points.
FIG6_GRID = {"Y1o": np.linspace(0, 0.10, 201), "dm23": np.linspace(-0.05, 0.05, 201)}


def plain_text(markup: str) -> str:
    """A note of report.html as plain text (tags removed, entities decoded), for the terminal."""
    return html.unescape(re.sub(r"<[^>]+>", "", markup))


def _degrees(value: float) -> str:
    """A phase in degrees to 0.1°, without a negative zero."""
    text = f"{value:.1f}"
    return "0.0" if text == "-0.0" else text


# ------------------------------------------------------------- sections
def dof_section(mechs: dict[str, Mechanism], expected: dict[str, int]) -> Section:
    """Coordinates, constraints and DOF of each mechanism."""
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
    body = [
        table_html(
            ["mechanism", "stages", "coordinates", "constraints", "DOF", "paper DOF", "independent"],
            rows,
            left=1,
        )
    ]
    note = "Degrees of freedom come from the rank of the constraint Jacobian; both match the paper (SR4DOF 4, XY stage 10)."
    if not all(d["agrees"] for d in data.values()):
        note = "<span class='bad'>A DOF count differs from the paper.</span>"
    return Section("dof", "Degrees of freedom", body, note, data)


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
    from .figures import bode_figure, new_figure

    ((param, values),) = cases.items()
    fig = new_figure((6 * len(panels), 6))
    axes = fig.subplots(2, len(panels), sharex=True, squeeze=False)
    rows, data = [], []
    for col, level in enumerate(panels):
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
                    _degrees(measured),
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
        bode_figure(curves, title=f"{fixed} = {level:.0%}", f_range=window, axes=(axes[0, col], axes[1, col]))
        if progress:
            progress(f"{key}: {fixed} = {level:.0%}")
    body = [
        figure_html(fig, title, f"{input} → {output}, modal damping ζ from the file"),
        table_html(
            [fixed, param, "CNMP zeros", "phase drop from zeros [deg]", "measured [deg]"], rows, left=2
        ),
    ]
    return Section(key, title, body, "", {"cases": data})


def table1_section(path: Path) -> Section:
    """Table 1: frequencies and eigenvectors at Y1o = 5 %, the project's beside the paper's."""
    from . import paper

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
        body.append(f"<h3>Δm23 = {dm23:.0%}</h3>" + table_html(header, rows))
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
    from .figures import new_figure
    from .plots import draw_mechanism

    mech = load(path)
    model = mech.linearize()
    fig = new_figure((5.5 * len(modes_shown), 5))
    axes = fig.subplots(1, len(modes_shown))
    for ax, mode in zip(np.atleast_1d(axes), modes_shown):
        draw_mechanism(mech, mode=mode, model=model, ax=ax)
    f = analysis.modes(model).frequencies_hz
    body = [
        figure_html(
            fig,
            "mode shapes",
            f"Modes {', '.join(map(str, modes_shown))} of the SR4DOF at the file's "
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
    from .figures import cnmp_map_figure
    from .studies import cnmp_map

    study = study or cnmp_map(load(path), input, output, grid)
    body = [figure_html(cnmp_map_figure(study), title)]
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
    from .figures import veering_figure
    from .studies import veering

    ((fixed, fixed_values),) = levels.items()
    body, data, rows = [], [], []
    for level in fixed_values:
        study = veering(load(path, **{fixed: level}), parameter, values, (3, 4))
        body.append(
            figure_html(veering_figure(study, title=f"{fixed} = {level:.0%}"), f"veering at {fixed}={level}")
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
    body.insert(0, table_html(["case", "kind", f"closest {parameter}", "frequency [Hz]", "gap [Hz]"], rows))
    from . import paper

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
    from .paper import SECONDARY_STAGES
    from .studies import table2_phase_drops

    results = table2_phase_drops(path)
    rows, data = [], []
    for r in results:
        rows.append(
            [
                f"{r.row.Ymso:.2%}",
                *[f"{100 * r.row.deviations[s]:+.2f}" for s in SECONDARY_STAGES],
                r.row.phase_drop_deg,
                r.predicted_deg,
                _degrees(r.measured_deg),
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
    return Section(
        "table2", "Table 2 — XY stage phase drops", [table_html(header, rows)], note, {"rows": data}
    )


def reproduce(out: Path, progress: Callable[[str], None] | None = None, force: bool = False) -> Report:
    """Regenerate the paper's results from ``mechanisms/sr4dof.yaml`` and ``xy_stage.yaml``
    into ``out`` (which must not hold another report unless ``force``)."""
    from . import paper

    check_folder(out, "the paper reproduction", force)  # before the work, not after
    step = progress or (lambda message: None)
    sr4dof, xy = resolve("sr4dof"), resolve("xy_stage")  # the shipped files, wherever flexnet is installed
    report = Report(
        "flexnet — reproduction of Cui, Okwudire & Awtar (2017)",
        "Every number and figure below was computed by flexnet from <code>mechanisms/sr4dof.yaml</code> and "
        "<code>mechanisms/xy_stage.yaml</code> alone (plate modulus, load stiffening on, modal damping ζ = 1e-3). "
        "Each section says what agrees with the paper and what does not, and why.",
        kind="the paper reproduction",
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
    from .studies import cnmp_map

    fig6 = cnmp_map(load(sr4dof), "P", "X1", FIG6_GRID)
    report.sections.append(cnmp_map_section(sr4dof, "P", "X1", FIG6_GRID, study=fig6))
    step("Fig. 7")
    report.sections.append(
        veering_section(sr4dof, "Y1o", np.linspace(0.0, 0.10, 41), {"dm23": [0.0, 0.02, 0.05]})
    )
    step("Table 2")
    report.sections.append(table2_section(xy))
    report.sections += beyond_the_paper(fig6, step)
    report.write(out, force)
    return report


def beyond_the_paper(fig6_study, step: Callable[[str], None]) -> list[Section]:
    """The sections beyond the paper (:mod:`flexnet.report_beyond`) on the shipped
    mechanisms; ``fig6_study`` is the paper model's CNMP map on :data:`FIG6_GRID`."""
    from . import report_beyond as beyond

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
    ]


def mechanism_report(
    mech: Mechanism,
    path: Path,
    overrides: dict,
    input: str,
    output: str,
    grid: dict[str, np.ndarray],
    progress: Callable[[str], None] | None = None,
) -> Report:
    """``flexnet report``: structure, operating point, modes, Bode, pole-zero map, zeros and a CNMP map."""
    from .figures import bode_figure, pole_zero_figure

    step = progress or (lambda message: None)
    settings = ", ".join(f"{k} = {v}" for k, v in overrides.items()) or "file defaults"
    report = Report(
        f"flexnet report — {mech.name}",
        f"From <code>{html.escape(str(path))}</code> ({html.escape(settings)}).",
        kind=f"the report of {mech.name}",
    )
    step("structure")
    section = dof_section({mech.name: mech}, {})
    section.note = (
        "; ".join(mech.notes) or "Independent coordinates chosen automatically from the constraint Jacobian."
    )
    report.sections.append(section)
    step("operating point")
    model = mech.linearize()
    op = model.operating_point
    rows = [[c, f"{v * 1e3:+.5f}"] for c, v in op.displacements.items()]
    flex = [[n, f"{op.deflections[n] * 1e3:+.5f}", f"{op.axial_forces[n]:+.4g}"] for n in op.deflections]
    body = [
        table_html(["coordinate", "displacement [mm]"], rows),
        table_html(["flexure", "transverse deflection [mm]", "axial force [N]"], flex),
    ]
    if op.holding_forces:
        body.append(
            table_html(["held coordinate", "force [N]"], [[c, f] for c, f in op.holding_forces.items()])
        )
    report.sections.append(
        Section(
            "operating_point",
            "Operating point",
            body,
            "; ".join(op.warnings),
            {
                "displacements_m": op.displacements,
                "axial_forces_n": op.axial_forces,
                "holding_forces_n": op.holding_forces,
            },
        )
    )
    step("modes")
    m = analysis.modes(model)
    header = ["mode", "f [Hz]", *m.independent]
    rows = [
        [str(k + 1), float(f), *[f"{v:+.4f}" for v in m.shapes_unit[:, k]]]
        for k, f in enumerate(m.frequencies_hz)
    ]
    report.sections.append(
        Section(
            "modes",
            "Modes",
            [table_html(header, rows)],
            "",
            {"frequencies_hz": m.frequencies_hz, "shapes": m.shapes_unit},
        )
    )
    step("frequency response and zeros")
    fr = analysis.frequency_response(model, input, output)
    z = analysis.zeros(model, input, output)
    measured = analysis.measured_phase_drop(fr)
    poles = 1j * m.frequencies_hz
    body = [
        figure_html(bode_figure([(f"{input}→{output}", fr)], title=f"{input} → {output}"), "Bode"),
        figure_html(
            pole_zero_figure(np.concatenate([poles, -poles]), z.zeros_hz, title="pole–zero map"), "pz"
        ),
        table_html(["class", "zeros"], [[k, v] for k, v in z.classes.items()]),
    ]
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
    report.sections.append(
        Section(
            "zeros",
            f"Channel {input} → {output}",
            body,
            text,
            {
                "zeros_hz": z.zeros_hz,
                "classes": z.classes,
                "phase_drop_deg": z.phase_drop_deg,
                "phase_drop_measured_deg": measured,
                "discriminant": z.discriminant,
            },
        )
    )
    if grid:
        step("CNMP map")
        from .studies import cnmp_map

        study = cnmp_map(mech, input, output, grid)
        body = []
        if len(grid) == 2:
            from .figures import cnmp_map_figure

            body.append(figure_html(cnmp_map_figure(study), "CNMP map"))
        else:
            from .figures import cnmp_line_figure

            ((name, values),) = study.axes.items()
            body.append(figure_html(cnmp_line_figure(study), "CNMP zeros along the grid"))
            body.append(
                table_html([name, "CNMP zeros"], [[f"{v:.4g}", int(c)] for v, c in zip(values, study.cnmp)])
            )
        share = float(np.mean(study.region))
        report.sections.append(
            Section(
                "cnmp_map",
                "CNMP map",
                body,
                f"CNMP zeros at {share:.1%} of {study.result.points} points.",
                {"axes": study.axes, "cnmp": study.cnmp, "discriminant": study.discriminant},
            )
        )
    return report
