"""No beam is hidden by a stage's body: every real beam of a drawing is drawn
end to end, above every body it crosses (or the body is translucent), so that
the crossing of a cross-spring pivot and the beams under a lever can be seen.

Checked on the figure's matplotlib artists, not on pixels: a beam's line is
the ``Line2D`` whose vertices run from the beam's start to its end [mm], a body
is a patch filled with the stages' face colour.
"""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_rgb, to_rgba
from matplotlib.lines import Line2D
from matplotlib.path import Path as MplPath

import flexnet
from flexnet.model.shapes import BeamShape, DrawingGeometry
from flexnet.viz.drawing import _BEAM, _DEFORMED, _STAGE_FACE, draw_mechanism

from .conftest import MECHANISMS

MM = 1e3
SHOWN = ["lever_amplifier", "cross_pivot", "sr4dof_beams"]


def _rest_beams(mech) -> list[BeamShape]:
    return [s for e in mech.elements for s in e.drawing(DrawingGeometry()) if isinstance(s, BeamShape)]


def _bodies(ax) -> list:
    """The patches that draw the stages' bodies (filled with the stage face colour)."""
    face = np.array(to_rgb(_STAGE_FACE))
    return [p for p in ax.patches if np.allclose(p.get_facecolor()[:3], face, atol=1e-3)]


def _outline(patch) -> MplPath:
    """The patch's outline in data coordinates [mm]."""
    return patch.get_path().transformed(patch.get_patch_transform())


def _translucent(patch) -> bool:
    alpha = patch.get_alpha()
    return (alpha is not None and alpha < 1) or patch.get_facecolor()[3] < 1


def _line_path(line: Line2D) -> MplPath:
    return MplPath(np.column_stack(line.get_data()))


def _hidden_by(ax, line: Line2D) -> list:
    """The opaque bodies that overlap ``line`` and are drawn above it."""
    path = _line_path(line)
    return [
        body
        for body in _bodies(ax)
        if _outline(body).intersects_path(path, filled=True)
        and not _translucent(body)
        and body.get_zorder() >= line.get_zorder()
    ]


def _beam_line(ax, beam: BeamShape) -> Line2D | None:
    """The solid line that draws ``beam`` from its start to its end [mm]."""
    start, end = np.asarray(beam.start) * MM, np.asarray(beam.end) * MM
    for line in ax.lines:
        if to_rgba(line.get_color()) != to_rgba(_BEAM) or line.get_linestyle() != "-":
            continue
        pts = np.column_stack(line.get_data())
        if len(pts) >= 2 and np.allclose(pts[0], start, atol=1e-9) and np.allclose(pts[-1], end, atol=1e-9):
            return line
    return None


@pytest.mark.parametrize("name", SHOWN)
def test_every_beam_is_drawn_end_to_end_above_the_bodies_it_crosses(name):
    mech = flexnet.load(MECHANISMS / f"{name}.yaml")
    ax = draw_mechanism(mech)
    beams = _rest_beams(mech)
    assert beams and _bodies(ax)
    for beam in beams:
        line = _beam_line(ax, beam)
        assert line is not None, f"{name}: beam `{beam.element}` is not drawn from its start to its end"
        hidden = _hidden_by(ax, line)
        assert not hidden, (
            f"{name}: beam `{beam.element}` (zorder {line.get_zorder()}) is under "
            f"{len(hidden)} opaque bodies (zorder {[b.get_zorder() for b in hidden]})"
        )


def test_the_crossing_of_the_pivot_is_drawn_over_the_rotor():
    # Both leaves of the cross-spring pivot overlap the rotor's body (they are
    # clamped into it): a V would be all that showed were the body above them.
    mech = flexnet.load(MECHANISMS / "cross_pivot.yaml")
    ax = draw_mechanism(mech)
    (rotor,) = _bodies(ax)
    for beam in _rest_beams(mech):
        line = _beam_line(ax, beam)
        assert _outline(rotor).intersects_path(_line_path(line), filled=True)
        assert line.get_zorder() > rotor.get_zorder() or _translucent(rotor)


@pytest.mark.parametrize("name, mode", [("cross_pivot", 1), ("lever_amplifier", 1), ("sr4dof_beams", 3)])
def test_the_deformed_beams_of_a_mode_are_not_hidden_either(name, mode):
    ax = draw_mechanism(flexnet.load(MECHANISMS / f"{name}.yaml"), mode=mode)
    deformed = [
        line
        for line in ax.lines
        if to_rgba(line.get_color()) == to_rgba(_DEFORMED) and line.get_linestyle() == "--"
    ]
    assert deformed
    for line in deformed:
        assert not _hidden_by(ax, line), f"{name} mode {mode}: a dashed deformed line is under a body"


@pytest.mark.parametrize("name", SHOWN)
def test_every_beam_end_on_a_stage_lies_in_that_stages_body(name):
    # a beam clamped to a stage ends at (or inside) the stage's drawn body: the
    # links of the lever reach the lever, crossed pivot beams do not cut it short
    mech = flexnet.load(MECHANISMS / f"{name}.yaml")
    ax = draw_mechanism(mech)
    outlines = [_outline(p) for p in _bodies(ax)]
    for e in mech.elements:
        for shape in e.drawing(DrawingGeometry()):
            if not isinstance(shape, BeamShape):
                continue
            for point, stage in ((shape.start, shape.stages[0]), (shape.end, shape.stages[1])):
                if stage == "ground":
                    continue
                inside = [o.contains_point(np.asarray(point) * MM, radius=1e-6) for o in outlines]
                assert any(inside), f"{e.name}: its end at {point} on `{stage}` is outside every body"
