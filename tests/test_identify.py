"""Model updating (flexnet.studies.identify, ``flexnet identify --frf``): synthetic
responses from hidden parameter sets, with noise, are recovered within the
uncertainty the fit reports; parameters the data cannot separate are reported
undetermined; user errors exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import flexnet
from flexnet.analysis import modes
from flexnet.format.frf import write_frf
from flexnet.studies.identify import Measurement, identify, modal_response

FREQUENCIES = np.geomspace(5.0, 300.0, 240)
HIDDEN = {"m_secondary": 0.0186, "dm23": 0.04}
ZETA = 0.004
NOISE = 0.01  # relative complex Gaussian noise on every point


def _measure(values: dict, rng, noise: float = NOISE) -> np.ndarray:
    model = flexnet.load("mechanisms/sr4dof.yaml", **values).linearize()
    m = modes(model)
    r = (model.output_row("X1") @ m.shapes) * (m.shapes.T @ model.input_vector("P"))
    G = modal_response(m.omega, r, np.full(m.omega.size, ZETA), 2 * np.pi * FREQUENCIES)
    e = rng.standard_normal(G.size) + 1j * rng.standard_normal(G.size)
    return G * (1 + noise * e / np.sqrt(2))


@pytest.fixture(scope="module")
def measurements():
    rng = np.random.default_rng(7)
    return [
        Measurement(FREQUENCIES, _measure({**HIDDEN, "Y1o": y}, rng), {"Y1o": y}, f"Y1o={y}")
        for y in (0.0, 0.03)
    ]


@pytest.fixture(scope="module")
def fitted(measurements):
    # from the file's values (m_secondary 3 % off, dm23 = 0 against 0.04): the
    # smoothing continuation alone reaches the basin, no screened starts
    mech = flexnet.load("mechanisms/sr4dof.yaml")
    return identify(mech, "P", "X1", ["m_secondary", "dm23"], measurements, local_fits=1)


def test_hidden_parameters_are_recovered_within_their_uncertainty(fitted):
    # 3σ: each estimate is off by more than that with probability 0.3 %
    for name, truth in HIDDEN.items():
        assert abs(fitted.parameters[name] - truth) <= 3 * fitted.std[name], name
        assert fitted.std[name] < 0.05 * abs(truth)  # and the data pin it down
    assert abs(fitted.damping[0] - ZETA) <= 3 * fitted.damping_std[0]
    assert fitted.converged and fitted.rank == 3 and all(fitted.determined.values())


def test_the_misfit_is_the_noise(fitted):
    # E|ln(1 + n e)|² ≈ n² for complex noise of RMS n: the fit leaves the noise, no model error
    assert abs(fitted.residual_rms - NOISE) < 0.15 * NOISE


def test_correlation_is_a_correlation_matrix(fitted):
    C = fitted.correlation
    np.testing.assert_allclose(C, C.T, atol=1e-12)
    np.testing.assert_allclose(np.diag(C), 1.0, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(C) > 0)
    # a heavier secondary stage and a larger split both lower mode 3: they trade off
    assert C[0, 1] < -0.5


def test_the_reported_uncertainty_matches_the_scatter_of_repeated_fits():
    """Ten noisy data sets from the same hidden values (a start next to them, one
    local fit each): the spread of the estimates is the reported std, to the
    sampling error of a 10-sample std (±45 % at 95 %)."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", **HIDDEN)
    rng = np.random.default_rng(11)
    estimates, stds = [], []
    for _ in range(10):
        data = [Measurement(FREQUENCIES, _measure({**HIDDEN, "Y1o": 0.03}, rng), {"Y1o": 0.03})]
        result = identify(mech, "P", "X1", ["m_secondary"], data, local_fits=1)
        estimates.append(result.parameters["m_secondary"])
        stds.append(result.std["m_secondary"])
    ratio = np.std(estimates, ddof=1) / np.mean(stds)
    assert 0.55 < ratio < 1.45, ratio


def test_parameters_that_enter_only_as_a_product_are_undetermined(measurements):
    """k = 24 E I / ((1 − ν²) L³): E and I enter the model only through k, so the
    data determine E·I and not E and I apart (a zero singular value)."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", **HIDDEN)
    result = identify(mech, "P", "X1", ["E", "I"], measurements[1:], local_fits=1)
    assert result.rank == 2  # of E, I, ζ
    assert not result.determined["E"] and not result.determined["I"] and result.determined["zeta"]
    assert np.isinf(result.std["E"])
    assert any("determine 2 of the 3" in n for n in result.notes)


def test_repeated_modes_are_refused_with_a_reason():
    mech = flexnet.load("mechanisms/xy_stage.yaml")
    data = [Measurement(FREQUENCIES, np.ones(FREQUENCIES.size, complex))]
    with pytest.raises(flexnet.ModelError, match="repeat"):
        identify(mech, "Fx", "Xms", ["dma"], data)


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flexnet", *args], capture_output=True, text=True)


@pytest.fixture(scope="module")
def csv_files(tmp_path_factory, measurements):
    out = tmp_path_factory.mktemp("frf")
    paths = []
    for meas, form in zip(measurements, ("real_imag", "magnitude_phase")):
        path = out / f"Y1o_{meas.operating['Y1o']}.csv"
        write_frf(path, meas.frequency_hz, meas.response, unit="um/N", form=form)
        paths.append(f"{path}@Y1o={meas.operating['Y1o']}")
    return paths


def test_cli_json_and_plot(csv_files, fitted, tmp_path):
    png = tmp_path / "fit.png"
    run = _cli(
        "identify", "mechanisms/sr4dof.yaml", "--input", "P", "--output", "X1",
        "--frf", csv_files[0], "--frf", csv_files[1], "--fit", "m_secondary=15g:21g,dm23=-0.08:0.08",
        "--starts", "8", "--json", "--plot", str(png),
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert set(data) >= {"parameters", "std", "correlation", "damping", "residual_rms"}
    assert list(data["parameters"]) == ["m_secondary", "dm23"]
    # the same fit as the Python call (the CSV holds the same numbers, written exactly)
    for name in HIDDEN:
        assert data["parameters"][name] == pytest.approx(fitted.parameters[name], rel=1e-6)
    assert np.array(data["correlation"]["matrix"]).shape == (3, 3)
    assert png.stat().st_size > 20_000


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--fit", "nope"], ["--fit", "`nope`"]),
        (["--fit", "dm23=0.1:-0.1"], ["--fit", "LO must be below HI"]),
        (["--fit", "m_secondary=15g:21"], ["--fit", "units"]),
        (["--fit", "dm23", "--starts", "-1"], ["--starts"]),
    ],
)
def test_cli_user_errors(csv_files, flags, words):
    run = _cli(
        "identify", "mechanisms/sr4dof.yaml", "--input", "P", "--output", "X1", "--frf", csv_files[0], *flags
    )
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    for w in words:
        assert w in run.stderr


def test_cli_data_in_the_wrong_unit(tmp_path):
    path = tmp_path / "rot.csv"
    write_frf(path, [1.0, 2.0], np.array([1.0, 2.0], complex), unit="rad/(N m)")
    run = _cli(
        "identify",
        "mechanisms/sr4dof.yaml",
        "--input",
        "P",
        "--output",
        "X1",
        "--frf",
        str(path),
        "--fit",
        "dm23",
    )
    assert run.returncode == 2 and "rad/(N m)" in run.stderr and "m/N" in run.stderr


def test_one_damping_ratio_per_mode():
    """Data whose modes have different damping: the per-mode fit recovers each ratio of
    a mode the channel shows (modes 1 and 3 of P → X1 at Y1o = 3 %) within 3σ."""
    zetas = np.array([0.002, 0.004, 0.008, 0.004])
    model = flexnet.load("mechanisms/sr4dof.yaml", **HIDDEN, Y1o=0.03).linearize()
    m = modes(model)
    r = (model.output_row("X1") @ m.shapes) * (m.shapes.T @ model.input_vector("P"))
    rng = np.random.default_rng(3)
    G = modal_response(m.omega, r, zetas, 2 * np.pi * FREQUENCIES)
    G = G * (1 + NOISE * (rng.standard_normal(G.size) + 1j * rng.standard_normal(G.size)) / np.sqrt(2))
    mech = flexnet.load("mechanisms/sr4dof.yaml", **HIDDEN, Y1o=0.03)
    result = identify(
        mech, "P", "X1", ["dm23"], [Measurement(FREQUENCIES, G)], per_mode_damping=True, local_fits=1
    )
    assert result.names == ["dm23", "zeta1", "zeta2", "zeta3", "zeta4"]
    for k in (0, 2):
        assert abs(result.damping[k] - zetas[k]) <= 3 * result.damping_std[k]
        assert result.determined[f"zeta{k + 1}"]
