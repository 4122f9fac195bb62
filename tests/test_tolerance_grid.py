"""P(CNMP) over a grid of two operating-point parameters (`flexnet tolerance` with
`--operating` twice, :func:`flexnet.studies.tolerance_grid`), the XY stage's X
operating point `Xmso`, and the cached workspace map of `flexnet reproduce`
(flexnet/paper/cached/workspace_tolerance.json).

Grid results are compared with the one-parameter study at the same operating
point and seed: the draws are the same (common random numbers), so the counts
must agree exactly.  The two only differ in how each equilibrium is found
(continued along the grid against solved from rest), which agrees to the
solver's tolerance; a sample would have to sit within that of a CNMP boundary
to be classified differently, and none does on these grids.
"""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys

import numpy as np
import pytest

import flexnet
from flexnet import analysis
from flexnet.studies import ToleranceOptions, tolerance, tolerance_grid

from .conftest import ROOT, XY_STAGE

CACHE = ROOT / "flexnet" / "paper" / "cached" / "workspace_tolerance.json"
#: Table 2 row 2 of the paper: Ymso = 4.88 % and the secondary-mass deviations
#: (docs/paper-comparison.md, "Table 2: the XY stage").
ROW2 = {
    "Ymso": 0.0488,
    "dma": -0.0816,
    "dmb": 0.1310,
    "dmc": 0.0857,
    "dmd": -0.1321,
    "dme": -0.1324,
    "dmf": 0.0066,
    "dmg": -0.0480,
    "dmh": -0.1312,
}
#: Its CNMP zeros s/2π [Hz], ±0.63 ± 164.93j (docs/paper-comparison.md, Table 2, row 2).
ROW2_CNMP_HZ = 0.63 + 164.93j
GRID = {"Xmso": [-0.04, 0.0, 0.03], "Ymso": [0.0, 0.02, 0.05]}
OPTIONS = ToleranceOptions(mass_sigma=0.02, samples=120, seed=7)


@pytest.fixture(scope="module")
def xy():
    return flexnet.load(XY_STAGE)


@pytest.fixture(scope="module")
def grid_fx(xy):
    return tolerance_grid(xy, "Fx", "Xms", GRID, OPTIONS)


# ------------------------------------------------------------------ Xmso
def _without_xmso() -> flexnet.Mechanism:
    """xy_stage.yaml as it was before Xmso: ms.x free, no Xmso parameter."""
    lines = XY_STAGE.read_text(encoding="utf-8").splitlines()
    kept = [ln for ln in lines if not ln.strip().startswith(("Xmso:", "- {coordinate: ms.x"))]
    assert len(kept) == len(lines) - 2
    return flexnet.loads("\n".join(kept), name="xy_stage")


def test_xmso_zero_leaves_the_table2_row_unchanged():
    before = _without_xmso().with_parameters(**ROW2)
    assert "Xmso" not in before.parameters
    for after in (flexnet.load(XY_STAGE, **ROW2), flexnet.load(XY_STAGE, Xmso=0.0, **ROW2)):
        old, new = before.linearize(), after.linearize()
        np.testing.assert_allclose(new.K, old.K, rtol=0, atol=1e-12 * np.abs(old.K).max())
        np.testing.assert_allclose(new.M, old.M, rtol=0, atol=1e-12 * np.abs(old.M).max())
        z_old, z_new = analysis.zeros(old, "Fx", "Xms"), analysis.zeros(new, "Fx", "Xms")
        assert z_new.classes == z_old.classes and z_new.classes["CNMP"] == 2
        np.testing.assert_allclose(np.sort_complex(z_new.u), np.sort_complex(z_old.u), rtol=1e-10)
        hz = z_new.zeros_hz
        assert hz[(hz.real > 0) & (hz.imag > 0)].tolist() == [pytest.approx(ROW2_CNMP_HZ, abs=0.006)]
        assert after.operating_point().holding_forces["ms.x"] == pytest.approx(0.0, abs=1e-12)


def test_xmso_moves_the_motion_stage_in_x_held_by_fx(xy):
    L = xy.parameters["L"]
    for x in (0.001, 0.03, -0.045):
        op = xy.with_parameters(Xmso=x).operating_point()
        q = dict(zip(op.coordinates, op.q))
        assert q["ms.x"] == pytest.approx(x * L, rel=1e-12)
        assert q["ms.y"] == pytest.approx(0.0, abs=1e-15)
        # the stage is the same turned by 90°: Fx holds Xmso as Fy holds Ymso
        along_y = xy.with_parameters(Ymso=x).operating_point().holding_forces["ms.y"]
        assert op.holding_forces["ms.x"] == pytest.approx(along_y, rel=1e-9)
        assert np.sign(op.holding_forces["ms.x"]) == np.sign(x)
    # Fx moves xl, xr and the motion stage in X: DPFMs e, f (to ground) and c, d (to
    # yb, yt) bend, two parallelograms k in series each: 4 · k/2 = 2k in all
    small = 0.001 * L
    force = xy.with_parameters(Xmso=0.001).operating_point().holding_forces["ms.x"]
    assert force == pytest.approx(2 * xy.parameters["k"] * small, rel=1e-3)


# ------------------------------------------------------------------ the grid study
def test_each_grid_point_equals_the_one_parameter_tolerance(xy, grid_fx):
    assert grid_fx.shape == (3, 3) and grid_fx.operating_params == ["Xmso", "Ymso"]
    for i, x in enumerate(GRID["Xmso"]):
        line = tolerance(xy.with_parameters(Xmso=x), "Fx", "Xms", "Ymso", GRID["Ymso"], OPTIONS)
        np.testing.assert_array_equal(grid_fx.counts[i], line.counts)
        np.testing.assert_array_equal(grid_fx.lower[i], line.lower)
        np.testing.assert_array_equal(grid_fx.upper[i], line.upper)
    assert np.all(grid_fx.counts[:, 0] == 0) and np.all(grid_fx.counts[:, 1:] > 0)  # the grid crosses CNMP


def test_the_other_channel_and_small_chunks_give_the_same_counts(xy):
    """Fy → Yms, with chunks smaller than a point's samples (a point split across chunks)."""
    grid = {"Ymso": [0.0, 0.03], "Xmso": [0.0, 0.05]}
    t = tolerance_grid(xy, "Fy", "Yms", grid, OPTIONS, chunk_size=50)
    for i, y in enumerate(grid["Ymso"]):
        line = tolerance(xy.with_parameters(Ymso=y), "Fy", "Yms", "Xmso", grid["Xmso"], OPTIONS)
        np.testing.assert_array_equal(t.counts[i], line.counts)
    assert t.counts[0, 0] == 0 and t.counts[:, 1].min() > 0


def test_a_grid_of_one_parameter_is_the_tolerance_line(xy):
    values = [0.0, 0.025, 0.05]
    one = tolerance(xy, "Fx", "Xms", "Ymso", values, OPTIONS).counts
    line = tolerance_grid(xy, "Fx", "Xms", {"Ymso": values}, OPTIONS).line()
    assert line.operating_param == "Ymso"
    np.testing.assert_array_equal(line.counts, one)


def test_stiffness_deviations_on_a_grid_equal_the_one_parameter_tolerance(xy):
    """Structural samples (one equilibrium per sample and point) take the same draws."""
    options = ToleranceOptions(mass_sigma=0.02, stiffness_sigma=0.02, samples=12, seed=5)
    grid = {"Xmso": [0.0, 0.03], "Ymso": [0.05]}
    t = tolerance_grid(xy, "Fx", "Xms", grid, options)
    for i, x in enumerate(grid["Xmso"]):
        line = tolerance(xy.with_parameters(Xmso=x), "Fx", "Xms", "Ymso", grid["Ymso"], options)
        np.testing.assert_array_equal(t.counts[i], line.counts)
    assert t.counts.min() > 0
    with pytest.raises(flexnet.ModelError, match="local backend"):
        tolerance_grid(xy, "Fx", "Xms", grid, options, backend="dask")


def test_the_grid_refuses_a_parameter_that_is_not_an_operating_point(xy):
    with pytest.raises(flexnet.ModelError, match="`dma` is not an operating-point parameter"):
        tolerance_grid(xy, "Fx", "Xms", {"Ymso": [0.0], "dma": [0.0]}, OPTIONS)


@pytest.mark.skipif(
    importlib.util.find_spec("distributed") is None,
    reason="dask.distributed is not installed (the optional `dask` extra)",
)
def test_dask_backend_gives_the_same_grid(xy):
    from dask.distributed import Client, LocalCluster

    grid = {"Xmso": [0.0, 0.04], "Ymso": [0.02, 0.05]}
    options = ToleranceOptions(mass_sigma=0.02, samples=60, seed=3)
    local = tolerance_grid(xy, "Fx", "Xms", grid, options, chunk_size=8)
    with (
        LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster,
        Client(cluster) as client,
    ):  # 30 chunks: more than the window of chunks kept in flight
        remote = tolerance_grid(xy, "Fx", "Xms", grid, options, backend="dask", client=client, chunk_size=8)
    np.testing.assert_array_equal(remote.counts, local.counts)
    assert local.counts.min() > 0


# ------------------------------------------------------------------ CLI
ARGS = ("tolerance", XY_STAGE, "--input", "Fx", "--output", "Xms", "--mass-sigma", "0.02", "--samples", "120")
ARGS = (*ARGS, "--seed", "7")


def test_cli_two_operating_nest_in_the_order_given(run_json, xy, grid_fx):
    data = run_json(*ARGS, "--operating", "Ymso=0:0.05:3", "--operating", "Xmso=-0.04:0.03:2")
    assert data["operating_params"] == ["Ymso", "Xmso"]
    assert data["operating_values"] == [[0.0, 0.025, 0.05], [-0.04, 0.03]]
    for key in ("probability", "lower", "upper", "counts"):
        assert np.shape(data[key]) == (3, 2), key
    assert data["units"] == {"operating_values": ["", ""]}
    assert {"samples", "confidence", "mass_sigma", "seed", "notes", "elapsed_s", "plot"} <= set(data)
    assert "operating_param" not in data
    # outer = Ymso: column 0 is Xmso = -0.04, the first row of grid_fx (Ymso 0, 0.02, 0.05 there)
    assert data["counts"][0][0] == grid_fx.counts[0, 0] == 0
    assert data["counts"][2][0] == grid_fx.counts[0, 2]
    assert data["probability"][2][1] == grid_fx.probability[2, 2]
    assert all(
        lo <= p <= hi
        for row in zip(data["lower"], data["probability"], data["upper"])
        for lo, p, hi in zip(*row)
    )


def test_cli_one_operating_keeps_its_keys(run_json):
    data = run_json(*ARGS, "--operating", "Ymso=0:0.05:3")
    assert data["operating_param"] == "Ymso" and "operating_params" not in data
    assert np.shape(data["probability"]) == (3,)


def test_cli_two_operating_text_and_map(run_cli, tmp_path):
    png = tmp_path / "map.png"
    code, out, err = run_cli(
        *ARGS, "--operating", "Xmso=-0.04:0.04:3", "--operating", "Ymso=0:0.05:3", "--plot", png
    )
    assert code == 0, err
    assert "rows Xmso [-], columns Ymso [-]" in out
    assert "largest P(CNMP)" in out and len(out.splitlines()) == 6
    assert png.stat().st_size > 10_000


@pytest.mark.parametrize(
    "operating, says",
    [
        (["Ymso=0:0.05:2", "Ymso=0:0.02:2"], "`Ymso` given twice"),
        (["Ymso=0:0.05:2", "Xmso=0:0.02:2", "Xmso=0:0.01:2"], "give it once, or twice"),
        (["Ymso=0:0.05:2", "dma=0:0.02:2"], "`dma` is not an operating-point parameter"),
        (["Ymso=0:0.05:2", "nope=0:0.02:2"], "no parameter `nope`"),
    ],
    ids=["twice", "three", "not-operating", "unknown"],
)
def test_cli_operating_errors_exit_2_naming_the_flag(run_cli, operating, says):
    flags = [a for o in operating for a in ("--operating", o)]
    code, out, err = run_cli(*ARGS, *flags)
    assert code == 2
    assert "--operating" in err and says in err
    assert "Traceback" not in err and out == ""


# ------------------------------------------------------------------ the cached map
@pytest.fixture(scope="module")
def cache():
    return json.loads(CACHE.read_text(encoding="utf-8"))


def test_the_cache_is_the_map_of_the_brief(cache):
    from flexnet.paper.workspace_tolerance import GRID as PAPER_GRID

    s = cache["settings"]
    assert s["operating_params"] == ["Xmso", "Ymso"] and s["samples"] == 1000
    assert [len(v) for v in s["operating_values"]] == [41, 41]
    assert s["operating_values"][0][0] == -0.05 and s["operating_values"][1][-1] == 0.05
    np.testing.assert_allclose(s["operating_values"], list(PAPER_GRID.values()), rtol=0, atol=1e-15)
    assert [(c["input"], c["output"]) for c in cache["channels"]] == [("Fx", "Xms"), ("Fy", "Yms")]
    assert all(np.shape(c["counts"]) == (41, 41) for c in cache["channels"])
    assert cache["regenerate"] == "python benchmarks/workspace_tolerance_study.py"


@pytest.mark.parametrize("channel", [0, 1])
def test_cached_points_equal_fresh_ones(cache, xy, channel):
    from flexnet.paper.workspace_tolerance import workspace_options

    c = cache["channels"][channel]
    x, y = (np.asarray(v) for v in cache["settings"]["operating_values"])
    i, j = 33, 8  # Xmso = 3 %, Ymso = −3 %
    fresh = tolerance(
        xy.with_parameters(Xmso=float(x[i])),
        c["input"],
        c["output"],
        "Ymso",
        [y[j], y[20]],
        workspace_options(),
    )
    assert fresh.counts.tolist() == [c["counts"][i][j], c["counts"][i][20]]


def test_reproduce_shows_the_cached_map_without_recomputing_it(cache):
    from flexnet.paper.workspace_tolerance import workspace_tolerance_section

    section = workspace_tolerance_section()
    assert section.key == "workspace_tolerance" and section.data["cached"]
    assert "python benchmarks/workspace_tolerance_study.py" in section.note
    fx = section.data["findings"]["Fx→Xms"]
    counts = np.asarray(cache["channels"][0]["counts"])
    assert fx["largest"] == counts.max() / 1000
    assert f"largest {100 * fx['largest']:.1f} %" in section.note


def test_the_docs_page_quotes_the_cached_map(cache):
    from flexnet.paper.workspace_tolerance import map_findings, maps_from_cache

    page = (ROOT / "docs" / "beyond-the-paper.md").read_text(encoding="utf-8")
    section = page.split("## 5. P(CNMP) over the workspace", 1)[1]
    findings = map_findings(maps_from_cache(cache))
    quotes = [f"{cache['wall_time_s']:.0f} s for both channels", "(workspace-tolerance.png)"]
    for key in ("Fx→Xms", "Fy→Yms"):
        f = findings[key]
        low, high = f["largest_interval"]
        quotes += [f"{100 * f['largest']:.1f} %", f"{100 * low:.1f}–{100 * high:.1f} %"]
        quotes += [f"{100 * f['mean_opposite_signs']:.1f} %", f"{100 * f['mean_same_signs']:.1f} %"]
        quotes += [f"at most {100 * f['rotation_180']:.1f}"]
    quotes += [f"{100 * findings['Fx→Xms']['share_above_half']:.1f} %"]
    quotes += [f"{100 * findings['swapped']['mean']:.1f} points on average"]
    missing = [q for q in quotes if q not in section]
    assert not missing, f"docs/beyond-the-paper.md, section 5, does not quote {missing}"
    assert (ROOT / "docs" / "workspace-tolerance.png").stat().st_size > 50_000


def test_benchmark_smoke_run():
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "workspace_tolerance_study.py"), "--smoke"],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    assert "Fx → Xms: P(CNMP)" in done.stdout and "wall time" in done.stdout
