"""Reports: a page of titled sections (HTML, figures embedded as PNG) and their
JSON results, and ``flexnet report`` for any mechanism.

Presentation only: every number comes from :mod:`flexnet.analysis` and
:mod:`flexnet.studies`.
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

from flexnet import analysis
from flexnet.errors import FlexnetError
from flexnet.model.mechanism import Mechanism
from flexnet.viz.jsonable import to_jsonable

__all__ = ["Section", "Report", "check_folder", "plain_text"]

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
    from flexnet.viz.figures import save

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
    from flexnet.viz.figures import bode_figure, pole_zero_figure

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
        from flexnet.studies.maps import cnmp_map

        study = cnmp_map(mech, input, output, grid)
        body = []
        if len(grid) == 2:
            from flexnet.viz.figures import cnmp_map_figure

            body.append(figure_html(cnmp_map_figure(study), "CNMP map"))
        else:
            from flexnet.viz.figures import cnmp_line_figure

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
