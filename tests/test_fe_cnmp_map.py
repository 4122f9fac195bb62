"""The cached FE CNMP map of the SR4DOF (flexnet/paper/cached/fe_cnmp_sr4dof.json).

Written by benchmarks/fe_cnmp_map.py (1.5-7 minutes), read by
flexnet.paper.fe_cache.cached_cnmp_map; these tests check the file's consistency,
recompute a few of its points and the cheap lumped maps, and compare its band
edges with the independent figures recorded in docs/validation-fe.md ("The FE
CNMP map").  The whole FE map is never recomputed here.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import flexnet

from .conftest import ROOT, SR4DOF
from .test_fe_beam_mass import BEAM_MASS, RHO
from .test_fe_crosscheck import needs_opensees

pytestmark = pytest.mark.fe

CACHE = Path(flexnet.__file__).parent / "paper" / "cached" / "fe_cnmp_sr4dof.json"
#: Independent figures (docs/validation-fe.md): at dm23 = 2 % the CNMP band
#: runs Y1o ≈ 4.25-8.5 % with beam mass, 3.5-7.5 % without, both given as the
#: first and last in-band points of a 0.25 % grid in Y1o.
INDEPENDENT_BANDS = {"fe": (0.0425, 0.085), "lumped_massless": (0.035, 0.075)}
#: The lumped model with beam mass has the beam FE's band (the first figure).
INDEPENDENT_BANDS["lumped_with_beam_mass"] = INDEPENDENT_BANDS["fe"]
INDEPENDENT_GRID = 0.0025


@pytest.fixture(scope="module")
def cache() -> dict:
    from flexnet.paper.fe_cache import cached_cnmp_map

    data = cached_cnmp_map()
    assert data == json.loads(CACHE.read_text())  # the package data is the checkout's file
    return data


def _zeros(point: dict) -> np.ndarray:
    return np.array([complex(z["re"], z["im"]) for z in point["zeros_hz"]])


def _point(cache: dict, y1o: float, dm23: float) -> dict:
    return next(p for p in cache["points"] if math.isclose(p["Y1o"], y1o) and math.isclose(p["dm23"], dm23))


def test_the_cache_covers_the_requested_grid_and_settings(cache):
    settings = cache["settings"]
    assert settings["mechanism"] == "mechanisms/sr4dof.yaml"
    assert (settings["input"], settings["output"]) == ("P", "X1")
    assert settings["parameters"] == {"rho": RHO} and settings["massless"] == {"rho": 0.0}
    assert settings["beam_mass_kg"] == pytest.approx(BEAM_MASS, rel=1e-12)  # 4.0 g per parallelogram
    assert settings["elements_per_beam"] == 32 and settings["band_factor"] == 2.0
    np.testing.assert_allclose(cache["axes"]["Y1o"], np.linspace(0, 0.1, 21), atol=1e-15)
    np.testing.assert_allclose(cache["axes"]["dm23"], np.linspace(-0.05, 0.05, 11), atol=1e-15)
    assert len(cache["points"]) == 21 * 11


def test_every_cached_count_is_that_of_its_band_zeros(cache):
    # A CNMP zero has Re s > 0 and Im s ≠ 0; every listed zero is in the band.
    for point in cache["points"]:
        z = _zeros(point)
        assert np.all(np.abs(z) < point["band_edge_hz"])
        cnmp = int(np.count_nonzero((z.real > 1e-9) & (np.abs(z.imag) > 1e-9)))
        assert point["fe_cnmp"] == cnmp, point


def test_no_cnmp_zeros_without_a_heavier_secondary_stage(cache):
    # Independent figure: none for dm23 ≤ 0, with or without beam mass.
    for point in cache["points"]:
        if point["dm23"] <= 1e-12:
            assert point["fe_cnmp"] == point["lumped_cnmp"] == point["lumped_massless_cnmp"] == 0, point


@pytest.mark.parametrize("model", sorted(INDEPENDENT_BANDS))
def test_band_edges_at_two_percent_match_the_independent_figures(cache, model):
    # Our edges are refined to 1e-4 (0.01 % of L); placed on the reference's
    # 0.25 % grid they give exactly its first and last in-band points.
    ((low, high),) = cache["band_edges"]["0.02"][model]
    first = math.ceil(low / INDEPENDENT_GRID - 1e-9) * INDEPENDENT_GRID
    last = math.floor(high / INDEPENDENT_GRID + 1e-9) * INDEPENDENT_GRID
    assert (first, last) == pytest.approx(INDEPENDENT_BANDS[model], abs=1e-12)


def test_the_lumped_model_with_beam_mass_has_the_fe_map(cache):
    # Measured: the same CNMP state at all 231 points, and band edges within
    # 1e-4 (0.01 % of L, one bisection bracket) of the FE's at dm23 = 1, 2, 5 %;
    # the massless lumped map differs at 13 points, its edges by up to 0.84 % of L.
    assert cache["disagreements"]["lumped_with_beam_mass"] == []
    assert len(cache["disagreements"]["lumped_massless"]) == 13
    tolerance = cache["settings"]["edge_tolerance"]
    for row in cache["band_edges"].values():
        (fe,), (lumped,) = row["fe"], row["lumped_with_beam_mass"]
        np.testing.assert_allclose(lumped, fe, atol=1.01 * tolerance)
        (fe_massless,), (lumped_massless,) = row["fe_massless"], row["lumped_massless"]
        np.testing.assert_allclose(lumped_massless, fe_massless, atol=2.01 * tolerance)


def test_band_edges_agree_with_the_grid(cache):
    # Every grid point inside a refined band has CNMP zeros and the grid
    # points next to it outside have none, for the FE and the lumped maps.
    values = np.array(cache["axes"]["Y1o"])
    for at, row in cache["band_edges"].items():
        for model, field in (
            ("fe", "fe_cnmp"),
            ("lumped_with_beam_mass", "lumped_cnmp"),
            ("lumped_massless", "lumped_massless_cnmp"),
        ):
            count = np.array([_point(cache, y, float(at))[field] for y in values])
            for low, high in row[model]:
                inside = (values >= low) & (values <= high)
                assert np.all(count[inside] > 0)
                below, above = values[values < low], values[values > high]
                assert below.size == 0 or count[values == below.max()][0] == 0
                assert above.size == 0 or count[values == above.min()][0] == 0


@pytest.mark.parametrize("rho, field", [(RHO, "lumped_cnmp"), (0.0, "lumped_massless_cnmp")])
def test_the_lumped_counts_are_flexnets(cache, rho, field):
    # The lumped maps are cheap: recompute them whole (flexnet.studies.cnmp_map).
    from flexnet.studies import cnmp_map

    grid = {k: np.array(v) for k, v in cache["axes"].items()}
    counts = cnmp_map(flexnet.load(SR4DOF, rho=rho), "P", "X1", grid, progress=False).cnmp
    cached = np.array([p[field] for p in cache["points"]]).reshape(counts.shape)
    np.testing.assert_array_equal(counts, cached)


@needs_opensees
@pytest.mark.parametrize(
    "y1o, dm23",
    [(0.05, 0.05), (0.04, 0.02), (0.085, 0.02)],  # inside both; lumped only; FE only
)
def test_recomputed_points_match_the_cache(cache, y1o, dm23):
    # The FE zeros come from the diagonally scaled pencil: OpenBLAS's kernels
    # agree on them to ~1e-9 relative (docs/validation-fe.md); 1e-7 leaves room.
    from flexnet.checks.fe.maps import fe_point_zeros

    point = _point(cache, y1o, dm23)
    z = fe_point_zeros(flexnet.load(SR4DOF, rho=RHO), "P", "X1", {"Y1o": y1o, "dm23": dm23})
    assert z.cnmp == point["fe_cnmp"]
    assert z.band_edge_hz == pytest.approx(point["band_edge_hz"], rel=1e-12)
    key = lambda s: (round(s.imag, 3), round(s.real, 3))  # noqa: E731
    np.testing.assert_allclose(sorted(z.zeros_hz, key=key), sorted(_zeros(point), key=key), rtol=1e-7)


@needs_opensees
def test_the_map_script_runs_and_writes_its_cache(tmp_path):
    out = tmp_path / "map.json"
    done = subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "fe_cnmp_map.py"),
            "--smoke",
            "--out",
            str(out),
            "--plot",
            "none",
        ],
        capture_output=True,
        text=True,
        timeout=600,  # a guard against a hang, not a speed check
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    data = json.loads(out.read_text())
    assert len(data["points"]) == 6 and set(data["band_edges"]) == {"0.05"}
    assert "wall time" in done.stdout and "CNMP band edges" in done.stdout and "regenerate" in done.stdout
    assert set(data["disagreements"]) == {"lumped_massless", "lumped_with_beam_mass"}
    assert set(data["band_edges"]["0.05"]) == {
        "fe",
        "fe_massless",
        "lumped_with_beam_mass",
        "lumped_massless",
    }
