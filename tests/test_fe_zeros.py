"""Zeros of the beam FE model and ``flexnet fe-check --input/--output``.

The reference quartets are recorded in docs/validation-fe.md ("Zeros"): an
independent beam FE with distributed mass (and a consistent-mass lumped
model) at Y1o = 5 %, dm23 = 5 %, channel P → X1; beam mass is the shipped
SR4DOF's ``rho=2700`` (aluminium beams).
"""

from __future__ import annotations

import json

import numpy as np
import pytest

import flexnet

from .conftest import SR4DOF
from .test_fe_beam_mass import RHO
from .test_fe_crosscheck import OPENSEES_PROBLEM, needs_opensees

pytestmark = pytest.mark.fe

#: Independent beam FE with mass: the CNMP quartet s/2π = ±re ± im·j [Hz].
FE_QUARTET = (1.01, 144.97)
#: Independent lumped model with consistent beam mass, same point.
LUMPED_MASS_QUARTET = (1.02, 144.87)
#: flexnet's massless lumped model at the same point (docs/validation-fe.md).
LUMPED_QUARTET = (1.29, 155.61)


def _quartet(zeros_hz: np.ndarray) -> tuple[float, float]:
    """(|Re|, |Im|) of the one complex quartet among ``zeros_hz`` [Hz]."""
    complex_ = zeros_hz[np.abs(zeros_hz.real) > 1e-6]
    assert complex_.size == 4
    np.testing.assert_allclose(np.abs(complex_.real), abs(complex_[0].real), rtol=1e-9)
    np.testing.assert_allclose(np.abs(complex_.imag), abs(complex_[0].imag), rtol=1e-9)
    return abs(complex_[0].real), abs(complex_[0].imag)


def _upper(zeros_hz: np.ndarray) -> np.ndarray:
    """The zeros with Im > 0, by imaginary part (to 1 µHz), then real part (one of each ± pair)."""
    z = zeros_hz[zeros_hz.imag > 0]
    return z[np.lexsort((z.real, np.round(z.imag, 6)))]


@pytest.fixture(scope="module")
def asymmetric():
    """Y1o = 5 %, dm23 = 5 %: zero comparisons with and without beam mass (≈ 2 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    from flexnet.checks.fe.compare import compare_zeros

    mech = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05)
    return {
        "massless": compare_zeros(mech, "P", "X1"),
        "mass": compare_zeros(mech.with_parameters(rho=RHO), "P", "X1"),
    }


@needs_opensees
def test_beam_fe_with_mass_has_the_independent_cnmp_quartet(asymmetric):
    # The reference is rounded to 0.01 Hz: measured ±1.0173 ± 144.9674j Hz;
    # tolerance 0.01 Hz on the real part, 0.05 % (the frequency tolerance of
    # test_fe_beam_mass.py) on the imaginary part.
    z = asymmetric["mass"]
    assert not z.fe.condensed
    assert z.fe.cnmp == 2 and z.lumped_classes["CNMP"] == 2
    re, im = _quartet(z.fe.zeros_hz)
    assert re == pytest.approx(FE_QUARTET[0], abs=0.01)
    assert im == pytest.approx(FE_QUARTET[1], rel=5e-4)
    # one more in-band zero pair: the real (MMP) pair just below mode 2
    assert z.fe.classes["MMP"] == 2 and z.fe.zeros_hz.size == 6


@needs_opensees
def test_the_lumped_zeros_with_beam_mass_are_the_independent_lumped_ones(asymmetric):
    # The lumped model with the file's beam mass: measured ±1.0173 ± 144.8702j
    # Hz against the independent consistent-mass lumped model's ±1.02 ± 144.87j
    # (rounded to 0.01 Hz; tolerance half a unit of that digit).  The FE's
    # quartet lies 0.067 % higher in Im, the large-deflection stiffening at
    # Y1o = 5 % like the frequencies (+0.068 %), and has the same Re to 1e-4.
    z = asymmetric["mass"]
    re, im = _quartet(z.lumped_zeros_hz)
    assert re == pytest.approx(LUMPED_MASS_QUARTET[0], abs=0.005)
    assert im == pytest.approx(LUMPED_MASS_QUARTET[1], abs=0.005)
    fe = _quartet(z.fe.zeros_hz)
    assert fe[1] / im - 1 == pytest.approx(6.71e-4, abs=1e-5)  # measured: 144.9674 / 144.8702 - 1
    assert fe[0] / re - 1 == pytest.approx(7e-5, abs=1e-4)  # measured: 1.01733 / 1.01725 - 1
    np.testing.assert_allclose(np.abs(_upper(z.fe.zeros_hz)), np.abs(_upper(z.lumped_zeros_hz)), rtol=1e-3)


@needs_opensees
def test_the_massless_lumped_zeros_are_recorded(asymmetric):
    # Lumped model of the file with rho = 0: ±1.2914 ± 155.6147j Hz (docs/validation-fe.md).
    re, im = _quartet(asymmetric["massless"].lumped_zeros_hz)
    assert re == pytest.approx(LUMPED_QUARTET[0], abs=0.005)
    assert im == pytest.approx(LUMPED_QUARTET[1], abs=0.005)


@needs_opensees
def test_massless_fe_zeros_follow_the_lumped_ones(asymmetric):
    # Massless beams: the FE quartet sits where the lumped one is, stiffened
    # like the frequencies (+0.097 % at Y1o = 5 %, measured +0.097 % on Im and
    # +0.05 % on Re); 0.5 % is the frequency bound of test_fe_crosscheck.py.
    z = asymmetric["massless"]
    assert z.fe.condensed and z.fe.cnmp == 2
    fe, lumped = _quartet(z.fe.zeros_hz), _quartet(z.lumped_zeros_hz)
    assert fe[1] / lumped[1] - 1 == pytest.approx(0.00097, abs=1e-4)
    assert fe[0] == pytest.approx(lumped[0], rel=5e-3)
    np.testing.assert_allclose(np.abs(_upper(z.fe.zeros_hz)), np.abs(_upper(z.lumped_zeros_hz)), rtol=5e-3)


@needs_opensees
def test_beam_internal_zeros_are_kept_apart(asymmetric):
    # Beyond twice the lumped band's top frequency the FE has zeros of its
    # own (the beams' bending modes from 1.5 kHz); they are listed up to 100×
    # the band edge with their classes and never counted in the band.
    fe = asymmetric["mass"].fe
    assert fe.band_edge_hz == pytest.approx(2 * 146.085, rel=1e-4)  # lumped f4 with beam mass: 146.085 Hz
    sizes = np.abs(fe.internal_zeros_hz)
    assert sizes.size and sizes.min() > 1500 and sizes.max() < fe.limit_hz
    assert fe.internal_classes["CNMP"] >= 2  # measured: quartets near 1.58 and 4.19 kHz
    assert fe.beyond_limit > 0


@needs_opensees
def test_condensed_and_full_pencils_give_the_same_zeros_for_massless_beams():
    # The condensed DOFs carry no mass, input or output, so condensing them
    # keeps the zeros exactly; only roundoff differs (measured 1e-8).
    from flexnet.checks.fe import fe_parts, solve
    from flexnet.checks.fe.modes import fe_zeros

    parts = fe_parts(flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05))
    condensed = fe_zeros(solve(parts)[1], "P", "X1", 314.0)
    full = fe_zeros(solve(parts, full=True)[1], "P", "X1", 314.0)
    assert condensed.condensed and not full.condensed
    assert condensed.classes == full.classes
    np.testing.assert_allclose(_upper(full.zeros_hz), _upper(condensed.zeros_hz), rtol=1e-7)


@needs_opensees
def test_symmetric_stages_cancel_modes_as_in_the_lumped_model():
    # dm23 = 0: the lumped model removes modes 2 and 4 (uncontrollable or
    # unobservable); in the FE the same modes meet a zero to ~1e-10 and are
    # listed as cancelled, leaving one real pair next to the lumped one.
    from flexnet.analysis import modes
    from flexnet.checks.fe.compare import compare_zeros

    mech = flexnet.load(SR4DOF, Y1o=0.05)
    z = compare_zeros(mech, "P", "X1")
    f = modes(mech.linearize()).frequencies_hz
    cancelled = np.abs(_upper(z.fe.cancelled_hz))
    assert cancelled[:2] == pytest.approx([f[1], f[3]], rel=5e-3)  # FE modes 2 and 4
    assert z.fe.cnmp == 0 and z.lumped_classes["CNMP"] == 0
    np.testing.assert_allclose(np.abs(_upper(z.fe.zeros_hz)), np.abs(_upper(z.lumped_zeros_hz)), rtol=5e-3)


def _fe_check_zeros(run_cli, *settings: str):
    """``fe-check`` of the SR4DOF with ``--set`` each setting, channel P → X1,
    ``--json``: the data, the FE zeros and the lumped zeros in the band [Hz]."""
    sets = [arg for setting in settings for arg in ("--set", setting)]
    code, out, err = run_cli("fe-check", SR4DOF, *sets, "--input", "P", "--output", "X1", "--json")
    assert code == 0, err
    data = json.loads(out)

    def zeros(key: str) -> np.ndarray:
        return np.array([complex(z["re"], z["im"]) for z in data[key]])

    return data, zeros("fe_zeros_hz"), zeros("lumped_zeros_hz")


@needs_opensees
def test_fe_check_json_reports_both_zero_sets(run_cli):
    data, fe, lumped = _fe_check_zeros(run_cli, "Y1o=0.05", "dm23=0.05")
    assert data["lumped_cnmp"] == 2 and data["fe_cnmp"] == 2
    assert _quartet(fe)[1] / _quartet(lumped)[1] - 1 == pytest.approx(0.00097, abs=1e-4)
    assert data["band_edge_hz"] == pytest.approx(2 * max(data["lumped_hz"]))
    # massless beams: beyond the band only a real pair near the axial modes (±7.38 kHz)
    assert data["fe_beam_internal_classes"]["MMP"] == len(data["fe_beam_internal_zeros_hz"]) == 2
    assert len(data["relative_difference"]) == 4  # the frequency comparison is still there


@needs_opensees
def test_fe_check_compares_the_lumped_and_fe_models_both_with_beam_mass(run_cli):
    # --set rho=2700 gives the lumped model and the FE the same beams' mass:
    # the quartets are the lumped ±1.0173 ± 144.8702j and the FE ±1.0173 ±
    # 144.9674j Hz (measured above; 1e-4 Hz covers their printed digits), and
    # the band edge is twice the lumped f4 with beam mass.
    data, fe, lumped = _fe_check_zeros(run_cli, "dm23=0.05", "rho=2700")
    assert data["lumped_cnmp"] == data["fe_cnmp"] == 2 and not data["fe_condensed"]
    assert data["beam_mass_kg"] == pytest.approx(4 * 2 * RHO * 0.025 * 0.000625 * 0.0475, rel=1e-12)
    np.testing.assert_allclose(_quartet(lumped), (1.0173, 144.8702), atol=1e-4)
    np.testing.assert_allclose(_quartet(fe), (1.0173, 144.9674), atol=1e-4)
    assert data["band_edge_hz"] == pytest.approx(2 * max(data["lumped_hz"]))
    assert data["next_fe_hz"] == pytest.approx(1525.6, abs=0.1)  # the beams' first bending mode


@needs_opensees
def test_fe_check_text_shows_the_zeros(run_cli):
    code, out, err = run_cli("fe-check", SR4DOF, "--set", "dm23=0.05", "--input", "P", "--output", "X1")
    assert code == 0, err
    assert "CNMP zeros: lumped 2, FE 2" in out
    assert "beam-internal" in out and "lumped band" in out
    code, out, _ = run_cli("fe-check", SR4DOF, "--set", "dm23=0.05")
    assert code == 0 and "zeros" not in out  # without a channel: as before


@pytest.mark.parametrize(
    "flags, message",
    [
        (["--input", "P"], "--input and --output together"),
        (["--input", "Q", "--output", "X1"], "no input `Q`"),
    ],
)
def test_fe_check_rejects_a_half_or_unknown_channel(run_cli, flags, message):
    code, out, err = run_cli("fe-check", SR4DOF, *flags)
    assert code == 2 and out == ""
    assert message in err and "Traceback" not in err
