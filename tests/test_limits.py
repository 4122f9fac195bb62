"""The Freudenberg–Looze bound (flexnet.analysis.limits, ``flexnet limits``, the sweep's
band limit).

The closed forms are checked against a direct numerical evaluation of the
Poisson integral weight (scipy quad, absolute/relative error 1e-12, so the
comparisons use 1e-9), against the limiting cases the bound must meet, and
against each other (the band a peak allows, fed back as a band, gives that
peak: both are closed forms, so 1e-9 relative).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy import integrate

import flexnet
from flexnet.analysis import zeros
from flexnet.analysis.limits import (
    channel_limits,
    max_band_batch,
    max_band_hz,
    poisson_weight,
    sensitivity_peak_min,
    theta,
)
from flexnet.studies.sweep import sweep

from .conftest import SR4DOF, XY_STAGE

ZEROS = [3.0 + 40.0j, 0.5 + 900.0j, 25.0 + 0.0j, 8.1 + 8.0j]  # rad/s, right half plane


def _quad_theta(z: complex, omega_1: float) -> float:
    value, _ = integrate.quad(
        lambda w: poisson_weight(z, w),
        0.0,
        omega_1,
        points=[abs(z.imag)] if z.imag else None,
        epsabs=1e-12,
        epsrel=1e-12,
        limit=500,
    )
    return value


@pytest.mark.parametrize("z", ZEROS)
@pytest.mark.parametrize("omega_1", [1.0, 39.0, 41.0, 300.0, 5000.0])
def test_theta_is_the_integral_of_the_poisson_weight(z, omega_1):
    assert theta(z, omega_1) == pytest.approx(_quad_theta(z, omega_1), rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("z", ZEROS)
def test_the_poisson_weight_integrates_to_pi(z):
    value, _ = integrate.quad(
        lambda w: poisson_weight(z, w), 0.0, np.inf, epsabs=1e-12, epsrel=1e-12, limit=500
    )
    assert value == pytest.approx(np.pi, rel=1e-9)


@pytest.mark.parametrize("z", ZEROS)
def test_bound_against_the_numerical_weight(z):
    band_hz, eps = 20.0, 0.3
    t = _quad_theta(z, 2 * np.pi * band_hz)
    assert sensitivity_peak_min([z], band_hz, eps) == pytest.approx(eps ** (-t / (np.pi - t)), rel=1e-9)


def test_limiting_cases():
    assert sensitivity_peak_min([], 100.0) == 1.0  # no right-half-plane zero
    assert sensitivity_peak_min(ZEROS, 0.0) == 1.0  # an empty band costs nothing
    assert max_band_hz([], 2.0) is None  # nothing limits the band
    # Θ → π as the band grows: the bound grows without limit
    assert sensitivity_peak_min([3.0 + 40.0j], 1e4) > 1e6
    # the real zero: Θ = 2 arctan(ω₁/x)
    x, w1 = 25.0, 2 * np.pi * 3.0
    t = 2 * np.arctan(w1 / x)
    assert sensitivity_peak_min([x], 3.0, 0.5) == pytest.approx(0.5 ** (-t / (np.pi - t)), rel=1e-12)
    # a stricter level ε or a wider band always costs more
    bands = np.linspace(0.1, 100.0, 50)
    peaks = [sensitivity_peak_min(ZEROS, b, 0.5) for b in bands]
    assert np.all(np.diff(peaks) > 0)
    assert sensitivity_peak_min(ZEROS, 10.0, 0.1) > sensitivity_peak_min(ZEROS, 10.0, 0.5)


@pytest.mark.parametrize("band_hz", [0.5, 3.0, 6.0, 12.0])
@pytest.mark.parametrize("eps", [0.1, 0.5, 0.9])
def test_the_peak_of_a_band_gives_back_the_band(band_hz, eps):
    peak = sensitivity_peak_min(ZEROS, band_hz, eps)
    assert np.isfinite(peak)  # (far past a zero the bound overflows a double: it is then inf)
    assert max_band_hz(ZEROS, peak, eps) == pytest.approx(band_hz, rel=1e-9)


def test_several_zeros_bound_by_the_worst_and_the_band_by_the_nearest():
    peak = 2.0
    bands = [max_band_hz([z], peak) for z in ZEROS]
    assert max_band_hz(ZEROS, peak) == pytest.approx(min(bands), rel=1e-12)
    # Θ* = π/2 for MS = 2, ε = 0.5: the band edge is |z| exactly
    np.testing.assert_allclose(bands, np.abs(ZEROS) / (2 * np.pi), rtol=1e-12)
    batch = max_band_batch(np.array([[ZEROS[0], np.nan], [np.nan, np.nan]]), peak)
    assert batch[0] == pytest.approx(bands[0], rel=1e-12) and np.isnan(batch[1])


def test_bad_levels_are_model_errors():
    with pytest.raises(flexnet.ModelError, match="epsilon"):
        sensitivity_peak_min(ZEROS, 10.0, 1.0)
    with pytest.raises(flexnet.ModelError, match="exceed 1"):
        max_band_hz(ZEROS, 1.0)


# --------------------------------------------------- channels and sweeps
def test_channel_limits_use_the_cnmp_quartet_of_sr4dof():
    z = zeros(flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize(), "P", "X1")
    limits = channel_limits(z.zeros, z.labels, z.u, peak=2.0)
    assert limits.rhp_zeros_hz.size == 1  # one CNMP pair, counted once (Θ is even in y)
    cnmp = z.zeros[(z.zeros.real > 0) & (z.zeros.imag > 0)]
    assert limits.max_band_hz == pytest.approx(abs(cnmp[0]) / (2 * np.pi), rel=1e-12)
    clean = zeros(flexnet.load(SR4DOF, Y1o=0.05, dm23=-0.05).linearize(), "P", "X1")
    assert channel_limits(clean.zeros, clean.labels, clean.u, peak=2.0).max_band_hz is None


def test_sweep_band_limit_equals_the_per_point_bound():
    sr4dof = flexnet.load(SR4DOF)
    grid = {"Y1o": [0.03, 0.05, 0.08], "dm23": [-0.05, 0.0, 0.02, 0.05]}
    result = sweep(sr4dof, "P", "X1", grid=grid, limit=(1.5, 0.3), progress=False)
    band = result.data["band_limit_hz"]
    for i, y1o in enumerate(grid["Y1o"]):
        for j, dm23 in enumerate(grid["dm23"]):
            z = zeros(sr4dof.with_parameters(Y1o=y1o, dm23=dm23).linearize(), "P", "X1")
            expected = channel_limits(z.zeros, z.labels, z.u, peak=1.5, epsilon=0.3).max_band_hz
            if expected is None:
                assert np.isnan(band[i, j])
            else:
                assert band[i, j] == pytest.approx(expected, rel=1e-9)  # batched vs QZ zeros
    assert np.isfinite(band).any() and np.isnan(band).any()


# ------------------------------------------------------------------- CLI
def test_cli_band_and_peak_are_inverse(run_json):
    common = ("limits", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=0.05", "--epsilon", "0.4")
    by_band = run_json(*common, "--band", "120")
    assert set(by_band) >= {"rhp_zeros_hz", "band_hz", "epsilon", "sensitivity_peak_min", "max_band_hz"}
    assert by_band["band_hz"] == 120.0 and by_band["epsilon"] == 0.4
    by_peak = run_json(*common, "--peak", repr(by_band["sensitivity_peak_min"]))
    assert by_peak["max_band_hz"] == pytest.approx(120.0, rel=1e-9)
    assert by_peak["rhp_zeros_hz"] == by_band["rhp_zeros_hz"] and len(by_band["rhp_zeros_hz"]) == 1


def test_cli_without_rhp_zeros_gives_one_and_null(run_json):
    common = ("limits", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=-0.05")
    assert run_json(*common, "--band", "500")["sensitivity_peak_min"] == 1.0
    data = run_json(*common, "--peak", "2")
    assert data["max_band_hz"] is None and data["rhp_zeros_hz"] == []


@pytest.mark.parametrize(
    "extra, message",
    [
        (("--band", "100", "--epsilon", "1.5"), "--epsilon"),
        (("--peak", "0.8"), "--peak"),
        (("--band", "-1"), "--band"),
        ((), "required"),
    ],
)
def test_cli_bad_limits_exit_2(run_cli, extra, message):
    code, out, err = run_cli("limits", SR4DOF, "--input", "P", "--output", "X1", *extra)
    assert code == 2 and message in err and "Traceback" not in err


def test_cli_sweep_maps_the_band_limit(run_cli, tmp_path):
    png = tmp_path / "band.png"
    code, out, err = run_cli(
        "sweep",
        SR4DOF,
        "--input",
        "P",
        "--output",
        "X1",
        "--grid",
        "Y1o=0.03:0.08:6",
        "--grid",
        "dm23=-0.05:0.05:5",
        "--limit-peak",
        "2",
        "--limit-plot",
        png,
        "--json",
    )
    assert code == 0, err
    data = json.loads(out)
    band = np.array(data["band_limit_hz"], dtype=float)
    cnmp = np.array(data["cnmp"])
    assert band.shape == (6, 5)
    np.testing.assert_array_equal(np.isfinite(band), cnmp > 0)  # only RHP zeros limit the band
    assert png.stat().st_size > 10_000
    code, out, err = run_cli(
        "sweep", SR4DOF, "--input", "P", "--output", "X1", "--grid", "Y1o=0.03:0.08:6", "--limit-plot", png
    )
    assert code == 2 and "--limit-plot" in err


def test_cli_limits_of_the_square_xy_plant(run_json):
    """The 2 × 2 XY plant has no right-half-plane transmission zero here
    (docs/cnmp-physics.md), though its Fx → Xms channel has a CNMP pair."""
    common = ("limits", XY_STAGE, "--set", "Ymso=0.0954", "--set", "dmb=0.05", "--set", "dme=-0.03")
    mimo = run_json(*common, "--input", "Fx,Fy", "--output", "Xms,Yms", "--peak", "2")
    assert mimo["rhp_zeros_hz"] == [] and mimo["max_band_hz"] is None
    siso = run_json(*common, "--input", "Fx", "--output", "Xms", "--peak", "2")
    assert len(siso["rhp_zeros_hz"]) >= 1 and siso["max_band_hz"] > 0
