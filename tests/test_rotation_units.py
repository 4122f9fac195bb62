"""Rotations and rotation channels in their own units (flexnet.model.quantities,
flexnet.viz.display): every command, run in-process through the CLI on the
cross-spring pivot of tests/data/pivot.yaml — a rotor on two crossed beams,
a moment M and a force F in, its rotation theta and its displacement Y out,
turned to rotor.theta = th0 = 10 mrad by M.

A rotation coordinate is in rad (shown in mrad where translations are shown
in mm), a moment in N m; a channel's unit is its output's over its input's;
the residues carry it over s^2.  Files without rotations keep their labels
and JSON keys (checked on SR4DOF beside each case).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest

from .conftest import ROOT, SR4DOF

PIVOT = ROOT / "tests" / "data" / "pivot.yaml"

#: Every channel of the pivot and its unit: moment→rotation, force→rotation,
#: moment→displacement, force→displacement.
CHANNELS = [
    ("M", "theta", "rad/(N m)", "rad/(N m s^2)", "rad_per_n_m"),
    ("F", "theta", "rad/N", "rad/(N s^2)", "rad_per_n"),
    ("M", "Y", "m/(N m)", "m/(N m s^2)", "m_per_n_m"),
    ("F", "Y", "m/N", "m/(N s^2)", "m_per_n"),
]


@pytest.fixture
def figures(monkeypatch):
    """The matplotlib figures the commands save, in order (they are still written)."""
    from flexnet.viz import figures as module

    saved, save = [], module.save

    def record(fig, path, dpi: int = 150):
        saved.append(fig)
        save(fig, path, dpi)

    monkeypatch.setattr(module, "save", record)
    return saved


def _lines(out: str, start: str) -> list[str]:
    return [line for line in out.splitlines() if line.startswith(start)]


# ------------------------------------------------------------ the helper
def test_units_of_coordinates_channels_residues_and_entries():
    import flexnet
    from flexnet.model.quantities import key_suffix, mass_unit, stiffness_unit

    units = flexnet.load(PIVOT).units
    assert (units.coordinate("rotor.theta"), units.coordinate("rotor.y")) == ("rad", "m")
    assert (units.input("M"), units.input("F"), units.output("theta"), units.output("Y")) == (
        "N m",
        "N",
        "rad",
        "m",
    )
    for i, o, unit, residue, suffix in CHANNELS:
        assert units.channel(i, o) == unit and units.residue(i, o) == residue
        assert key_suffix(unit) == suffix
    assert [stiffness_unit("r.x", c) for c in ("r.y", "r.theta")] == ["N/m", "N"]
    assert stiffness_unit("r.theta", "r.theta") == "N m/rad"
    assert [mass_unit("r.x", "r.y"), mass_unit("r.x", "r.theta"), mass_unit("r.theta", "r.theta")] == [
        "kg",
        "kg m",
        "kg m^2",
    ]
    assert units.holding("rotor.theta") == "N m" and units.parameter("th0") == "rad"
    assert units.parameter("a") == "m"  # a length: the unit of its dimension


def test_the_pivot_loads_and_has_sensible_modes(run_cli, run_json):
    code, out, err = run_cli("check", PIVOT)
    assert code == 0 and "valid; 3 coordinates, 3 DOF" in out, err
    data = run_json("modes", PIVOT)
    f = np.array(data["frequencies_hz"])
    assert 10 < f[0] < 100 < 1000 < f[1] <= f[2]  # the pivot's rotation, then its stiff translations
    assert abs(data["shapes"][0][data["independent"].index("rotor.theta")]) > 0.99


# ------------------------------------------------------------ structure
def test_info_names_the_unit_of_coordinates_and_channels(run_cli):
    code, out, _ = run_cli("info", PIVOT)
    assert code == 0
    assert "coordinates (3; x, y [m], theta [rad]): rotor.x rotor.y rotor.theta" in out
    assert "inputs: M [N m], F [N]" in out
    assert "outputs: theta [rad], Y [m]" in out
    code, out, _ = run_cli("info", SR4DOF)
    assert "coordinates (8): " in out and "[rad]" not in out and "outputs: X1 [m]" in out


def test_matrices_show_rotations_in_mrad_under_a_heading_that_says_so(run_cli):
    code, out, _ = run_cli("matrices", PIVOT)
    assert code == 0
    lines = out.splitlines()
    head = lines.index("operating point (displacement [mm], rotation [mrad]):")
    (theta,) = [line for line in lines[head + 1 : head + 4] if "rotor.theta" in line]
    assert theta.split()[1:] == ["+10.000000", "mrad"]  # th0 = 10 mrad, in mrad
    assert all(line.endswith(" mm") for line in lines[head + 1 : head + 4] if line != theta)
    assert "operating point (displacement [mm]):" not in out
    assert "holding forces [N] and moments [N m]: rotor.theta 0.0021956 N m" in out
    assert "M [kg; kg m between x or y and theta; kg m^2 between thetas]" in out
    assert "K [N/m; N between x or y and theta; N m/rad between thetas]" in out
    assert _lines(out, "input M (generalized force per N m over")
    assert _lines(out, "input F (generalized force per N over")
    assert _lines(out, "output theta (rad per unit of") and _lines(out, "output Y (m per unit of")


def test_matrices_json_units_name_each_entry(run_json):
    data = run_json("matrices", PIVOT)
    units, index = data["units"], data["independent"].index
    x, theta = index("rotor.x"), index("rotor.theta")
    assert data["operating_point"]["rotor.theta"] == pytest.approx(0.01)  # SI, unchanged
    assert units["operating_point"] == {"rotor.x": "m", "rotor.y": "m", "rotor.theta": "rad"}
    assert units["holding_forces"] == {"rotor.theta": "N m"}
    assert (units["M"][x][x], units["M"][x][theta], units["M"][theta][theta]) == ("kg", "kg m", "kg m^2")
    assert (units["K"][x][x], units["K"][theta][x], units["K"][theta][theta]) == ("N/m", "N", "N m/rad")
    assert run_json("matrices", SR4DOF)["units"] == {
        "M": "kg",
        "K": "N/m",
        "operating_point": "m",
        "holding_forces": "N",
        "axial_forces": "N",
    }


# ------------------------------------------------------------ dynamics
def test_modes_label_each_coordinate_of_a_mixed_shape(run_cli, run_json):
    code, out, _ = run_cli("modes", PIVOT)
    assert "unit-norm shape over rotor.x [m], rotor.y [m], rotor.theta [rad]" in out
    units = run_json("modes", PIVOT)["units"]
    assert units["coordinate_units"]["rotor.theta"] == "rad"
    assert units["mass_normalized_units"] == {
        "rotor.x": "1/sqrt(kg)",
        "rotor.y": "1/sqrt(kg)",
        "rotor.theta": "rad/(m sqrt(kg))",
    }
    assert "1/sqrt(kg)" not in units["shapes_mass_normalized"]
    code, out, _ = run_cli("modes", SR4DOF)
    assert "unit-norm shape over 1.x, 1.y, 2.y, 3.y" in out and "[m]" not in out


@pytest.mark.parametrize(("input", "output", "unit", "residue", "suffix"), CHANNELS)
def test_zeros_and_residues_in_the_channel_unit(run_cli, run_json, input, output, unit, residue, suffix):
    code, out, _ = run_cli("zeros", PIVOT, "--input", input, "--output", output)
    assert code == 0
    assert f"pivot: zeros of {input} -> {output} [{unit}] (undamped model)" in out
    (block,) = _lines(out, "modal residues")
    assert block.endswith(f"[{residue}]:")
    assert ("m/N" in out) == (unit == "m/N")  # no m/N but on the force→displacement channel
    data = run_json("zeros", PIVOT, "--input", input, "--output", output)
    assert data["units"]["residues"] == residue


@pytest.mark.parametrize(("input", "output", "unit", "residue", "suffix"), CHANNELS)
def test_bode_axis_and_json_key_in_the_channel_unit(
    run_json, figures, tmp_path, input, output, unit, residue, suffix
):
    data = run_json("bode", PIVOT, "--input", input, "--output", output, "--out", tmp_path / "b.png")
    assert f"magnitude_{suffix}" in data
    assert ("magnitude_m_per_n" in data) == (unit == "m/N")
    assert figures[0].axes[0].get_ylabel() == f"magnitude [dB re 1 {unit}]"
    assert (tmp_path / "b.png").stat().st_size > 0


def test_a_mixed_set_labels_every_entry(run_cli, run_json, figures, tmp_path):
    code, out, _ = run_cli("zeros", PIVOT, "--input", "M,F", "--output", "theta,Y")
    assert "[by entry: rad/(N m), rad/N, m/(N m), m/N]" in out
    data = run_json("bode", PIVOT, "--input", "M,F", "--output", "theta,Y", "--out", tmp_path / "b.png")
    assert "magnitude" in data and "magnitude_m_per_n" not in data and "singular_values_m_per_n" not in data
    assert data["units"]["entries"] == [["rad/(N m)", "rad/N"], ["m/(N m)", "m/N"]]
    labels = [ax.get_ylabel() for ax in figures[0].axes if ax.get_ylabel().startswith("|G|")]
    assert labels == [f"|G| [dB re 1 {u}]" for u in ("rad/(N m)", "rad/N", "m/(N m)", "m/N")]
    assert figures[0].axes[-1].get_ylabel() == "singular values [dB, mixed units]"


def test_limits_name_the_channel_unit(run_cli):
    code, out, _ = run_cli("limits", PIVOT, "--input", "M", "--output", "theta", "--band", "10")
    assert code == 0 and "bound for M -> theta [rad/(N m)]" in out and "m/N" not in out
    code, out, _ = run_cli("limits", PIVOT, "--input", "F", "--output", "theta", "--band", "10")
    assert "bound for F -> theta [rad/N]" in out


# ------------------------------------------------------------ studies
def test_sweep_of_a_rotation_in_rad_and_its_map_in_mrad(run_cli, run_json, figures, tmp_path):
    common = ("sweep", PIVOT, "--input", "M", "--output", "theta", "--grid", "th0=0:0.02:3")
    code, out, _ = run_cli(*common, "--plot", tmp_path / "line.png")
    assert code == 0 and "  th0 [rad]: 0 .. 0.02 (3 values)" in out
    assert figures[0].axes[0].get_xlabel() == "th0 [mrad]"
    data = run_json(*common, "--grid", "a=4mm:6mm:3", "--plot", tmp_path / "map.png")
    assert data["axis_units"] == {"th0": "rad", "a": "m"} and data["axes"]["th0"] == [0.0, 0.01, 0.02]
    map_axes = figures[1].axes[0]
    assert (map_axes.get_xlabel(), map_axes.get_ylabel()) == ("th0 [mrad]", "a [mm]")
    plain = run_json("sweep", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0:0.1:3")
    assert plain["axis_units"] == {"Y1o": ""}  # dimensionless: a fraction (of L)


def test_veering_along_a_rotation(run_cli, run_json, figures, tmp_path):
    common = ("veering", PIVOT, "--path", "th0=0:0.02:5", "--modes", "2,3")
    code, out, _ = run_cli(*common, "--plot", tmp_path / "v.png")
    assert code == 0 and "modes 2 and 3 along th0 [rad] = 0 .. 0.02 (5 values)" in out
    assert "closest approach at th0 [rad] = " in out
    axes = figures[0].axes
    assert axes[-1].get_xlabel() == "th0 [mrad]"
    legend = [t.get_text() for t in axes[1].get_legend().get_texts()]
    assert legend == ["rotor.x [m]", "rotor.y [m]", "rotor.theta [rad]"]
    units = run_json(*common)["units"]
    assert units["values"] == "rad" and units["coordinate_units"]["rotor.theta"] == "rad"


def test_tolerance_along_a_rotation(run_cli, run_json, figures, tmp_path):
    common = ("tolerance", PIVOT, "--input", "M", "--output", "theta", "--operating", "th0=0:0.02:3")
    common += ("--mass-sigma", "0.02", "--samples", "20")
    code, out, _ = run_cli(*common, "--plot", tmp_path / "t.png")
    assert code == 0
    assert re.search(r"^\s+th0 \[rad\]\s+P\s+lower\s+upper$", out, re.M)
    assert figures[0].axes[0].get_xlabel() == "th0 [mrad]"
    assert run_json(*common)["units"] == {"operating_values": "rad"}


# ------------------------------------------------------------ design statics
def test_statics_of_a_turned_rotor_in_mrad_held_by_a_moment(run_cli, run_json, figures, tmp_path):
    code, out, _ = run_cli("statics", PIVOT)
    assert code == 0 and "  rotor.theta +10.000000 mrad" in out
    assert "holding forces [N] and moments [N m]: rotor.theta 0.0021956 N m" in out
    data = run_json("statics", PIVOT)
    assert data["units"]["rotor.theta"] == "rad" and data["holding_units"] == {"rotor.theta": "N m"}
    common = ("statics", PIVOT, "--grid", "th0=0mrad:20mrad:3")
    code, out, _ = run_cli(*common, "--plot", tmp_path / "ld.png")
    assert "  th0 [rad]: 0 .. 0.02 (3 values)" in out and "held rotor.theta [N m]" in out
    top, bottom = figures[0].axes
    assert (top.get_ylabel(), bottom.get_xlabel()) == ("holding force [N m]", "rotor.theta [mrad]")
    grid = run_json(*common)
    assert grid["axis_units"] == {"th0": "rad"} and grid["holding_units"] == {"rotor.theta": "N m"}


def test_range_and_stiffness_of_a_rotation_in_their_units(run_cli, run_json):
    code, out, _ = run_cli("range", PIVOT, "--coordinate", "rotor.theta", "--strength", "600MPa")
    assert code == 0 and re.search(r"positive: \+\d+\.\d+ mrad, where beam\d reaches 600 MPa", out)
    data = run_json("range", PIVOT, "--coordinate", "rotor.theta", "--strength", "600MPa")
    assert {"rotation_rad", "holding_moment_n_m"} <= set(data["positive"])
    assert "displacement_m" not in data["positive"] and "holding_force_n" not in data["positive"]
    code, out, _ = run_cli("stiffness", PIVOT, "--stage", "rotor")
    assert "rotor.theta" in out and re.search(r"rotor\.theta\s+\S+ N m/rad$", out, re.M)
    units = run_json("stiffness", PIVOT, "--stage", "rotor")["units"]
    assert units["stiffness"][2] == ["N", "N", "N m/rad"]
    assert units["compliance"][2] == ["rad/N", "rad/N", "rad/(N m)"]


# ------------------------------------------------------------ report and FE
def test_report_tables_figures_and_results_in_their_units(run_cli, figures, tmp_path):
    out_dir = tmp_path / "report"
    code, _, err = run_cli(
        "report", PIVOT, "--input", "M", "--output", "theta", "--grid", "th0=0:0.02:3", "--out", out_dir
    )
    assert code == 0, err
    page = (out_dir / "report.html").read_text()
    tables = re.findall(r"<table>.*?</table>", page)
    (displacements,) = [t for t in tables if "displacement [mm]" in t]
    (rotations,) = [t for t in tables if "rotation [mrad]" in t]
    assert "rotor.theta" in rotations and "+10.00000" in rotations and "rotor.theta" not in displacements
    assert any("<th>moment [N m]</th>" in t and "rotor.theta" in t for t in tables)
    assert "<th>rotor.theta [rad]</th>" in page  # the mode shapes
    assert "<h2>Channel M → theta [rad/(N m)]</h2>" in page
    assert "<th class='l'>th0 [rad]</th>" in page
    labels = [ax.get_ylabel() for fig in figures for ax in fig.axes]
    assert "magnitude [dB re 1 rad/(N m)]" in labels and not any("m/N" in label for label in labels)
    assert "th0 [mrad]" in [ax.get_xlabel() for fig in figures for ax in fig.axes]
    results = json.loads((out_dir / "results.json").read_text())
    op = results["operating_point"]
    assert op["rotations_rad"] == {"rotor.theta": pytest.approx(0.01)}
    assert set(op["displacements_m"]) == {"rotor.x", "rotor.y"}
    assert op["holding_moments_n_m"] == {"rotor.theta": pytest.approx(0.0021956, rel=1e-4)}
    assert op["holding_forces_n"] == {}
    assert results["cnmp_map"]["axis_units"] == {"th0": "rad"}


def test_fe_check_names_the_holding_moment_and_splits_the_operating_point(run_cli, run_json):
    pytest.importorskip("openseespy")
    code, out, err = run_cli("fe-check", PIVOT)
    assert code == 0, err
    (held,) = _lines(out, "holding ")
    assert re.fullmatch(r"holding moment on rotor\.theta: lumped \S+ N m, FE \S+ N m", held)
    data = run_json("fe-check", PIVOT)
    for model in ("lumped", "fe"):
        assert data[f"{model}_operating_point_rad"] == {"rotor.theta": pytest.approx(0.01)}
        assert set(data[f"{model}_operating_point_m"]) == {"rotor.x", "rotor.y"}
        assert set(data[f"{model}_holding_moments_n_m"]) == {"rotor.theta"}
        assert data[f"{model}_holding_forces_n"] == {}


def test_notebook_tables_label_rotation_entries():
    import flexnet
    from flexnet.analysis import modes
    from flexnet.viz.display import linear_model_html, modes_html

    model = flexnet.load(PIVOT).linearize()
    page = linear_model_html(model)
    assert "M [kg; kg m between x or y and theta; kg m^2 between thetas]" in page
    assert "K [N/m; N between x or y and theta; N m/rad between thetas]" in page
    assert "input M (per N m)" in page and "output theta (rad)" in page
    assert "[m per unit coordinate]" not in page
    assert "<th>rotor.theta [rad]</th>" in modes_html(modes(model))
