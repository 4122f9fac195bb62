"""Drawings of mechanisms (presentation only; no physics here).

:func:`draw_mechanism` draws a :class:`~flexnet.model.mechanism.Mechanism` the way
the paper's Fig. 3 does: stages as bodies at their ``position``, the
flexures, springs as zigzags, bearings as rollers on hatched ground, and the
declared inputs and outputs as arrows (arcs for moments and rotations).
With ``mode=N`` it draws the N-th mode shape instead (arrows and arcs on the
stages and a deformed overlay, like the paper's Fig. 4), with the natural
frequency in the title; with ``operating_point=True`` the deflected
equilibrium, exaggerated by a stated factor.

What is drawn comes from the elements: each element that supports
``"drawing"`` describes itself with the neutral primitives of
:mod:`flexnet.model.shapes` (this module renders those and never asks an
element's type); an element without the capability is drawn as a plain line
between its stages, and the figure and :func:`drawing_notes` say so.

Geometry (millimetres on the axes; the file's positions are in metres):

* A stage's body is a box about its position whose area grows with its
  mass.  Real beams (:class:`~flexnet.model.shapes.BeamShape`) are drawn at
  their attachment points; a body reaches every point where a beam is
  clamped to it and stops at the face the beam leaves from.  A body that
  encloses other stages is drawn as a frame with a window around each of
  them.  A stage that rotates is marked at its reference point (+).
  Flexures are drawn over the (opaque) bodies, so that every beam shows end
  to end, also where it crosses a body or is clamped inside one (the
  crossing of a cross-spring pivot, beams under a lever).
* Ideal parallelograms (:class:`~flexnet.model.shapes.GuidedPair`) have no
  transverse geometry: their beams run along the direction d from one
  body to the other, on the transverse line of the heavier stage, one beam
  spacing apart; a light stage that carries several pairs (a DPFM's
  secondary stage) is stretched across all of them, as the bar it is.
  Pairs to ``ground`` are drawn with their length L and end at a wall.
* Displaced states (a mode shape, the operating point) move every point of
  a body as the rigid body it is, p = X + u + (R(θ) - I)(X - P): rotations
  are shown to the same scale as translations, and each beam is drawn as
  the cubic through its moved ends with the ends' slopes.
* Without positions in the file the stages are laid out from the graph
  (:func:`networkx.kamada_kawai_layout`); the drawing is then a schematic
  (flexures along the lines joining the stages, not along d) and says so.

The figures are built with the object-oriented matplotlib API on the Agg
canvas, so importing this module never changes the global backend.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx
import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, FancyArrowPatch, Polygon, Rectangle
from matplotlib.path import Path as MplPath
from matplotlib.transforms import Bbox, offset_copy

from flexnet.errors import ModelError
from flexnet.model.graph import AXES, coordinate_name
from flexnet.model.shapes import GROUND, BeamShape, DrawingGeometry, GuidedPair, SpringShape, hermite_curve

__all__ = [
    "draw_mechanism",
    "drawing_notes",
    "has_positions",
    "layout_positions",
    "save_figure",
    "mode_shapes_figure",
    "LAYOUT_NOTE",
]

#: Text shown in figures (and printed by ``flexnet draw``) when the file gives no positions.
LAYOUT_NOTE = "no `position` in the file: schematic layout from the graph (not to scale)"

_MM = 1e3  # metres → millimetres on the axes
_LABEL_PT = 8.5  # stage label font size [pt]
#: Largest displacement of any point of a body in a displayed state, in reference beam lengths.
_DISPLAY_REACH = 0.35

# Colours and weights chosen to stay distinct in greyscale print.
_STAGE_FACE = "#dbe6f2"
_STAGE_EDGE = "#1f3b5a"
_BEAM = "#222222"
_SPRING = "#444444"
_GROUND = "#555555"
_INPUT = "#b2182b"
_OUTPUT = "#2166ac"
_MODE = "black"
_DEFORMED = "#d95f02"
_PLAIN = "#888888"

# Layers (matplotlib zorder): flexures lie above the bodies they cross or are
# clamped into (a cross-spring pivot's crossing, beams under a lever), below
# a rotating stage's reference mark, the symbols, arrows and labels.
_BODY_Z = 5  # bodies' faces; frames' outlines at 5.1, the reference mark (+) at 5.2
_FLEXURE_Z = 5.15  # beams and guided pairs at rest
_DEFORMED_Z = 7  # a displaced state's dashed overlay: bodies, beams and pairs


def undrawn_note(element) -> str:
    """The note for an element whose class does not support ``"drawing"``."""
    a, b = element.stages
    return (
        f"element `{element.name}` ({element.kind}) cannot draw itself: "
        f"shown as a plain line between {a} and {b}"
    )


@dataclass
class _Box:
    """A stage's body [mm]: the rectangle ``lo``..``hi`` minus its ``windows``."""

    name: str
    position: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    mass: float
    label: str | None = None
    fixed: tuple[str, ...] = ()
    rotates: bool = False
    sides: dict[str, list[float]] = field(default_factory=lambda: {"+x": [], "-x": [], "+y": [], "-y": []})
    nominal: np.ndarray = field(default_factory=lambda: np.zeros(2))
    #: Where real beams are clamped at rest, and the direction each leaves in.
    attachments: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    #: Extents (lo, hi) of the symbols drawn on the body (rollers, springs to ground).
    extras: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    windows: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)

    def __post_init__(self):
        self.nominal = self.hi - self.lo

    @property
    def center(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def size(self) -> np.ndarray:
        return self.hi - self.lo

    def bbox(self) -> Bbox:
        return Bbox([self.lo, self.hi])

    def cover(self, axis: int, low: float, high: float) -> None:
        """Stretch the box along ``axis`` so that it spans [low, high]."""
        self.lo[axis] = min(self.lo[axis], low)
        self.hi[axis] = max(self.hi[axis], high)

    def exit(self, point: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Where the ray from ``point`` (inside the box) along unit ``u`` leaves it."""
        steps = []
        for k in range(2):
            if u[k] > 1e-12:
                steps.append((self.hi[k] - point[k]) / u[k])
            elif u[k] < -1e-12:
                steps.append((self.lo[k] - point[k]) / u[k])
        return point + max(0.0, min(steps, default=0.0)) * u

    def mark(self, u: np.ndarray, point: np.ndarray) -> None:
        """Record that something attaches to the body at ``point`` [mm] on its face
        toward ``u`` (the nearest axis-aligned face for a slanted ``u``)."""
        k, sign = _dominant(u)
        side = ("+" if sign > 0 else "-") + "xy"[k]
        self.sides[side].append(float(point[1 - k]))

    def overlaps(self, bbox: Bbox) -> bool:
        """Does ``bbox`` [mm] overlap a solid part of the body (its windows left out)?"""
        cells, _ = self.outline()
        return any(Bbox([c.min(axis=0), c.max(axis=0)]).overlaps(bbox) for c in cells)

    def corners(self) -> np.ndarray:
        return np.array([self.lo, [self.hi[0], self.lo[1]], self.hi, [self.lo[0], self.hi[1]]])

    def solid(self, point: np.ndarray) -> bool:
        """True if ``point`` lies on the body (inside the box, outside every window)."""
        inside = bool(np.all(point >= self.lo - 1e-9) and np.all(point <= self.hi + 1e-9))
        return inside and not any(np.all(point > lo) and np.all(point < hi) for lo, hi in self.windows)

    def outline(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """Filled cells (4 corners each) and outline segments (2 points each) [mm]."""
        if not self.windows:
            c = self.corners()
            return [c], [np.array([c[i], c[(i + 1) % 4]]) for i in range(4)]
        cuts = [np.clip(np.array([lo, hi]), self.lo, self.hi) for lo, hi in self.windows]
        xs = np.unique(np.concatenate([[self.lo[0], self.hi[0]], *(c[:, 0] for c in cuts)]))
        ys = np.unique(np.concatenate([[self.lo[1], self.hi[1]], *(c[:, 1] for c in cuts)]))
        mid = lambda v: 0.5 * (v[1:] + v[:-1])  # noqa: E731
        filled = np.array([[self.solid(np.array([x, y])) for y in mid(ys)] for x in mid(xs)])
        cells, edges = [], []
        for i, j in zip(*np.nonzero(filled)):
            x0, x1, y0, y1 = xs[i], xs[i + 1], ys[j], ys[j + 1]
            cells.append(np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
            for di, dj, seg in (
                (-1, 0, [[x0, y0], [x0, y1]]),
                (1, 0, [[x1, y0], [x1, y1]]),
                (0, -1, [[x0, y0], [x1, y0]]),
                (0, 1, [[x0, y1], [x1, y1]]),
            ):
                ni, nj = i + di, j + dj
                if not (0 <= ni < filled.shape[0] and 0 <= nj < filled.shape[1] and filled[ni, nj]):
                    edges.append(np.array(seg, float))
        return cells, edges


def _side(u: np.ndarray) -> str | None:
    """``+x``/``-x``/``+y``/``-y`` for an axis-aligned unit vector, else None."""
    for name, vec in (("+x", (1, 0)), ("-x", (-1, 0)), ("+y", (0, 1)), ("-y", (0, -1))):
        if np.allclose(u, vec, atol=1e-9):
            return name
    return None


def _normal(u: np.ndarray) -> np.ndarray:
    return np.array([-u[1], u[0]])


def _dominant(u: np.ndarray) -> tuple[int, float]:
    """Axis (0: x, 1: y) along which ``u`` mostly points, and its sign."""
    k = int(np.argmax(np.abs(u)))
    return k, float(np.sign(u[k]))


def has_positions(mech) -> bool:
    """True if every stage of ``mech`` has a drawing ``position``."""
    return all(stage.position is not None for stage in mech.stages.values())


def _reference_length(mech) -> float:
    """A representative flexure length [m] (the elements' ``length_scale``) that
    sets the drawing's proportions."""
    lengths = [e.length_scale for e in mech.elements if e.length_scale]
    if lengths:
        return float(np.median(lengths))
    return 0.05


def layout_positions(mech) -> tuple[dict[str, np.ndarray], bool]:
    """Drawing positions [m] of every stage and of ``ground``.

    Returns
    -------
    positions, from_layout
        The file's positions when every stage has one (``from_layout`` False;
        ``ground`` is then absent), else a Kamada–Kawai layout of the graph
        scaled so that a typical element spans about 1.3 flexure lengths
        (``from_layout`` True; ``ground`` included).
    """
    if has_positions(mech):
        return {n: np.asarray(s.position, float) for n, s in mech.stages.items()}, False
    graph = nx.Graph(mech.graph)
    if graph.number_of_nodes() == 1:
        raw = {next(iter(graph.nodes)): np.zeros(2)}
    else:
        raw = _untangled_layout(graph)
    lengths = [np.linalg.norm(raw[a] - raw[b]) for a, b in graph.edges]
    typical = float(np.median(lengths)) if lengths else 1.0
    scale = 1.3 * _reference_length(mech) / (typical or 1.0)
    return {n: scale * np.asarray(p, float) for n, p in raw.items()}, True


def _crossings(graph: nx.Graph, pos: dict) -> int:
    """Number of pairs of straight edges that cross in layout ``pos``."""

    def orient(p, q, r):
        return np.sign((q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0]))

    edges = list(graph.edges)
    count = 0
    for i, (a, b) in enumerate(edges):
        for c, d in edges[i + 1 :]:
            if len({a, b, c, d}) < 4:
                continue
            p, q, r, s = pos[a], pos[b], pos[c], pos[d]
            if orient(p, q, r) * orient(p, q, s) < 0 and orient(r, s, p) * orient(r, s, q) < 0:
                count += 1
    return count


def _untangled_layout(graph: nx.Graph) -> dict:
    """Kamada–Kawai layout, started from a planar embedding when the graph is
    planar; the candidate with the fewest edge crossings wins (deterministic)."""
    candidates = [nx.kamada_kawai_layout(graph)]
    if nx.check_planarity(graph)[0]:
        planar = nx.planar_layout(graph)
        candidates += [nx.kamada_kawai_layout(graph, pos=planar), planar]
    return min(candidates, key=lambda pos: _crossings(graph, pos))


def _boxes(mech, positions: dict[str, np.ndarray], ref: float) -> dict[str, _Box]:
    """Nominal boxes [mm]: square, area proportional to mass, clipped."""
    heaviest = max((s.mass for s in mech.stages.values()), default=1.0) or 1.0
    boxes = {}
    for name, stage in mech.stages.items():
        side = ref * float(np.clip(0.45 * math.sqrt(max(stage.mass, 0.0) / heaviest), 0.12, 0.45))
        p = positions[name] * _MM
        boxes[name] = _Box(
            name, p, p - side / 2, p + side / 2, stage.mass, stage.label, tuple(stage.fixed), stage.rotates
        )
    if GROUND in positions:
        side = 0.3 * ref
        p = positions[GROUND] * _MM
        boxes[GROUND] = _Box(GROUND, p, p - side / 2, p + side / 2, math.inf)
    return boxes


def _fit_to_attachments(box: _Box, pad: float) -> None:
    """Make ``box`` reach every attachment point of real beams: the box holds
    its position and every attachment; a face that a beam leaves through
    (outward, from an attachment on that face) stops at it, every other face
    is padded; and the box keeps at least its nominal size (grown on its free
    faces).  A beam that leaves inward or slantwise from inside the body (the
    crossed beams of a pivot under a lever) neither cuts the box nor sets a face."""
    points = np.array([box.position, *(p for p, _ in box.attachments)])
    lo, hi = points.min(axis=0), points.max(axis=0)
    tolerance = 1e-9 * max(1.0, float(np.abs(points).max()))
    for k in range(2):
        leaving = [(p[k], s) for p, u in box.attachments for axis, s in [_dominant(u)] if axis == k]
        low = any(s < 0 and c <= lo[k] + tolerance for c, s in leaving)
        high = any(s > 0 and c >= hi[k] - tolerance for c, s in leaving)
        lo[k] = lo[k] if low else lo[k] - pad
        hi[k] = hi[k] if high else hi[k] + pad
        missing = box.nominal[k] - (hi[k] - lo[k])
        if missing > 0 and not (low and high):
            if not low and not high:
                lo[k], hi[k] = lo[k] - missing / 2, hi[k] + missing / 2
            elif low:
                hi[k] += missing
            else:
                lo[k] -= missing
    box.lo, box.hi = lo, hi


@dataclass
class _Pair:
    """A parallelogram's beams as drawn: two segments [mm] and the stages they join."""

    shape: GuidedPair
    beams: list[tuple[np.ndarray, np.ndarray]]
    ends: tuple[str, str]  # stage at each end of the segments (ground allowed)
    along: np.ndarray  # unit vector root → tip
    wall: tuple[np.ndarray, float] | None = None  # ground wall centre and half-width


class _Scene:
    """Collects what is drawn, so that limits and labels can be set last, and
    the paths that later arrows and labels must keep clear of."""

    def __init__(self, ax: Axes, ref: float):
        self.ax = ax
        self.ref = ref  # reference beam length [mm]
        self.points: list[np.ndarray] = []
        self.obstacles: list[tuple[str, MplPath]] = []

    def extend(self, *pts) -> None:
        self.points.extend(np.asarray(p, float) for p in pts)

    def block(self, pts, kind: str, closed: bool = False) -> None:
        """Keep later arrows and labels off the polyline (or polygon) ``pts`` [mm]
        (``kind``: what it is, e.g. ``beam``, ``spring``, ``wall``, ``label``)."""
        pts = np.asarray(pts, float)
        self.obstacles.append((kind, MplPath(np.vstack([pts, pts[:1]]) if closed else pts)))

    def blocked(self, bbox: Bbox, kinds: tuple[str, ...] | None = None) -> bool:
        """Does ``bbox`` [mm] meet an obstacle (of ``kinds``; default any)?"""
        return any(
            path.intersects_bbox(bbox, filled=False)
            for kind, path in self.obstacles
            if kinds is None or kind in kinds
        )

    def line(self, pts, block: str | None = "line", **kw) -> None:
        pts = np.asarray(pts, float)
        self.ax.plot(pts[:, 0], pts[:, 1], solid_capstyle="butt", **kw)
        self.extend(*pts)
        if block:
            self.block(pts, block)

    def arrow(self, tail, head, color, lw=2.0, style="-|>", ls="-", z=6) -> None:
        self.ax.add_patch(
            FancyArrowPatch(
                tail,
                head,
                arrowstyle=style,
                mutation_scale=14,
                color=color,
                lw=lw,
                linestyle=ls,
                shrinkA=0,
                shrinkB=0,
                zorder=z,
            )
        )
        self.extend(tail, head)
        self.block([tail, head], "arrow")

    def arc(self, center, radius, start, sweep, color, lw=2.0, ls="-", z=6) -> np.ndarray:
        """A curved arrow about ``center`` [mm] from angle ``start`` turning by
        ``sweep`` [rad] (counterclockwise positive); returns its tip."""
        angles = start + np.linspace(0.0, sweep, 30)
        pts = np.asarray(center) + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        self.ax.plot(pts[:-3, 0], pts[:-3, 1], color=color, lw=lw, ls=ls, zorder=z, solid_capstyle="butt")
        self.ax.add_patch(
            FancyArrowPatch(
                pts[-4],
                pts[-1],
                arrowstyle="-|>",
                mutation_scale=12,
                color=color,
                lw=lw,
                shrinkA=0,
                shrinkB=0,
                zorder=z,
            )
        )
        self.extend(*pts)
        self.block(pts, "arrow")
        return pts[-1]

    def wall(self, center, outward, half_width, depth=None) -> None:
        """Ground: a thick line across ``outward`` with hatching beyond it."""
        n = _normal(outward)
        depth = 0.09 * self.ref if depth is None else depth
        a, b = center - half_width * n, center + half_width * n
        far = [b + depth * outward, a + depth * outward]
        self.ax.add_patch(
            Polygon(
                [a, b, *far],
                closed=True,
                facecolor="none",
                edgecolor=_GROUND,
                hatch="////",
                linewidth=0,
                zorder=1,
            )
        )
        self.line([a, b], block=None, color=_GROUND, lw=2.2, zorder=2)
        self.extend(*far)
        self.block([a, b, *far], "wall", closed=True)

    def zigzag(self, start, end, width, **kw) -> None:
        """A spring from ``start`` to ``end`` [mm]."""
        start, end = np.asarray(start, float), np.asarray(end, float)
        span = end - start
        length = float(np.linalg.norm(span))
        if length == 0:
            return
        u = span / length
        n = _normal(u)
        lead = 0.15 * length
        coils = 6
        pts = [start, start + lead * u]
        for i in range(2 * coils):
            t = lead + (i + 0.5) * (length - 2 * lead) / (2 * coils)
            pts.append(start + t * u + (width if i % 2 == 0 else -width) * n)
        pts += [end - lead * u, end]
        self.line(pts, block="spring", color=_SPRING, lw=1.4, zorder=3)

    def spiral(self, center, radius, **kw) -> np.ndarray:
        """A torsional spring: a spiral of two turns about ``center`` [mm]; returns its outer end."""
        t = np.linspace(0.0, 4 * np.pi, 120)
        r = radius * (0.15 + 0.85 * t / t[-1])
        pts = np.asarray(center) + np.column_stack([r * np.cos(t), r * np.sin(t)])
        self.line(pts, block="spring", color=_SPRING, lw=1.3, zorder=6)
        return pts[-1]


def _free_offset(box: _Box, side: str | None) -> float:
    """Offset along the box edge that keeps an arrow clear of beams and springs."""
    if side is None:
        return 0.0
    k = 1 if side in ("+x", "-x") else 0
    half = 0.5 * box.size[k]
    centre = box.position[k]
    taken = box.sides[side]
    if not taken:
        return 0.0
    candidates = [centre + f * half for f in (0.0, 0.55, -0.55, 0.8, -0.8)]
    candidates = [c for c in candidates if box.lo[k] < c < box.hi[k]] or [centre]
    best = max(candidates, key=lambda c: min(abs(c - t) for t in taken))
    return best - centre


def _segment_boxes(tail: np.ndarray, head: np.ndarray, half_width: float, pieces: int = 8) -> list[Bbox]:
    """Boxes covering a segment widened by ``half_width`` [mm], one per piece
    (a slanted segment is not covered by one axis-aligned box)."""
    ends = np.linspace(0.0, 1.0, pieces + 1)[:, None] * (np.asarray(head) - tail) + tail
    return [
        Bbox([np.minimum(p, q) - half_width, np.maximum(p, q) + half_width])
        for p, q in zip(ends[:-1], ends[1:])
    ]


def _toward(A: _Box, B: _Box) -> np.ndarray:
    """Unit vector from ``A``'s position to ``B``'s."""
    span = B.position - A.position
    return span / (np.linalg.norm(span) or 1.0)


def _stretch(box: _Box, n: np.ndarray, line_point: np.ndarray, sp: float) -> None:
    """Stretch ``box`` across the beam pair through ``line_point`` (axis-aligned beams only)."""
    side = _side(np.abs(n))
    if side is None:
        return
    k = 0 if side == "+x" else 1
    c, margin = line_point[k], 0.3 * sp
    box.cover(k, c - sp / 2 - margin, c + sp / 2 + margin)


def _beam_lines(through: np.ndarray, n: np.ndarray, sp: float) -> list[np.ndarray]:
    """Points on the two beam lines, ``sp`` apart about the line through ``through``."""
    return [through - 0.5 * sp * n, through + 0.5 * sp * n]


def _placement(edge, face, u, kind, length, start):
    """(tail, head, label anchor, face, start) of a channel arrow on ``face`` at ``edge`` [mm]:
    an input pushes toward the face or pulls away from it, an output leaves it."""
    if kind == "input":
        tail, head = (edge - length * u, edge) if face @ u < 0 else (edge, edge + length * u)
        return tail, head, (tail if face @ u < 0 else head), face, start
    return edge, edge + length * u, edge + length * u, face, start


def _beside(box: _Box, gap: float) -> list[tuple[np.ndarray, str, str]]:
    """Places (position, ha, va) beside ``box``: the sides with the fewest
    attachments first, each at its middle, then toward its ends."""
    order = sorted(("+y", "-y", "+x", "-x"), key=lambda s: len(box.sides[s]))
    places = []
    for side in order:
        for f in (0.5, 0.15, 0.85):
            if side in ("+y", "-y"):
                x = box.lo[0] + f * box.size[0]
                y = box.hi[1] + gap if side == "+y" else box.lo[1] - gap
                places.append((np.array([x, y]), "center", "bottom" if side == "+y" else "top"))
            else:
                y = box.lo[1] + f * box.size[1]
                x = box.hi[0] + gap if side == "+x" else box.lo[0] - gap
                places.append((np.array([x, y]), "left" if side == "+x" else "right", "center"))
    return places


# ------------------------------------------------------------------ the drawing's parts
class _Sheet:
    """What every step of one drawing shares: the mechanism, its bodies [mm],
    the elements' primitives at rest, the guided pairs once placed and the
    scene drawn so far, and the questions the steps ask of them (is a place
    free? where does a point of a body move?)."""

    def __init__(self, mech, ax: Axes):
        self.mech = mech
        self.positions, self.schematic = layout_positions(mech)
        self.ref = _reference_length(mech) * _MM
        self.boxes = _boxes(mech, self.positions, self.ref)
        self.scene = _Scene(ax, self.ref)
        self.ax = ax
        self.pairs: list[_Pair] = []
        self.rest = DrawingGeometry({n: p for n, p in self.positions.items() if n != GROUND})
        self.shapes, self.plain = self.describe(self.rest)
        self.notes = [undrawn_note(e) for e in self.plain]

    def describe(self, geometry: DrawingGeometry) -> tuple[list, list]:
        """The primitives of every element that draws itself, and the elements that cannot."""
        shapes, plain = [], []
        for e in self.mech.elements:
            if "drawing" in e.supports:
                shapes.extend(e.drawing(geometry))
            else:
                plain.append(e)
        return shapes, plain

    def of_kind(self, kind: type, shapes: list | None = None) -> list:
        """The primitives of class ``kind`` (among ``shapes``; default those at rest)."""
        return [s for s in (self.shapes if shapes is None else shapes) if isinstance(s, kind)]

    def encloses(self, outer: str, inner: str) -> bool:
        """True when stage ``outer``'s body surrounds the centre of ``inner``'s (a frame)."""
        if GROUND in (outer, inner) or outer == inner:
            return False
        box, p = self.boxes[outer], self.boxes[inner].center
        return bool(np.all(p > box.lo) and np.all(p < box.hi))

    def blocked(
        self, bbox: Bbox, stage: str | None = None, own: bool = True, kinds: tuple[str, ...] | None = None
    ) -> bool:
        """Would ``bbox`` [mm] overlap a body (``stage``'s own only if ``own``; a
        frame around ``stage`` only where it is solid, once its windows are cut),
        or something drawn so far (of ``kinds``, default any)?"""
        for name, box in self.boxes.items():
            if name == stage:
                if own and box.bbox().overlaps(bbox):
                    return True
                continue
            if stage is not None and self.encloses(name, stage) and not box.windows:
                continue
            if box.overlaps(bbox):
                return True
        return self.scene.blocked(bbox, kinds)

    def moved_points(self, stage: str, pts: np.ndarray, moved: DrawingGeometry) -> np.ndarray:
        """Points [mm] fixed to ``stage``'s body, where ``moved`` puts them."""
        if stage == GROUND or stage not in self.boxes:
            return pts
        metres = np.asarray(pts, float) / _MM
        return moved.moved(stage, metres, metres - self.boxes[stage].position / _MM) * _MM

    def arc_radius(self, box: _Box, low: float, high: float) -> float:
        """Radius [mm] of an arc about a stage's reference point: 0.3 of the body's
        smaller side within [low, high] reference lengths, kept off its windows."""
        radius = float(np.clip(0.3 * box.size.min(), low * self.ref, high * self.ref))
        for lo, hi in box.windows:
            gap = float(np.linalg.norm(np.maximum(0.0, np.maximum(lo - box.position, box.position - hi))))
            radius = min(radius, max(gap - 0.02 * self.ref, 0.04 * self.ref))
        return radius

    def pt_per_mm(self) -> float:
        """Printed points per millimetre of drawing, for the current figure size."""
        pts = np.array(self.scene.points) if self.scene.points else np.zeros((1, 2))
        extent = pts.max(axis=0) - pts.min(axis=0) + 0.16 * self.ref
        fig = self.ax.figure
        bbox = self.ax.get_position()
        width_pt = bbox.width * fig.get_figwidth() * 72
        height_pt = bbox.height * fig.get_figheight() * 72
        return min(width_pt / extent[0], height_pt / extent[1])


class _Planner:
    """Where the flexures go, before anything is drawn: bodies reach the points
    where real beams are clamped to them, guided pairs are placed one beam
    spacing apart, and light stages are stretched across the pairs they carry."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def fit_beams(self) -> None:
        """Bodies reach the points where real beams are clamped to them."""
        sheet = self.sheet
        if sheet.schematic:
            return
        for beam in sheet.of_kind(BeamShape):
            self._attach(beam)
        for box in sheet.boxes.values():
            if box.attachments:
                _fit_to_attachments(box, 0.05 * sheet.ref)
                for point, out in box.attachments:
                    box.mark(out, point)
            sheet.scene.extend(box.lo, box.hi)

    def _attach(self, beam: BeamShape) -> None:
        """Record where ``beam`` is clamped to its stages at rest [mm], and the direction it leaves in."""
        u = beam.rest_direction
        for stage, point, out in (
            (beam.stages[0], beam.rest_start, u),
            (beam.stages[1], beam.rest_end, -u),
        ):
            if stage != GROUND:
                self.sheet.boxes[stage].attachments.append((np.asarray(point) * _MM, out))

    def plan_parallelograms(self) -> None:
        """Place every guided pair and stretch light stages across their beams."""
        plans = [self._plan(g) for g in self.sheet.of_kind(GuidedPair)]
        # First stretch (a DPFM's secondary stage spans both of its beam pairs), then place.
        for plan in plans:
            self._stretch_for(plan)
        for plan in plans:
            getattr(self, f"_place_{plan[0]}")(*plan[1:])

    def _plan(self, g: GuidedPair) -> tuple:
        """How a pair is placed: ``("schematic", g)``, ``("ground", g, stage,
        outward)`` or ``("pair", g, heavier stage)``."""
        a, b = g.stages
        if self.sheet.schematic:
            return ("schematic", g)
        if GROUND in (a, b):
            stage = b if a == GROUND else a
            out = g.direction if b == GROUND else -g.direction
            return ("ground", g, stage, out)
        stages = self.sheet.mech.stages
        heavy = a if stages[a].mass >= stages[b].mass else b
        return ("pair", g, heavy)

    def _stretch_for(self, plan: tuple) -> None:
        """Stretch the light stage of a pair (or the stage of a pair to ground) across its beams."""
        boxes = self.sheet.boxes
        if plan[0] == "pair":
            g, heavy = plan[1], plan[2]
            n = _normal(g.direction)
            light = g.stages[1] if heavy == g.stages[0] else g.stages[0]
            _stretch(boxes[light], n, boxes[heavy].position, self._spacing(heavy, n))
        elif plan[0] == "ground":
            g, stage, out = plan[1:]
            n = _normal(out)
            _stretch(boxes[stage], n, boxes[stage].position, self._ground_spacing(stage, n))

    def _spacing(self, stage: str, n: np.ndarray) -> float:
        """Beam spacing [mm] of a pair on ``stage``'s line: half its nominal extent across the beams."""
        size = self.sheet.boxes[stage].nominal
        return min(0.5 * (abs(n[0]) * size[0] + abs(n[1]) * size[1]), 0.25 * self.sheet.ref)

    def _ground_spacing(self, stage: str, n: np.ndarray) -> float:
        """A stage's beams to ground are spaced like those of its heaviest neighbour."""
        mech = self.sheet.mech
        neighbours = [s for s in mech.graph.neighbors(stage) if s != GROUND] or [stage]
        heaviest = max(neighbours, key=lambda s: mech.stages[s].mass)
        return max(self._spacing(heaviest, n), self._spacing(stage, n))

    def _place_pair(self, g: GuidedPair, heavy: str) -> None:
        """A pair between two stages, along d on the heavier stage's line."""
        sheet = self.sheet
        d, n = g.direction, _normal(g.direction)
        A, B = sheet.boxes[g.stages[0]], sheet.boxes[g.stages[1]]
        sp = self._spacing(heavy, n)
        beams = []
        for point in _beam_lines(sheet.boxes[heavy].position, n, sp):
            qa = A.position + ((point - A.position) @ n) * n
            qb = B.position + ((point - B.position) @ n) * n
            root, tip = A.exit(qa, d), B.exit(qb, -d)
            if (tip - root) @ d < 0.05 * sheet.ref:  # B is not ahead of A along d: draw length L
                tip = root + g.length * _MM * d
            beams.append((root, tip))
            A.mark(d, root)
            B.mark(-d, tip)
        sheet.pairs.append(_Pair(g, beams, g.stages, d))

    def _place_ground(self, g: GuidedPair, stage: str, out: np.ndarray) -> None:
        """A pair from ``stage`` to ground: length L along ``out``, ending at a wall."""
        box = self.sheet.boxes[stage]
        n = _normal(out)
        sp = self._ground_spacing(stage, n)
        beams = []
        for point in _beam_lines(box.position, n, sp):
            root = box.exit(point, out)
            beams.append((root, root + g.length * _MM * out))
            box.mark(out, root)
        wall_centre = 0.5 * (beams[0][1] + beams[1][1])
        self.sheet.pairs.append(_Pair(g, beams, (stage, GROUND), out, (wall_centre, 0.8 * sp)))

    def _place_schematic(self, g: GuidedPair) -> None:
        """A pair of a schematic: along the line joining its stages, beside any earlier pair between them."""
        sheet = self.sheet
        A, B = sheet.boxes[g.stages[0]], sheet.boxes[g.stages[1]]
        u = _toward(A, B)
        n = _normal(u)
        sp = min(0.12 * sheet.ref, 0.6 * min(A.nominal.min(), B.nominal.min()))
        same = sum(1 for p in sheet.pairs if set(p.ends) == set(g.stages))
        shift = same * 2.2 * sp * n
        beams = []
        for t in (-sp / 2, sp / 2):
            offset = t * n + shift
            root, tip = A.exit(A.position + offset, u), B.exit(B.position + offset, -u)
            beams.append((root, tip))
            A.mark(u, root)
            B.mark(-u, tip)
        sheet.pairs.append(_Pair(g, beams, g.stages, u))


class _Flexures:
    """Guided pairs, real beams (with their clamps to ground) and the plain lines
    of elements that cannot draw themselves: solid at rest, dashed between the
    moved ends of the bodies in a displaced state."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def draw_pairs(self, moved: DrawingGeometry | None = None) -> None:
        """The placed guided pairs: at rest with their walls, or deformed to ``moved``."""
        scene = self.sheet.scene
        for pair in self.sheet.pairs:
            for root, tip in pair.beams:
                if moved is None:
                    scene.line([root, tip], block="beam", color=_BEAM, lw=1.6, zorder=_FLEXURE_Z)
                else:
                    self._deformed_beam(pair, root, tip, moved)
            if pair.wall is not None and moved is None:
                scene.wall(pair.wall[0], pair.along, pair.wall[1])

    def _deformed_beam(self, pair: _Pair, root, tip, moved: DrawingGeometry) -> None:
        """A guided beam between its moved ends (points of the stages' bodies)."""
        a, b = pair.ends
        ends = [self.sheet.moved_points(stage, np.array([p]), moved)[0] for stage, p in ((a, root), (b, tip))]
        turns = (float(moved.pose(a)[2]), float(moved.pose(b)[2]))
        pts = hermite_curve(ends[0], ends[1], pair.along, turns)
        self.sheet.scene.line(pts, block=None, color=_DEFORMED, lw=1.3, ls="--", zorder=_DEFORMED_Z)

    def draw_beams(self, shapes: list | None = None, deformed: bool = False) -> None:
        """Real beams: centrelines as thick as the beams (at least 1.2 pt)."""
        sheet = self.sheet
        pt_per_mm = sheet.pt_per_mm()
        for beam in sheet.of_kind(BeamShape, shapes):
            pts = self._centreline(beam)
            if deformed:
                sheet.scene.line(pts, block=None, color=_DEFORMED, ls="--", lw=1.3, zorder=_DEFORMED_Z)
            else:
                lw = float(np.clip(beam.thickness * _MM * pt_per_mm, 1.2, 4.0))
                sheet.scene.line(pts, block="beam", color=_BEAM, lw=lw, zorder=_FLEXURE_Z)
        if not deformed and not sheet.schematic:
            self._beam_clamps()

    def _centreline(self, beam: BeamShape) -> np.ndarray:
        """The beam's centreline [mm]; in a schematic, the line between the bodies of its stages."""
        if self.sheet.schematic:
            A, B = self.sheet.boxes[beam.stages[0]], self.sheet.boxes[beam.stages[1]]
            u = _toward(A, B)
            return np.array([A.exit(A.position, u), B.exit(B.position, -u)])
        return beam.centreline() * _MM

    def _beam_clamps(self) -> None:
        """A wall at every beam end clamped to ground (ends on one line share a wall)."""
        for key, points in self._ground_ends().items():
            out = np.array(key[:2])
            n = _normal(out)
            along = [p @ n for p in points]
            centre = points[0] + (0.5 * (max(along) + min(along)) - along[0]) * n
            self.sheet.scene.wall(centre, out, 0.5 * (max(along) - min(along)) + 0.06 * self.sheet.ref)

    def _ground_ends(self) -> dict[tuple, list[np.ndarray]]:
        """Beam ends clamped to ground [mm], grouped by the line (outward direction and offset) they lie on."""
        groups: dict[tuple, list[np.ndarray]] = {}
        for beam in self.sheet.of_kind(BeamShape):
            u = beam.rest_direction
            for stage, point, out in (
                (beam.stages[0], beam.rest_start, -u),
                (beam.stages[1], beam.rest_end, u),
            ):
                if stage == GROUND:
                    p = np.asarray(point) * _MM
                    key = (*np.round(out, 6), round(float(p @ out), 3))
                    groups.setdefault(key, []).append(p)
        return groups

    def draw_plain(self) -> None:
        """Elements that cannot draw themselves: a dotted line between their stages."""
        sheet = self.sheet
        for e in sheet.plain:
            a, b = e.stages
            ends = []
            for stage, other in ((a, b), (b, a)):
                if stage in sheet.boxes:
                    ends.append(sheet.boxes[stage].position)
                else:  # ground without a position: below the other stage
                    ends.append(sheet.boxes[other].position - np.array([0.0, 0.4 * sheet.ref]))
            sheet.scene.line(ends, block="beam", color=_PLAIN, lw=1.4, ls=":", zorder=2)
            if GROUND in e.stages and GROUND not in sheet.boxes:
                sheet.scene.wall(ends[1] if b == GROUND else ends[0], np.array([0.0, -1.0]), 0.08 * sheet.ref)


class _Springs:
    """Springs: zigzags along their axis, torsional ones as spirals; a spring to
    ground leaves its stage on the clearer side and ends at a wall."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def draw_springs(self) -> None:
        """Every spring primitive, between its stages or from its stage to ground."""
        for spring in self.sheet.of_kind(SpringShape):
            a, b = spring.stages
            if self.sheet.schematic or GROUND not in (a, b):
                self._between(spring)
            elif spring.axis is None:
                self._torsion_to_ground(a if b == GROUND else b)
            else:
                self._to_ground(spring, a if b == GROUND else b)

    def _between(self, spring: SpringShape) -> None:
        """A spring between two bodies, on the line joining their positions."""
        sheet = self.sheet
        A, B = (sheet.boxes[s] for s in spring.stages)
        u = _toward(A, B)
        start, end = A.exit(A.position, u), B.exit(B.position, -u)
        if spring.axis is None:
            middle = 0.5 * (start + end)
            sheet.scene.line([start, middle], block="spring", color=_SPRING, lw=1.4, zorder=3)
            sheet.scene.spiral(middle, 0.05 * sheet.ref)
            sheet.scene.line([middle, end], block="spring", color=_SPRING, lw=1.4, zorder=3)
        else:
            sheet.scene.zigzag(start, end, 0.06 * sheet.ref)

    def _torsion_to_ground(self, stage: str) -> None:
        """A spiral about the stage's reference point, its outer end on a small wall."""
        ref = self.sheet.ref
        outer = self.sheet.scene.spiral(self.sheet.boxes[stage].position, 0.07 * ref)
        self.sheet.scene.wall(outer, np.array([0.0, -1.0]), 0.05 * ref, depth=0.05 * ref)

    def _to_ground(self, spring: SpringShape, stage: str) -> None:
        """A zigzag from the stage's face along the chosen direction of its axis to a wall."""
        sheet = self.sheet
        box = sheet.boxes[stage]
        width, length = 0.06 * sheet.ref, 0.3 * sheet.ref
        u = self._ground_direction(spring, stage, width, length)
        start = box.exit(box.position, u)
        end = start + length * u
        sheet.scene.zigzag(start, end, width)
        sheet.scene.wall(end, u, 1.6 * width)
        box.mark(u, start)
        far = end + 0.09 * sheet.ref * u
        n = _normal(u)
        ext = np.array([start, far, start + 1.6 * width * n, far - 1.6 * width * n])
        box.extras.append((ext.min(axis=0), ext.max(axis=0)))

    def _ground_direction(self, spring: SpringShape, stage: str, width: float, length: float) -> np.ndarray:
        """Which way along its axis a spring to ground leaves ``stage``: clear of
        beams first, then on the face with fewer attachments, then away from the
        other stages."""
        sheet = self.sheet
        box = sheet.boxes[stage]
        centroid = np.mean([b.position for n, b in sheet.boxes.items() if n != GROUND], axis=0)
        axis = np.asarray(spring.axis, float)
        choices = []
        for sign in (1.0, -1.0):
            u = sign * axis
            side = _side(u)
            busy = len(box.sides[side]) if side else 0
            away = float(u @ (box.position - centroid))
            start = box.exit(box.position, u)
            path = _segment_boxes(start, start + (length + 0.09 * sheet.ref) * u, width)
            clash = any(sheet.blocked(piece, stage, own=False, kinds=("beam",)) for piece in path)
            choices.append((clash, busy, -away, sign))
        *_, sign = min(choices)
        return sign * axis


class _Bearings:
    """Fixed coordinates: rollers on hatched ground for a stage fixed along one
    axis, a cross-hatched body for one fixed in x and y."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def draw_bearings(self) -> None:
        """The bearing of every stage with fixed translations."""
        for box in self.sheet.boxes.values():
            if box.name == GROUND or not box.fixed:
                continue
            if set(box.fixed) >= {"x", "y"}:
                box_patch = Polygon(
                    box.corners(),
                    closed=True,
                    facecolor="none",
                    edgecolor=_GROUND,
                    hatch="xx",
                    lw=0,
                    zorder=5.5,
                )
                self.sheet.ax.add_patch(box_patch)
                continue
            if "x" not in box.fixed and "y" not in box.fixed:
                continue
            self._rollers(box, 1 if "y" in box.fixed else 0)

    def _rollers(self, box: _Box, axis: int) -> None:
        """Rollers on the side (across the fixed axis) that carries fewer beams,
        as large as the free space there allows."""
        sheet = self.sheet
        sides = ("-y", "+y") if axis == 1 else ("-x", "+x")
        side = min(sides, key=lambda s: (len(box.sides[s]), sides.index(s)))
        out = np.array({"-y": (0, -1), "+y": (0, 1), "-x": (-1, 0), "+x": (1, 0)}[side], float)
        edge = box.hi[axis] if out[axis] > 0 else box.lo[axis]
        k = 1 - axis
        span = box.hi[k] - box.lo[k]
        r, region = self._roller_radius(box, axis, out, edge)
        for f in (0.2, 0.5, 0.8):
            c = np.zeros(2)
            c[k] = box.lo[k] + f * span
            c[axis] = edge + r * out[axis]
            sheet.ax.add_patch(Circle(c, r, facecolor="white", edgecolor=_GROUND, lw=1.2, zorder=3))
            sheet.scene.extend(c + r * out)
        centre = np.zeros(2)
        centre[k] = box.lo[k] + 0.5 * span
        centre[axis] = edge + 2 * r * out[axis]
        sheet.scene.wall(centre, out, 0.6 * span, depth=2 * r)
        box.sides[side].append(float(box.position[k]))
        box.extras.append((region.min, region.max))

    def _roller_radius(self, box: _Box, axis: int, out: np.ndarray, edge: float) -> tuple[float, Bbox]:
        """The largest roller radius [mm] whose rollers and ground (the region
        returned) keep clear of other stages' beam attachments, else the smallest."""
        ref = self.sheet.ref
        k = 1 - axis
        for r in (0.045 * ref, 0.035 * ref, 0.025 * ref):
            reach = np.zeros(2)
            reach[axis] = edge + 4 * r * out[axis]
            reach[k] = box.hi[k]
            corner = np.zeros(2)
            corner[axis], corner[k] = edge, box.lo[k]
            region = Bbox([np.minimum(corner, reach), np.maximum(corner, reach)])
            if not self._crowds_attachments(region, box.name, 0.04 * ref):
                break
        return r, region

    def _crowds_attachments(self, region: Bbox, stage: str, margin: float) -> bool:
        """Does ``region`` come within ``margin`` of another stage's beam attachments?"""
        grown = Bbox([region.min - margin, region.max + margin])
        return any(
            grown.contains(*p)
            for name, box in self.sheet.boxes.items()
            if name != stage
            for p, _ in box.attachments
        )


class _Bodies:
    """The stages' bodies: boxes, frames with windows around the stages they
    enclose, ground boxes of a schematic, and the mark of a rotating stage."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def cut_windows(self) -> None:
        """A body that encloses other stages becomes a frame with a window around
        each of them (their bodies and symbols, with a clearance)."""
        sheet = self.sheet
        clearance = 0.025 * sheet.ref
        for name, box in sheet.boxes.items():
            for other, inner in sheet.boxes.items():
                if sheet.encloses(name, other):
                    parts = [(inner.lo, inner.hi), *inner.extras]
                    lo = np.min([p[0] for p in parts], axis=0) - clearance
                    hi = np.max([p[1] for p in parts], axis=0) + clearance
                    box.windows.append((lo, hi))

    def draw_boxes(self) -> None:
        """Every body, with its reference point marked (+) if the stage rotates."""
        for box in self.sheet.boxes.values():
            if box.name == GROUND:
                self._ground(box)
            elif not box.windows:
                self._solid(box)
            else:
                self._frame(box)
            if box.rotates:
                self._reference_mark(box)
            self.sheet.scene.extend(box.lo, box.hi)

    def _ground(self, box: _Box) -> None:
        """Ground of a schematic: a hatched box."""
        self.sheet.ax.add_patch(
            Rectangle(
                box.lo,
                *box.size,
                facecolor="white",
                edgecolor=_GROUND,
                hatch="////",
                lw=1.5,
                zorder=_BODY_Z,
            )
        )

    def _solid(self, box: _Box) -> None:
        """A body without windows: one filled box."""
        self.sheet.ax.add_patch(
            Rectangle(box.lo, *box.size, facecolor=_STAGE_FACE, edgecolor=_STAGE_EDGE, lw=1.6, zorder=_BODY_Z)
        )

    def _frame(self, box: _Box) -> None:
        """A body with windows: its solid cells filled, its outline drawn."""
        ax = self.sheet.ax
        cells, edges = box.outline()
        for cell in cells:
            ax.add_patch(Polygon(cell, closed=True, facecolor=_STAGE_FACE, lw=0, zorder=_BODY_Z))
        for edge in edges:
            ax.plot(*edge.T, color=_STAGE_EDGE, lw=1.6, zorder=5.1, solid_capstyle="projecting")

    def _reference_mark(self, box: _Box) -> None:
        """A + at the reference point of a stage that rotates."""
        s = 0.04 * self.sheet.ref
        for d in (np.array([s, 0.0]), np.array([0.0, s])):
            self.sheet.ax.plot(
                *np.array([box.position - d, box.position + d]).T,
                color=_STAGE_EDGE,
                lw=1.0,
                zorder=5.2,
            )


class _DisplacedState:
    """A displaced state (a mode shape, the operating point): the bodies and
    flexures moved, dashed, and each stage's motion as a labelled arrow and arc."""

    def __init__(self, sheet: _Sheet, flexures: _Flexures):
        self.sheet = sheet
        self.flexures = flexures

    def draw_displaced(self, moved: DrawingGeometry) -> None:
        """The displaced state as a dashed overlay: bodies moved as rigid bodies,
        guided pairs and real beams between their moved ends."""
        for box in self.sheet.boxes.values():
            if box.name == GROUND or not np.any(moved.pose(box.name)):
                continue
            self._moved_body(box, moved)
        self.flexures.draw_pairs(moved)
        shapes, _ = self.sheet.describe(moved)
        self.flexures.draw_beams(shapes, deformed=True)

    def _moved_body(self, box: _Box, moved: DrawingGeometry) -> None:
        """The outline of ``box`` where ``moved`` puts it (a polygon, or a frame's edges)."""
        sheet = self.sheet
        if not box.windows:
            corners = sheet.moved_points(box.name, box.corners(), moved)
            sheet.ax.add_patch(
                Polygon(
                    corners,
                    closed=True,
                    facecolor="none",
                    edgecolor=_DEFORMED,
                    lw=1.3,
                    ls="--",
                    zorder=_DEFORMED_Z,
                )
            )
            sheet.scene.extend(*corners)
            return
        _, edges = box.outline()
        for edge in edges:
            pts = sheet.moved_points(box.name, edge, moved)
            sheet.scene.line(pts, block=None, color=_DEFORMED, lw=1.3, ls="--", zorder=_DEFORMED_Z)

    def draw_motion(self, moved: DrawingGeometry, labels: dict[str, tuple[str, str]]) -> None:
        """Arrows from each stage's position along its displayed translation (at
        least a short one, so that a small motion keeps its direction) and an
        arc for its rotation, labelled with ``labels[stage]`` = (translation, rotation)."""
        for name, (move_text, turn_text) in labels.items():
            box = self.sheet.boxes[name]
            x, y, theta = moved.pose(name)
            if move_text:
                self._translation(box, np.array([x, y]) * _MM, move_text)
            if turn_text:
                self._rotation(box, theta, turn_text)

    def _translation(self, box: _Box, u: np.ndarray, text: str) -> None:
        """An arrow from the stage's position along its displayed translation ``u`` [mm]."""
        sheet = self.sheet
        shortest = 0.15 * sheet.ref
        size = float(np.linalg.norm(u))
        vec = u if size >= shortest else u * (shortest / size)
        p = box.position
        box.mark(vec, p)
        sheet.scene.arrow(p, p + vec, _MODE, lw=2.4 if size >= shortest else 1.6, z=9)
        unit = vec / np.linalg.norm(vec)
        self._tag(p + vec + 0.05 * sheet.ref * unit, unit, text)

    def _rotation(self, box: _Box, theta: float, text: str) -> None:
        """An arc of 110° about the stage's reference point, turning with ``theta``."""
        sheet = self.sheet
        radius = sheet.arc_radius(box, 0.06, 0.12)
        sweep = math.copysign(math.radians(110), theta)
        start = math.radians(200) if theta > 0 else math.radians(-20)
        tip = sheet.scene.arc(box.position, radius, start, sweep, _MODE, lw=1.6, z=9)
        out = (tip - box.position) / radius
        self._tag(tip + 0.05 * sheet.ref * out, out, text)

    def _tag(self, at: np.ndarray, unit: np.ndarray, text: str) -> None:
        """A motion's label at ``at`` [mm], aligned away from the arrow's ``unit`` direction."""
        sheet = self.sheet
        ha = "left" if unit[0] > 0.3 else "right" if unit[0] < -0.3 else "center"
        va = "bottom" if unit[1] > 0.3 else "top" if unit[1] < -0.3 else "center"
        sheet.ax.text(
            *at,
            text,
            fontsize=8.5,
            ha=ha,
            va=va,
            zorder=10,
            bbox={"boxstyle": "round,pad=0.1", "facecolor": "white", "edgecolor": "none", "alpha": 0.8},
        )
        sheet.scene.extend(at + 0.15 * sheet.ref * unit)
        pt = sheet.pt_per_mm()
        sheet.scene.block(
            _label_corners(at, ha, va, (len(text) * 5.1 + 2) / pt, 11 / pt), "label", closed=True
        )


class _Channels:
    """The declared inputs and outputs: arrows for forces and displacements,
    arcs for moments and rotations, each with its name, placed clear of
    bodies, beams and earlier symbols."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet
        self._arcs: dict[str, int] = {}  # arcs drawn so far about each stage

    def draw_channels(self) -> None:
        """Inputs as solid arrows (pushing on the face behind them, or pulling on
        the face ahead when that one is clearer), outputs as dashed arrows
        leaving the face they point to; moments and rotations as arcs.  An
        arrow that would cross a body or a beam moves along the face, then to
        the faces beside."""
        data = self.sheet.mech.data
        for kind, channels in (("input", data.inputs), ("output", data.outputs)):
            for name, ch in channels.items():
                box = self.sheet.boxes[ch.stage]
                direction = np.asarray(ch.direction, float)
                if np.linalg.norm(direction[:2]) > 1e-12:
                    self._arrow(name, kind, box, direction[:2] / np.linalg.norm(direction[:2]))
                if abs(direction[2]) > 1e-12:
                    self._arc(name, kind, box, direction[2])

    def _arc(self, name: str, kind: str, box: _Box, sense: float) -> None:
        """A moment or a rotation: an arc of 240° about the stage's reference point,
        on the body, turned so that its label is clear."""
        sheet = self.sheet
        color = _INPUT if kind == "input" else _OUTPUT
        earlier = self._arcs.get(box.name, 0)
        self._arcs[box.name] = earlier + 1
        radius = sheet.arc_radius(box, 0.07, 0.14) * (1 + 0.5 * earlier)
        sweep = math.copysign(math.radians(240), sense)
        tips = (
            (210, 30, 270, 90, 300, 120, 240, 60)
            if kind == "input"
            else (30, 210, 90, 270, 120, 300, 60, 240)
        )
        starts = [math.radians(t) - sweep for t in tips]
        start = self._arc_start(name, box, radius, sweep, starts)
        tip = sheet.scene.arc(
            box.position, radius, start, sweep, color, lw=2.0, ls="-" if kind == "input" else "--"
        )
        out = (tip - box.position) / radius
        self._label(name, tip + 0.02 * sheet.ref * out, out, color)

    def _arc_start(self, name: str, box: _Box, radius: float, sweep: float, starts: list[float]) -> float:
        """The first of ``starts`` [rad] whose arc puts its label in a clear place (else the first)."""
        sheet = self.sheet

        def label_box(start):
            out = np.array([math.cos(start + sweep), math.sin(start + sweep)])
            corners = self._label_place(name, box.position + (radius + 0.02 * sheet.ref) * out, out)[3]
            return Bbox([corners.min(axis=0), corners.max(axis=0)])

        return next((a for a in starts if not sheet.blocked(label_box(a), box.name, own=False)), starts[0])

    def _arrow(self, name: str, kind: str, box: _Box, u: np.ndarray) -> None:
        """A force or a displacement along unit ``u``: the first clear placement, else the first."""
        sheet = self.sheet
        length = 0.32 * sheet.ref
        color = _INPUT if kind == "input" else _OUTPUT
        candidates = self._candidates(box, u, kind, length)
        chosen = next(
            (
                c
                for c in candidates
                if not any(
                    sheet.blocked(piece, box.name, own=False)
                    for piece in _segment_boxes(c[0], c[1], 0.05 * sheet.ref)
                )
            ),
            candidates[0],
        )
        tail, head, anchor, face, start = chosen
        if kind == "input":
            sheet.scene.arrow(tail, head, color, lw=2.4)
        else:
            sheet.scene.arrow(tail, head, color, lw=2.0, ls=(0, (3, 1.5)))
        self._label(name, anchor, face, color)
        box.mark(face, start)

    def _candidates(self, box: _Box, u: np.ndarray, kind: str, length: float) -> list:
        """(tail, head, label anchor, face, start) of each placement, best first:
        on the faces along ``u`` (the clearer first, offsets along the face), then
        on the body, then beside the faces across ``u``."""
        return [
            *self._on_faces(box, u, kind, length),
            *self._on_body(box, u),
            *self._beside_body(box, u, length),
        ]

    def _on_faces(self, box: _Box, u: np.ndarray, kind: str, length: float) -> list:
        """Placements on the faces along ``u``, the clearer face first, offsets along each face."""
        faces = [-u, u] if kind == "input" else [u]
        push = faces[0]
        # Pull (draw ahead of the stage) only when that face is clearly clearer.
        faces.sort(key=lambda f: self._crowding(box, f) + (0.0 if f is push else 0.25))
        out = []
        for face in faces:
            side = _side(face)
            k = 1 if side in ("+x", "-x") else 0
            offsets = [_free_offset(box, side)] if side else [0.0]
            if side:
                offsets += [f * 0.5 * box.size[k] for f in (0.0, 0.55, -0.55, 0.8, -0.8)]
            for offset in offsets:
                start = box.position.copy()
                if side is not None:  # from the position, or nearer the middle when it is on an edge
                    start[k] = np.clip(
                        start[k], box.lo[k] + 0.25 * box.size[k], box.hi[k] - 0.25 * box.size[k]
                    )
                    start[k] += offset
                edge = box.exit(start, face)
                if not box.solid(edge - 0.01 * self.sheet.ref * face):
                    continue
                out.append(_placement(edge, face, u, kind, length, start))
        return out

    @staticmethod
    def _on_body(box: _Box, u: np.ndarray) -> list:
        """Placements on the body itself, through its centre and beside it across ``u``."""
        n = _normal(u)
        extent, height = abs(box.size @ u), abs(box.size @ n)
        out = []
        for shift in (0.0, -0.3, 0.3):
            centre = box.center + shift * height * n
            tail, head = centre - 0.35 * extent * u, centre + 0.35 * extent * u
            if box.solid(tail) and box.solid(head):
                out.append((tail, head, 0.5 * (tail + head), n, centre))
        return out

    def _beside_body(self, box: _Box, u: np.ndarray, length: float) -> list:
        """Placements beside the faces across ``u``."""
        n = _normal(u)
        out = []
        for across in (n, -n):
            edge = box.exit(box.position, across) + 0.05 * self.sheet.ref * across
            tail = edge - 0.5 * length * u
            out.append((tail, tail + length * u, tail + length * u, u, box.position))
        return out

    @staticmethod
    def _crowding(box: _Box, face: np.ndarray) -> float:
        """How hard it is to fit an arrow on ``face``: 0 when free, more with less clearance."""
        side = _side(face)
        if side is None or not box.sides[side]:
            return 0.0
        k = 1 if side in ("+x", "-x") else 0
        offset = _free_offset(box, side)
        clearance = min(abs(box.position[k] + offset - t) for t in box.sides[side])
        return 1.0 + 1.0 / (1.0 + clearance)

    def _label(self, text, anchor, face, color) -> None:
        """A channel's name beyond ``anchor`` [mm] on the side of ``face``."""
        pos, ha, va, corners = self._label_place(text, anchor, face)
        self.sheet.ax.text(*pos, text, color=color, fontsize=10, fontweight="bold", ha=ha, va=va, zorder=8)
        self.sheet.scene.extend(pos + 0.2 * self.sheet.ref * face)
        self.sheet.scene.block(corners, "label", closed=True)

    def _label_place(self, text: str, anchor: np.ndarray, face: np.ndarray):
        """Position, alignment and corners [mm] of a channel's label beyond ``anchor``."""
        pos = anchor + 0.06 * self.sheet.ref * face
        ha = "left" if face[0] > 0.5 else "right" if face[0] < -0.5 else "center"
        va = "bottom" if face[1] > 0.5 else "top" if face[1] < -0.5 else "center"
        pt = self.sheet.pt_per_mm()
        return pos, ha, va, _label_corners(pos, ha, va, (len(text) * 6.0 + 2) / pt, 12 / pt)


class _StageLabels:
    """Each stage's name and mass (and label when it fits): on the body when it
    fits there, else beside it, in the first place that is clear."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet

    def plan(self, pt_per_mm: float, outside: bool) -> list[tuple]:
        """Name and mass of each stage: inside its box when they fit on the body
        (beside it first when ``outside`` and a side is free), else beside it,
        the sides with the fewest attachments first; the first place clear of
        bodies, beams, springs, arrows and earlier labels wins.
        Returns (position, text, ha, va, width, height) per label, sizes in mm."""
        labels = []
        for box in self.sheet.boxes.values():
            if box.name == GROUND:
                continue
            pos, ha, va, text = self._choose(box, pt_per_mm, outside)
            w, h = self._size(text, pt_per_mm)
            labels.append((pos, "\n".join(text), ha, va, w, h))
            self.sheet.scene.block(_label_corners(pos, ha, va, w, h), "label", closed=True)
        return labels

    def _choose(self, box: _Box, pt_per_mm: float, outside: bool) -> tuple:
        """(position, ha, va, lines) of ``box``'s label: the first clear candidate, else the first."""
        lines = [box.name, _grams(box.mass)]
        full = [*lines, box.label] if box.label else lines
        text = full if self._fits(box, full, pt_per_mm) else lines
        inside = []
        if self._fits(box, text, pt_per_mm):
            up = np.array([0.0, 0.5 * (box.size[1] - self._size(text, pt_per_mm)[1])])
            inside = [
                (c, "center", "center", text, False) for c in (box.center, box.center + up, box.center - up)
            ]
        beside = [(*place, lines, True) for place in _beside(box, 3 / pt_per_mm)]
        free_side = any(not box.sides[s] for s in box.sides)
        order = beside + inside if outside and free_side else inside + beside
        chosen = next((c for c in order if not self._blocked(box, c, pt_per_mm)), (inside or beside)[0])
        return chosen[:4]

    @staticmethod
    def _size(lines: list[str], pt_per_mm: float) -> tuple[float, float]:
        """Width and height [mm] of a label of ``lines``."""
        w = (max(len(t) for t in lines) * 0.6 * _LABEL_PT + 4) / pt_per_mm
        h = (len(lines) * 1.2 * _LABEL_PT + 3) / pt_per_mm
        return w, h

    def _fits(self, box: _Box, lines: list[str], pt_per_mm: float) -> bool:
        """Does a label of ``lines`` fit on ``box`` (a body without windows)?"""
        w, h = self._size(lines, pt_per_mm)
        return box.size[0] >= w and box.size[1] >= h and not box.windows

    def _blocked(self, box: _Box, candidate: tuple, pt_per_mm: float) -> bool:
        """Would the label ``candidate`` of ``box`` meet a body or something drawn?"""
        pos, ha, va, text, own = candidate
        corners = _label_corners(pos, ha, va, *self._size(text, pt_per_mm))
        return self.sheet.blocked(Bbox([corners.min(axis=0), corners.max(axis=0)]), box.name, own=own)

    def reserve(self, labels: list[tuple]) -> None:
        """Make the limits include the planned ``labels``."""
        for pos, _, ha, va, w, h in labels:
            x0 = pos[0] - {"left": 0, "center": w / 2, "right": w}[ha]
            y0 = pos[1] - {"bottom": 0, "center": h / 2, "top": h}[va]
            self.sheet.scene.extend((x0, y0), (x0 + w, y0 + h))

    def draw(self, labels: list[tuple]) -> None:
        """The planned ``labels``, on white."""
        for pos, text, ha, va, _, _ in labels:
            self.sheet.ax.text(
                *pos,
                text,
                fontsize=_LABEL_PT,
                ha=ha,
                va=va,
                zorder=8,
                linespacing=1.15,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.75},
            )


class _Finish:
    """The last steps: stage labels, limits around everything drawn, title,
    axis labels with the drawing's notes, and the legend below the axes."""

    def __init__(self, sheet: _Sheet):
        self.sheet = sheet
        self.labels = _StageLabels(sheet)

    def finish(self, title: str, labels_outside: bool = False) -> None:
        """Stage labels, limits (everything drawn plus the labels), titles and axis labels."""
        sheet = self.sheet
        sheet.ax.set_aspect("equal", adjustable="box")
        labels = self.labels.plan(sheet.pt_per_mm(), labels_outside)
        self.labels.reserve(labels)
        self._set_limits()
        self.labels.draw(labels)
        self._titles(title)

    def _set_limits(self) -> None:
        """Axis limits [mm] around every point drawn, with a margin."""
        pts = np.array(self.sheet.scene.points)
        pad = 0.08 * self.sheet.ref
        lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
        self.sheet.ax.set_xlim(lo[0], hi[0])
        self.sheet.ax.set_ylim(lo[1], hi[1])

    def _titles(self, title: str) -> None:
        """Title and axis labels [mm] (none on a schematic), the notes under the x axis."""
        ax, schematic = self.sheet.ax, self.sheet.schematic
        ax.set_title(title, fontsize=11)
        if schematic:
            ax.set_xticks([])
            ax.set_yticks([])
        else:
            ax.set_xlabel("x [mm]")
            ax.set_ylabel("y [mm]")
        notes = ([LAYOUT_NOTE] if schematic else []) + self.sheet.notes
        if notes:
            ax.set_xlabel(("x [mm]\n" if not schematic else "") + "\n".join(notes), fontsize=9)

    def legend(self, displaced: tuple[str, str] | None, rotation: bool = False) -> None:
        """The legend below the axes: for a displaced state ``displaced`` =
        (what the arrows show, what the dashed overlay shows)."""
        if displaced is not None:
            handles = self._state_handles(*displaced, rotation)
        else:
            handles = self._channel_handles()
        if handles:
            self._place_legend(handles)

    @staticmethod
    def _state_handles(motion: str, overlay: str, rotation: bool) -> list[Line2D]:
        """Legend entries of a displaced state: the arrows, the overlay and, if shown, the arcs."""
        handles = [
            Line2D([], [], color=_MODE, lw=2.4, marker=">", markersize=6, label=motion),
            Line2D([], [], color=_DEFORMED, lw=1.3, ls="--", label=overlay),
        ]
        if rotation:
            handles.append(
                Line2D(
                    [],
                    [],
                    color=_MODE,
                    lw=1.6,
                    marker="$\\circlearrowleft$",
                    markersize=9,
                    label="rotation (drawn to the translations' scale)",
                )
            )
        return handles

    def _channel_handles(self) -> list[Line2D]:
        """Legend entries of the inputs and outputs (what kinds each draws)."""
        data = self.sheet.mech.data
        inputs, outputs = data.inputs.values(), data.outputs.values()
        handles = []
        if inputs:
            label = f"input ({_channel_kinds(inputs, 'force', 'moment')})"
            handles.append(Line2D([], [], color=_INPUT, lw=2.4, marker=">", markersize=6, label=label))
        if outputs:
            handles.append(
                Line2D(
                    [],
                    [],
                    color=_OUTPUT,
                    lw=2.0,
                    ls=(0, (3, 1.5)),
                    marker=">",
                    markersize=6,
                    label=f"output ({_channel_kinds(outputs, 'displacement', 'rotation')})",
                )
            )
        return handles

    def _place_legend(self, handles: list[Line2D]) -> None:
        """One row of ``handles`` centred below the axes, under the x label and notes."""
        ax = self.sheet.ax
        lines = ax.get_xlabel().count("\n") + 1
        base = -10 if self.sheet.schematic else -26
        below = offset_copy(ax.transAxes, fig=ax.figure, y=base - 12 * lines, units="points")
        ax.legend(
            handles=handles,
            loc="upper center",
            bbox_to_anchor=(0.5, 0.0),
            bbox_transform=below,
            ncol=len(handles),
            fontsize=8.5,
            frameon=False,
        )


class _Drawing(_Sheet):
    """One drawing of one mechanism: the shared sheet and the parts that work on
    it, in the steps :func:`draw_mechanism` runs (planning, flexures, springs,
    bearings, bodies, a displaced state or the channels, finishing)."""

    def __init__(self, mech, ax: Axes):
        super().__init__(mech, ax)
        self.planner = _Planner(self)
        self.flexures = _Flexures(self)
        self.springs = _Springs(self)
        self.bearings = _Bearings(self)
        self.bodies = _Bodies(self)
        self.displaced = _DisplacedState(self, self.flexures)
        self.channels = _Channels(self)
        self.finishing = _Finish(self)

    def fit_beams(self) -> None:
        """Bodies reach the points where real beams are clamped to them."""
        self.planner.fit_beams()

    def plan_parallelograms(self) -> None:
        """Place every guided pair and stretch light stages across their beams."""
        self.planner.plan_parallelograms()

    def draw_pairs(self) -> None:
        """The guided pairs at rest."""
        self.flexures.draw_pairs()

    def draw_beams(self) -> None:
        """The real beams at rest, with their clamps to ground."""
        self.flexures.draw_beams()

    def draw_plain(self) -> None:
        """Elements that cannot draw themselves, as dotted lines."""
        self.flexures.draw_plain()

    def draw_springs(self) -> None:
        """The springs."""
        self.springs.draw_springs()

    def draw_bearings(self) -> None:
        """Rollers and fixed bodies."""
        self.bearings.draw_bearings()

    def cut_windows(self) -> None:
        """Windows in the frames around the stages they enclose."""
        self.bodies.cut_windows()

    def draw_boxes(self) -> None:
        """The bodies."""
        self.bodies.draw_boxes()

    def draw_state(self, moved: DrawingGeometry, labels: dict[str, tuple[str, str]]) -> None:
        """A displaced state: the dashed overlay, then the labelled motion of each stage."""
        self.displaced.draw_displaced(moved)
        self.displaced.draw_motion(moved, labels)

    def draw_channels(self) -> None:
        """The inputs and outputs."""
        self.channels.draw_channels()

    def finish(self, title: str, labels_outside: bool = False) -> None:
        """Stage labels, limits, title and axis labels."""
        self.finishing.finish(title, labels_outside)

    def legend(self, displaced: tuple[str, str] | None, rotation: bool = False) -> None:
        """The legend below the axes."""
        self.finishing.legend(displaced, rotation)


def _channel_kinds(channels, translation: str, rotation: str) -> str:
    """``translation``, ``rotation`` or both, as the channels' directions have them."""
    kinds = []
    if any(np.linalg.norm(np.asarray(c.direction, float)[:2]) > 1e-12 for c in channels):
        kinds.append(translation)
    if any(abs(float(np.asarray(c.direction, float)[2])) > 1e-12 for c in channels):
        kinds.append(rotation)
    return ", ".join(kinds)


def _label_corners(pos, ha, va, w, h) -> np.ndarray:
    x0 = pos[0] - {"left": 0, "center": w / 2, "right": w}[ha]
    y0 = pos[1] - {"bottom": 0, "center": h / 2, "top": h}[va]
    return np.array([[x0, y0], [x0 + w, y0], [x0 + w, y0 + h], [x0, y0 + h]])


def _grams(mass: float) -> str:
    return f"{mass * 1e3:.3g} g"


# ------------------------------------------------------------------ displayed states
def _stage_poses(mech, coordinates: list[str], values: np.ndarray) -> dict[str, np.ndarray]:
    """(x [m], y [m], θ [rad]) of every stage from a vector over ``coordinates``."""
    value = dict(zip(coordinates, np.asarray(values, float)))
    return {
        name: np.array([value.get(coordinate_name(name, axis), 0.0) for axis in AXES]) for name in mech.stages
    }


def _reach(drawing: _Drawing, poses: dict[str, np.ndarray]) -> float:
    """Largest displacement [m] of any point of any body, to first order:
    max over stages of |u| + |θ| r, r the farthest body corner from the position."""
    reach = 0.0
    for name, pose in poses.items():
        box = drawing.boxes[name]
        r = float(np.max(np.linalg.norm(box.corners() - box.position, axis=1))) / _MM
        reach = max(reach, float(np.hypot(pose[0], pose[1])) + abs(float(pose[2])) * r)
    return reach


def _nice_factor(value: float) -> float:
    """The largest of 1, 2, 5 × 10ᵏ not above ``value`` (at least 1)."""
    if not value > 1:
        return 1.0
    k = math.floor(math.log10(value))
    return max(m * 10.0**k for m in (1, 2, 5) if m * 10.0**k <= value)


def _mode_state(mech, drawing: _Drawing, model, mode: int):
    """Mode ``mode`` (1-based): displayed poses (one scale for translations and
    rotations), label texts per stage and the natural frequency [Hz]."""
    from flexnet.analysis.modal import modes

    model = model if model is not None else mech.linearize()
    result = modes(model)
    count = len(result.frequencies_hz)
    if not 1 <= mode <= count:
        raise ModelError(
            f"mode {mode} does not exist: {mech.name} has {count} mode{'s' if count != 1 else ''} (1..{count})"
        )
    poses = _stage_poses(mech, result.coordinates, result.shapes_physical[:, mode - 1])
    scale = _DISPLAY_REACH * drawing.ref / _MM / (_reach(drawing, poses) or 1.0)
    labels = {}
    for name, (x, y, theta) in poses.items():
        move = float(np.hypot(x, y))
        labels[name] = (
            f"{move:.2g}" if move >= 5e-3 else "",
            f"θ {abs(theta):.2g}" if abs(theta) >= 5e-3 else "",
        )
    shown = {n: scale * p for n, p in poses.items()}
    return shown, {n: t for n, t in labels.items() if any(t)}, float(result.frequencies_hz[mode - 1])


def _operating_state(mech, drawing: _Drawing, exaggeration: float | None):
    """The operating point's poses times the exaggeration factor (default the
    largest of 1, 2, 5 × 10ᵏ that keeps the largest displacement of a body
    within 0.35 flexure lengths), label texts per stage, and the factor."""
    op = mech.operating_point()
    poses = _stage_poses(mech, op.coordinates, op.q)
    if exaggeration is None:
        exaggeration = _nice_factor(_DISPLAY_REACH * drawing.ref / _MM / (_reach(drawing, poses) or 1.0))
    elif not (exaggeration > 0 and math.isfinite(exaggeration)):
        raise ModelError(f"the exaggeration factor must be a positive number, got {exaggeration!r}")
    labels = {}
    for name, (x, y, theta) in poses.items():
        move = float(np.hypot(x, y))
        labels[name] = (
            _length(move) if move > 1e-9 else "",
            f"θ {_angle(theta)}" if abs(theta) > 1e-9 else "",
        )
    shown = {n: exaggeration * p for n, p in poses.items()}
    return shown, {n: t for n, t in labels.items() if any(t)}, float(exaggeration)


def _length(metres: float) -> str:
    return f"{metres * 1e3:.3g} mm" if metres >= 1e-3 else f"{metres * 1e6:.3g} µm"


def _angle(radians: float) -> str:
    value = abs(radians)
    return f"{value * 1e3:.3g} mrad" if value >= 1e-3 else f"{value * 1e6:.3g} µrad"


def drawing_notes(mech) -> list[str]:
    """What a drawing of ``mech`` says about itself: the schematic layout (no
    positions in the file) and every element drawn as a plain line because its
    class does not support ``"drawing"``."""
    notes = [] if has_positions(mech) else [LAYOUT_NOTE]
    return notes + [undrawn_note(e) for e in mech.elements if "drawing" not in e.supports]


def draw_mechanism(
    mech,
    mode: int | None = None,
    model=None,
    ax: Axes | None = None,
    title: str | None = None,
    operating_point: bool = False,
    exaggeration: float | None = None,
) -> Axes:
    """Draw a mechanism, one of its mode shapes, or its deflected operating point.

    Parameters
    ----------
    mech
        The :class:`~flexnet.model.mechanism.Mechanism` to draw.
    mode
        1-based mode number: draw that mode shape (arrows and arcs on the
        stages and a dashed deformed overlay in which translations and
        rotations share one scale, the largest displacement of a body being
        0.35 flexure lengths) and its frequency [Hz] in the title; inputs and
        outputs are then left out.  None draws the mechanism with its inputs
        and outputs.
    model
        The :class:`~flexnet.model.linear.LinearModel` the mode comes from
        (default ``mech.linearize()``).
    ax
        Axes to draw on; default a new figure sized to the mechanism.
    title
        Title; default the mechanism's name.  With ``mode`` the mode number and
        its frequency are appended, with ``operating_point`` the factor.
    operating_point
        Draw the static equilibrium (:meth:`~flexnet.model.mechanism.Mechanism.operating_point`)
        as a dashed overlay, displacements and rotations times ``exaggeration``,
        each stage labelled with its real displacement [mm or µm] and rotation
        [mrad or µrad].  Ignored with ``mode``.
    exaggeration
        The factor of the operating-point overlay (default: the largest of
        1, 2, 5 × 10ᵏ that keeps a body's largest displacement within 0.35
        flexure lengths).

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (``ax.figure`` to save it).

    Raises
    ------
    ModelError
        If ``mode`` is not between 1 and the number of modes, or
        ``exaggeration`` is not a positive number.

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.viz.drawing import draw_mechanism, save_figure
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml")
    >>> ax = draw_mechanism(mech, mode=3)
    >>> ax.get_title().startswith("sr4dof — mode 3")
    True
    """
    if mech.data.space.pose != 3:  # three orthographic views
        from flexnet.viz.spatial_drawing import draw_spatial

        return draw_spatial(mech, mode, model, ax, title, operating_point, exaggeration)
    if ax is None:
        fig = Figure(figsize=(7.5, 5.5))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
    drawing = _Drawing(mech, ax)
    drawing.fit_beams()
    drawing.plan_parallelograms()
    heading = title or mech.name
    state = None
    if mode is not None:
        poses, labels, freq = _mode_state(mech, drawing, model, mode)
        heading = f"{heading} — mode {mode}: {freq:.2f} Hz"
        state = ("mode shape", "deformed (exaggerated)")
    elif operating_point:
        poses, labels, factor = _operating_state(mech, drawing, exaggeration)
        heading = f"{heading} — operating point, displacements ×{factor:g}"
        state = ("displacement", f"deflected (displacements and rotations ×{factor:g})")
    _fit_figure(ax, drawing)
    drawing.draw_pairs()
    drawing.draw_beams()
    drawing.draw_plain()
    drawing.draw_springs()
    drawing.draw_bearings()
    drawing.cut_windows()
    drawing.draw_boxes()
    rotation = False
    if state is not None:
        moved = DrawingGeometry(drawing.rest.positions, poses)
        drawing.draw_state(moved, labels)
        rotation = any(t[1] for t in labels.values())
    else:
        drawing.draw_channels()
    _fit_figure(ax, drawing)
    drawing.finish(heading, labels_outside=state is not None)
    drawing.legend(state, rotation)
    return ax


def mode_shapes_figure(mech, model, modes=(2, 3, 4)):
    """Mode shapes ``modes`` (1-based) of ``mech`` side by side, drawn at ``model``'s operating point."""
    from flexnet.viz.figures import new_figure

    fig = new_figure((5.5 * len(modes), 5))
    axes = fig.subplots(1, len(modes))
    for ax, mode in zip(np.atleast_1d(axes), modes):
        draw_mechanism(mech, mode=mode, model=model, ax=ax)
    return fig


def _fit_figure(ax: Axes, drawing: _Drawing) -> None:
    """Resize a figure this module created so the mechanism fills it."""
    if not drawing.scene.points:
        return
    pts = np.array(drawing.scene.points)
    extent = pts.max(axis=0) - pts.min(axis=0) + 0.24 * drawing.ref
    fig = ax.figure
    if len(fig.axes) == 1:
        width = 8.0
        height = float(np.clip(width * extent[1] / extent[0] + 1.0, 3.5, 9.0))
        fig.set_size_inches(width, height)


def save_figure(ax_or_fig: Any, path: str | Path, dpi: int = 150) -> Path:
    """Write the figure of ``ax_or_fig`` to ``path`` (format from the suffix)."""
    fig = ax_or_fig.figure if isinstance(ax_or_fig, Axes) else ax_or_fig
    path = Path(path)
    fig.savefig(path, dpi=dpi, bbox_inches="tight")
    return path
