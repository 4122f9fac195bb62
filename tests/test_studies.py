"""Design studies: the CNMP map (paper Fig. 6), curve veering (Fig. 7),
tolerance Monte Carlo and the asymmetric design that avoids CNMP zeros.

Reference values are those of docs/paper-comparison.md, section Reference
values (an independent implementation), unless a test says otherwise.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import flexnet
from flexnet import analysis, studies

from .conftest import SR4DOF, XY_STAGE

Y1O = np.linspace(0.0, 0.10, 50)
DM23 = np.linspace(-0.05, 0.05, 50)


@pytest.fixture(scope="module")
def sr4dof():
    return flexnet.load(SR4DOF)


@pytest.fixture(scope="module")
def cnmp_map(sr4dof):
    return studies.cnmp_map(sr4dof, "P", "X1", {"Y1o": Y1O, "dm23": DM23})


# ------------------------------------------------------------------ CNMP map
def test_no_cnmp_zeros_without_positive_mass_asymmetry(cnmp_map):
    assert not cnmp_map.region[:, DM23 <= 0].any()


def test_cnmp_band_widens_with_positive_asymmetry(sr4dof):
    # docs/paper-comparison.md, Reference values: at dm23 = 5 % the band is roughly Y1o = 4–9.5 %; the grid
    # step is 0.1 % and the stated tolerance on each edge is ±0.5 % of L.
    y = np.linspace(0.0, 0.10, 101)
    m = studies.cnmp_map(sr4dof, "P", "X1", {"Y1o": y, "dm23": [0.01, 0.03, 0.05]})
    widths = []
    for k in range(3):
        band = y[m.region[:, k]]
        assert band.size, "expected a CNMP band for dm23 > 0"
        assert np.all(np.diff(np.flatnonzero(m.region[:, k])) == 1), "the band is one interval"
        widths.append(band.max() - band.min())
    assert widths[0] < widths[1] < widths[2]
    band = y[m.region[:, 2]]
    assert band.min() == pytest.approx(0.04, abs=0.005)
    assert band.max() == pytest.approx(0.095, abs=0.005)


def test_discriminant_sign_agrees_with_pointwise_pencil_classification(sr4dof, cnmp_map):
    # One linearization per Y1o; dm23 only changes m2 = m_secondary (1 + dm23),
    # so M = Cᵀ diag(m) C is rebuilt per point from the coordinate masses.
    # Every reliable, determinate point must agree: D < 0 ⇔ one CNMP quartet.
    checked = 0
    for a, y in enumerate(Y1O):
        mech = sr4dof.with_parameters(Y1o=float(y))
        model = mech.linearize()
        base = mech.assembly.masses()
        stage2 = np.array([c.startswith("2.") for c in mech.coordinates])
        for b, d in enumerate(DM23):
            masses = np.where(stage2, base * (1 + d), base)
            point = dataclasses.replace(model, M=model.C.T @ (masses[:, None] * model.C))
            z = analysis.zeros(point, "P", "X1")
            if z.classes["indeterminate"] or not cnmp_map.reliable[a, b]:
                continue
            assert (cnmp_map.discriminant[a, b] < 0) == (z.classes["CNMP"] > 0), (y, d)
            assert (cnmp_map.cnmp[a, b] > 0) == (z.classes["CNMP"] > 0), (y, d)
            checked += 1
    assert checked > 0.9 * Y1O.size * DM23.size


# ------------------------------------------------------------------ veering
@pytest.fixture(scope="module")
def symmetric_veering(sr4dof):
    return studies.veering(sr4dof, "Y1o", np.linspace(0.0, 0.10, 41))


def test_symmetric_modes_cross_near_reference(symmetric_veering):
    v = symmetric_veering
    # docs/paper-comparison.md, Reference values: crossing near Y1o ≈ 6.3 % at ≈ 155.7 Hz (paper: 6.6 %, 153 Hz).
    # Tolerances: 0.05 % of L in Y1o (the reference is quoted to 0.1 %) and
    # 0.1 Hz in frequency (quoted to 0.1 Hz).
    assert v.kind == "crossing"
    assert v.minimum_parameter == pytest.approx(0.063, abs=5e-4)
    assert v.minimum_frequency_hz == pytest.approx(155.7, abs=0.1)
    assert v.minimum_gap_hz < 0.01  # ~0: the refined minimum resolves xatol = 1e-5 in Y1o
    assert v.xatol <= 1e-4


def test_mac_tracking_differs_from_sorted_order_across_crossing(symmetric_veering):
    v = symmetric_veering
    before = v.values < v.minimum_parameter
    # mode 3 (sorted at Y1o = 0) is the 4th sorted mode after the crossing
    assert np.all(v.sorted_index[before, 2] == 2)
    assert np.all(v.sorted_index[~before, 2] == 3)
    assert v.swapped
    # tracked loci are continuous, sorted ones have a kink: the tracked mode 3 is
    # above the sorted third frequency after the crossing
    assert np.all(v.frequencies_hz[~before, 2] >= v.sorted_frequencies_hz[~before, 2])


def test_asymmetric_modes_veer(sr4dof):
    v = studies.veering(sr4dof.with_parameters(dm23=0.05), "Y1o", np.linspace(0.0, 0.10, 41))
    assert v.kind == "veering"
    assert not v.swapped
    # the gap stays open: > 1 Hz everywhere (measured minimum ≈ 3.5 Hz near Y1o ≈ 6.9 %)
    assert v.gap_hz.min() > 1.0 and v.minimum_gap_hz > 1.0
    assert 0.05 < v.minimum_parameter < 0.09
    # Fig. 7 mode localization: y2 dominates mode 3 and y3 dominates mode 4 at the veering point
    k = int(np.argmin(np.abs(v.values - v.minimum_parameter)))
    y2, y3 = v.independent.index("2.y"), v.independent.index("3.y")
    assert abs(v.components[k, y2, 0]) > 0.95 and abs(v.components[k, y3, 0]) < 0.2
    assert abs(v.components[k, y3, 1]) > 0.95 and abs(v.components[k, y2, 1]) < 0.2


# ------------------------------------------------------------------ tolerance
def test_wilson_interval_brackets_estimate():
    lo, hi = studies.wilson_interval(np.array([0, 50, 100]), 100)
    assert lo[0] == 0 and hi[0] == pytest.approx(3.84 / 103.84, rel=1e-3)  # z² / (n + z²)
    assert lo[1] < 0.5 < hi[1]
    assert hi[2] == 1


def test_large_negative_offset_has_no_cnmp_under_tolerance(sr4dof):
    t = studies.tolerance(
        sr4dof.with_parameters(dm23=-0.2),
        "P",
        "X1",
        "Y1o",
        [0.04, 0.06, 0.08],
        studies.ToleranceOptions(mass_sigma=0.02, samples=3000),
    )
    assert np.all(t.counts == 0)
    assert np.all(t.upper < 0.002)  # Wilson upper bound for 0/3000 at 95 %: 0.0013


def test_symmetric_design_is_likely_cnmp_under_tolerance(sr4dof):
    t = studies.tolerance(
        sr4dof, "P", "X1", "Y1o", [0.06], studies.ToleranceOptions(mass_sigma=0.02, samples=2000)
    )
    # measured P ≈ 0.42; dm23_eff = ε2 − ε3 > 0 about half the time inside the band
    assert t.lower[0] > 0.2


def test_uniform_distribution_and_stiffness_deviations(sr4dof):
    t = studies.tolerance(
        sr4dof,
        "P",
        "X1",
        "Y1o",
        [0.06],
        studies.ToleranceOptions(mass_sigma=0.02, stiffness_sigma=0.02, distribution="uniform", samples=60),
    )
    assert 0 < t.probability[0] < 1
    assert any("solved per sample" in n for n in t.notes)


def test_tolerance_options_refuse_what_is_not_a_tolerance():
    with pytest.raises(flexnet.ModelError, match="samples must be at least 1"):
        studies.ToleranceOptions(mass_sigma=0.02, samples=0)
    with pytest.raises(flexnet.ModelError, match="non-negative"):
        studies.ToleranceOptions(mass_sigma=-0.01)
    with pytest.raises(flexnet.ModelError, match="unknown distribution `lognormal`"):
        studies.ToleranceOptions(mass_sigma=0.01, distribution="lognormal")
    assert studies.ToleranceOptions(mass_sigma=0.01, seed=4).reseeded().seed == 5


def test_flexure_stiffness_perturbation_changes_operating_point(sr4dof):
    mech = sr4dof.with_parameters(Y1o=0.05)
    soft = studies.with_flexure_stiffness(mech, [0.9, 1.0, 1.0, 1.0])
    f0 = analysis.modes(mech.linearize()).frequencies_hz
    f1 = analysis.modes(soft.linearize()).frequencies_hz
    assert not np.allclose(f0, f1)
    assert not np.allclose(mech.operating_point().q, soft.operating_point().q)


def test_design_asymmetry_offset_is_confirmed_by_tolerance(sr4dof):
    ops = np.linspace(0.0, 0.10, 11)
    options = studies.ToleranceOptions(mass_sigma=0.02, samples=1000)
    d = studies.design_asymmetry(sr4dof, "P", "X1", {"dm23": np.linspace(-0.2, 0.0, 21)}, "Y1o", ops, options)
    assert d.chosen is not None
    dm = d.chosen["dm23"]
    assert dm < 0  # the paper's insight: a negative intentional asymmetry avoids CNMP zeros
    assert d.boundary["dm23"] > dm and d.margin > 0
    assert d.check.upper.max() < 0.01
    # an independent study (other seed, more samples) at the chosen design
    options = studies.ToleranceOptions(mass_sigma=0.02, samples=4000, seed=11)
    t = studies.tolerance(sr4dof.with_parameters(dm23=dm), "P", "X1", "Y1o", ops, options)
    assert t.probability.max() < 0.01
    # ... while the symmetric design fails by far
    assert d.worst_upper[-1] > 0.2


# ------------------------------------------------------------------ CLI
def test_cli_sweep_json_contract(run_json):
    data = run_json(
        "sweep",
        SR4DOF,
        "--input",
        "P",
        "--output",
        "X1",
        "--grid",
        "Y1o=0:0.1:3",
        "--grid",
        "dm23=-0.05:0.05:2",
    )
    assert data["axes"] == {"Y1o": [0.0, 0.05, 0.1], "dm23": [-0.05, 0.05]}
    assert data["points"] == 6
    assert np.array(data["cnmp"]).shape == (3, 2)
    assert data["cnmp"][1] == [0, 2]  # docs/paper-comparison.md: one CNMP quartet at Y1o = 5 %, dm23 = 5 %
    assert data["discriminant"][1][1] < 0 < data["discriminant"][1][0]
    assert data["elapsed_s"] >= 0


def test_cli_sweep_random_samples(run_json):
    data = run_json(
        "sweep", SR4DOF, "--input", "P", "--output", "X1", "--random", "dm23=uniform(-0.05,0.05)",
        "--samples", "200", "--set", "Y1o=0.06",
    )  # fmt: skip
    assert data["points"] == 200
    assert len(data["samples"]["dm23"]) == 200
    assert all(-0.05 <= x <= 0.05 for x in data["samples"]["dm23"])
    # CNMP only for positive asymmetry (docs/paper-comparison.md, Reference values)
    assert all(x > 0 for x, c in zip(data["samples"]["dm23"], data["cnmp"]) if c)


@pytest.mark.parametrize(
    "spec",
    ["dm23=normal(0,0.05", "dm23=gauss(0,0.05)", "dm23=normal(0,-1)", "dm23=uniform(1,0)", "normal(0,1)",
     "dm23=normal(0,__import__('os'))"],
)  # fmt: skip
def test_cli_random_parse_errors_exit_2(run_cli, spec):
    code, _, err = run_cli("sweep", SR4DOF, "--input", "P", "--output", "X1", "--random", spec)
    assert code == 2
    assert "--random" in err


@pytest.mark.parametrize(
    "flags",
    [
        ["--grid", "Y1o=0:0.1"],
        ["--grid", "nope=0:1:3"],
        ["--grid", "Y1o=0:0.1:3", "--random", "dm23=normal(0,0.01)"],
        ["--grid", "Y1o=0:0.1:3", "--out", "result.txt"],
    ],
)
def test_cli_sweep_bad_flags_exit_2(run_cli, flags):
    code, _, err = run_cli("sweep", SR4DOF, "--input", "P", "--output", "X1", *flags)
    assert code == 2 and "error" in err


def test_cli_veering_json_contract(run_json):
    data = run_json("veering", SR4DOF, "--path", "Y1o=0.04:0.08:17", "--modes", "3,4")
    assert data["kind"] == "crossing" and data["swapped"] is True
    assert data["modes"] == [3, 4]
    assert data["minimum"]["parameter"] == pytest.approx(
        0.063, abs=5e-4
    )  # docs/paper-comparison.md, Reference values
    assert data["minimum"]["frequency_hz"] == pytest.approx(155.7, abs=0.1)
    assert np.array(data["frequencies_hz"]).shape == (17, 2)
    assert np.array(data["components"]).shape == (2, 17, 4)
    assert data["independent"] == ["1.x", "1.y", "2.y", "3.y"]


@pytest.mark.parametrize("modes", ["3", "3,3", "0,1", "3,9", "a,b"])
def test_cli_veering_bad_modes_exit_2(run_cli, modes):
    code, _, err = run_cli("veering", SR4DOF, "--path", "Y1o=0.04:0.08:5", "--modes", modes)
    assert code == 2 and "--modes" in err


def test_cli_tolerance_and_plot(run_json, tmp_path):
    png = tmp_path / "tol.png"
    data = run_json(
        "tolerance", SR4DOF, "--input", "P", "--output", "X1", "--operating", "Y1o=0.02:0.06:3",
        "--mass-sigma", "0.02", "--samples", "500", "--plot", png,
    )  # fmt: skip
    assert data["counts"][0] == 0 and data["counts"][2] > 0
    assert all(lo <= p <= hi for lo, p, hi in zip(data["lower"], data["probability"], data["upper"]))
    assert png.stat().st_size > 0


def test_cli_figures_written(run_cli, tmp_path):
    code, _, err = run_cli(
        "sweep", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0:0.1:11", "--grid",
        "dm23=-0.05:0.05:11", "--plot", tmp_path / "map.png", "--out", tmp_path / "map.nc",
    )  # fmt: skip
    assert code == 0, err
    assert (tmp_path / "map.png").stat().st_size > 0
    loaded = flexnet.studies.sweep.SweepResult.load(str(tmp_path / "map.nc"))
    assert loaded.shape == (11, 11)


@pytest.mark.parametrize(
    ("grid", "cnmp"),
    [
        ({"Y1o": [0.04, 0.06], "dm23": [0.0, 0.05]}, True),  # 2 x 2
        ({"Y1o": [0.05], "dm23": np.linspace(-0.05, 0.05, 5)}, True),  # 1 x N
        ({"Y1o": np.linspace(0.0, 0.1, 4), "dm23": [-0.05, 0.0]}, False),  # no CNMP for dm23 <= 0
    ],
    ids=["2x2", "1xN", "no-cnmp"],
)
def test_cnmp_map_figure_draws_coarse_grids_and_maps_without_cnmp(tmp_path, grid, cnmp):
    from flexnet.viz.figures import cnmp_map_figure, save

    study = studies.cnmp_map(flexnet.load(SR4DOF), "P", "X1", grid)
    assert bool(study.region.any()) == cnmp
    fig = cnmp_map_figure(study)
    ax = fig.axes[0]
    assert ax.get_xlabel() == "operating point Y1o [% of L]"
    assert ax.get_ylabel() == "mass asymmetry Δm23 = m2/m3 − 1 [%]"
    texts = [t.get_text() for t in ax.texts]
    if cnmp:
        assert ax.get_legend().get_texts()[0].get_text() == "CNMP zeros (D < 0)" and not texts
    else:  # said across the map, not as a legend entry of nothing
        assert ax.get_legend() is None
        assert texts == [f"no CNMP zeros at any of the {study.cnmp.size} points"]
    if min(len(v) for v in grid.values()) < 3:  # drawn as cells: every cell has an area
        from matplotlib.collections import QuadMesh

        meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
        assert meshes
        for mesh in meshes:
            corners = mesh.get_coordinates()
            assert np.ptp(corners[..., 0]) > 0 and np.ptp(corners[..., 1]) > 0
    save(fig, tmp_path / "map.png")
    assert (tmp_path / "map.png").stat().st_size > 5_000


def test_cnmp_line_figure_labels_its_axis_and_shades_the_cnmp_points(tmp_path):
    from flexnet.viz.figures import cnmp_line_figure, save

    study = studies.cnmp_map(flexnet.load(SR4DOF, dm23=0.05), "P", "X1", {"Y1o": [0.0, 0.05, 0.1]})
    assert study.region.tolist() == [
        False,
        True,
        False,
    ]  # docs/paper-comparison.md, Fig. 6: at dm23 = 5 % the band is Y1o ≈ 4–9.5 %
    ax = cnmp_line_figure(study).axes[0]
    assert ax.get_xlabel() == "operating point Y1o [% of L]"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["scaled D (eq. 8)", "CNMP zeros"]
    save(ax.figure, tmp_path / "line.png")
    assert (tmp_path / "line.png").stat().st_size > 5_000


def test_a_map_without_d_or_cnmp_says_so_instead_of_a_flat_colour_bar():
    # the XY stage (10 DOF) has no D; with dma < 0 nowhere CNMP: no count field, no colour bar
    from flexnet.viz.figures import cnmp_map_figure

    xy_stage = flexnet.load(XY_STAGE)
    grid = {"Ymso": np.linspace(0.01, 0.05, 3), "dma": [-0.02, -0.01]}
    study = studies.cnmp_map(xy_stage, "Fx", "Xms", grid)
    assert study.discriminant is None and not study.region.any()
    fig = cnmp_map_figure(study, units={n: xy_stage.units.parameter(n) for n in grid})
    assert len(fig.axes) == 1  # no colour bar
    assert [t.get_text() for t in fig.axes[0].texts] == ["no CNMP zeros at any of the 6 points"]


@pytest.mark.parametrize(
    "path, name, label",
    [
        (SR4DOF, "m_secondary", "m_secondary [kg]"),
        (SR4DOF, "L", "L [mm]"),
        (SR4DOF, "k", "k [N/m]"),
        (SR4DOF, "E", "E [Pa]"),
        (SR4DOF, "rho", "rho [kg/m^3]"),
        (SR4DOF, "nu", "nu [-]"),
        (SR4DOF, "Y1o", "operating point Y1o [% of L]"),
    ],
)
def test_sweep_axes_say_each_parameters_unit(path, name, label):
    # the unit of a parameter's dimension, from the file's dimensional analysis
    from flexnet.viz.figures import parameter_label

    mech = flexnet.load(path)
    assert parameter_label(name, mech.units.parameter(name))[0] == label
