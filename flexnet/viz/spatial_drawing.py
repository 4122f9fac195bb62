"""Drawings of mechanisms in space: three orthographic views.

A mechanism of a file in space (``space: 3d``) is drawn in its top view
(x–y), front view (x–z) and side view (y–z), first-angle free: each view
looks along the missing axis, both in metres scaled to millimetres.  Every
element that supports ``"drawing"`` describes itself with
:mod:`flexnet.model.shapes` primitives from the stages' displayed poses
(:class:`~flexnet.model.shapes.SpaceGeometry`); stages are their reference
points, labelled.  A mode shape or the operating point is drawn dashed over
the rest geometry, translations and rotations on one scale: the largest
displacement of an attachment point is 0.35 of the longest element.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from flexnet.errors import ModelError
from flexnet.model.graph import coordinate_name
from flexnet.model.shapes import SpaceGeometry

__all__ = ["draw_spatial", "VIEWS"]

#: The views: title and the two global axes (0 x, 1 y, 2 z) across and up.
VIEWS = (("top (x-y)", (0, 1)), ("front (x-z)", (0, 2)), ("side (y-z)", (1, 2)))
_MM = 1e3
_DISPLAY_REACH = 0.35
_REST, _MOVED = "#9a9a9a", "#c0392b"


def _stage_poses(mech, coordinates: list[str], values: np.ndarray) -> dict[str, np.ndarray]:
    """(x, y, z [m], rx, ry, rz [rad]) of every stage from a vector over ``coordinates``."""
    value = dict(zip(coordinates, np.asarray(values, float)))
    axes = mech.data.space.axes
    return {name: np.array([value.get(coordinate_name(name, a), 0.0) for a in axes]) for name in mech.stages}


def _positions(mech) -> dict[str, np.ndarray]:
    return {
        n: np.asarray(s.position if s.position is not None else np.zeros(3), float)
        for n, s in mech.stages.items()
    }


def _shapes(mech, poses: dict | None) -> list:
    geometry = SpaceGeometry(_positions(mech), poses or {})
    return [shape for e in mech.elements if "drawing" in e.capabilities for shape in e.drawing(geometry)]


def _reference_length(mech) -> float:
    lengths = [e.length_scale for e in mech.elements if e.length_scale]
    return max(lengths) if lengths else 0.05


def _reach(mech, poses: dict[str, np.ndarray]) -> float:
    """Largest displacement [m] of an element's end, to first order in the rotations."""
    reach = 0.0
    for shape in _shapes(mech, None):
        for stage, rest in zip(shape.stages, (shape.rest_start, shape.rest_end)):
            pose = poses.get(stage)
            if pose is not None:
                arm = rest - _positions(mech)[stage]
                reach = max(reach, float(np.linalg.norm(pose[:3] + np.cross(pose[3:], arm))))
    return reach


def _scaled(mech, poses: dict[str, np.ndarray], factor: float | None) -> tuple[dict, float]:
    if factor is None:
        factor = _DISPLAY_REACH * _reference_length(mech) / (_reach(mech, poses) or 1.0)
    return {n: factor * p for n, p in poses.items()}, factor


def _nice(value: float) -> float:
    """The largest of 1, 2, 5 × 10ᵏ not above ``value`` (at least 1)."""
    if not value > 1:
        return 1.0
    k = math.floor(math.log10(value))
    return max(m * 10.0**k for m in (1, 2, 5) if m * 10.0**k <= value)


def _bodies(mech, shapes: list, poses: dict | None) -> dict[str, np.ndarray]:
    """Each stage's points as drawn: its reference point and its elements' ends (k × 3) [m]."""
    points = {n: [p + (poses or {}).get(n, np.zeros(6))[:3]] for n, p in _positions(mech).items()}
    for shape in shapes:
        for stage, end in zip(shape.stages, (shape.start, shape.end)):
            if stage in points:
                points[stage].append(end)
    return {n: np.array(p) for n, p in points.items()}


def _outline(ax: Axes, points: np.ndarray, i: int, j: int, **style) -> None:
    """The convex outline of a body's points in the view (a line where they are collinear)."""
    from scipy.spatial import ConvexHull, QhullError

    flat = np.unique(np.round(points[:, [i, j]] * _MM, 9), axis=0)
    if len(flat) < 2:
        return
    try:
        ring = flat[ConvexHull(flat).vertices]
        ring = np.vstack([ring, ring[:1]])
    except (QhullError, ValueError):  # collinear points: their extreme pair
        ring = flat[[np.argmin(flat @ (flat[-1] - flat[0])), np.argmax(flat @ (flat[-1] - flat[0]))]]
    ax.plot(ring[:, 0], ring[:, 1], **style)


def _draw_view(ax: Axes, mech, across_up: tuple[int, int], moved: dict | None, title: str) -> None:
    i, j = across_up
    names = "xyz"
    rest_shapes = _shapes(mech, None)
    for body in _bodies(mech, rest_shapes, None).values():
        _outline(ax, body, i, j, color="#2c3e50", lw=3.0, alpha=0.6)
    if moved is not None:
        moved_shapes = _shapes(mech, moved)
        for body in _bodies(mech, moved_shapes, moved).values():
            _outline(ax, body, i, j, color=_MOVED, lw=1.6, ls="--")
    for shape in rest_shapes:
        line = shape.centreline() * _MM
        ax.plot(line[:, i], line[:, j], color=_REST, lw=2.0, solid_capstyle="round")
    if moved is not None:
        for shape in moved_shapes:
            line = shape.centreline() * _MM
            ax.plot(line[:, i], line[:, j], color=_MOVED, lw=1.4, ls="--")
    for name, stage in mech.stages.items():
        p = _positions(mech)[name] * _MM
        ax.plot(p[i], p[j], "s", color="#2c3e50", ms=7)
        ax.annotate(stage.label or name, (p[i], p[j]), textcoords="offset points", xytext=(6, 6), fontsize=8)
        if moved is not None and name in moved:
            q = p + moved[name][:3] * _MM
            ax.plot(q[i], q[j], "s", mfc="none", mec=_MOVED, ms=7)
    ax.set_xlabel(f"{names[i]} [mm]")
    ax.set_ylabel(f"{names[j]} [mm]")
    ax.set_title(title, fontsize=9)
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, lw=0.3, alpha=0.5)


def _mode(mech, model, mode: int):
    from flexnet.analysis.modal import modes

    result = modes(model if model is not None else mech.linearize())
    count = len(result.frequencies_hz)
    if not 1 <= mode <= count:
        raise ModelError(
            f"mode {mode} does not exist: {mech.name} has {count} mode{'s' if count != 1 else ''} (1..{count})"
        )
    poses = _stage_poses(mech, result.coordinates, result.shapes_physical[:, mode - 1])
    return poses, float(result.frequencies_hz[mode - 1])


def _best_view(mech, moved: dict | None) -> tuple[str, tuple[int, int]]:
    """The view that shows the most of the displayed motion (the top view at rest)."""
    if not moved:
        return VIEWS[0]
    seen = []
    for _view, (i, j) in VIEWS:
        total = 0.0
        for a, b in zip(_shapes(mech, None), _shapes(mech, moved)):
            d = b.centreline(9) - a.centreline(9)
            total += float(np.sum(d[:, i] ** 2 + d[:, j] ** 2))
        seen.append(total)
    return VIEWS[int(np.argmax(seen))]


def draw_spatial(
    mech,
    mode: int | None = None,
    model=None,
    ax: Axes | None = None,
    title: str | None = None,
    operating_point: bool = False,
    exaggeration: float | None = None,
) -> Axes:
    """Draw a mechanism in space, one of its mode shapes or its operating point:
    three orthographic views, or into ``ax`` the one view that shows most of the
    motion.  Arguments as :func:`flexnet.viz.drawing.draw_mechanism`; returns the
    first axes drawn on (``.figure`` to save it)."""
    heading, moved = title or mech.name, None
    if mode is not None:
        poses, frequency = _mode(mech, model, mode)
        moved, _ = _scaled(mech, poses, None)
        heading = f"{heading} — mode {mode}: {frequency:.2f} Hz"
    elif operating_point:
        if exaggeration is not None and not (exaggeration > 0 and math.isfinite(exaggeration)):
            raise ModelError(f"the exaggeration factor must be a positive number, got {exaggeration!r}")
        op = mech.operating_point()
        poses = _stage_poses(mech, op.coordinates, op.q)
        if exaggeration is None:
            exaggeration = _nice(_DISPLAY_REACH * _reference_length(mech) / (_reach(mech, poses) or 1.0))
        moved, factor = _scaled(mech, poses, exaggeration)
        heading = f"{heading} — operating point, displacements ×{factor:g}"
    if ax is not None:
        view, axes = _best_view(mech, moved)
        _draw_view(ax, mech, axes, moved, f"{heading}\n{view}")
        return ax
    fig = Figure(figsize=(13.5, 4.8))
    FigureCanvasAgg(fig)
    axes = fig.subplots(1, 3)
    for a, (view, across_up) in zip(axes, VIEWS):
        _draw_view(a, mech, across_up, moved, view)
    fig.suptitle(heading)
    return axes[0]
