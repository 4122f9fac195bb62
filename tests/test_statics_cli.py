"""The design-statics commands (`statics`, `range`, `stiffness`, `buckling`) and
the static sweep behind `statics --grid`: their JSON contracts, units, user
errors (exit 2, one message) and the interrupt/resume of a static sweep."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import flexnet
from flexnet.errors import ModelError
from flexnet.model.stresses import element_stresses
from flexnet.studies.statics import StaticsInterrupted, StaticsResult, static_sweep

from .conftest import SR4DOF

DATA = Path(__file__).parent / "data"
FREE = DATA / "leaf_guide_free.yaml"
PIVOT = DATA / "pivot.yaml"
GUIDE = "leaf_guide"


# ---------------------------------------------------------------- statics, one state
def test_statics_json_of_one_state_is_the_python_result(run_json):
    data = run_json("statics", GUIDE)
    mech = flexnet.load(GUIDE)
    op = mech.operating_point()
    stresses = element_stresses(mech.assembly, op)
    assert data["coordinates"] == op.coordinates
    assert data["displacements"] == pytest.approx(op.displacements)
    assert data["holding_forces"] == pytest.approx(op.holding_forces)
    assert set(data["elements"]) == {"leaves.1", "leaves.2"}
    for name, entry in data["elements"].items():
        assert entry["axial_force_n"] == pytest.approx(stresses[name].axial_force_n)
        assert entry["max_stress_pa"] == pytest.approx(stresses[name].max_stress_pa)
        assert entry["safety_factor"] == pytest.approx(600e6 / stresses[name].max_stress_pa)
    assert data["units"] == {"stage.x": "m", "stage.y": "m", "stage.theta": "rad"}


def test_statics_text_names_units_and_the_smallest_safety_factor(run_cli):
    code, out, _ = run_cli("statics", GUIDE, "--strength", "300MPa")
    assert code == 0
    assert "largest stress [MPa], strength [MPa], safety factor [-]" in out
    assert "smallest safety factor: 4.72" in out  # 300 MPa / 63.54 MPa


def test_an_unknown_stress_is_null_and_said(run_cli, run_json):
    data = run_json("statics", SR4DOF)
    assert all(e["max_stress_pa"] is None for e in data["elements"].values())
    code, out, _ = run_cli("statics", SR4DOF)
    assert "not known" in out and "give the beams' section" in out


def test_a_moment_holds_a_rotation_in_its_own_unit(run_cli, run_json):
    code, out, _ = run_cli("statics", PIVOT)
    assert "rotor.theta +10.000000 mrad" in out and "N m" in out
    assert run_json("statics", PIVOT)["units"]["rotor.theta"] == "rad"


# ---------------------------------------------------------------- statics over a grid
def test_statics_grid_json_has_axes_in_order_and_arrays_shaped_like_the_grid(run_json):
    data = run_json("statics", GUIDE, "--grid", "stroke=0:0.1:3", "--grid", "Fx=-5N:5N:2")
    assert [a["name"] for a in data["axes"]] == ["stroke", "Fx"]
    assert data["axes"][0]["values"] == pytest.approx([0.0, 0.05, 0.1])
    assert np.shape(data["displacements"]["stage.y"]) == (3, 2)
    assert np.shape(data["elements"]["leaves.1"]["max_stress_pa"]) == (3, 2)
    assert np.shape(data["holding_forces"]["stage.y"]) == (3, 2)
    y = np.array(data["displacements"]["stage.y"])
    assert y[:, 0] == pytest.approx([0.0, 0.05 * 0.05, 0.1 * 0.05])  # the prescribed stroke·L
    assert data["axis_units"] == {"stroke": "", "Fx": "N"}


def test_the_grid_equals_one_state_at_each_point(run_json):
    data = run_json("statics", GUIDE, "--grid", "stroke=0.02:0.06:3")
    for k, stroke in enumerate(data["axes"][0]["values"]):
        one = run_json("statics", GUIDE, "--set", f"stroke={stroke!r}")
        assert data["holding_forces"]["stage.y"][k] == pytest.approx(
            one["holding_forces"]["stage.y"], rel=1e-9
        )
        got = data["elements"]["leaves.2"]["max_stress_pa"][k]
        assert got == pytest.approx(one["elements"]["leaves.2"]["max_stress_pa"], rel=1e-9)


def test_a_short_grid_prints_each_point_and_counts_those_beyond_the_strength(run_cli):
    code, out, _ = run_cli("statics", GUIDE, "--grid", "stroke=0:0.1:3", "--strength", "300MPa")
    assert code == 0
    rows = [line.split() for line in out.splitlines() if line.strip().startswith(("0 ", "0.05 ", "0.1 "))]
    assert [r[0] for r in rows] == ["0", "0.05", "0.1"]
    assert rows[0][2] == "0"  # the unstressed rest state, not roundoff
    # docs/validation-fe.md, "Design statics": 321.87 MPa at 5 %, 655.34 MPa at 10 %, both above 300 MPa
    assert [float(r[2]) for r in rows[1:]] == pytest.approx([321.87, 655.336], rel=1e-4)
    assert "the strength is exceeded at 2 of 3 points" in out


def test_a_point_without_equilibrium_is_null_and_counted(run_cli, run_json):
    code, out, err = run_cli("statics", GUIDE, "--grid", "stroke=0.1:0.6:3", "--json")
    data = json.loads(out)
    assert data["displacements"]["stage.y"][-1] is None  # 60 % of L: beyond the beam model
    assert any("without a static equilibrium" in n for n in data["notes"])


def test_statics_plot_of_a_prescribed_stroke(run_cli, tmp_path):
    png = tmp_path / "ld.png"
    code, out, _ = run_cli("statics", GUIDE, "--grid", "stroke=0:0.1:5", "--plot", png)
    assert code == 0 and png.stat().st_size > 10_000
    assert f"wrote {png}" in out


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--plot", "x.png"], "--plot needs a grid of one parameter"),
        (["--grid", "stroke=0:0.1:3", "--grid", "Fx=0:1:2", "--plot", "x.png"], "--plot needs a grid"),
        (["--out", "x.json"], "--out and --resume are for a grid"),
        (["--grid", "stroke=0:0.1:3", "--out", "x.nc"], "--out must end in .json"),
        (["--grid", "stroke=0:0.1:3", "--resume"], "--resume needs --out"),
        (["--grid", "nothing=0:1:3"], "no parameter `nothing`"),
        (["--grid", "L=1mm:2kg:3"], "--grid"),
        (["--strength", "7"], "must be a positive stress|"),
    ],
)
def test_statics_flag_errors_exit_2_with_one_message(run_cli, flags, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run_cli("statics", GUIDE, *flags)
    if flags == ["--strength", "7"]:  # a bare strength is SI: 7 Pa is accepted
        assert code == 0
        return
    assert code == 2 and message in err and "Traceback" not in err
    assert len(err.strip().splitlines()) == 1


# ---------------------------------------------------------------- interrupt and resume
def test_an_interrupted_static_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    mech = flexnet.load(GUIDE)
    grid = {"stroke": np.linspace(0.0, 0.15, 7), "Fx": np.array([-10.0, 0.0, 10.0])}
    whole = static_sweep(mech, grid=grid)
    path = str(tmp_path / "partial.json")

    def stop(done, total):
        if done == 8:
            raise KeyboardInterrupt

    with pytest.raises(StaticsInterrupted) as info:
        static_sweep(mech, grid=grid, checkpoint=path, on_point=stop)
    assert info.value.saved == path and info.value.done == 8
    partial = StaticsResult.load(path)
    assert not partial.complete and int(partial.done.sum()) == 8
    resumed = static_sweep(mech, grid=grid, checkpoint=path, resume=True)
    # equal to the solver's tolerance (module notes of flexnet.studies.statics):
    # displacements within 1e-12 m (2e-11 L), forces and stresses within 1e-8 relative
    np.testing.assert_allclose(resumed.data["displacements"], whole.data["displacements"], rtol=0, atol=1e-12)
    for key in ("holding_forces", "axial_force_n", "max_stress_pa"):
        scale = np.nanmax(np.abs(whole.data[key]))
        np.testing.assert_allclose(resumed.data[key], whole.data[key], rtol=0, atol=1e-8 * scale)
    assert resumed.complete


def test_resuming_a_different_sweep_is_refused(tmp_path, run_cli):
    mech = flexnet.load(GUIDE)
    path = str(tmp_path / "r.json")
    static_sweep(mech, grid={"stroke": [0.0, 0.01]}).save(path)
    with pytest.raises(ModelError, match="different static sweep"):
        static_sweep(mech, grid={"stroke": [0.0, 0.02]}, checkpoint=path, resume=True)
    code, _, err = run_cli("statics", GUIDE, "--grid", "stroke=0:0.02:2", "--out", path, "--resume")
    assert code == 2 and "different static sweep" in err


def test_a_saved_static_sweep_reads_back_equal(tmp_path):
    result = static_sweep(flexnet.load(GUIDE), grid={"stroke": [0.0, 0.05]})
    path = str(tmp_path / "s.json")
    result.save(path)
    again = StaticsResult.load(path)
    assert again.to_json()["displacements"] == result.to_json()["displacements"]
    assert again.elements == result.elements and again.prescribed == ["stage.y"]


# ---------------------------------------------------------------- range
def test_range_json_contract(run_json):
    data = run_json("range", GUIDE, "--coordinate", "stage.y")
    for side, sign in (("positive", 1), ("negative", -1)):
        limit = data[side]
        assert set(limit) >= {"displacement_m", "element", "stress_pa", "limit", "holding_force_n"}
        assert sign * limit["displacement_m"] == pytest.approx(4.5917e-3, rel=1e-4)
        assert limit["stress_pa"] == pytest.approx(600e6, rel=1e-6) and limit["limit"] == "strength"
    assert data["positive"]["element"] == "leaves.2" and data["negative"]["element"] == "leaves.1"


def test_range_of_a_rotation_is_in_rad_held_by_a_moment(run_json):
    data = run_json("range", PIVOT, "--coordinate", "rotor.theta", "--strength", "200MPa")
    assert "rotation_rad" in data["positive"] and "holding_moment_n_m" in data["positive"]
    assert data["positive"]["rotation_rad"] == pytest.approx(-data["negative"]["rotation_rad"], rel=1e-9)


def test_a_lower_strength_gives_a_smaller_range(run_json):
    full = run_json("range", GUIDE, "--coordinate", "stage.y")["positive"]["displacement_m"]
    half = run_json("range", GUIDE, "--coordinate", "stage.y", "--strength", "300MPa")["positive"]
    assert half["displacement_m"] < 0.55 * full and half["stress_pa"] == pytest.approx(300e6, rel=1e-6)


@pytest.mark.parametrize(
    "file, flags, message",
    [
        (
            GUIDE,
            ["--coordinate", "stage.y", "--strength", "3m"],
            "must be a stress (a pressure, Pa), got a length",
        ),
        (GUIDE, ["--coordinate", "stage.q"], "is not a coordinate"),
        (FREE, ["--coordinate", "stage.y"], "no element has both a known stress and a strength"),
        (SR4DOF, ["--coordinate", "1.y", "--strength", "300MPa"], "no element has both"),
    ],
)
def test_range_user_errors_exit_2(run_cli, file, flags, message):
    code, _, err = run_cli("range", file, *flags)
    assert code == 2 and message in err and "Traceback" not in err


# ---------------------------------------------------------------- stiffness
def test_stiffness_json_contract_with_units(run_json):
    data = run_json("stiffness", GUIDE, "--stage", "stage")
    assert data["coordinates"] == ["stage.x", "stage.y", "stage.theta"]
    K, C = np.array(data["stiffness"]), np.array(data["compliance"])
    assert np.allclose(K @ C, np.eye(3), atol=1e-8)
    assert data["units"]["stiffness"][1][1] == "N/m" and data["units"]["stiffness"][1][2] == "N"
    assert data["units"]["compliance"][2][2] == "rad/(N m)"


def test_stiffness_of_a_rigid_direction_is_null(run_json):
    data = run_json("stiffness", DATA / "leaf_guide_free_ideal.yaml", "--stage", "stage", "--set", "Fx=0")
    assert data["stiffness"] is None
    assert np.allclose(np.abs(data["rigid_directions"]), [[1.0, 0.0]])


def test_stiffness_of_an_unknown_stage_exits_2(run_cli):
    code, _, err = run_cli("stiffness", GUIDE, "--stage", "rotor")
    assert code == 2 and "no stage `rotor` (stages: stage)" in err


# ---------------------------------------------------------------- buckling
def test_buckling_json_contract(run_json):
    data = run_json("buckling", FREE)
    E, T, H, L = 210e9, 0.5e-3, 20e-3, 0.05
    assert data["load_factor"] == pytest.approx(2 * math.pi**2 * E * H * T**3 / 12 / L**2, rel=1e-4)
    assert data["kind"] == "bifurcation"
    assert max(data["mode"].values(), key=abs) == pytest.approx(1.0)
    assert data["critical_loads"][0]["force_n"][0] == pytest.approx(-data["load_factor"])


def test_buckling_text(run_cli):
    code, out, _ = run_cli("buckling", GUIDE, "--set", "Fx=-10N")
    assert code == 0 and "(limit point)" in out and "linearized estimate" in out


def test_buckling_without_loads_exits_2_naming_the_field(run_cli):
    code, _, err = run_cli("buckling", SR4DOF)
    assert code == 2 and "operating_point.loads" in err and "Traceback" not in err
