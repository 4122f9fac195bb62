"""The bending modulus of wide blades from solid finite elements
(flexnet.checks.fe.solid_blade): the cached study, a few cases rerun live,
the two exact limits of pure bending, and the table of docs/theory.md.

Every figure and tolerance here is from docs/theory.md, "The bending modulus
of wide blades", whose numbers ``python benchmarks/wide_blade_modulus.py``
regenerates into flexnet/paper/cached/wide_blade_modulus.json.  The live
cases were measured on this code (OpenSeesPy 3.7.1.2, UmfPack); the whole
file runs in about 20 s on two cores.
"""

from __future__ import annotations

import json
import re
from dataclasses import asdict, replace

import pytest

from flexnet.checks.fe.solid_blade import (
    DELTA_OVER_L,
    MESH,
    Mesh,
    guided_blade_modulus,
    pure_bending_modulus,
)

from .conftest import ROOT
from .test_fe_crosscheck import needs_opensees

pytestmark = [pytest.mark.fe, needs_opensees]

CACHE = ROOT / "flexnet" / "paper" / "cached" / "wide_blade_modulus.json"
THEORY = ROOT / "docs" / "theory.md"
SECTION = "### The bending modulus of wide blades"

#: The steel blade of the study [SI] (docs/theory.md).
E, NU, LENGTH, THICKNESS = 210e9, 0.3, 50e-3, 0.5e-3
PLATE = 1 / (1 - NU**2)

#: A rerun on the table's own mesh reproduces the cache: the linear solve is
#: deterministic and its equilibrium residual is ~1e-8 (the cache's
#: ``equilibrium``), so 1e-6 allows round-off on another machine and catches
#: any change of mesh, boundary conditions or element.
REPRODUCE = 1e-6
#: The pure-bending limits are exact for the 20-node brick (its quadratic
#: field holds the Saint-Venant solution, curl included): measured within
#: 1.2e-8 on one element up H/2 and 3e-8 in the cache; 1e-6 as the brief's bound.
EXACT = 1e-6
#: The same H/L at another thickness: H = 25 mm, L = 50 mm at T = 0.25, 0.5
#: and 1 mm agree within 0.103 % in the cache (docs/theory.md: "within 0.1 %");
#: the live T = 1 mm differs from the T = 0.5 mm table row by -0.077 %.
SAME_H_OVER_L = 1.1e-3
#: At H/L = 0.2, T = 1 mm on the default mesh is measured -0.31 % from the
#: table's T = 0.5 mm row (-0.32 % with 160 elements along L): "0.3 % below" in
#: docs/theory.md.  0.4 % bounds it; the same-H/T row (H/L = 0.1) is 1.4 % away.
SAME_H_OVER_L_02 = 4e-3
#: H/T = 80 on a mesh 4 times coarser up the height (4 elements up H/2, not
#: 16) is measured +0.0895 % above the cache (a coarser mesh is stiffer: every
#: refinement of the study lowers E_eff), so it must land in (0, 0.1 %).
COARSE = 1e-3
COARSE_MESH = replace(MESH, across_size=5e-3)
#: One element up H/2 and through T, two along the half strip: pure bending needs no more.
TINY_MESH = Mesh(through=1, along=2, along_ratio=1.0, across_size=1.0, across_ratio=1.0)


@pytest.fixture(scope="module")
def cache() -> dict:
    return json.loads(CACHE.read_text(encoding="utf-8"))


def _row(cache: dict, h_over_t: float) -> dict:
    (row,) = [r for r in cache["table"] if r["H_over_T"] == pytest.approx(h_over_t)]
    return row


def _guided(height: float, thickness: float = THICKNESS, mesh: Mesh = MESH):
    return guided_blade_modulus(LENGTH, height, thickness, modulus=E, nu=NU, mesh=mesh)


# --- (a) the cached study --------------------------------------------------------


def test_the_cache_was_computed_with_this_model(cache):
    settings = cache["settings"]
    assert settings["mesh"] == asdict(MESH)
    assert (settings["E_Pa"], settings["nu"], settings["L_m"], settings["T_m"]) == (E, NU, LENGTH, THICKNESS)
    assert settings["delta_over_L"] == DELTA_OVER_L
    assert cache["regenerate"] == "python benchmarks/wide_blade_modulus.py"
    assert [r["H_over_T"] for r in cache["table"]] == pytest.approx(
        [1, 2, 4, 6, 10, 15, 20, 30, 40, 50, 60, 80]
    )


def test_the_modulus_rises_strictly_with_the_height(cache):
    ratios = [r["E_eff_over_E"] for r in sorted(cache["table"], key=lambda r: r["H_mm"])]
    assert all(b > a for a, b in zip(ratios, ratios[1:])), ratios


def test_every_blade_lies_between_young_and_the_plate_modulus(cache):
    assert cache["plate_factor"] == pytest.approx(PLATE, rel=1e-15)
    for row in cache["table"]:
        assert 1 < row["E_eff_over_E"] < PLATE, row
        assert row["E_eff_over_plate"] == pytest.approx(row["E_eff_over_E"] / PLATE, rel=1e-12)
        assert row["equilibrium"] < 1e-6


def test_the_paper_table3_blade(cache):
    # docs/theory.md: E_eff = 1.0845 E = 0.9664 E/(1-nu^2); k = 7859, 8524, 8820 N/m
    t3 = cache["table3_blade"]
    assert (t3["E"], t3["nu"], t3["L"], t3["H"], t3["T"]) == (69e9, 0.33, 47.5e-3, 25e-3, 0.625e-3)
    assert t3["E_eff_over_E"] == pytest.approx(1.0845, abs=5e-5)
    assert t3["E_eff_over_plate"] == pytest.approx(0.9664, abs=5e-5)
    k = t3["parallelogram_k_N_per_m"]
    inertia = t3["H"] * t3["T"] ** 3 / 12
    assert k["plain"] == pytest.approx(24 * t3["E"] * inertia / t3["L"] ** 3, rel=1e-12)
    assert k["plate"] == pytest.approx(k["plain"] / (1 - t3["nu"] ** 2), rel=1e-12)
    assert k["solid_fe"] == pytest.approx(k["plain"] * t3["E_eff_over_E"], rel=1e-12)
    assert [round(k[n]) for n in ("plain", "solid_fe", "plate")] == [7859, 8524, 8820]
    assert round(1 - k["solid_fe"] / k["plate"], 3) == 0.034  # "3.4 % softer"
    assert round(1 - (k["solid_fe"] / k["plate"]) ** 0.5, 3) == 0.017  # "about 1.7 % lower"


def test_the_cached_mesh_element_and_limit_checks(cache):
    # docs/theory.md: refinement moves E_eff by 0.032 % at most; SSPbrick within
    # 0.026 %; stdBrick shear-locks by +15 %; the pure-bending limits to 3e-8.
    assert max(r["largest"] for r in cache["refinement"]) < 3.2e-4
    for row in cache["elements"]:
        if row["element"] == "SSPbrick":
            assert abs(row["relative_to_20NodeBrick"]) < 2.7e-4, row
        else:
            assert row["relative_to_20NodeBrick"] == pytest.approx(0.15, abs=0.01), row
    for row in cache["pure_bending"]:
        assert row["E_eff_over_E"] == pytest.approx(row["exact"], rel=3e-8), row


def test_the_table_of_the_theory_page_is_the_cache(cache):
    text = THEORY.read_text(encoding="utf-8")
    section = text.split(SECTION, 1)[1].split("\n## ", 1)[0]
    rows = re.findall(r"^\| (\d+) \| ([\d.]+) \| ([\d.]+) \| ([\d.]+) \|$", section, flags=re.M)
    assert len(rows) >= 6
    for h_over_t, h_over_l, over_e, over_plate in rows:
        row = _row(cache, float(h_over_t))
        assert float(h_over_l) == pytest.approx(row["H_over_L"], abs=5e-3)
        assert float(over_e) == pytest.approx(row["E_eff_over_E"], abs=5.1e-5)
        assert float(over_plate) == pytest.approx(row["E_eff_over_plate"], abs=5.1e-5)
    t3 = cache["table3_blade"]
    for figure in (f"{t3['E_eff_over_E']:.4f} E", f"{t3['E_eff_over_plate']:.4f} E/(1 − ν²)"):
        assert figure in section


# --- (b) live reruns against the cache ----------------------------------------------


def test_a_narrow_blade_reproduces_the_cache(cache):
    row = _row(cache, 1)
    r = _guided(0.5e-3)
    assert r.dofs == row["dofs"]
    assert r.ratio == pytest.approx(row["E_eff_over_E"], rel=REPRODUCE)
    assert r.plate_ratio == pytest.approx(row["E_eff_over_plate"], rel=REPRODUCE)
    assert r.modulus == pytest.approx(E * row["E_eff_over_E"], rel=REPRODUCE)
    assert r.equilibrium < 1e-6


def test_the_widest_blade_on_a_coarser_mesh_converges_to_the_cache(cache):
    row = _row(cache, 80)
    r = _guided(40e-3, mesh=COARSE_MESH)
    assert 0 < r.ratio / row["E_eff_over_E"] - 1 < COARSE, r.ratio


# --- (c) the exact limits of pure bending ---------------------------------------------


@pytest.mark.parametrize("height", [0.5e-3, 40e-3], ids=["H/T=1", "H/T=80"])
@pytest.mark.parametrize("held", [False, True], ids=["free", "held"])
def test_pure_bending_gives_young_free_and_the_plate_modulus_held(height, held):
    r = pure_bending_modulus(LENGTH, height, THICKNESS, modulus=E, nu=NU, restrain_curl=held, mesh=TINY_MESH)
    assert r.ratio == pytest.approx(PLATE if held else 1.0, rel=EXACT)
    assert r.plate_ratio == pytest.approx(1.0 if held else 1 / PLATE, rel=EXACT)
    assert r.equilibrium < 1e-9


# --- (d) the transition follows H/L, not H/T -----------------------------------------


def test_the_same_h_over_l_at_another_thickness_gives_the_same_modulus(cache):
    rows = {r["T_mm"]: r["E_eff_over_E"] for r in cache["same_H_over_L"]["rows"]}
    assert max(rows.values()) / min(rows.values()) - 1 < SAME_H_OVER_L
    # live: T = 1 mm (H/T = 25), its elements of the same shape as the table's (40 along L)
    r = _guided(25e-3, thickness=1e-3, mesh=replace(MESH, along=40))
    assert r.ratio == pytest.approx(rows[1.0], rel=REPRODUCE)
    assert abs(r.ratio / _row(cache, 50)["E_eff_over_E"] - 1) < SAME_H_OVER_L
    # ... while the table's blades of about the same H/T (20 and 30, at H/L = 0.2
    # and 0.3) are 1.6 % to 2.9 % away: H/T does not decide it
    for h_over_t in (20, 30):
        assert abs(_row(cache, h_over_t)["E_eff_over_E"] / r.ratio - 1) > 10 * SAME_H_OVER_L


def test_at_h_over_l_one_fifth_a_thicker_blade_follows_h_over_l(cache):
    r = _guided(10e-3, thickness=1e-3)  # H/T = 10, H/L = 0.2
    same_h_over_l = _row(cache, 20)["E_eff_over_E"]  # T = 0.5 mm, H/L = 0.2
    same_h_over_t = _row(cache, 10)["E_eff_over_E"]  # T = 0.5 mm, H/L = 0.1
    assert abs(r.ratio / same_h_over_l - 1) < SAME_H_OVER_L_02, r.ratio
    assert abs(r.ratio / same_h_over_t - 1) > 3 * SAME_H_OVER_L_02, r.ratio  # measured 1.4 %


def test_a_mesh_or_blade_that_is_not_one_is_refused():
    with pytest.raises(ValueError, match="element must be one of"):
        Mesh(element="bbarBrick")
    with pytest.raises(ValueError, match="at least 1"):
        Mesh(along=0)
    with pytest.raises(ValueError, match="-1 < nu < 0.5"):
        _guided(10e-3, thickness=-1e-3)
