"""Drawing as an element capability: the primitives each element declares,
the renderer's independence of element types, real beams, frames, rotations
in mode shapes and the deflected operating point.

Reference figures of the stage on two beams are the independent corotational
beam finite-element model recorded in docs/validation-fe.md ("A stage on two
real beams").
"""

from __future__ import annotations

import ast
import dataclasses
import json
import re
from pathlib import Path
from typing import ClassVar

import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.patches import Polygon
from matplotlib.path import Path as MplPath

import flexnet
from flexnet.analysis import modes
from flexnet.model.elements import Spring
from flexnet.model.shapes import (
    BeamShape,
    DrawingGeometry,
    GuidedPair,
    SpaceBeamShape,
    SpaceGeometry,
    SpringShape,
    hermite_curve,
)
from flexnet.viz.drawing import LAYOUT_NOTE, _Drawing, draw_mechanism, drawing_notes, has_positions

from .conftest import MECHANISMS, ROOT, SR4DOF
from .test_beams_and_rotation import STAGE_ON_TWO_BEAMS  # two beams from ground at (-L, ±w/2) to (0, ±w/2)

SR4DOF_BEAMS = MECHANISMS / "sr4dof_beams.yaml"
L, W = 0.0475, 0.020


def _two_beams(**params) -> flexnet.Mechanism:
    return flexnet.loads(STAGE_ON_TWO_BEAMS, name="stage-on-two-beams", **params)


def _rotation(theta: float) -> np.ndarray:
    return np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])


# ------------------------------------------------------------ primitives
def test_a_beam_at_rest_is_drawn_at_its_attachment_points():
    top = next(e for e in _two_beams().elements if e.name == "top")
    (shape,) = top.drawing(DrawingGeometry())
    assert isinstance(shape, BeamShape) and shape.stages == ("ground", "s")
    np.testing.assert_allclose(shape.start, [-L, W / 2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(shape.end, [0.0, W / 2], rtol=0, atol=1e-15)
    np.testing.assert_allclose(shape.rest_start, shape.start, rtol=0, atol=0)
    assert shape.thickness == pytest.approx(0.625e-3, rel=1e-12)
    assert shape.turns == (0.0, 0.0)
    # At rest the centreline is the straight segment between the ends (roundoff only).
    line = shape.centreline(11)
    np.testing.assert_allclose(line[:, 1], W / 2, rtol=0, atol=1e-15)
    np.testing.assert_allclose(line[:, 0], np.linspace(-L, 0.0, 11), rtol=0, atol=1e-15)


@pytest.mark.parametrize("theta", [0.3, -1.1, 2.5])
def test_a_beam_end_turns_with_its_stage_as_a_rigid_point(theta):
    """A point at arm (0, w/2) on a stage at the origin turned by θ is at R(θ)·arm;
    with a translation u as well, at u + R(θ)·arm; the ground end stays put."""
    top = next(e for e in _two_beams().elements if e.name == "top")
    arm = np.array([0.0, W / 2])
    (turned,) = top.drawing(DrawingGeometry(poses={"s": np.array([0.0, 0.0, theta])}))
    np.testing.assert_allclose(turned.end, _rotation(theta) @ arm, rtol=0, atol=1e-15)
    np.testing.assert_allclose(turned.start, [-L, W / 2], rtol=0, atol=0)
    assert turned.turns == (0.0, theta)
    u = np.array([0.004, -0.002])
    (moved,) = top.drawing(DrawingGeometry(poses={"s": np.array([*u, theta])}))
    np.testing.assert_allclose(moved.end, u + _rotation(theta) @ arm, rtol=0, atol=1e-15)


def test_the_centreline_meets_the_ends_with_the_ends_slopes():
    """The drawn beam starts and ends at the moved ends, and leaves each end
    along the rest direction turned by that end's rotation (slopes estimated by
    one-sided differences over 1e-5 of the length: error below 1e-5 rad for
    this curvature)."""
    start, end, direction = np.array([0.0, 0.0]), np.array([0.05, 0.004]), np.array([1.0, 0.0])
    turns = (0.02, -0.05)
    pts = hermite_curve(start, end, direction, turns, points=100_001)
    np.testing.assert_allclose(pts[0], start, atol=1e-15)
    np.testing.assert_allclose(pts[-1], end, atol=1e-15)
    for (p, q), turn in (((pts[0], pts[1]), turns[0]), ((pts[-2], pts[-1]), turns[1])):
        slope = np.arctan2(*(q - p)[::-1])
        assert slope == pytest.approx(turn, abs=1e-5)


def test_guided_beams_without_rotation_follow_3xi2_minus_2xi3():
    """Both ends unturned: the curve is the guided beam's w = t(3ξ² - 2ξ³)
    across the chord's transverse offset t, to first order in t/L (here t/L =
    2e-4, so the chord's tilt changes w by ~(t/L)² t)."""
    t = 1e-5
    pts = hermite_curve(np.zeros(2), np.array([L, t]), np.array([1.0, 0.0]), (0.0, 0.0), points=21)
    xi = pts[:, 0] / L
    np.testing.assert_allclose(pts[:, 1], t * (3 * xi**2 - 2 * xi**3), rtol=0, atol=1e-12)


def test_ideal_parallelograms_and_springs_describe_themselves():
    mech = flexnet.load(SR4DOF)
    shapes = {e.name: e.drawing(DrawingGeometry()) for e in mech.elements}
    (pair,) = shapes["12"]
    assert isinstance(pair, GuidedPair) and pair.stages == ("1", "2")
    np.testing.assert_array_equal(pair.direction, [-1.0, 0.0])
    assert pair.length == pytest.approx(L, rel=1e-12)
    (spring,) = shapes["k4"]
    assert isinstance(spring, SpringShape) and spring.stages == ("4", "ground")
    np.testing.assert_array_equal(spring.axis, [1.0, 0.0])
    torsional = flexnet.loads(
        """
stages:
  s: {mass: 0.1, inertia: 1e-4, position: [0, 0]}
elements:
  - {type: spring, name: kx, from: s, axis: x, stiffness: 100}
  - {type: spring, name: ky, from: s, axis: y, stiffness: 100}
  - {type: spring, name: kt, from: s, axis: theta, stiffness: 2}
"""
    )
    (twist,) = next(e for e in torsional.elements if e.name == "kt").drawing(DrawingGeometry())
    assert twist.axis is None


@pytest.mark.parametrize("path", sorted(MECHANISMS.glob("*.yaml")), ids=lambda p: p.stem)
def test_every_shipped_element_draws_itself(path):
    mech = flexnet.load(path)
    in_space = mech.data.space.pose == 6
    geometry = SpaceGeometry() if in_space else DrawingGeometry()
    kinds = (SpaceBeamShape,) if in_space else (BeamShape, GuidedPair, SpringShape)
    for e in mech.elements:
        assert "drawing" in e.supports, e.name
        shapes = e.drawing(geometry)
        assert shapes and all(isinstance(s, kinds) for s in shapes), e.name
    assert drawing_notes(mech) == ([] if has_positions(mech) else [LAYOUT_NOTE])


# ------------------------------------------------------------ no type checks
ELEMENT_CLASSES = {"Element", "Parallelogram", "Beam", "Spring", "SpatialBeam"}
DRAWING_MODULES = [
    "flexnet/viz/drawing.py",
    "flexnet/viz/spatial_drawing.py",
    "flexnet/model/shapes.py",
    "flexnet/cli/authoring.py",
]


@pytest.mark.parametrize("module", DRAWING_MODULES)
def test_no_drawing_module_names_an_element_class(module):
    tree = ast.parse((ROOT / module).read_text())
    names = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    names |= {a.name for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) for a in n.names}
    names |= {n.attr for n in ast.walk(tree) if isinstance(n, ast.Attribute)}
    assert not names & ELEMENT_CLASSES, f"{module} names {sorted(names & ELEMENT_CLASSES)}"


@dataclasses.dataclass(frozen=True)
class _Opaque(Spring):
    """A spring whose class does not declare the drawing capability."""

    supports: ClassVar[frozenset[str]] = frozenset({"fe"})

    def drawing(self, geometry):  # never asked for: the renderer checks `supports`
        raise AssertionError("drawing() called on an element that does not support it")


def test_an_element_without_drawing_is_a_plain_line_with_a_note():
    mech = flexnet.load(SR4DOF)
    k4 = next(e for e in mech.elements if e.name == "k4")
    opaque = _Opaque(**{f.name: getattr(k4, f.name) for f in dataclasses.fields(k4)})
    mech.data.elements[mech.data.elements.index(k4)] = opaque
    expected = "element `k4` (spring) cannot draw itself: shown as a plain line between 4 and ground"
    assert drawing_notes(mech) == [expected]
    ax = draw_mechanism(mech)
    assert expected in ax.get_xlabel()
    # The plain line starts at stage 4's position [mm]; the other spring is still a zigzag.
    dotted = [line for line in ax.lines if line.get_linestyle() == ":"]
    assert len(dotted) == 1
    x, y = dotted[0].get_data()
    np.testing.assert_allclose([x[0], y[0]], np.array(mech.stages["4"].position) * 1e3, rtol=1e-12)
    plain = flexnet.load(SR4DOF)
    assert drawing_notes(plain) == [] and expected not in draw_mechanism(plain).get_xlabel()


# ------------------------------------------------------------ real beams and frames
def _label_boxes(ax):
    """Data-coordinate boxes [mm] of the stage labels (their text has a mass in g)."""
    renderer = ax.figure.canvas.get_renderer()
    inverse = ax.transData.inverted()
    return {
        t.get_text(): t.get_window_extent(renderer).transformed(inverse)
        for t in ax.texts
        if re.search(r"\d g\b", t.get_text())
    }


@pytest.mark.parametrize("mode", [None, 3])
def test_sr4dof_beams_labels_are_clear_of_every_beam(mode):
    mech = flexnet.load(SR4DOF_BEAMS)
    ax = draw_mechanism(mech, mode=mode)
    ax.figure.canvas.draw()
    labels = _label_boxes(ax)
    assert len(labels) == 5
    for e in mech.elements:
        for shape in e.drawing(DrawingGeometry()):
            if isinstance(shape, BeamShape):
                path = MplPath(shape.centreline() * 1e3)
                for text, box in labels.items():
                    assert not path.intersects_bbox(box, filled=False), f"beam {shape.element} hides {text!r}"


def test_sr4dof_beams_intermediate_stages_sit_in_windows_of_stage_1s_frame():
    fig = Figure()
    drawing = _Drawing(flexnet.load(SR4DOF_BEAMS), fig.add_subplot(1, 1, 1))
    drawing.fit_beams()
    drawing.draw_beams()
    drawing.draw_springs()
    drawing.draw_bearings()
    drawing.cut_windows()
    frame = drawing.boxes["1"]
    assert drawing.encloses("1", "4") and drawing.encloses("1", "5") and len(frame.windows) == 2
    cells, _ = frame.outline()
    for inner in ("4", "5"):
        box = drawing.boxes[inner]
        for cell in cells:  # no solid part of the frame under the intermediate stage
            lo, hi = cell.min(axis=0), cell.max(axis=0)
            assert np.any(box.hi <= lo + 1e-9) or np.any(box.lo >= hi - 1e-9), inner
    # Every beam end lies on the body it is clamped to, and outer beams reach the frame's bars.
    for e in drawing.mech.elements:
        for shape in e.drawing(DrawingGeometry()):
            if isinstance(shape, BeamShape):
                for stage, point in zip(shape.stages, (shape.rest_start, shape.rest_end)):
                    assert drawing.boxes[stage].solid(point * 1e3), (shape.element, stage)


def test_beams_cross_no_other_stage_in_sr4dof_beams():
    fig = Figure()
    drawing = _Drawing(flexnet.load(SR4DOF_BEAMS), fig.add_subplot(1, 1, 1))
    drawing.fit_beams()
    for e in drawing.mech.elements:
        for shape in e.drawing(DrawingGeometry()):
            if not isinstance(shape, BeamShape):
                continue
            inner = MplPath(shape.centreline()[1:-1] * 1e3)  # without the clamped ends
            for name, box in drawing.boxes.items():
                if name not in shape.stages:
                    assert not inner.intersects_bbox(box.bbox(), filled=False), (shape.element, name)


# ------------------------------------------------------------ displaced states
def _moved_body(ax, corners_at_rest: np.ndarray) -> np.ndarray:
    """Corners [mm] of the dashed overlay polygon that moves the box ``corners_at_rest``."""
    polygons = [p for p in ax.patches if isinstance(p, Polygon) and p.get_linestyle() == "--"]
    assert len(polygons) == 1
    return polygons[0].get_xy()[:4]


def _rigid_motion(rest: np.ndarray, moved: np.ndarray, reference: np.ndarray):
    """Rotation φ [rad] and translation τ [mm] of the reference point that carry
    the corners ``rest`` to ``moved`` (p' = P + τ + R(φ)(p - P))."""
    edge_rest, edge_moved = rest[1] - rest[0], moved[1] - moved[0]
    phi = np.arctan2(*edge_moved[::-1]) - np.arctan2(*edge_rest[::-1])
    tau = moved[0] - reference - _rotation(phi) @ (rest[0] - reference)
    return float(phi), tau


def test_a_mode_shape_turns_the_body_to_the_translations_scale():
    """Mode 3 of the stage on two beams pushed 5 % of L couples its axial
    motion with yaw.  The drawn body is the rest body moved rigidly by one
    factor F times the unit mode shape: F θ / |F u| equals θ/|u| of the shape
    (to roundoff of the drawn corners), and the largest displacement of a
    corner is 0.35 L (plots.py: displays reach 0.35 flexure lengths; first
    order, so a 1 % margin covers the rotation's second-order terms)."""
    mech = _two_beams(push=0.05)
    model = mech.linearize()
    shape = modes(model).shapes_physical[:, 2]
    value = dict(zip(model.coordinates, shape))
    u, theta = np.array([value["s.x"], value["s.y"]]), value["s.theta"]
    assert abs(theta) > 0.1 and np.linalg.norm(u) > 0.1  # both motions are there
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    drawing = _Drawing(mech, ax)
    drawing.fit_beams()
    rest = drawing.boxes["s"].corners()
    draw_mechanism(mech, mode=3, model=model, ax=ax)
    moved = _moved_body(ax, rest)
    phi, tau = _rigid_motion(rest, moved, np.zeros(2))
    factor = np.linalg.norm(tau) / 1e3 / np.linalg.norm(u)
    assert phi == pytest.approx(factor * theta, rel=1e-9)
    np.testing.assert_allclose(tau / 1e3, factor * u, rtol=1e-9, atol=1e-15)
    reach = np.max(np.linalg.norm(moved - rest, axis=1))
    assert reach == pytest.approx(0.35 * L * 1e3, rel=0.01)
    assert "rotation (drawn to the translations' scale)" in [
        t.get_text() for t in ax.get_legend().get_texts()
    ]


def test_the_operating_point_is_drawn_times_the_stated_factor():
    """The overlay is the equilibrium's rigid motion times the factor in the
    title; the labels give the real displacement and rotation.  The rotation
    agrees with the independent FE figure at push = 5 %: 122.05 µrad
    (docs/validation-fe.md; the lumped model is within 0.1 % there)."""
    mech = _two_beams(push=0.05)
    op = dict(zip(mech.operating_point().coordinates, mech.operating_point().q))
    u, theta = np.array([op["s.x"], op["s.y"]]), op["s.theta"]
    assert theta == pytest.approx(122.05e-6, rel=1e-3)
    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    drawing = _Drawing(mech, ax)
    drawing.fit_beams()
    rest = drawing.boxes["s"].corners()
    draw_mechanism(mech, operating_point=True, ax=ax)
    factor = float(re.search(r"×(\S+)", ax.get_title()).group(1))
    assert factor == 5.0  # 1, 2, 5 × 10^k: 5 keeps the 2.4 mm push within 0.35 L = 16.6 mm
    phi, tau = _rigid_motion(rest, _moved_body(ax, rest), np.zeros(2))
    assert phi == pytest.approx(factor * theta, rel=1e-9)
    np.testing.assert_allclose(tau / 1e3, factor * u, rtol=1e-9)
    texts = [t.get_text() for t in ax.texts]
    assert f"{np.linalg.norm(u) * 1e3:.3g} mm" in texts and f"θ {theta * 1e6:.3g} µrad" in texts
    draw_mechanism(mech, operating_point=True, exaggeration=2.0, ax=(ax := Figure().add_subplot(1, 1, 1)))
    assert ax.get_title().endswith("×2")


def test_mode_and_operating_point_of_sr4dof_beams_turn_the_frame():
    """The yaw mode (mode 5) turns stage 1's frame: its dashed outline is the
    frame's outline rotated about stage 1's position."""
    mech = flexnet.load(SR4DOF_BEAMS)
    model = mech.linearize()
    assert len(modes(model).frequencies_hz) == 11
    ax = draw_mechanism(mech, mode=5, model=model)
    dashed = [
        line.get_xydata() for line in ax.lines if line.get_linestyle() == "--" and len(line.get_xydata()) == 2
    ]
    angles = {round(float(np.degrees(np.arctan2(*(b - a)[::-1]))) % 90, 1) for a, b in dashed}
    assert any(1.0 < a < 89.0 for a in angles)  # not axis-aligned: the frame has turned


# ------------------------------------------------------------ the command
def test_draw_writes_different_pngs_of_sr4dof_beams_at_rest_and_for_mode_3(run_cli, tmp_path):
    rest, mode3 = tmp_path / "rest.png", tmp_path / "mode3.png"
    code, _, err = run_cli("draw", SR4DOF_BEAMS, "--out", rest)
    assert code == 0, err
    code, out, err = run_cli("draw", SR4DOF_BEAMS, "--mode", "3", "--out", mode3, "--json")
    assert code == 0, err
    data = json.loads(out)
    frequency = modes(flexnet.load(SR4DOF_BEAMS).linearize()).frequencies_hz[2]
    assert data["title"] == f"sr4dof_beams — mode 3: {frequency:.2f} Hz" and data["notes"] == []
    a, b = imread(rest), imread(mode3)
    assert min(a.shape[0], b.shape[0]) > 300
    ink = [float(np.mean(np.any(img[..., :3] < 0.95, axis=-1))) for img in (a, b)]
    assert all(0.02 < i < 0.5 for i in ink)  # a drawing, neither blank nor filled
    assert a.shape != b.shape or not np.array_equal(a, b)
    code, _, err = run_cli("draw", SR4DOF_BEAMS, "--mode", "12", "--out", tmp_path / "x.png")
    assert code == 2 and "11 modes" in err and "Traceback" not in err


def test_draw_operating_point_flags(run_cli, tmp_path):
    out = tmp_path / "op.png"
    code, text, err = run_cli(
        "draw", SR4DOF_BEAMS, "--operating-point", "--exaggerate", "4", "--out", out, "--json"
    )
    assert code == 0, err
    data = json.loads(text)
    assert data["operating_point"] is True and data["title"].endswith("operating point, displacements ×4")
    assert Path(data["out"]).stat().st_size > 0
    code, _, err = run_cli("draw", SR4DOF, "--exaggerate", "4", "--out", tmp_path / "x.png")
    assert code == 2 and "--exaggerate applies to --operating-point only" in err
    code, _, err = run_cli(
        "draw", SR4DOF, "--operating-point", "--exaggerate", "0", "--out", tmp_path / "x.png"
    )
    assert code == 2 and "positive number" in err and "Traceback" not in err
    code, _, err = run_cli("draw", SR4DOF, "--operating-point", "--mode", "2", "--out", tmp_path / "x.png")
    assert code == 2 and "not allowed with" in err
    assert not (tmp_path / "x.png").exists()
