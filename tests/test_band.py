"""The band a lumped model describes: the beams' own first bending mode, which
the model lacks, and how the commands mark modes and zeros beyond it.

The FE reference is the beam finite-element model of flexnet.checks.fe (20 elements
per beam, distributed mass); docs/validation-fe.md records the figure.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import flexnet
from flexnet.model.mechanism import OWN_MODE_MARGIN

from .conftest import MECHANISMS, SR4DOF

SR4DOF_BEAMS = MECHANISMS / "sr4dof_beams.yaml"
ALUMINIUM = 2700.0  # kg/m^3


def _own_modes(path, **parameters) -> set[float]:
    return {e.own_mode_hz for e in flexnet.load(path, **parameters).elements if e.own_mode_hz}


def test_massless_elements_have_no_band_edge():
    for path in (SR4DOF, SR4DOF_BEAMS):
        mech = flexnet.load(path)
        assert all(e.own_mode_hz is None for e in mech.elements)
        assert mech.linearize().band_hz is None


def test_beam_own_mode_is_the_clamped_clamped_formula():
    # f = λ²/(2π L²) √(EI/(ρA)), λ = 4.7300 (cos λ cosh λ = 1), from the beam's own fields
    beam = next(e for e in flexnet.load(SR4DOF_BEAMS, rho=ALUMINIUM).elements if e.kind == "beam")
    lam = 4.730040745
    assert abs(math.cos(lam) * math.cosh(lam) - 1.0) < 1e-8
    ei = beam.modulus * beam.height * beam.thickness**3 / 12
    expected = (
        lam**2 / (2 * math.pi * beam.length**2) * math.sqrt(ei / (ALUMINIUM * beam.height * beam.thickness))
    )
    assert beam.own_mode_hz == pytest.approx(expected, rel=1e-12)


def test_ideal_parallelogram_and_its_beams_agree_on_the_own_mode():
    # sr4dof.yaml's k = 24 EI/L^3 and beam_mass = 2 rho H T L describe the same
    # beams as sr4dof_beams.yaml's sections: the same first bending mode, to the
    # rounding of the files' stiffness (0.1 %).
    ideal, beams = _own_modes(SR4DOF, rho=ALUMINIUM), _own_modes(SR4DOF_BEAMS, rho=ALUMINIUM)
    assert len(ideal) == 1 and len(beams) == 1
    assert ideal.pop() == pytest.approx(beams.pop(), rel=1e-3)


def test_band_is_half_the_lowest_own_mode():
    model = flexnet.load(SR4DOF, rho=ALUMINIUM).linearize()
    assert model.band_hz == pytest.approx(min(_own_modes(SR4DOF, rho=ALUMINIUM)) / OWN_MODE_MARGIN)


def test_modes_command_marks_modes_beyond_the_band(run_cli, run_json):
    data = run_json("modes", str(SR4DOF_BEAMS), "--set", f"rho={ALUMINIUM}")
    beyond = int(np.sum(np.asarray(data["frequencies_hz"]) > data["band_hz"]))
    assert 0 < beyond < len(data["frequencies_hz"])
    code, out, _ = run_cli("modes", str(SR4DOF_BEAMS), "--set", f"rho={ALUMINIUM}")
    assert code == 0 and f"note: {beyond} modes above" in out
    assert run_json("modes", str(SR4DOF))["band_hz"] is None
    code, out, _ = run_cli("modes", str(SR4DOF), "--set", f"rho={ALUMINIUM}")  # four modes below 200 Hz
    assert code == 0 and "beyond the band" not in out


@pytest.mark.fe
def test_own_mode_is_the_fe_first_mode_the_lumped_model_lacks():
    # docs/validation-fe.md: SR4DOF of real aluminium beams at Y1o = 5 %: the
    # FE's first mode without a lumped partner lies at the beams' first
    # clamped-clamped bending mode, to 0.1 % (the stages are heavy against
    # the beams, so they hold the beam ends; the axial preload shifts it little).
    pytest.importorskip("openseespy.opensees", reason="OpenSeesPy is in the fe extra")
    from flexnet.checks.fe.compare import compare_frequencies

    mech = flexnet.load(SR4DOF_BEAMS, rho=ALUMINIUM, Y1o=0.05)
    result = compare_frequencies(mech)
    first_lacking = float(np.min(result.fe_unpaired_hz))
    assert first_lacking == pytest.approx(min(_own_modes(SR4DOF_BEAMS, rho=ALUMINIUM)), rel=1e-3)
    assert result.band_edge_hz == pytest.approx(mech.linearize().band_hz, rel=1e-3)
