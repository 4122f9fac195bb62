"""Transmission zeros of square MIMO channel sets (issue 12): against SLICOT,
against the SISO analysis for one channel, the batched sweep against the
per-point function, the errors, and the CLI.

SLICOT (ab08nd through python-control's ``zeros``) works on the state space
``LinearModel.to_control`` exports, undamped (ratio 0): its zeros in s are
squared and compared with flexnet's zeros in u = s², 1e-6 relative (the
tolerance of tests/test_slicot_random.py), with a floor of 1e-6 ω_s² for
zeros near the origin, whose roots ±√u move by the square root of the
roundoff in u.  Where the two differ by more, a 40-digit determinant of the
structured pencil [[K + uM, Q], [C, 0]] decides: flexnet's zero must make it
at least as small as SLICOT's.  Only channel sets without cancelled modes or
indeterminate (double) zeros are compared, since SLICOT returns invariant
zeros and resolves double roots only to ~√ε.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment

import flexnet
from flexnet.analysis import zeros
from flexnet.analysis.transmission import frequency_response_matrix, transmission_zeros
from flexnet.checks.random_mechanisms import random_mechanism
from flexnet.studies.sweep import analyze_chunk, sweep

from .conftest import SR4DOF, XY_STAGE

control = pytest.importorskip("control", reason="python-control is in the test extra")
pytest.importorskip("slycot", reason="slycot (SLICOT) is in the test extra")
mp = pytest.importorskip("mpmath")

RELATIVE = 1e-6
#: Zeros are compared up to this multiple of the highest natural frequency (as in
#: tests/test_slicot_random.py: beyond it neither algorithm resolves them).
BAND = 10.0
XY_SET = (["Fx", "Fy"], ["Xms", "Yms"])


def _slicot_u(model, inputs, outputs) -> np.ndarray:
    s = np.asarray(control.zeros(model.to_control(inputs, outputs, ratio=0.0)), complex)
    return (s[np.abs(s) <= BAND * model.velocity_scale()]) ** 2


def _our_u(model, z) -> np.ndarray:
    s = z.zeros[np.abs(z.zeros) <= BAND * model.velocity_scale()]
    return s**2


def _pencil_determinant(model, Q, C, u: complex) -> float:
    """|det [[K + uM, Q], [C, 0]]| at 40 digits."""
    n, p = Q.shape
    with mp.workdps(40):
        A = mp.matrix(n + p, n + p)
        for i in range(n):
            for j in range(n):
                A[i, j] = mp.mpf(model.K[i, j]) + mp.mpc(u) * mp.mpf(model.M[i, j])
            for j in range(p):
                A[i, n + j] = mp.mpf(Q[i, j])
                A[n + j, i] = mp.mpf(C[j, i])
        return float(abs(mp.det(A)))


def _compare(model, inputs, outputs) -> int:
    """Match flexnet's zeros with SLICOT's; returns how many needed the high-precision verdict."""
    z = transmission_zeros(model, inputs, outputs)
    ours, theirs = _our_u(model, z), _slicot_u(model, inputs, outputs)
    assert ours.size == theirs.size, (np.sort_complex(ours), np.sort_complex(theirs))
    floor = 1e-6 * model.velocity_scale() ** 2
    cost = np.abs(ours[:, None] - theirs[None, :]) / np.maximum(np.abs(theirs)[None, :], floor)
    rows, cols = linear_sum_assignment(cost)
    Q = np.column_stack([model.input_vector(i) for i in inputs])
    C = np.vstack([model.output_row(o) for o in outputs])
    adjudicated = 0
    for a, b, d in zip(ours[rows], theirs[cols], cost[rows, cols]):
        if d > RELATIVE:
            assert _pencil_determinant(model, Q, C, a) <= _pencil_determinant(model, Q, C, b), (a, b, d)
            adjudicated += 1
    return adjudicated


@pytest.mark.parametrize(
    "params",
    [{"Ymso": 0.05, "dma": 0.03, "dmc": -0.02, "dmf": 0.04}, {"Ymso": 0.0954, "dmb": 0.05, "dme": -0.03}],
)
def test_xy_stage_transmission_zeros_agree_with_slicot(params):
    model = flexnet.load(XY_STAGE, **params).linearize()
    z = transmission_zeros(model, *XY_SET)
    assert z.u.size == model.dof - 2  # n - p finite zeros in u: C M⁻¹ Q is regular
    assert not z.classes["indeterminate"] and not z.cancellations  # asymmetric: simple zeros only
    assert _compare(model, *XY_SET) == 0


def _random_square_set(seed: int, rng: np.random.Generator):
    """A random mechanism with p = 2 or 3 new inputs and outputs on random independent coordinates."""
    model = random_mechanism(seed).load().linearize()
    p = int(rng.integers(2, 4))
    if model.dof <= p:
        return None
    rows = [model.coordinates.index(c) for c in model.independent]
    for j, k in enumerate(rng.choice(rows, p, replace=False)):
        model.inputs[f"u{j}"] = model.C[k].copy()
    for j, k in enumerate(rng.choice(rows, p, replace=False)):
        model.outputs[f"y{j}"] = model.C[k].copy()
    return model, [f"u{j}" for j in range(p)], [f"y{j}" for j in range(p)]


def _is_singular(model, inputs, outputs) -> bool:
    """σ_min/σ_max of the undamped G(u) = C (K + uM)⁻¹ Q ≤ 1e-9 at several complex u
    across the modes, from K and M directly (damping may lift a structural
    singularity of the undamped matrix, so the check is on the undamped one)."""
    Q = np.column_stack([model.input_vector(i) for i in inputs])
    C = np.vstack([model.output_row(o) for o in outputs])
    w2 = np.linalg.eigvals(np.linalg.solve(model.M, model.K)).real.clip(1.0)
    for u in np.concatenate([w2 * (0.5 + 0.3j), w2 * (-1.3 + 0.1j)]):
        sigma = np.linalg.svd(C @ np.linalg.solve(model.K + u * model.M, Q), compute_uv=False)
        if sigma[-1] > 1e-9 * sigma[0]:
            return False
    return True


def test_random_square_sets_agree_with_slicot():
    rng = np.random.default_rng(12)
    checked = singular = skipped = adjudicated = cnmp = 0
    for seed in range(300):
        drawn = _random_square_set(seed, rng)
        if drawn is None:
            continue
        model, inputs, outputs = drawn
        try:
            z = transmission_zeros(model, inputs, outputs)
        except flexnet.ModelError as exc:
            assert "singular at every frequency" in str(exc)
            assert _is_singular(model, inputs, outputs)  # e.g. X forces and Y sensors, decoupled
            singular += 1
            continue
        if z.cancellations or z.classes["indeterminate"]:
            skipped += 1
            continue
        adjudicated += _compare(model, inputs, outputs) > 0
        checked += 1
        cnmp += z.classes["CNMP"] > 0
    assert checked >= 70  # 77 of the 300 draws: the rest are singular, skipped or too small
    assert singular > 0 and cnmp > 0  # both branches and the CNMP class are exercised
    # measured: 1e-6 agreement on all but a few badly scaled sets (10 g stages beside 30 kg),
    # where the 40-digit determinant shows flexnet's zeros to be the better roots
    assert adjudicated <= 0.1 * checked


# ---------------------------------------------------------- SISO = MIMO(1)
@pytest.mark.parametrize("Y1o, dm23", [(0.05, 0.05), (0.05, 0.0), (0.0, 0.05), (0.08, -0.03)])
def test_one_channel_set_equals_the_siso_zeros(Y1o, dm23):
    model = flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23).linearize()
    siso, mimo = zeros(model, "P", "X1"), transmission_zeros(model, ["P"], ["X1"])
    assert mimo.classes == siso.classes
    assert [c["mode"] for c in mimo.cancellations] == [c["mode"] for c in siso.cancellations]
    # the same pencil up to a diagonal scaling of the states: roundoff apart
    np.testing.assert_allclose(np.sort_complex(mimo.u), np.sort_complex(siso.u), rtol=1e-9)


# --------------------------------------------------------------- errors
def test_non_square_and_dependent_sets_are_model_errors():
    model = flexnet.load(XY_STAGE, Ymso=0.05).linearize()
    with pytest.raises(flexnet.ModelError, match="as many inputs as outputs"):
        transmission_zeros(model, ["Fx", "Fy"], ["Xms"])
    model.inputs["Fx_back"] = -2.0 * model.inputs["Fx"]  # the same actuator direction, reversed
    with pytest.raises(flexnet.ModelError, match="linearly dependent.*rank 1 < 2"):
        transmission_zeros(model, ["Fx", "Fx_back"], ["Xms", "Yms"])
    model.outputs["Xms2"] = 3.0 * model.outputs["Xms"]
    with pytest.raises(flexnet.ModelError, match="outputs Xms, Xms2 are linearly dependent"):
        transmission_zeros(model, ["Fx", "Fy"], ["Xms", "Xms2"])


def test_a_set_singular_at_every_frequency_is_a_model_error():
    """At Ymso = 0 the X and Y motions decouple: Fy moves neither X output."""
    model = flexnet.load(XY_STAGE, Ymso=0.0).linearize()
    model.outputs["Xc"] = model.C[model.coordinates.index("c.x")].copy()  # across the beams of DPFM c
    with pytest.raises(flexnet.ModelError, match="singular at every frequency"):
        transmission_zeros(model, ["Fx", "Fy"], ["Xms", "Xc"])
    assert _is_singular(model, ["Fx", "Fy"], ["Xms", "Xc"])


# ------------------------------------------------- exported state space
def test_to_control_exports_every_channel_of_the_set():
    """The python-control system of a set is the p × p transfer matrix flexnet evaluates."""
    model = flexnet.load(XY_STAGE, Ymso=0.05, dma=0.02).linearize()
    sys = model.to_control(*XY_SET)
    assert (sys.ninputs, sys.noutputs) == (2, 2)
    assert list(sys.input_labels) == XY_SET[0] and list(sys.output_labels) == XY_SET[1]
    f = np.array([5.0, 30.0, 155.0, 400.0])
    ours = frequency_response_matrix(model, *XY_SET, f_hz=f).response
    theirs = sys(2j * np.pi * f)  # (outputs, inputs, frequencies)
    np.testing.assert_allclose(ours, np.moveaxis(theirs, -1, 0), rtol=1e-8, atol=1e-8 * np.abs(ours).max())


# ----------------------------------------------------------------- sweep
def test_sweep_of_a_set_matches_transmission_zeros_point_by_point():
    xy = flexnet.load(XY_STAGE)
    rng = np.random.default_rng(1)
    samples = {f"dm{c}": rng.normal(0.0, 0.05, 25) for c in "abcdefgh"}
    samples["Ymso"] = rng.uniform(0.0, 0.1, 25)
    result = sweep(xy, *XY_SET, samples=samples, progress=False)
    assert (result.input, result.output) == ("Fx,Fy", "Xms,Yms")
    for k in range(25):
        point = xy.with_parameters(**{n: float(v[k]) for n, v in samples.items()}).linearize()
        z = transmission_zeros(point, *XY_SET)
        assert result.data["cnmp"][k] == z.classes["CNMP"]
        assert result.data["rnmp"][k] == z.classes["RNMP"]
        assert result.data["indeterminate"][k] == z.classes["indeterminate"]
        assert result.data["mmp"][k] == z.classes["MMP"] + 2 * len(z.cancellations)
    assert np.isnan(result.data["discriminant"]).all()  # D is for single 4-mode channels


# ------------------------------------------------------------------- CLI
def test_cli_zeros_of_a_set_has_the_siso_keys(run_json):
    data = run_json("zeros", XY_STAGE, "--input", "Fx,Fy", "--output", "Xms,Yms", "--set", "Ymso=0.05")
    z = transmission_zeros(flexnet.load(XY_STAGE, Ymso=0.05).linearize(), *XY_SET)
    assert data["inputs"] == ["Fx", "Fy"] and data["outputs"] == ["Xms", "Yms"]
    assert data["classes"] == z.classes
    assert len(data["zeros"]) == len(data["zeros_hz"]) == 2 * z.u.size
    np.testing.assert_allclose([v["im"] for v in data["zeros_hz"]], z.zeros_hz.imag, rtol=1e-12)


@pytest.mark.parametrize(
    "extra, message",
    [
        (("--input", "Fx,Fy", "--output", "Xms"), "square set"),
        (("--input", "Fx,", "--output", "Xms,Yms"), "NAME,NAME"),
        (("--input", "Fx,Fx", "--output", "Xms,Yms"), "twice"),
    ],
)
@pytest.mark.parametrize("command", ["zeros", "sweep"])
def test_cli_bad_sets_exit_2(run_cli, command, extra, message):
    grid = ("--grid", "Ymso=0:0.1:3") if command == "sweep" else ()
    code, out, err = run_cli(command, XY_STAGE, *extra, *grid)
    assert code == 2 and message in err and "Traceback" not in err


def test_cli_bode_of_a_set_writes_the_grid_and_singular_values(run_cli, tmp_path):
    import json

    out = tmp_path / "grid.png"
    code, stdout, err = run_cli(
        "bode",
        XY_STAGE,
        "--input",
        "Fx,Fy",
        "--output",
        "Xms,Yms",
        "--set",
        "Ymso=0.05",
        "--out",
        out,
        "--json",
    )
    assert code == 0, err
    data = json.loads(stdout)
    magnitude, sigma = np.array(data["magnitude_m_per_n"]), np.array(data["singular_values_m_per_n"])
    assert magnitude.shape == (len(data["f_hz"]), 2, 2) and sigma.shape == (len(data["f_hz"]), 2)
    # ‖G‖₂ = σ₁ lies between the largest entry and the Frobenius norm
    assert np.all(sigma[:, 0] >= magnitude.max(axis=(1, 2)) * (1 - 1e-12))
    assert np.all(sigma[:, 0] <= np.linalg.norm(magnitude, axis=(1, 2)) * (1 + 1e-12))
    assert out.stat().st_size > 20_000


def test_zeros_beyond_the_band_are_set_aside_as_for_one_channel():
    # The 39-DOF XY stage of real beams: its deflated 2 x 2 pencil has eigenvalues
    # near 3e7 Hz, 2000 x its highest mode (roundoff around a cluster of infinite
    # ones); like flexnet.analysis.zeros, transmission_zeros lists them apart,
    # unclassified, and the sweep counts them the same way.
    from flexnet.analysis import BAND_FACTOR

    path = XY_STAGE.parent / "xy_stage_beams.yaml"
    model = flexnet.load(path, Ymso=0.03).linearize()
    z = transmission_zeros(model, *XY_SET)
    top = BAND_FACTOR * 2 * np.pi * z.frequencies_hz.max()
    assert z.out_of_band.size > 0 and np.all(np.abs(z.out_of_band) > top)
    assert np.all(np.abs(z.zeros) <= top)
    assert sum(z.classes.values()) == 2 * z.u.size  # classes count zeros in s, two per u
    _compare(model, *XY_SET)  # the zeros in the band are SLICOT's
    # the sweep's batched analysis of the same model (a sweep's own linearization, of a
    # path's points together, differs by the beams' interior tolerance, and that
    # roundoff decides how many of those far eigenvalues come out finite)
    Q = np.column_stack([model.input_vector(n) for n in XY_SET[0]])
    c = np.vstack([model.output_row(n) for n in XY_SET[1]])
    result = analyze_chunk(model.K, model.M[None], Q, c)
    assert result["out_of_band"][0] == z.out_of_band.size // 2
    assert result["cnmp"][0] == z.classes["CNMP"] and result["rnmp"][0] == z.classes["RNMP"]


@pytest.mark.parametrize("Ymso", [0.03, 0.063])
def test_the_2x2_plant_is_cnmp_free_with_beam_mass_but_not_with_real_beams(Ymso):
    # docs/cnmp-physics.md: the beams' own mass (aluminium) leaves the ideal XY
    # stage's 2 x 2 plant without right-half-plane zeros; the XY stage of real
    # beams has a CNMP pair near 157 Hz (docs/beyond-the-paper.md).
    # (masses a few per mille off nominal: at nominal ones the zeros are double
    # roots on the imaginary axis, labelled indeterminate)
    off = {"dma": 0.001, "dmb": -0.002, "dmc": 0.0015}
    ideal = transmission_zeros(flexnet.load(XY_STAGE, Ymso=Ymso, rho=2700.0, **off).linearize(), *XY_SET)
    assert ideal.rhp_zeros == 0 and ideal.classes["indeterminate"] == 0
    beams = flexnet.load(XY_STAGE.parent / "xy_stage_beams.yaml", Ymso=Ymso).linearize()
    z = transmission_zeros(beams, *XY_SET)
    cnmp = z.zeros_hz[(z.zeros.real > 0) & (z.zeros.imag > 0) & (np.abs(z.zeros_hz) < 200.0)]
    assert z.classes["CNMP"] == 2 and cnmp.size == 1
    assert 150.0 < cnmp[0].imag < 160.0
