"""Authoring help: `flexnet draw`, `flexnet new`, and the committed JSON Schema."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml
from matplotlib.figure import Figure
from matplotlib.image import imread

import flexnet
from flexnet.cli.authoring import STARTERS
from flexnet.model.mechanism import file_schema as json_schema

from .conftest import MECHANISMS, ROOT, SR4DOF, XY_STAGE

SCHEMA_FILE = ROOT / "flexnet.schema.json"
SHIPPED = sorted(MECHANISMS.glob("*.yaml"))


def _ink(path: Path) -> tuple[tuple[int, int], float]:
    """Image size (width, height) [px] and the fraction of pixels that are not white."""
    img = imread(path)
    rgb = img[..., :3]
    return (img.shape[1], img.shape[0]), float(np.mean(np.any(rgb < 0.95, axis=-1)))


# ------------------------------------------------------------------ draw
@pytest.mark.parametrize("mechanism", [SR4DOF, XY_STAGE], ids=["sr4dof", "xy_stage"])
def test_draw_writes_a_png_with_a_drawing_on_it(run_cli, tmp_path, mechanism):
    out = tmp_path / "mech.png"
    code, _, err = run_cli("draw", mechanism, "--out", out)
    assert code == 0, err
    (width, height), ink = _ink(out)
    assert width >= 800 and height >= 400
    # Boxes, beams and labels cover a few per cent of the page; a blank or
    # fully filled image would be a broken drawing.
    assert 0.02 < ink < 0.5


def test_draw_mode_puts_the_frequency_in_the_title_and_changes_the_picture(run_cli, tmp_path):
    plain, moded = tmp_path / "plain.png", tmp_path / "mode3.png"
    assert run_cli("draw", SR4DOF, "--out", plain)[0] == 0
    code, out, err = run_cli("draw", SR4DOF, "--mode", "3", "--out", moded, "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["mode"] == 3 and data["layout"] == "file"
    assert "mode 3" in data["title"] and "Hz" in data["title"]
    frequency = float(data["title"].split(":")[-1].split("Hz")[0])
    # docs/paper-comparison.md, Reference values: Table 1, dm23 = 0
    assert frequency == pytest.approx(156.40, abs=0.02)
    assert _ink(moded)[1] > 0.02
    assert not np.array_equal(imread(plain), imread(moded))


def test_draw_title_names_the_overridden_parameters(run_cli, tmp_path):
    code, out, _ = run_cli(
        "draw", SR4DOF, "--set", "dm23=0.05", "--mode", "3", "--out", tmp_path / "m.png", "--json"
    )
    assert code == 0
    title = json.loads(out)["title"]
    assert "dm23=0.05" in title
    assert float(title.split(":")[-1].split("Hz")[0]) == pytest.approx(153.16, abs=0.02)


def test_draw_rejects_a_mode_that_does_not_exist(run_cli, tmp_path):
    code, _, err = run_cli("draw", SR4DOF, "--mode", "5", "--out", tmp_path / "m.png")
    assert code == 2
    assert "mode 5" in err and "4 modes" in err and "Traceback" not in err
    assert not (tmp_path / "m.png").exists()


def test_draw_reports_an_unwritable_output(run_cli, tmp_path):
    code, _, err = run_cli("draw", SR4DOF, "--out", tmp_path / "missing" / "m.png")
    assert code == 2 and "cannot write" in err and "Traceback" not in err


def test_draw_without_positions_lays_out_the_graph_and_says_so(run_cli, tmp_path):
    text = SR4DOF.read_text()
    stripped = "\n".join(
        line.split(", position:")[0] + ("}" if ", position:" in line else "") for line in text.splitlines()
    )
    assert "position" not in stripped.split("elements:")[0].split("stages:")[1]
    src = tmp_path / "nopos.yaml"
    src.write_text(stripped)
    assert flexnet.load(src).dof == 4
    out = tmp_path / "nopos.png"
    code, _, err = run_cli("draw", src, "--mode", "2", "--out", out)
    assert code == 0, err
    assert "schematic layout from the graph" in err
    assert _ink(out)[1] > 0.02
    code, out_text, _ = run_cli("draw", src, "--out", tmp_path / "n2.png", "--json")
    assert json.loads(out_text)["layout"] == "graph"


def test_draw_mechanism_draws_on_given_axes():
    from flexnet.viz.drawing import draw_mechanism

    fig = Figure()
    ax = fig.add_subplot(1, 1, 1)
    assert draw_mechanism(flexnet.load(SR4DOF), ax=ax) is ax
    assert ax.get_xlabel() == "x [mm]" and ax.get_ylabel() == "y [mm]"
    labels = " ".join(t.get_text() for t in ax.texts)
    for name in ("P", "X1", "284 g", "18 g", "177 g"):
        assert name in labels


def _segments_cross(p, q, r, s) -> bool:
    def orient(a, b, c):
        return np.sign((b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0]))

    return orient(p, q, r) * orient(p, q, s) < 0 and orient(r, s, p) * orient(r, s, q) < 0


def _passes_through(box, p, q) -> bool:
    """Does segment p-q run through the interior of ``box`` (shrunk by 0.5 mm)?"""
    lo, hi = box.lo + 0.5, box.hi - 0.5
    for t in np.linspace(0.0, 1.0, 200):
        x = p + t * (q - p)
        if np.all(x > lo) and np.all(x < hi):
            return True
    return False


@pytest.mark.parametrize("mechanism", [SR4DOF, XY_STAGE], ids=["sr4dof", "xy_stage"])
def test_shipped_layouts_have_straight_beams_that_cross_nothing(mechanism):
    from flexnet.viz.drawing import _Drawing

    fig = Figure()
    drawing = _Drawing(flexnet.load(mechanism), fig.add_subplot(1, 1, 1))
    drawing.plan_parallelograms()
    beams = [(pair, root, tip) for pair in drawing.pairs for root, tip in pair.beams]
    for pair, root, tip in beams:
        along = (tip - root) / np.linalg.norm(tip - root)
        assert along @ pair.shape.direction == pytest.approx(1.0), pair.shape.element
        for name, box in drawing.boxes.items():
            if name not in pair.ends:
                assert not _passes_through(box, root, tip), (
                    f"beam of {pair.shape.element} crosses stage {name}"
                )
    for i, (pa, p, q) in enumerate(beams):
        for pb, r, s in beams[i + 1 :]:
            if pa is not pb:
                assert not _segments_cross(p, q, r, s), f"{pa.shape.element} crosses {pb.shape.element}"


# ------------------------------------------------------------------ new
@pytest.mark.parametrize("kind", sorted(STARTERS))
def test_each_starter_loads_and_analyses_with_its_dof(run_cli, tmp_path, kind):
    out = tmp_path / f"{kind}.yaml"
    code, _, err = run_cli("new", kind, "--out", out)
    assert code == 0, err
    assert out.read_text().startswith("# yaml-language-server: $schema=")
    mech = flexnet.load(out)
    assert mech.dof == STARTERS[kind]
    code, text, err = run_cli("modes", out, "--json")
    assert code == 0, err
    freqs = json.loads(text)["frequencies_hz"]
    assert len(freqs) == mech.dof and all(f > 1.0 for f in freqs)
    assert not list(
        jsonschema.Draft202012Validator(json_schema()).iter_errors(yaml.safe_load(out.read_text()))
    )


def test_starters_reproduce_known_frequencies(tmp_path, run_cli):
    # The sr4dof starter is the paper's mechanism: Table 1 at Y1o = 5 %, dm23 = 0
    # (docs/paper-comparison.md, Reference values).
    out = tmp_path / "s.yaml"
    run_cli("new", "sr4dof", "--out", out)
    from flexnet.analysis import modes

    f = modes(flexnet.load(out).linearize()).frequencies_hz
    assert f == pytest.approx([18.18, 27.61, 156.40, 157.31], abs=0.01)
    # One stage on a parallelogram: f = sqrt(k/m)/2pi with k = 24 E' I / L^3.
    run_cli("new", "parallelogram", "--out", tmp_path / "p.yaml")
    E, nu, H, T, L, m = 69e9, 0.33, 25e-3, 0.625e-3, 47.5e-3, 0.284
    k = 24 * E / (1 - nu**2) * (H * T**3 / 12) / L**3
    f = modes(flexnet.load(tmp_path / "p.yaml").linearize()).frequencies_hz
    assert f[0] == pytest.approx(np.sqrt(k / m) / (2 * np.pi), rel=1e-9)


def test_new_refuses_to_overwrite_without_force(run_cli, tmp_path):
    out = tmp_path / "mine.yaml"
    out.write_text("# my own work\n")
    code, _, err = run_cli("new", "dpfm", "--out", out)
    assert code == 2
    assert "already exists" in err and "--force" in err and "Traceback" not in err
    assert out.read_text() == "# my own work\n"
    code, _, err = run_cli("new", "dpfm", "--out", out, "--force")
    assert code == 0, err
    assert flexnet.load(out).dof == 2


def test_new_without_out_prints_the_starter(run_cli):
    code, out, _ = run_cli("new", "parallelogram")
    assert code == 0
    assert flexnet.loads(out).dof == 1


def test_new_points_editors_at_a_schema_file_found_above(run_cli, tmp_path):
    (tmp_path / "flexnet.schema.json").write_text("{}")
    (tmp_path / "designs").mkdir()
    out = tmp_path / "designs" / "d.yaml"
    assert run_cli("new", "dpfm", "--out", out)[0] == 0
    assert out.read_text().splitlines()[0] == "# yaml-language-server: $schema=../flexnet.schema.json"


def test_new_rejects_an_unknown_kind(run_cli, tmp_path):
    code, _, err = run_cli("new", "tripod", "--out", tmp_path / "t.yaml")
    assert code == 2 and "invalid choice" in err


# ------------------------------------------------------------------ schema
def test_committed_schema_file_is_up_to_date(run_cli):
    committed = json.loads(SCHEMA_FILE.read_text())
    assert committed == json_schema(), "regenerate it: flexnet schema > flexnet.schema.json"
    code, out, _ = run_cli("schema")
    assert code == 0 and json.loads(out) == committed


def test_schema_file_is_a_valid_json_schema():
    jsonschema.Draft202012Validator.check_schema(json.loads(SCHEMA_FILE.read_text()))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_schema_accepts_every_shipped_mechanism(path):
    assert path.read_text().splitlines()[0] == "# yaml-language-server: $schema=../flexnet.schema.json"
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA_FILE.read_text()))
    errors = [e.message for e in validator.iter_errors(yaml.safe_load(path.read_text()))]
    assert errors == []


@pytest.mark.parametrize(
    "breakage, expected",
    [
        (lambda d: d["stages"]["1"].update(mas=d["stages"]["1"].pop("mass")), "'mas' was unexpected"),
        (lambda d: d["stages"]["1"].update(mass=[0.284]), "is not valid"),
        (lambda d: d["elements"][0].update(type="hinge"), "is not valid"),
        (lambda d: d["elements"][0].update(direction="+w"), "is not valid"),
        (lambda d: d["stages"]["4"].update(fixed=["w"]), "'w' is not one of"),
        (lambda d: d.pop("stages"), "'stages' is a required property"),
    ],
    ids=[
        "misspelled-key",
        "mass-not-a-number",
        "unknown-element",
        "bad-direction",
        "bad-fixed-axis",
        "no-stages",
    ],
)
def test_schema_rejects_a_broken_mechanism(breakage, expected):
    data = yaml.safe_load(SR4DOF.read_text())
    breakage(data)
    validator = jsonschema.Draft202012Validator(json.loads(SCHEMA_FILE.read_text()))
    messages = [e.message for e in validator.iter_errors(data)]
    assert messages, "the broken file was accepted"
    assert any(expected in m for m in messages), messages
