"""Reports: :class:`~flexnet.studies.findings.Findings` rendered as a page of
titled sections (``report.html``, figures embedded as PNG) and their JSON
results (``results.json``).

Presentation only: the findings are computed elsewhere (:mod:`flexnet.paper`
for ``flexnet reproduce``, :mod:`flexnet.studies.mechanism_report` for
``flexnet report``); here tables become HTML and each figure request is drawn
by the function :data:`FIGURES` names.
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

from flexnet.errors import FlexnetError
from flexnet.studies.findings import Block, Figure, Findings, Section, Table
from flexnet.viz import control_figures, drawing, figures
from flexnet.viz.jsonable import to_jsonable

__all__ = ["FIGURES", "write", "page", "draw", "section_figures", "check_folder", "plain_text", "Report"]

#: The figure functions a :class:`~flexnet.studies.findings.Figure` may name.
FIGURES: dict[str, Callable[..., Any]] = {
    "bode": figures.bode_figure,
    "bode_panels": figures.bode_panels_figure,
    "pole_zero": figures.pole_zero_figure,
    "cnmp_map": figures.cnmp_map_figure,
    "cnmp_line": figures.cnmp_line_figure,
    "cnmp_comparison": figures.cnmp_comparison_figure,
    "veering": figures.veering_figure,
    "band_limit_map": control_figures.band_limit_map_figure,
    "mode_shapes": drawing.mode_shapes_figure,
}

#: ``<meta name=...>`` of report.html naming which report a folder holds.
_MARKER = "flexnet-report"
_MARKER_PATTERN = re.compile(rf"<meta name='{_MARKER}' content='([^']*)'>")


class ReportFolderError(FlexnetError):
    """The output folder holds another report (exit 2 unless --force)."""


def _kind_in(path: Path) -> str | None:
    try:
        head = path.read_text(encoding="utf-8", errors="replace")[:2000]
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
    existing = out / "report.html"
    if force or not existing.exists():
        return
    found = _kind_in(existing)
    if found != kind:
        held = found or "a report.html flexnet did not write"
        raise ReportFolderError(
            f"{out} holds {held}; choose another --out or add --force to replace it", file=str(out)
        )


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
    buf = io.BytesIO()
    figures.save(fig, buf)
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


def draw(request: Figure):
    """The matplotlib figure of a figure request."""
    return FIGURES[request.draw](*request.args, **request.kwargs)


def _block_html(block: Block) -> str:
    if isinstance(block, Table):
        return table_html(block.header, block.rows, block.left)
    if isinstance(block, Figure):
        return figure_html(draw(block), block.alt, block.caption)
    return block


def section_figures(section: Section) -> dict[str, Any]:
    """The named figures of a section, drawn: name → matplotlib figure (for saving as files)."""
    return {f.name: draw(f) for f in section.figures if f.name}


def page(findings: Findings) -> str:
    """``report.html`` of ``findings``: self-contained, figures embedded."""
    toc = "".join(f'<li><a href="#{s.key}">{html.escape(s.title)}</a></li>' for s in findings.sections)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        f"<meta name='{_MARKER}' content='{html.escape(findings.kind, quote=True)}'>",
        f"<title>{html.escape(findings.title)}</title><style>{_CSS}</style></head><body>",
        f"<h1>{html.escape(findings.title)}</h1><p>{findings.intro}</p><ol class='toc'>{toc}</ol>",
    ]
    for s in findings.sections:
        parts.append(f"<section id='{s.key}'><h2>{html.escape(s.title)}</h2>")
        parts.extend(_block_html(block) for block in s.body)
        if s.note:
            parts.append(f"<p class='note'>{s.note}</p>")
        parts.append("</section>")
    parts.append("</body></html>")
    return "\n".join(parts)


def write(findings: Findings, out: Path, force: bool = False) -> tuple[Path, Path]:
    """Write ``report.html`` and ``results.json`` of ``findings`` into ``out``
    (which must not hold another kind of report unless ``force``, see :func:`check_folder`)."""
    check_folder(out, findings.kind, force)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FlexnetError(f"cannot create the folder {out} ({exc.strerror})") from None
    html_path = out / "report.html"
    html_path.write_text(page(findings), encoding="utf-8")
    results = out / "results.json"
    results.write_text(json.dumps(to_jsonable(findings.results()), indent=1), encoding="utf-8")
    return html_path, results


class Report(Findings):
    """Findings that write themselves (:func:`write`, :func:`page`)."""

    def write(self, out: Path, force: bool = False) -> tuple[Path, Path]:
        return write(self, out, force)

    def html(self) -> str:
        return page(self)
