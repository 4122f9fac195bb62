"""Reports: `flexnet reproduce` and `flexnet report` (issue 5), and the
sections of `reproduce` beyond the paper (issues 10-12): every number they
show is recomputed here with the library, or checked independently."""

from __future__ import annotations

import json
import sys
import time

import numpy as np
import pytest

import flexnet
from flexnet import analysis
from flexnet.paper import published as paper

from .conftest import MECHANISMS, ROOT, SR4DOF, XY_STAGE

REPRODUCE_SECTIONS = [
    "dof",
    "table1",
    "fig4",
    "fig5",
    "fig6",
    "fig7",
    "table2",
    "beam_mass",
    "rotating_beams",
    "control",
    "out_of_plane",
    "workspace_tolerance",
]


@pytest.fixture(scope="module")
def reproduced(tmp_path_factory):
    from flexnet.cli.app import main

    out = tmp_path_factory.mktemp("reproduce")
    start = time.perf_counter()
    assert main(["--quiet", "reproduce", "--out", str(out)]) == 0
    (out / "wall_time_s").write_text(f"{time.perf_counter() - start:.2f}")
    return out


@pytest.fixture(scope="module")
def results(reproduced) -> dict:
    return json.loads((reproduced / "results.json").read_text(encoding="utf-8"))


def test_reproduce_writes_every_result(reproduced):
    page = (reproduced / "report.html").read_text(encoding="utf-8")
    results = json.loads((reproduced / "results.json").read_text(encoding="utf-8"))
    assert list(results) == REPRODUCE_SECTIONS
    for key in REPRODUCE_SECTIONS:
        assert f"id='{key}'" in page
    # figures are embedded, so the page is self-contained: Fig. 4, 5, 6 and three veering plots at least
    assert page.count("data:image/png;base64,") >= 6


def test_reproduce_results_carry_the_papers_claims(reproduced):
    results = json.loads((reproduced / "results.json").read_text(encoding="utf-8"))
    assert results["dof"]["sr4dof"]["dof"] == 4 and results["dof"]["xy_stage"]["dof"] == 10
    cases = {(c["Y1o"], c["dm23"]): c for c in results["fig5"]["cases"]}
    # Fig. 5 / Sec. 4.1: 360° extra phase drop only for Y1o = 5 %, dm23 = 5 %
    assert cases[(0.05, 0.05)]["phase_drop_deg"] == 360.0
    assert all(c["phase_drop_deg"] == 0.0 for k, c in cases.items() if k != (0.05, 0.05))
    # Fig. 6 / Sec. 4.2: no CNMP zeros for m2 <= m3
    dm23 = results["fig6"]["axes"]["dm23"]
    cnmp = results["fig6"]["cnmp"]
    assert all(cnmp[i][j] == 0 for i in range(len(cnmp)) for j, d in enumerate(dm23) if d <= 0)
    assert any(cnmp[i][j] > 0 for i in range(len(cnmp)) for j, d in enumerate(dm23) if d > 0)
    # Table 2: predicted (zeros) and measured (response) phase drops agree in every row
    for row in results["table2"]["rows"]:
        assert row["predicted_deg"] == pytest.approx(row["measured_deg"], abs=1.0)


def test_report_for_any_mechanism_contains_every_section(run_cli, tmp_path):
    code, out, err = run_cli(
        "--quiet",
        "report",
        SR4DOF,
        "--input",
        "P",
        "--output",
        "X1",
        "--set",
        "dm23=0.05",
        "--grid",
        "Y1o=0:0.1:11",
        "--grid",
        "dm23=-0.05:0.05:5",
        "--out",
        tmp_path,
    )
    assert code == 0, err
    page = (tmp_path / "report.html").read_text(encoding="utf-8")
    for key in ("dof", "operating_point", "modes", "zeros", "cnmp_map"):
        assert f"id='{key}'" in page
    results = json.loads((tmp_path / "results.json").read_text(encoding="utf-8"))
    assert (
        results["zeros"]["classes"]["CNMP"] == 2
    )  # Y1o = 5 %, dm23 = 5 %: one quartet (docs/paper-comparison.md, Reference values)
    assert len(results["cnmp_map"]["cnmp"]) == 11


def test_report_rejects_a_bad_grid(run_cli, tmp_path):
    code, _, err = run_cli(
        "report", XY_STAGE, "--input", "Fx", "--output", "Xms", "--grid", "Ymso=0:0.1", "--out", tmp_path
    )
    assert code == 2
    assert "--grid" in err and "Traceback" not in err


def _report(run_cli, *extra):
    return run_cli(
        "--quiet", "report", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0.04:0.06:2", *extra
    )


def test_report_names_its_default_folder_after_the_mechanism(run_cli, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = _report(run_cli)
    assert code == 0, err
    page = (tmp_path / "flexnet-report-sr4dof" / "report.html").read_text(encoding="utf-8")
    assert "<meta name='flexnet-report' content='the report of sr4dof'>" in page
    assert not (tmp_path / "flexnet-report").exists()  # reproduce's folder is left alone
    # the same report is updated in place without --force
    assert _report(run_cli)[0] == 0


def test_no_report_overwrites_another_without_force(run_cli, tmp_path):
    out = tmp_path / "out"
    assert _report(run_cli, "--out", out)[0] == 0
    before = (out / "report.html").read_text(encoding="utf-8")
    code, _, err = run_cli("--quiet", "reproduce", "--out", out)
    assert code == 2
    assert "holds the report of sr4dof" in err and "--force" in err and "Traceback" not in err
    assert (out / "report.html").read_text(encoding="utf-8") == before
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "report.html").write_text("<html>my own page</html>")
    code, _, err = _report(run_cli, "--out", tmp_path / "mine")
    assert code == 2 and "a report.html flexnet did not write" in err
    assert _report(run_cli, "--out", tmp_path / "mine", "--force")[0] == 0
    assert "flexnet report" in (tmp_path / "mine" / "report.html").read_text(encoding="utf-8")


# ---------------------------------------------------------------- beyond the paper
#: Same computation in the same process: equal but for the JSON round trip of floats (exact) and
#: BLAS threading order (~1e-12); 1e-9 relative leaves room for neither to matter.
SAME = 1e-9
BEAMS = MECHANISMS / "sr4dof_beams.yaml"
XY_BEAMS = MECHANISMS / "xy_stage_beams.yaml"
LEVER = MECHANISMS / "lever_amplifier.yaml"


def test_reproduce_finishes_and_says_how_long_it_took(reproduced, capsys):
    with capsys.disabled():  # the figure goes to the test output; no timed assertion (machines vary)
        print(f"\n[flexnet reproduce: {(reproduced / 'wall_time_s').read_text()} s]")
    page = (reproduced / "report.html").read_text(encoding="utf-8")
    for key in ("beam_mass", "rotating_beams", "control"):
        assert f"<section id='{key}'>" in page


def test_notes_are_plain_text_on_the_terminal():
    from flexnet.viz.report import plain_text

    assert (
        plain_text("regenerate with <code>python a.py</code> &lt; 1 %") == "regenerate with python a.py < 1 %"
    )


def _sub(axes: dict, step: int = 20) -> tuple[dict, tuple]:
    """Every ``step``-th value of each axis of a two-parameter map, and the index into the full map."""
    (a, x), (b, y) = axes.items()
    i, j = np.arange(0, len(x), step), np.arange(0, len(y), step)
    return {a: np.asarray(x)[i], b: np.asarray(y)[j]}, np.ix_(i, j)


def _cnmp_at(mech, **point) -> int:
    return analysis.zeros(mech.with_parameters(**point).linearize(), "P", "X1").classes["CNMP"]


def _edges_are_where_the_count_changes(mech, edges: dict, end: float) -> None:
    """A refined edge is the middle of a bracket < 1e-4 wide: 1e-4 to either side the CNMP state differs."""
    from flexnet.paper.beyond import EDGE_TOLERANCE

    for dm23, bands in edges.items():
        assert len(bands) == 1
        low, high = bands[0]
        assert _cnmp_at(mech, Y1o=low - EDGE_TOLERANCE, dm23=float(dm23)) == 0
        assert _cnmp_at(mech, Y1o=low + EDGE_TOLERANCE, dm23=float(dm23)) > 0
        if high < end:
            assert _cnmp_at(mech, Y1o=high - EDGE_TOLERANCE, dm23=float(dm23)) > 0
            assert _cnmp_at(mech, Y1o=high + EDGE_TOLERANCE, dm23=float(dm23)) == 0


def test_table1_with_beam_mass_is_the_library_s_and_the_cached_fe(results):
    from flexnet.paper.beyond import RHO
    from flexnet.paper.fe_cache import FE_TABLE1, cached_data

    cache = {c["dm23"]: c for c in cached_data(FE_TABLE1)["cases"]}
    for dm23 in paper.TABLE1:
        case = results["beam_mass"]["table1"]["cases"][f"dm23={dm23}"]
        for key, params in (("massless_hz", {}), ("beam_mass_hz", {"rho": RHO})):
            model = flexnet.load(SR4DOF, Y1o=paper.TABLE1_Y1O, dm23=dm23, **params).linearize()
            assert case[key] == pytest.approx(analysis.modes(model).frequencies_hz, rel=SAME)
        assert case["fe_hz"] == cache[dm23]["fe_hz"]
        assert case["paper_hz"] == list(paper.TABLE1[dm23].frequencies_hz)
        # the cache was written by today's lumped model (else the report says to regenerate it)
        assert case["cache_current"] and case["cache_lumped_hz"] == pytest.approx(
            case["beam_mass_hz"], rel=1e-6
        )
    # docs/validation-fe.md ("Beam mass", 32 elements per beam, Y1o = 5 %, dm23 = 0): printed to 4 decimals
    fe0 = results["beam_mass"]["table1"]["cases"]["dm23=0.0"]["fe_hz"]
    assert fe0 == pytest.approx([17.9716, 27.3742, 145.1178, 146.7770], abs=5e-5)


def test_the_fe_figures_say_they_are_cached_and_how_to_regenerate_them(reproduced, results):
    from flexnet.viz.report import plain_text

    data = results["beam_mass"]
    assert (
        data["table1"]["cache"]["cached"]
        and data["table1"]["cache"]["regenerate"] == "python benchmarks/fe_table1.py"
    )
    assert data["fe_map"]["cache"]["cached"]
    assert data["fe_map"]["cache"]["regenerate"] == "python benchmarks/fe_cnmp_map.py"
    page = plain_text((reproduced / "report.html").read_text(encoding="utf-8"))
    for words in (
        "The FE column is cached",
        "regenerate it with python benchmarks/fe_table1.py",
        "The FE map is cached, not computed here",
        "Regenerate it with python benchmarks/fe_cnmp_map.py",
    ):
        assert words in page
    for script in ("fe_table1.py", "fe_cnmp_map.py"):
        assert (ROOT / "benchmarks" / script).is_file()


def test_beam_mass_maps_edges_and_veering_are_the_library_s(results):
    from flexnet.paper.beyond import RHO
    from flexnet.studies import cnmp_map, veering

    data = results["beam_mass"]["cnmp_map"]
    assert data["cnmp_massless"] == results["fig6"]["cnmp"]
    grid, index = _sub(data["axes"])
    heavy = flexnet.load(SR4DOF, rho=RHO)
    assert np.array_equal(cnmp_map(heavy, "P", "X1", grid).cnmp, np.array(data["cnmp_beam_mass"])[index])
    _edges_are_where_the_count_changes(heavy, data["band_edges"]["beam_mass"], end=0.1)
    _edges_are_where_the_count_changes(flexnet.load(SR4DOF), data["band_edges"]["massless"], end=0.1)
    for key, params in (("massless", {}), ("beam_mass", {"rho": RHO})):
        v = veering(flexnet.load(SR4DOF, dm23=0.0, **params), "Y1o", np.linspace(0, 0.1, 41), (3, 4))
        case = results["beam_mass"]["veering"][key]
        assert (case["kind"], case["Y1o"]) == (v.kind, pytest.approx(v.minimum_parameter, rel=SAME))


def test_the_cached_fe_map_is_summarized_from_the_cache(results):
    from flexnet.paper.fe_cache import cached_cnmp_map

    cache = cached_cnmp_map()
    fe = np.array([p["fe_cnmp"] > 0 for p in cache["points"]])
    same = results["beam_mass"]["fe_map"]["same_state_as_fe"]
    assert same["lumped_with_beam_mass"] == np.count_nonzero(
        fe == [p["lumped_cnmp"] > 0 for p in cache["points"]]
    )
    assert same["lumped_massless"] == np.count_nonzero(
        fe == [p["lumped_massless_cnmp"] > 0 for p in cache["points"]]
    )
    assert results["beam_mass"]["fe_map"]["cache"]["points"] == len(cache["points"]) == 231
    # the cache's lumped edges and today's (bisected on another grid) are each within 5e-5 of the true edge
    assert results["beam_mass"]["fe_map"]["live_lumped_edge_difference"] <= 1e-4


def test_the_beam_mass_section_runs_without_opensees(monkeypatch):
    from flexnet.paper.beyond import beam_mass_section
    from flexnet.studies import cnmp_map

    for module in ("openseespy", "openseespy.opensees"):
        monkeypatch.setitem(sys.modules, module, None)  # any use of OpenSees now fails
    grid = {"Y1o": np.linspace(0, 0.1, 11), "dm23": np.linspace(-0.05, 0.05, 11)}
    section = beam_mass_section(SR4DOF, grid, cnmp_map(flexnet.load(SR4DOF), "P", "X1", grid), lambda m: None)
    assert section.data["fe_map"]["cache"]["points"] == 231


@pytest.mark.fe
def test_the_cached_fe_table1_is_what_the_fe_model_gives_today():
    from flexnet.checks.fe.compare import compare_frequencies
    from flexnet.paper.beyond import RHO
    from flexnet.paper.fe_cache import FE_TABLE1, cached_data

    from .test_fe_crosscheck import OPENSEES_PROBLEM

    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    case = next(c for c in cached_data(FE_TABLE1)["cases"] if c["dm23"] == 0.05)
    r = compare_frequencies(flexnet.load(SR4DOF, Y1o=paper.TABLE1_Y1O, dm23=0.05, rho=RHO))
    # the FE solution is deterministic to ~1e-9 (tests/test_fe_crosscheck.py)
    assert r.fe_hz == pytest.approx(case["fe_hz"], rel=1e-7)


@pytest.mark.parametrize(
    "shape, words",
    [
        ({"1.theta": 1.0}, "stage 1 yaw"),
        ({"2.x": 1.0, "3.x": -1.0}, "stages 2, 3 axial on their beams (opposed)"),
        ({"2.y": 1.0, "3.y": 1.0}, "stages 2, 3 transverse on their beams (together)"),
        ({"1.x": -1.0, "4.x": 0.8, "5.x": 0.8}, "stage 1 against 4, 5, axial on their beams"),
        ({"1.y": 1.0, "2.theta": 0.01}, "stage 1 transverse on its beams"),
    ],
)
def test_a_mode_is_named_by_the_coordinates_that_carry_its_kinetic_energy(shape, words):
    from flexnet.checks.fe.compare import coordinate_weights
    from flexnet.paper.beyond import describe_mode

    mech = flexnet.load(BEAMS)
    vector = np.array([shape.get(c, 0.0) for c in mech.coordinates])
    assert describe_mode(mech, vector, coordinate_weights(mech)) == words


def test_new_modes_of_real_beams_are_those_no_ideal_mode_resembles(results):
    from flexnet.checks.fe.compare import coordinate_weights, lumped_modes

    data = results["rotating_beams"]["modes"]
    assert data["new_modes"] == [5, 6, 7, 8, 9, 10, 11]
    assert data["what_moves"][4] == "stage 1 yaw"
    ideal, beams = flexnet.load(SR4DOF, Y1o=0.05), flexnet.load(BEAMS, Y1o=0.05)
    hz, shapes = lumped_modes(beams.linearize())
    assert data["cases"]["Y1o=0.05"]["beams_hz"] == pytest.approx(hz, rel=SAME)
    _, ideal_shapes = lumped_modes(ideal.linearize())
    rows = [beams.coordinates.index(c) for c in ideal.coordinates]
    w = coordinate_weights(ideal)
    a, b = ideal_shapes, shapes[rows]
    mac = (a.T @ (w[:, None] * b)) ** 2 / np.outer(np.sum(w[:, None] * a**2, 0), np.sum(w[:, None] * b**2, 0))
    # modes 1-4 have the ideal shapes to MAC 0.99999 (docs/validation-fe.md pairs modes alike), so the pairing
    # leaves 5-11 new; none of these resembles an ideal mode (MAC < 0.05) but the yaw mode 5, whose MAC of 0.59
    # is that of the 1 % of its kinetic energy left in the ideal model's coordinates
    best = mac.max(axis=0)
    full = coordinate_weights(beams)[:, None] * shapes**2
    outside = 1 - full[rows].sum(axis=0) / full.sum(axis=0)
    assert np.all(best[:4] > 0.99999)
    assert np.all(best[5:] < 0.05) and best[4] < 0.6 and outside[4] > 0.98


def test_the_cnmp_region_of_real_beams_is_the_library_s(reproduced, results):
    from flexnet.studies import cnmp_map
    from flexnet.viz.report import plain_text

    data = results["rotating_beams"]["cnmp_map"]
    grid, index = _sub(data["axes"])
    beams = flexnet.load(BEAMS)
    assert np.array_equal(cnmp_map(beams, "P", "X1", grid).cnmp, np.array(data["cnmp"])[index])
    _edges_are_where_the_count_changes(beams, data["band_edges"]["beams"], end=0.1)
    assert data["beams_points"] == np.count_nonzero(np.array(data["cnmp"]) > 0) > 0
    page = plain_text((reproduced / "report.html").read_text(encoding="utf-8"))
    assert "The CNMP region survives in the SR4DOF of real beams" in page


def test_xy_stage_of_real_beams_and_the_lever_are_the_library_s(results):
    for case in results["rotating_beams"]["xy_stage_beams"]:
        mech = flexnet.load(XY_BEAMS, Ymso=case["Ymso"])
        assert case["yaw_rad"] == pytest.approx(mech.operating_point().displacements["ms.theta"], rel=SAME)
        assert case["cnmp"] == analysis.zeros(mech.linearize(), "Fx", "Xms").classes["CNMP"]
    for stroke in results["rotating_beams"]["lever_amplifier"]["strokes"]:
        d = flexnet.load(LEVER, push=stroke["push_m"]).operating_point().displacements
        assert stroke["ratio"] == pytest.approx(d["out.y"] / d["in.y"], rel=SAME)
        assert (
            -4.0 < stroke["ratio"] < -3.7
        )  # the arms' 4 : 1 less the pivot's and links' give (test_beams_and_rotation)


def test_the_band_limit_map_is_the_sweep_s_and_a_wall_only_where_cnmp(results):
    from flexnet.paper.beyond import EPSILON, PEAK
    from flexnet.studies.sweep import sweep

    data = results["control"]["band_limit_map"]
    band = np.array(data["band_limit_hz"], dtype=float)  # None (not limited) → NaN
    assert np.array_equal(np.isfinite(band), np.array(results["fig6"]["cnmp"]) > 0)
    grid, index = _sub(data["axes"])
    fresh = sweep(flexnet.load(SR4DOF), "P", "X1", grid=grid, limit=(PEAK, EPSILON), progress=False)
    # stored to 1e-3 Hz
    np.testing.assert_allclose(band[index], fresh.data["band_limit_hz"], atol=5e-4 + 1e-9, equal_nan=True)


def test_designs_their_band_and_how_often_they_hit_the_wall(results):
    from flexnet.paper.beyond import MC_SAMPLES, MC_SEED, MC_SIGMA
    from flexnet.studies import ToleranceOptions, tolerance

    designs = {d["label"]: d for d in results["control"]["designs"]}
    symmetric, wrong, chosen = designs["symmetric"], designs["m2 > m3"], designs["m2 < m3, recommended"]
    # docs/cnmp-physics.md, section 4 (MS = 2, ε = 0.5, quoted to the digits shown)
    assert (
        symmetric["rhp_zeros_hz"] == []
        and symmetric["max_band_hz"] is None
        and symmetric["peak_for_band"] == 1
    )
    (z,) = wrong["rhp_zeros_hz"]
    assert (z["re"], z["im"]) == (pytest.approx(1.291, abs=5e-4), pytest.approx(155.615, abs=5e-4))
    assert wrong["max_band_hz"] == pytest.approx(155.62, abs=5e-3)
    assert wrong["peak_for_band"] == pytest.approx(900.8, abs=0.05)
    for d in designs.values():
        mech = flexnet.load(SR4DOF, Y1o=0.05, dm23=d["dm23"])
        t = tolerance(
            mech, "P", "X1", "Y1o", [0.05], ToleranceOptions(MC_SIGMA, samples=MC_SAMPLES, seed=MC_SEED)
        )
        assert d["wall_count"] == int(t.counts[0])
    # the recommended design keeps P(CNMP) below 1 % over Y1o = 0-10 % with fresh random draws, and
    # one candidate step closer to symmetry does not (the search's grid steps by 1 %)
    fresh = tolerance(
        flexnet.load(SR4DOF, dm23=chosen["dm23"]),
        "P",
        "X1",
        "Y1o",
        np.linspace(0, 0.1, 11),
        ToleranceOptions(MC_SIGMA, seed=99),
    )
    closer = tolerance(
        flexnet.load(SR4DOF, dm23=chosen["dm23"] + 0.01),
        "P",
        "X1",
        "Y1o",
        np.linspace(0, 0.1, 11),
        ToleranceOptions(MC_SIGMA, seed=99),
    )
    assert fresh.upper.max() < 0.01 <= closer.upper.max()
    assert chosen["wall_probability"] < 0.01 < symmetric["wall_probability"]


def test_residues_and_the_quartet_s_mode_pair_are_the_library_s(results):
    from flexnet.analysis.cnmp_physics import modal_residues

    data = results["control"]["residues"]
    model = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize()
    expected = modal_residues(model, "P", "X1")
    assert [r["residue"] for r in data["residues"]] == pytest.approx(
        [r["residue"] for r in expected], rel=SAME
    )
    assert (data["sign_changes"], data["max_quartets"]) == (2, 1)  # docs/cnmp-physics.md, section 1
    (q,) = data["quartets"]
    assert q["modes"] == [3, 4]
    assert q["relative_error_u"] <= 6.1e-4  # docs/cnmp-physics.md, section 2: ≤ 6.1e-4 across the band


def test_the_xy_single_channel_has_a_cnmp_pair_and_the_ideal_2x2_plant_none(results):
    from flexnet.analysis.transmission import channel_matrices

    plants = results["control"]["xy_plants"]
    ideal_siso, ideal_mimo = plants[0], plants[1]
    assert (ideal_siso["square"], ideal_mimo["square"]) == (False, True)
    assert len(ideal_siso["rhp_zeros_hz"]) == 1 and ideal_siso["classes"]["CNMP"] == 2
    assert (
        ideal_mimo["rhp_zeros_hz"] == []
        and ideal_mimo["classes"]["RNMP"] == ideal_mimo["classes"]["CNMP"] == 0
    )
    # the 2 x 2 plant of real beams has a CNMP transmission zero: G(s) = C (K + s² M)⁻¹ Q loses rank there
    # (σ_min/σ_max ~1e-11, against ~1e-2 a fraction of a hertz away)
    for plant in (p for p in plants[2:] if p["square"]):
        model = flexnet.load(XY_BEAMS, **plant["parameters"]).linearize()
        Q, C = channel_matrices(model, ["Fx", "Fy"], ["Xms", "Yms"])
        pair = next(z for z in plant["rhp_zeros_hz"] if z["im"] > 0)
        for shift, bound in ((0.0, 1e-8), (0.3, None)):
            s = 2 * np.pi * complex(pair["re"] + shift, pair["im"])
            sigma = np.linalg.svd(C @ np.linalg.solve(model.K + s**2 * model.M, Q), compute_uv=False)
            if bound is None:
                assert sigma[1] / sigma[0] > 1e-3
            else:
                assert sigma[1] / sigma[0] < bound


def _minus(text: str) -> str:
    return text.replace("-", "−")


def _zero(z: dict) -> str:
    return f"{z['re']:.3f} + {z['im']:.3f}j"


def _beam_mass_quotes(results: dict) -> list[str]:
    from flexnet.paper.beyond import _bands_text

    data = results["beam_mass"]
    quotes = []
    for case in data["table1"]["cases"].values():
        for key in ("massless_hz", "beam_mass_hz", "fe_hz"):
            quotes += [f"| {f:.2f} " for f in case[key]]
        quotes += [f"| {f:g} " for f in case["paper_hz"]]
    drops = [-100 * d["beam_mass_shift"][k] for d in data["table1"]["cases"].values() for k in (2, 3)]
    worst = max(100 * abs(v) for d in data["table1"]["cases"].values() for v in d["fe_minus_lumped"])
    quotes += [f"{min(drops):.1f}–{max(drops):.1f} %", f"within {worst:.3f} %"]
    quotes.append(f"differ at {data['cnmp_map']['points_differing']} points")
    edges = {**data["cnmp_map"]["band_edges"], **data["fe_map"]["band_edges"]}
    for key in ("massless", "beam_mass", "fe", "fe_massless"):
        quotes += [f"| {_bands_text(bands, 0.1)} |" for bands in edges[key].values()]
    shifts = data["cnmp_map"]["edge_shifts"]
    quotes.append(", ".join(f"{100 * shifts[k]['lower']:+.2f}" for k in ("0.01", "0.02")))
    quotes.append(f"{100 * shifts['0.01']['upper']:+.2f} and {100 * shifts['0.02']['upper']:+.2f} %")
    for case in data["veering"].values():
        quotes.append(f"{100 * case['Y1o']:.2f} % ({case['frequency_hz']:.1f} Hz)")
    same = data["fe_map"]["same_state_as_fe"]
    quotes += [
        f"at {same['lumped_with_beam_mass']} of 231 points",
        f"massless lumped model at {same['lumped_massless']}",
    ]
    return quotes


def _rotating_quotes(results: dict) -> list[str]:
    from flexnet.paper.beyond import _bands_text

    data = results["rotating_beams"]
    modes = data["modes"]
    quotes = [f"| {k + 1} | {name}" for k, name in enumerate(modes["what_moves"])]
    for case in modes["cases"].values():
        quotes += [f"{f:.2f}" for f in case["beams_hz"]] + [f"/ {f:.2f}" for f in case["ideal_hz"]]
    maps = data["cnmp_map"]
    quotes += [
        f"at {maps['beams_points']} of",
        f"model {maps['ideal_points']}, {maps['common_points']} in common",
    ]
    quotes += [f"| {_bands_text(bands, 0.1)} |" for bands in maps["band_edges"]["beams"].values()]
    shifts = maps["edge_shifts"]
    quotes.append(", ".join(f"{100 * shifts[k]['lower']:+.2f}" for k in ("0.01", "0.02")))
    quotes.append(f"{100 * shifts['0.01']['upper']:+.2f} and {100 * shifts['0.02']['upper']:+.2f} %")
    beams = data["veering"]["beams"]
    quotes.append(f"Y1o = {100 * beams['Y1o']:.2f} % ({beams['frequency_hz']:.1f} Hz)")
    for case in data["xy_stage_beams"]:
        quotes += [f"{1e6 * case['yaw_rad']:.0f} µrad", _zero(case["cnmp_zeros_hz"][0])]
    quotes += [_minus(f"{s['ratio']:.3f}") for s in data["lever_amplifier"]["strokes"]]
    return quotes


def _control_quotes(results: dict) -> list[str]:
    data = results["control"]
    band = data["band_limit_map"]
    quotes = [
        f"at {band['limited_points']} points",
        f"{band['lowest_band_hz']:.1f}–{band['highest_band_hz']:.1f} Hz",
    ]
    search = data["search"]
    quotes += [
        _minus(f"Δm23 = {100 * search['chosen']:+.0f} %"),
        _minus(f"{100 * search['boundary']:+.2f} %"),
    ]
    for d in data["designs"]:
        quotes += [f"{100 * d['wall_probability']:.2f} %", f"| {d['peak_for_band']:.4g} |"]
        quotes += [_zero(z) for z in d["rhp_zeros_hz"]]
        quotes += [] if d["max_band_hz"] is None else [f"{d['max_band_hz']:.2f} Hz"]
    residues = data["residues"]
    quotes += [
        f"{r['residue']:+.4e}".replace("-", "−", 1 if r["residue"] < 0 else 0) for r in residues["residues"]
    ]
    (q,) = residues["quartets"]
    quotes.append(f"±{q['approximation_hz']['re']:.3f} ± {q['approximation_hz']['im']:.3f}j Hz")
    quotes.append(f"{q['relative_error_u']:.1e} in u, {100 * q['relative_error_re_s']:.1f} % in Re s")
    for plant in data["xy_plants"]:
        quotes += [_zero(z) for z in plant["rhp_zeros_hz"] if z["im"] > 0]
        quotes += [] if plant["max_band_hz"] is None else [f"{plant['max_band_hz']:.2f}"]
    return quotes


def test_the_docs_page_quotes_what_the_library_computes(results):
    # docs/beyond-the-paper.md quotes the report's numbers; the other tests here check those against the
    # library, so the page cannot drift from it
    page = (ROOT / "docs" / "beyond-the-paper.md").read_text(encoding="utf-8")
    quotes = _beam_mass_quotes(results) + _rotating_quotes(results) + _control_quotes(results)
    missing = [q for q in quotes if q not in page]
    assert not missing, f"docs/beyond-the-paper.md does not quote {missing}"
    for figure in ("beam-mass-map", "fe-map", "beams-map", "band-limit-map"):
        assert f"(beyond-{figure}.png)" in page and (ROOT / "docs" / f"beyond-{figure}.png").is_file()
