"""Drawings of mechanisms (presentation only; no physics here).

:func:`draw_mechanism` draws a :class:`~flexnet.mechanism.Mechanism` the way
the paper's Fig. 3 does: stages as boxes at their ``position``, each
parallelogram as its pair of beams, springs as zigzags, bearings as rollers
on hatched ground, and the declared inputs and outputs as arrows.  With
``mode=N`` it draws the N-th mode shape instead (arrows on the stages and a
deformed overlay, like the paper's Fig. 4), with the natural frequency in
the title.

Geometry (millimetres on the axes; the file's positions are in metres):

* A stage's box is centred on its position; its area grows with its mass.
  A light stage that carries several beam pairs (a DPFM's secondary stage)
  is stretched across all of them, as the bar it is.
* The beams of a parallelogram A → B run along its direction d from A's box
  to B's box, on the transverse line of the heavier of the two stages, the
  two beams one beam spacing apart.  Beams to ``ground`` are drawn with
  their length L and end at a hatched wall.
* Without positions in the file the stages are laid out from the graph
  (:func:`networkx.kamada_kawai_layout`); the drawing is then a schematic
  (beams along the lines joining the stages, not along d) and says so.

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
from matplotlib.transforms import offset_copy

from .elements import Parallelogram, Spring
from .errors import ModelError
from .schema import GROUND

__all__ = ["draw_mechanism", "has_positions", "layout_positions", "save_figure", "LAYOUT_NOTE"]

#: Text shown in figures (and printed by ``flexnet draw``) when the file gives no positions.
LAYOUT_NOTE = "no `position` in the file: schematic layout from the graph (not to scale)"

_MM = 1e3  # metres → millimetres on the axes
_LABEL_PT = 8.5  # stage label font size [pt]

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


@dataclass
class _Box:
    """A stage's rectangle [mm]: lower-left ``lo`` and upper-right ``hi``."""

    name: str
    position: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    mass: float
    label: str | None = None
    fixed: tuple[str, ...] = ()
    sides: dict[str, list[float]] = field(default_factory=lambda: {"+x": [], "-x": [], "+y": [], "-y": []})
    nominal: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        self.nominal = self.hi - self.lo

    @property
    def center(self) -> np.ndarray:
        return 0.5 * (self.lo + self.hi)

    @property
    def size(self) -> np.ndarray:
        return self.hi - self.lo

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
        return point + max(0.0, min(steps)) * u

    def corners(self, shift: np.ndarray | None = None) -> np.ndarray:
        s = np.zeros(2) if shift is None else shift
        return np.array(
            [
                self.lo + s,
                [self.hi[0] + s[0], self.lo[1] + s[1]],
                self.hi + s,
                [self.lo[0] + s[0], self.hi[1] + s[1]],
            ]
        )


def _side(u: np.ndarray) -> str | None:
    """``+x``/``-x``/``+y``/``-y`` for an axis-aligned unit vector, else None."""
    for name, vec in (("+x", (1, 0)), ("-x", (-1, 0)), ("+y", (0, 1)), ("-y", (0, -1))):
        if np.allclose(u, vec, atol=1e-9):
            return name
    return None


def _normal(u: np.ndarray) -> np.ndarray:
    return np.array([-u[1], u[0]])


def has_positions(mech) -> bool:
    """True if every stage of ``mech`` has a drawing ``position``."""
    return all(stage.position is not None for stage in mech.stages.values())


def _reference_length(mech) -> float:
    """A representative beam length [m] that sets the drawing's proportions."""
    lengths = [e.length for e in mech.elements if isinstance(e, Parallelogram)]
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
        scaled so that a typical element spans about 1.3 beam lengths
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
        boxes[name] = _Box(name, p, p - side / 2, p + side / 2, stage.mass, stage.label, tuple(stage.fixed))
    if GROUND in positions:
        side = 0.3 * ref
        p = positions[GROUND] * _MM
        boxes[GROUND] = _Box(GROUND, p, p - side / 2, p + side / 2, math.inf)
    return boxes


@dataclass
class _Pair:
    """A parallelogram's beams as drawn: two segments [mm] and the stages they join."""

    element: Parallelogram
    beams: list[tuple[np.ndarray, np.ndarray]]
    ends: tuple[str, str]  # stage at each end of the segments (ground allowed)
    along: np.ndarray  # unit vector root → tip
    wall: tuple[np.ndarray, float] | None = None  # ground wall centre and half-width


class _Scene:
    """Collects what is drawn, so that limits and labels can be set last."""

    def __init__(self, ax: Axes, ref: float):
        self.ax = ax
        self.ref = ref  # reference beam length [mm]
        self.points: list[np.ndarray] = []

    def extend(self, *pts) -> None:
        self.points.extend(np.asarray(p, float) for p in pts)

    def line(self, pts, **kw) -> None:
        pts = np.asarray(pts, float)
        self.ax.plot(pts[:, 0], pts[:, 1], solid_capstyle="butt", **kw)
        self.extend(*pts)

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

    def wall(self, center, outward, half_width) -> None:
        """Ground: a thick line across ``outward`` with hatching beyond it."""
        n = _normal(outward)
        depth = 0.09 * self.ref
        a, b = center - half_width * n, center + half_width * n
        self.ax.add_patch(
            Polygon(
                [a, b, b + depth * outward, a + depth * outward],
                closed=True,
                facecolor="none",
                edgecolor=_GROUND,
                hatch="////",
                linewidth=0,
                zorder=1,
            )
        )
        self.line([a, b], color=_GROUND, lw=2.2, zorder=2)
        self.extend(a + depth * outward, b + depth * outward)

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
        self.line(pts, color=_SPRING, lw=1.4, zorder=3)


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


class _Drawing:
    """One drawing of one mechanism (state shared by the drawing steps)."""

    def __init__(self, mech, ax: Axes):
        self.mech = mech
        self.positions, self.schematic = layout_positions(mech)
        self.ref = _reference_length(mech) * _MM
        self.boxes = _boxes(mech, self.positions, self.ref)
        self.scene = _Scene(ax, self.ref)
        self.ax = ax
        self.pairs: list[_Pair] = []

    # ---------------------------------------------------------- geometry
    def _spacing(self, stage: str, n: np.ndarray) -> float:
        """Beam spacing of a pair on ``stage``'s line: half its nominal extent across the beams."""
        size = self.boxes[stage].nominal
        return min(0.5 * (abs(n[0]) * size[0] + abs(n[1]) * size[1]), 0.25 * self.ref)

    def _ground_spacing(self, stage: str, n: np.ndarray) -> float:
        """A stage's beams to ground are spaced like those of its heaviest neighbour."""
        neighbours = [s for s in self.mech.graph.neighbors(stage) if s != GROUND] or [stage]
        heaviest = max(neighbours, key=lambda s: self.mech.stages[s].mass)
        return max(self._spacing(heaviest, n), self._spacing(stage, n))

    def plan_parallelograms(self) -> None:
        """Place every beam pair and stretch light stages across their beams."""
        plans = []
        for e in self.mech.elements:
            if not isinstance(e, Parallelogram):
                continue
            if self.schematic:
                plans.append(("schematic", e))
                continue
            if GROUND in (e.a, e.b):
                stage = e.b if e.a == GROUND else e.a
                out = e.direction if e.b == GROUND else -e.direction
                plans.append(("ground", e, stage, out))
                continue
            heavy = e.a if self.mech.stages[e.a].mass >= self.mech.stages[e.b].mass else e.b
            plans.append(("pair", e, heavy))
        # First stretch (a DPFM's secondary stage spans both of its beam pairs), then place.
        for plan in plans:
            if plan[0] == "pair":
                e, heavy = plan[1], plan[2]
                n = _normal(e.direction)
                light = e.b if heavy == e.a else e.a
                self._stretch(self.boxes[light], n, self.boxes[heavy].position, self._spacing(heavy, n))
            elif plan[0] == "ground":
                e, stage, out = plan[1:]
                n = _normal(out)
                self._stretch(
                    self.boxes[stage], n, self.boxes[stage].position, self._ground_spacing(stage, n)
                )
        for plan in plans:
            getattr(self, f"_place_{plan[0]}")(*plan[1:])

    def _stretch(self, box: _Box, n: np.ndarray, line_point: np.ndarray, sp: float) -> None:
        """Stretch ``box`` across the beam pair through ``line_point`` (axis-aligned beams only)."""
        side = _side(np.abs(n))
        if side is None:
            return
        k = 0 if side == "+x" else 1
        c, margin = line_point[k], 0.3 * sp
        box.cover(k, c - sp / 2 - margin, c + sp / 2 + margin)

    @staticmethod
    def _lines(through: np.ndarray, n: np.ndarray, sp: float) -> list[np.ndarray]:
        """Points on the two beam lines, ``sp`` apart about the line through ``through``."""
        return [through - 0.5 * sp * n, through + 0.5 * sp * n]

    def _place_pair(self, e: Parallelogram, heavy: str) -> None:
        d, n = e.direction, _normal(e.direction)
        A, B = self.boxes[e.a], self.boxes[e.b]
        sp = self._spacing(heavy, n)
        beams = []
        for point in self._lines(self.boxes[heavy].position, n, sp):
            qa = A.position + ((point - A.position) @ n) * n
            qb = B.position + ((point - B.position) @ n) * n
            root, tip = A.exit(qa, d), B.exit(qb, -d)
            if (tip - root) @ d < 0.05 * self.ref:  # B is not ahead of A along d: draw length L
                tip = root + e.length * _MM * d
            beams.append((root, tip))
            self._mark(A, d, root)
            self._mark(B, -d, tip)
        self.pairs.append(_Pair(e, beams, (e.a, e.b), d))

    def _place_ground(self, e: Parallelogram, stage: str, out: np.ndarray) -> None:
        box = self.boxes[stage]
        n = _normal(out)
        sp = self._ground_spacing(stage, n)
        beams = []
        for point in self._lines(box.position, n, sp):
            root = box.exit(point, out)
            beams.append((root, root + e.length * _MM * out))
            self._mark(box, out, root)
        wall_centre = 0.5 * (beams[0][1] + beams[1][1])
        self.pairs.append(_Pair(e, beams, (stage, GROUND), out, (wall_centre, 0.8 * sp)))

    def _place_schematic(self, e: Parallelogram) -> None:
        A, B = self.boxes[e.a], self.boxes[e.b]
        span = B.position - A.position
        u = span / (np.linalg.norm(span) or 1.0)
        n = _normal(u)
        sp = min(0.12 * self.ref, 0.6 * min(A.nominal.min(), B.nominal.min()))
        same = sum(1 for p in self.pairs if set(p.ends) == {e.a, e.b})
        shift = same * 2.2 * sp * n
        beams = []
        for t in (-sp / 2, sp / 2):
            offset = t * n + shift
            root, tip = A.exit(A.position + offset, u), B.exit(B.position + offset, -u)
            beams.append((root, tip))
            self._mark(A, u, root)
            self._mark(B, -u, tip)
        self.pairs.append(_Pair(e, beams, (e.a, e.b), u))

    def _mark(self, box: _Box, u: np.ndarray, point: np.ndarray) -> None:
        """Record that something attaches to ``box`` at ``point`` on its face
        toward ``u`` (the nearest axis-aligned face for a slanted ``u``)."""
        k = int(np.argmax(np.abs(u)))
        side = ("+" if u[k] > 0 else "-") + "xy"[k]
        box.sides[side].append(float(point[1 - k]))

    # ---------------------------------------------------------- drawing
    def draw_pairs(self, shapes: dict[str, np.ndarray] | None = None, overlay: bool = False) -> None:
        for pair in self.pairs:
            for root, tip in pair.beams:
                if not overlay:
                    self.scene.line([root, tip], color=_BEAM, lw=1.6, zorder=2)
                else:
                    self._deformed_beam(pair, root, tip, shapes)
            if pair.wall is not None and not overlay:
                self.scene.wall(pair.wall[0], pair.along, pair.wall[1])

    def _deformed_beam(self, pair: _Pair, root, tip, shapes) -> None:
        ua = shapes.get(pair.ends[0], np.zeros(2))
        ub = shapes.get(pair.ends[1], np.zeros(2))
        d = pair.along
        n = _normal(d)
        rel = ub - ua
        xi = np.linspace(0.0, 1.0, 40)[:, None]
        # Guided-guided beam: transverse shape 3ξ² − 2ξ³ (zero slope at both ends).
        pts = root + ua + xi * (tip - root + (rel @ d) * d) + (rel @ n) * (3 * xi**2 - 2 * xi**3) * n
        self.scene.line(pts, color=_DEFORMED, lw=1.3, ls="--", zorder=4)

    def draw_springs(self) -> None:
        centroid = np.mean([b.position for n, b in self.boxes.items() if n != GROUND], axis=0)
        for e in self.mech.elements:
            if not isinstance(e, Spring):
                continue
            width = 0.06 * self.ref
            if self.schematic or (e.a != GROUND and e.b != GROUND):
                A, B = self.boxes[e.a], self.boxes[e.b]
                span = B.position - A.position
                u = span / (np.linalg.norm(span) or 1.0)
                self.scene.zigzag(A.exit(A.position, u), B.exit(B.position, -u), width)
                continue
            stage = e.a if e.b == GROUND else e.b
            box = self.boxes[stage]
            axis = np.asarray(e.axis, float)
            choices = []
            for sign in (1.0, -1.0):
                u = sign * axis
                side = _side(u)
                busy = len(box.sides[side]) if side else 0
                away = float(u @ (box.position - centroid))
                choices.append((busy, -away, sign))
            _, _, sign = min(choices)
            u = sign * axis
            start = box.exit(box.position, u)
            end = start + 0.3 * self.ref * u
            self.scene.zigzag(start, end, width)
            self.scene.wall(end, u, 1.6 * width)
            self._mark(box, u, start)

    def draw_bearings(self) -> None:
        for box in self.boxes.values():
            if box.name == GROUND or not box.fixed:
                continue
            if set(box.fixed) == {"x", "y"}:
                box_patch = Polygon(
                    box.corners(),
                    closed=True,
                    facecolor="none",
                    edgecolor=_GROUND,
                    hatch="xx",
                    lw=0,
                    zorder=5.5,
                )
                self.ax.add_patch(box_patch)
                continue
            axis = 1 if box.fixed[0] == "y" else 0
            # Rollers on the side (across the fixed axis) that carries fewer beams.
            sides = ("-y", "+y") if axis == 1 else ("-x", "+x")
            side = min(sides, key=lambda s: (len(box.sides[s]), sides.index(s)))
            out = {"-y": (0, -1), "+y": (0, 1), "-x": (-1, 0), "+x": (1, 0)}[side]
            out = np.array(out, float)
            r = 0.045 * self.ref
            edge = box.hi[axis] if out[axis] > 0 else box.lo[axis]
            k = 1 - axis
            span = box.hi[k] - box.lo[k]
            for f in (0.2, 0.5, 0.8):
                c = np.zeros(2)
                c[k] = box.lo[k] + f * span
                c[axis] = edge + r * out[axis]
                self.ax.add_patch(Circle(c, r, facecolor="white", edgecolor=_GROUND, lw=1.2, zorder=3))
                self.scene.extend(c + r * out)
            centre = np.zeros(2)
            centre[k] = box.lo[k] + 0.5 * span
            centre[axis] = edge + 2 * r * out[axis]
            self.scene.wall(centre, out, 0.6 * span)
            box.sides[side].append(float(box.position[k]))

    def draw_boxes(self, shapes: dict[str, np.ndarray] | None = None) -> None:
        for box in self.boxes.values():
            if box.name == GROUND:
                self.ax.add_patch(
                    Rectangle(
                        box.lo,
                        *box.size,
                        facecolor="white",
                        edgecolor=_GROUND,
                        hatch="////",
                        lw=1.5,
                        zorder=5,
                    )
                )
            else:
                self.ax.add_patch(
                    Rectangle(
                        box.lo, *box.size, facecolor=_STAGE_FACE, edgecolor=_STAGE_EDGE, lw=1.6, zorder=5
                    )
                )
            self.scene.extend(box.lo, box.hi)
            if shapes is not None and box.name in shapes:
                self.ax.add_patch(
                    Polygon(
                        box.corners(shapes[box.name]),
                        closed=True,
                        facecolor="none",
                        edgecolor=_DEFORMED,
                        lw=1.3,
                        ls="--",
                        zorder=7,
                    )
                )
                self.scene.extend(*box.corners(shapes[box.name]))

    def draw_channels(self) -> None:
        """Inputs as solid arrows (pushing on the face behind them, or pulling on
        the face ahead when that one is clearer), outputs as dashed arrows
        leaving the face they point to."""
        length = 0.32 * self.ref
        for kind, channels in (("input", self.mech.data.inputs), ("output", self.mech.data.outputs)):
            for name, ch in channels.items():
                box = self.boxes[ch.stage]
                u = np.asarray(ch.direction, float)[:2]
                faces = [-u, u] if kind == "input" else [u]
                # Pull (draw ahead of the stage) only when that face is clearly clearer.
                face = min(faces, key=lambda f: self._crowding(box, f) + (0.0 if f is faces[0] else 0.25))
                side = _side(face)
                start = box.position.copy()
                if side is not None:
                    k = 1 if side in ("+x", "-x") else 0
                    start[k] += _free_offset(box, side)
                edge = box.exit(start, face)
                if kind == "input":
                    tail, head = (edge - length * u, edge) if face @ u < 0 else (edge, edge + length * u)
                    self.scene.arrow(tail, head, _INPUT, lw=2.4)
                    anchor = tail if face @ u < 0 else head
                else:
                    tail, head = edge, edge + length * u
                    self.scene.arrow(tail, head, _OUTPUT, lw=2.0, ls=(0, (3, 1.5)))
                    anchor = head
                self._channel_label(name, anchor, face, _INPUT if kind == "input" else _OUTPUT)
                self._mark(box, face, start)

    def _crowding(self, box: _Box, face: np.ndarray) -> float:
        """How hard it is to fit an arrow on ``face``: 0 when free, more with less clearance."""
        side = _side(face)
        if side is None or not box.sides[side]:
            return 0.0
        k = 1 if side in ("+x", "-x") else 0
        offset = _free_offset(box, side)
        clearance = min(abs(box.position[k] + offset - t) for t in box.sides[side])
        return 1.0 + 1.0 / (1.0 + clearance)

    def _channel_label(self, text, anchor, face, color) -> None:
        pos = anchor + 0.06 * self.ref * face
        ha = "left" if face[0] > 0.5 else "right" if face[0] < -0.5 else "center"
        va = "bottom" if face[1] > 0.5 else "top" if face[1] < -0.5 else "center"
        self.ax.text(*pos, text, color=color, fontsize=10, fontweight="bold", ha=ha, va=va, zorder=8)
        self.scene.extend(pos + 0.2 * self.ref * face)

    def draw_mode_arrows(self, shapes: dict[str, np.ndarray], amplitudes: dict[str, float]) -> None:
        """Arrows from each stage's position; a short arrow of minimum length keeps
        the direction of a small motion visible, and the label gives its size."""
        shortest = 0.15 * self.ref
        for name, u in shapes.items():
            size = float(np.linalg.norm(u))
            if amplitudes[name] < 5e-3:
                continue
            vec = u if size >= shortest else u * (shortest / size)
            p = self.boxes[name].position
            self._mark(self.boxes[name], vec, p)
            self.scene.arrow(p, p + vec, _MODE, lw=2.4 if size >= shortest else 1.6, z=9)
            unit = vec / np.linalg.norm(vec)
            tip = p + vec + 0.05 * self.ref * unit
            ha = "left" if unit[0] > 0.3 else "right" if unit[0] < -0.3 else "center"
            va = "bottom" if unit[1] > 0.3 else "top" if unit[1] < -0.3 else "center"
            self.ax.text(
                *tip,
                f"{amplitudes[name]:.2g}",
                fontsize=8.5,
                ha=ha,
                va=va,
                zorder=10,
                bbox={"boxstyle": "round,pad=0.1", "facecolor": "white", "edgecolor": "none", "alpha": 0.8},
            )
            self.scene.extend(tip + 0.15 * self.ref * unit)

    # ---------------------------------------------------------- limits and labels
    def finish(self, title: str, labels_outside: bool = False) -> None:
        """Stage labels, limits (everything drawn plus the labels), titles and axis labels."""
        self.ax.set_aspect("equal", adjustable="box")
        labels = self._plan_labels(self._pt_per_mm(), labels_outside)
        for pos, _, ha, va, w, h in labels:
            x0 = pos[0] - {"left": 0, "center": w / 2, "right": w}[ha]
            y0 = pos[1] - {"bottom": 0, "center": h / 2, "top": h}[va]
            self.scene.extend((x0, y0), (x0 + w, y0 + h))
        self._set_limits()
        for pos, text, ha, va, _, _ in labels:
            self.ax.text(
                *pos,
                text,
                fontsize=_LABEL_PT,
                ha=ha,
                va=va,
                zorder=8,
                linespacing=1.15,
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "edgecolor": "none", "alpha": 0.75},
            )
        self.ax.set_title(title, fontsize=11)
        if self.schematic:
            self.ax.set_xticks([])
            self.ax.set_yticks([])
            self.ax.set_xlabel(LAYOUT_NOTE, fontsize=9)
        else:
            self.ax.set_xlabel("x [mm]")
            self.ax.set_ylabel("y [mm]")

    def _set_limits(self) -> None:
        pts = np.array(self.scene.points)
        pad = 0.08 * self.ref
        lo, hi = pts.min(axis=0) - pad, pts.max(axis=0) + pad
        self.ax.set_xlim(lo[0], hi[0])
        self.ax.set_ylim(lo[1], hi[1])

    def _pt_per_mm(self) -> float:
        """Printed points per millimetre of drawing, for the current figure size."""
        pts = np.array(self.scene.points)
        extent = pts.max(axis=0) - pts.min(axis=0) + 0.16 * self.ref
        fig = self.ax.figure
        bbox = self.ax.get_position()
        width_pt = bbox.width * fig.get_figwidth() * 72
        height_pt = bbox.height * fig.get_figheight() * 72
        return min(width_pt / extent[0], height_pt / extent[1])

    def _plan_labels(self, pt_per_mm: float, outside: bool):
        """Name and mass of each stage: inside its box when they fit (and
        ``outside`` is False), else beside it on a side free of beams.
        Returns (position, text, ha, va, width, height) per label, sizes in mm."""

        def size(lines):
            w = (max(len(t) for t in lines) * 0.6 * _LABEL_PT + 4) / pt_per_mm
            h = (len(lines) * 1.2 * _LABEL_PT + 3) / pt_per_mm
            return w, h

        def fits(box, lines):
            w, h = size(lines)
            return box.size[0] >= w and box.size[1] >= h

        labels = []
        for box in self.boxes.values():
            if box.name == GROUND:
                continue
            lines = [box.name, _grams(box.mass)]
            free_side = any(not box.sides[s] for s in box.sides)
            if (not outside or not free_side) and fits(box, lines):
                if box.label and fits(box, [*lines, box.label]):
                    lines.append(box.label)
                pos, ha, va = box.center, "center", "center"
            else:
                side = min(("+y", "-y", "+x", "-x"), key=lambda s: len(box.sides[s]))
                gap = 3 / pt_per_mm
                if side == "+y":
                    pos, ha, va = np.array([box.center[0], box.hi[1] + gap]), "center", "bottom"
                elif side == "-y":
                    pos, ha, va = np.array([box.center[0], box.lo[1] - gap]), "center", "top"
                elif side == "+x":
                    pos, ha, va = np.array([box.hi[0] + gap, box.center[1]]), "left", "center"
                else:
                    pos, ha, va = np.array([box.lo[0] - gap, box.center[1]]), "right", "center"
            labels.append((pos, "\n".join(lines), ha, va, *size(lines)))
        return labels

    def legend(self, mode: bool) -> None:
        handles = []
        if mode:
            handles.append(Line2D([], [], color=_MODE, lw=2.4, marker=">", markersize=6, label="mode shape"))
            handles.append(Line2D([], [], color=_DEFORMED, lw=1.3, ls="--", label="deformed (exaggerated)"))
        else:
            if self.mech.data.inputs:
                handles.append(
                    Line2D([], [], color=_INPUT, lw=2.4, marker=">", markersize=6, label="input (force)")
                )
            if self.mech.data.outputs:
                handles.append(
                    Line2D(
                        [],
                        [],
                        color=_OUTPUT,
                        lw=2.0,
                        ls=(0, (3, 1.5)),
                        marker=">",
                        markersize=6,
                        label="output (displacement)",
                    )
                )
        if handles:
            below = offset_copy(
                self.ax.transAxes, fig=self.ax.figure, y=-38 if not self.schematic else -22, units="points"
            )
            self.ax.legend(
                handles=handles,
                loc="upper center",
                bbox_to_anchor=(0.5, 0.0),
                bbox_transform=below,
                ncol=len(handles),
                fontsize=8.5,
                frameon=False,
            )


def _grams(mass: float) -> str:
    return f"{mass * 1e3:.3g} g"


def _mode_displacements(mech, model, mode: int, ref_mm: float):
    """Mode ``mode`` (1-based) of ``mech``: arrow vectors [mm] per stage, the
    relative amplitude of each stage's motion (unit-norm shape), and the
    natural frequency [Hz]."""
    from .analysis import modes

    model = model if model is not None else mech.linearize()
    result = modes(model)
    count = len(result.frequencies_hz)
    if not 1 <= mode <= count:
        raise ModelError(
            f"mode {mode} does not exist: {mech.name} has {count} mode{'s' if count != 1 else ''} (1..{count})"
        )
    value = dict(zip(result.coordinates, result.shapes_physical[:, mode - 1]))
    vectors = {
        name: np.array([value.get(f"{name}.x", 0.0), value.get(f"{name}.y", 0.0)]) for name in mech.stages
    }
    amplitudes = {name: float(np.linalg.norm(v)) for name, v in vectors.items()}
    largest = max(amplitudes.values()) or 1.0
    scale = 0.35 * ref_mm / largest
    return {n: v * scale for n, v in vectors.items()}, amplitudes, float(result.frequencies_hz[mode - 1])


def draw_mechanism(
    mech, mode: int | None = None, model=None, ax: Axes | None = None, title: str | None = None
) -> Axes:
    """Draw a mechanism, or one of its mode shapes, on matplotlib axes.

    Parameters
    ----------
    mech
        The :class:`~flexnet.mechanism.Mechanism` to draw.
    mode
        1-based mode number: draw that mode shape (arrows on the stages and a
        dashed deformed overlay, exaggerated) and its frequency [Hz] in the
        title; inputs and outputs are then left out.  None draws the
        mechanism with its inputs and outputs.
    model
        The :class:`~flexnet.linear.LinearModel` the mode comes from
        (default ``mech.linearize()``).
    ax
        Axes to draw on; default a new figure sized to the mechanism.
    title
        Title; default the mechanism's name.  With ``mode`` the mode number and
        its frequency are appended.

    Returns
    -------
    matplotlib.axes.Axes
        The axes drawn on (``ax.figure`` to save it).

    Raises
    ------
    ModelError
        If ``mode`` is not between 1 and the number of modes.

    Examples
    --------
    >>> import flexnet
    >>> from flexnet.plots import draw_mechanism, save_figure
    >>> mech = flexnet.load("mechanisms/sr4dof.yaml")
    >>> ax = draw_mechanism(mech, mode=3)
    >>> ax.get_title().startswith("sr4dof — mode 3")
    True
    """
    if ax is None:
        fig = Figure(figsize=(7.5, 5.5))
        FigureCanvasAgg(fig)
        ax = fig.add_subplot(1, 1, 1)
    drawing = _Drawing(mech, ax)
    drawing.plan_parallelograms()
    shapes = None
    heading = title or mech.name
    if mode is not None:
        shapes, amplitudes, freq = _mode_displacements(mech, model, mode, drawing.ref)
        heading = f"{heading} — mode {mode}: {freq:.2f} Hz"
    drawing.draw_pairs()
    drawing.draw_springs()
    drawing.draw_bearings()
    drawing.draw_boxes(shapes)
    if shapes is not None:
        drawing.draw_pairs(shapes, overlay=True)
        drawing.draw_mode_arrows(shapes, amplitudes)
    else:
        drawing.draw_channels()
    _fit_figure(ax, drawing)
    drawing.finish(heading, labels_outside=shapes is not None)
    drawing.legend(shapes is not None)
    return ax


def _fit_figure(ax: Axes, drawing: _Drawing) -> None:
    """Resize a figure this module created so the mechanism fills it."""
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
