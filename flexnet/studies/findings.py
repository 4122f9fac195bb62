"""Findings: what a study found, as titled sections of text, tables and figure
requests, before any rendering.

A report (``flexnet reproduce``, ``flexnet report``) is computed as
:class:`Findings` by the family that knows the physics — :mod:`flexnet.paper`
for the paper, :mod:`flexnet.studies.mechanism_report` for any mechanism —
and rendered by :mod:`flexnet.viz.report` into ``report.html`` (tables,
figures drawn from their requests) and ``results.json`` (each section's
:attr:`Section.data`).  The computing side never imports presentation: a
figure is asked for by the name of the viz function that draws it and the
data it draws (:class:`Figure`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["Table", "Figure", "Block", "Section", "Findings"]


@dataclass
class Table:
    """A table: a header, rows of cells (text, or numbers shown to 4 significant
    digits) and how many leading columns are left-aligned labels."""

    header: list[str]
    rows: list[list[Any]]
    left: int = 1


@dataclass
class Figure:
    """A figure to draw: ``draw`` names a figure function of :mod:`flexnet.viz`
    (the keys of :data:`flexnet.viz.report.FIGURES`), called with ``args`` and
    ``kwargs``; ``alt`` and ``caption`` go with the picture, and ``name``, when
    given, files it under that name (the docs figures of
    benchmarks/beyond_the_paper.py)."""

    draw: str
    args: tuple = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    alt: str = ""
    caption: str = ""
    name: str | None = None


#: One piece of a section's body: an HTML fragment (a heading, a paragraph), a
#: :class:`Table` or a :class:`Figure`.
Block = str | Table | Figure


@dataclass
class Section:
    """One result: a title, its body, a note on agreement, and its JSON data."""

    key: str
    title: str
    body: list[Block] = field(default_factory=list)
    note: str = ""
    data: dict[str, Any] = field(default_factory=dict)

    @property
    def figures(self) -> list[Figure]:
        """The figure requests of the body, in order."""
        return [block for block in self.body if isinstance(block, Figure)]


@dataclass
class Findings:
    """An ordered list of sections under a title and an introduction (HTML);
    ``kind`` says which report it is (a folder holds one kind)."""

    title: str
    intro: str
    sections: list[Section] = field(default_factory=list)
    kind: str = "report"

    def results(self) -> dict[str, dict[str, Any]]:
        """Each section's data by key: the content of ``results.json``."""
        return {s.key: s.data for s in self.sections}
