"""Out-of-plane motion (docs/beyond-the-paper.md, "Is out-of-plane motion
negligible?"): the classification of modes, the spatial twins of sr4dof_beams
and xy_stage_beams, the tilted actuator and the offset sensor, and the cached
study (flexnet/paper/cached/out_of_plane.json) against fresh points.

Every reference number below comes from that docs section (which quotes the
cache written by ``python benchmarks/out_of_plane_study.py``).  The cache is
checked at two operating points with the files' default sub-elements (the
cache's own setting, so the tolerances are those of the solver, not of the
discretization); the tests whose result does not depend on the sub-element
count (the input vector of a tilted actuator, the sensor's row) use 4 per
leaf to keep the operating-point solve short.
"""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
import yaml

import flexnet
from flexnet import analysis
from flexnet.format.source import read_yaml
from flexnet.studies.out_of_plane import (
    OFFSET_M,
    TILT_RAD,
    XY_CHANNELS,
    classify_modes,
    load_with_segments,
    perturbed_zeros,
    sensor_row,
    study_point,
    tilted_input,
)

from .conftest import MECHANISMS, ROOT

CACHE = ROOT / "flexnet" / "paper" / "cached" / "out_of_plane.json"
XY_3D = MECHANISMS / "xy_stage_3d.yaml"
SR4DOF_3D = MECHANISMS / "sr4dof_3d.yaml"


@pytest.fixture(scope="module")
def cache() -> dict:
    return json.loads(CACHE.read_text(encoding="utf-8"))


def _complex(pairs) -> np.ndarray:
    return np.array([complex(*p) for p in pairs])


def test_leaf_guide_at_rest_has_modes_2_to_4_out_of_plane():
    # docs/beyond-the-paper.md, "Is out-of-plane motion negligible?": leaf_guide_3d at
    # rest, modes 2-4 (z, rx, ry of the stage) out of plane, 1, 5, 6 in plane,
    # each with a share of 1 or 0 to roundoff (the guide is symmetric about z = 0)
    modes = classify_modes(flexnet.load("leaf_guide_3d").linearize())
    assert [int(k) + 1 for k in np.flatnonzero(modes.out_of_plane)] == [2, 3, 4]
    assert np.all(np.abs(modes.out_of_plane_share - modes.out_of_plane) < 1e-9)


def test_sr4dof_3d_has_the_in_plane_modes_of_sr4dof_beams():
    # docs/beyond-the-paper.md, "Is out-of-plane motion negligible?": at Y1o = 5 % the 11
    # in-plane modes of sr4dof_3d with its default 24 sub-elements per leaf against
    # sr4dof_beams' 8 per beam: the first four within 9.2e-7, all within 7.7e-5 (the modes
    # above 600 Hz stretch the beams, and the chain converges as 1/N²); with 8 per leaf
    # the two agree to 3.2e-10 (the planar sub-element exactly)
    planar = analysis.modes(flexnet.load("sr4dof_beams").linearize()).frequencies_hz
    spatial = classify_modes(flexnet.load(SR4DOF_3D).linearize())
    in_plane = spatial.frequencies_hz[~spatial.out_of_plane]
    assert in_plane.size == planar.size == 11
    np.testing.assert_allclose(in_plane[:4], planar[:4], rtol=2e-6)
    np.testing.assert_allclose(in_plane, planar, rtol=1e-4)
    same = classify_modes(load_with_segments(SR4DOF_3D, 8).linearize())
    np.testing.assert_allclose(same.frequencies_hz[~same.out_of_plane], planar, rtol=1e-8)
    # its first out-of-plane mode, the motion stage's roll: 414.9 Hz (the same section)
    first = spatial.first_out_of_plane(1)[0]
    assert spatial.frequencies_hz[first] == pytest.approx(414.9, abs=0.1)
    assert spatial.what_moves[first].startswith("1.rx")


@pytest.fixture(scope="module")
def declared(tmp_path_factory):
    """xy_stage_3d at Ymso = 5 % with a tilted actuator declared in the file
    (4 sub-elements per leaf: the input vectors do not depend on it)."""
    data, _ = read_yaml(XY_3D)
    c, s = np.cos(TILT_RAD), np.sin(TILT_RAD)
    data["inputs"]["Fx_tilted"] = {"stage": "xl", "direction": [float(c), 0.0, float(s)]}
    data["inputs"]["Fy_tilted"] = {"stage": "yb", "direction": [0.0, float(c), float(s)]}
    path = tmp_path_factory.mktemp("tilted") / "xy_stage_3d_tilted.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return load_with_segments(path, 4, Ymso=0.05).linearize()


def test_the_tilted_actuator_is_the_rotated_direction(declared):
    # the force of the file's unit vector (cos 1°, 0, sin 1°) on xl is the input vector
    # tilted_input builds from Fx and Fxz, at a deflected operating point
    for name, channel in (("Fx_tilted", XY_CHANNELS[0]), ("Fy_tilted", XY_CHANNELS[1])):
        built = tilted_input(declared, channel.input, channel.across)
        expected = declared.input_vector(name)
        assert np.linalg.norm(built - expected) <= 1e-12 * np.linalg.norm(expected)
        # and it is not the untilted one: the out-of-plane share is sin 1° of the force
        assert np.linalg.norm(built - declared.input_vector(channel.input)) > 1e-3 * np.linalg.norm(expected)


def test_the_offset_sensor_reads_the_point_above_the_stage(declared):
    # a point h above the reference point moves by δu + δw × (0, 0, h): δx + h δry, δy − h δrx;
    # a point h along +x, read along y, moves by δy + h δrz
    h = OFFSET_M
    x = sensor_row(declared, (1, 0, 0), (0, 0, h))
    y = sensor_row(declared, (0, 1, 0), (0, 0, h))
    yaw = sensor_row(declared, (0, 1, 0), (h, 0, 0))
    row = declared.output_row
    np.testing.assert_allclose(x, row("Xms") + h * row("ryms"), rtol=0, atol=1e-15)
    np.testing.assert_allclose(y, row("Yms") - h * row("rxms"), rtol=0, atol=1e-15)
    np.testing.assert_allclose(yaw, row("Yms") + h * row("yaw"), rtol=0, atol=1e-15)


def test_an_unchanged_channel_has_unchanged_zeros():
    model = flexnet.load("sr4dof", Y1o=0.05, dm23=0.05).linearize()
    z = analysis.zeros(model, "P", "X1")
    same = perturbed_zeros(z, z, "none")
    assert same.cnmp_shift_hz == 0.0 and same.largest_shift_hz == 0.0
    assert same.new_zeros_hz == [] and same.lost_zeros_hz == []
    assert all(v == 0 for v in same.class_change.values())


def test_the_cache_records_how_it_was_made(cache):
    assert cache["regenerate"] == "python benchmarks/out_of_plane_study.py"
    settings = cache["settings"]
    # 24 sub-elements per leaf (the default of a file in space), the planar twin's 8
    assert settings["segments"] == 24 and settings["planar_segments"] == 8
    assert settings["tilt_rad"] == pytest.approx(np.deg2rad(1.0)) and settings["offset_m"] == 1e-3
    # 21 strokes 0-5 % of L and the Table 2 row's 4.88 %, for two cases
    assert len(settings["strokes"]) == 22 and set(cache["findings"]) == {"nominal", "table2"}
    assert len(cache["points"]) == 44
    assert (ROOT / "docs" / "out-of-plane-modes.png").exists()


@pytest.fixture(
    scope="module", params=[("nominal", 0.05), ("table2", 0.0488)], ids=["nominal-5%", "table2-4.88%"]
)
def fresh(request, cache):
    """A point of the cache recomputed: the spatial model with its default sub-elements, the planar twin."""
    case, stroke = request.param
    params = {**cache["settings"]["cases"][case], "Ymso": stroke}
    started = time.perf_counter()
    spatial = flexnet.load(XY_3D, **params).linearize()
    planar = flexnet.load("xy_stage_beams", **params).linearize()
    point = study_point(spatial, [planar, None, None], case=case, stroke=stroke, parameters=params)
    cached = next(p for p in cache["points"] if p["case"] == case and abs(p["stroke"] - stroke) < 1e-9)
    return point, cached, time.perf_counter() - started


def test_the_cached_modes_are_those_of_a_fresh_computation(fresh):
    point, cached, _ = fresh
    # the same solve: frequencies to 1e-7 (Newton's residual), the same first out-of-plane modes
    kept = len(cached["modes"]["frequencies_hz"])  # the first 30 modes (the benchmark's MODES_KEPT)
    np.testing.assert_allclose(
        point.modes.frequencies_hz[:kept], cached["modes"]["frequencies_hz"], rtol=1e-7
    )
    np.testing.assert_allclose(point.first_out_of_plane_hz, cached["first_out_of_plane_hz"], rtol=1e-7)
    assert point.first_out_of_plane_what == cached["first_out_of_plane_what"]


def test_the_cached_zeros_are_those_of_a_fresh_computation(fresh):
    point, cached, _ = fresh
    for channel, old in zip(point.channels, cached["channels"], strict=True):
        assert channel.classes == old["classes"] and channel.planar_classes == old["planar_classes"]
        np.testing.assert_allclose(channel.cnmp_zeros_hz, _complex(old["cnmp_zeros_hz"]), atol=1e-5)
        # symmetric about its mid-plane: no out-of-plane mode in an in-plane channel (cache: ≤ 1e-24)
        assert channel.out_of_plane_residue < 1e-18
        for new, was in zip(channel.perturbations, old["perturbations"], strict=True):
            assert new.classes == was["classes"] and len(new.new_zeros_hz) == len(was["new_zeros_hz"])
            if was["cnmp_shift_hz"] is not None and was["cnmp_shift_hz"] > 1e-8:  # both changes at once
                assert new.cnmp_shift_hz == pytest.approx(was["cnmp_shift_hz"], rel=1e-3)


def test_the_out_of_plane_modes_stay_above_the_cnmp_band(cache):
    # docs/beyond-the-paper.md: the first out-of-plane mode, the motion stage's heave, falls with
    # the stroke (195.2 Hz at rest, 180.8 Hz at Ymso = 5 %) and stays above the band
    low, high = cache["band_hz"]
    for case in ("nominal", "table2"):
        first = [p["first_out_of_plane_hz"][0] for p in cache["points"] if p["case"] == case]
        assert np.all(np.diff(first) < 0) and min(first) > high + 10.0
    nominal = cache["findings"]["nominal"]
    assert nominal["first_out_of_plane_hz"] == pytest.approx([195.2, 180.8], abs=0.05)
    assert 150.0 < low < high < 170.0


def test_reproduce_shows_the_cached_study_without_recomputing_it(cache):
    from flexnet.paper.out_of_plane import out_of_plane_section

    started = time.perf_counter()
    section = out_of_plane_section()
    assert time.perf_counter() - started < 1.0  # reads the cache, solves nothing
    assert section.key == "out_of_plane" and "python benchmarks/out_of_plane_study.py" in section.note
    assert f"{cache['findings']['nominal']['first_out_of_plane_hz'][0]:.1f} Hz" in section.note


def test_the_benchmark_runs_to_the_end_in_its_smoke_mode():
    # 2 strokes with 8 sub-elements per leaf (about 25 s): the script runs and prints its findings
    import subprocess
    import sys

    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / "out_of_plane_study.py"), "--smoke", "--quiet"],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    for line in ("CNMP band of the planar files", "first out-of-plane mode", "sr4dof_3d", "wall time"):
        assert line in done.stdout, line
