"""The beams' own mass in the lumped model (issue 10): the consistent mass of
the guided-beam velocity field (flexnet/model/elements/parallelogram.py,
docs/theory.md "The beams' own mass").

Reference figures: an independent lumped model with the same consistent beam
mass (docs/theory.md, "The beams' own mass", checks) and a beam
finite-element model with distributed mass (docs/validation-fe.md, "Beam
mass").  Aluminium beams: ρ = 2700 kg/m³,
L × H × T = 47.5 × 25 × 0.625 mm, 4.0 g per parallelogram.
"""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.analysis import modes, zeros
from flexnet.model.elements import BEAM_MASS_DEFLECTION, Parallelogram
from flexnet.studies.sweep import mass_only_parameters, sweep

from .conftest import SR4DOF, XY_STAGE

RHO = 2700.0
BEAM_MASS = 2 * RHO * 0.025 * 0.000625 * 0.0475  # kg per parallelogram

#: Independent lumped model with consistent beam mass, Y1o → f1…f4 [Hz]
#: (docs/theory.md), quoted to 0.01 Hz.
INDEPENDENT = {0.05: (17.97, 27.35, 145.02, 146.68)}
#: … and its f3, f4 at Y1o = 10 % [Hz].
INDEPENDENT_10 = (140.32, 142.22)
#: Beam FE with distributed mass (docs/validation-fe.md), Y1o → f1…f4 [Hz].
FE = {0.05: (17.97, 27.37, 145.12, 146.77), 0.10: (17.97, 27.45, 140.86, 142.75)}


def test_massless_beams_leave_every_result_bit_identical():
    plain = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize()
    explicit = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05, rho=0.0).linearize()
    assert not flexnet.load(SR4DOF).assembly.has_element_mass()
    for name in ("M", "K", "C"):
        np.testing.assert_array_equal(getattr(explicit, name), getattr(plain, name))


def test_rho_gives_every_flexure_its_beams_mass():
    mech = flexnet.load(SR4DOF, rho=RHO)
    assert [e.beam_mass for e in mech.elements if isinstance(e, Parallelogram)] == pytest.approx(
        [BEAM_MASS] * 4
    )
    assert BEAM_MASS == pytest.approx(4.0078e-3, rel=1e-4)  # 2.0 g per beam


@pytest.mark.parametrize("y1o", sorted(INDEPENDENT))
def test_frequencies_with_beam_mass_match_the_independent_lumped_model(y1o):
    f = modes(flexnet.load(SR4DOF, Y1o=y1o, rho=RHO).linearize()).frequencies_hz
    np.testing.assert_allclose(f, INDEPENDENT[y1o], atol=0.006)  # quoted to 0.01 Hz


def test_beam_mass_at_ten_percent_matches_the_independent_lumped_model():
    f = modes(flexnet.load(SR4DOF, Y1o=0.10, rho=RHO).linearize()).frequencies_hz
    np.testing.assert_allclose(f[2:], INDEPENDENT_10, atol=0.015)  # the reference omits the deflection term


@pytest.mark.parametrize("y1o", sorted(FE))
def test_beam_mass_brings_the_lumped_model_within_half_a_percent_of_beam_elements(y1o):
    # the target: 0.5 % for every SR4DOF frequency up to Y1o = 10 %
    f = modes(flexnet.load(SR4DOF, Y1o=y1o, rho=RHO).linearize()).frequencies_hz
    assert np.all(np.abs(f / np.array(FE[y1o]) - 1) < 0.005)
    massless = modes(flexnet.load(SR4DOF, Y1o=y1o).linearize()).frequencies_hz
    assert np.all(massless[2:] / np.array(FE[y1o][2:]) - 1 > 0.06)  # the error it removes


def test_the_cnmp_quartet_moves_with_the_beams_mass():
    z = zeros(flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05, rho=RHO).linearize(), "P", "X1")
    assert z.classes["CNMP"] == 2
    quartet = z.zeros_hz[(z.zeros_hz.real > 0) & (z.zeros_hz.imag > 0)][0]
    # independent consistent-mass model ±1.02 ± 144.87j Hz; beam FE ±1.01 ± 144.97j
    assert quartet.real == pytest.approx(1.02, abs=0.006)
    assert quartet.imag == pytest.approx(144.87, abs=0.006)


def test_mass_matrix_stays_symmetric_positive_definite():
    for mech in (flexnet.load(SR4DOF, Y1o=0.10, rho=RHO), flexnet.load(XY_STAGE, Ymso=0.05, rho=RHO)):
        M = mech.linearize().M
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_a_rigid_translation_carries_the_whole_beam_mass():
    p = Parallelogram(
        "p", "A", "B", direction=np.array([0.6, 0.8]), length=0.05, stiffness=1e4, beam_mass=0.004
    )
    M = p.beam_mass * type(p).mass_batch(type(p).bank([p]), np.array([[1e-4, 2e-3, 0, 0.0, 2.3e-3, 0]]))[0]
    for v in ([1.0, 0.0], [0.0, 1.0], [0.3, -0.7]):
        V = np.array([*v, 0.0, *v, 0.0])
        assert V @ M @ V == pytest.approx(0.004 * np.dot(v, v), rel=1e-12)


def test_the_arc_length_motion_adds_its_deflection_term():
    # ṫ² coefficient of the kinetic energy: m_b (13/35 + κ τ²) with τ = t/L,
    # κ = ∫S² - 12/25 = 162/1925 (docs/theory.md)
    p = Parallelogram(
        "p", "A", "B", direction=np.array([1.0, 0.0]), length=0.05, stiffness=1e4, beam_mass=1.0
    )
    tau = 0.08
    P = np.array([[0, 0, 0, -0.6 * tau**2 * 0.05, tau * 0.05, 0]])
    M = type(p).mass_batch(type(p).bank([p]), P)[0]
    v = np.array([0, 0, 0, 0, 1.0, 0])  # ṫ = 1 with the near end at rest
    assert v @ M @ v == pytest.approx(13 / 35 + BEAM_MASS_DEFLECTION * tau**2, rel=1e-12)
    assert BEAM_MASS_DEFLECTION == pytest.approx(162 / 1925)


def test_a_sweep_over_the_density_is_mass_only_and_matches_each_point():
    mech = flexnet.load(SR4DOF, Y1o=0.06, dm23=0.03)
    assert {"rho", "dm23"} <= mass_only_parameters(mech) and "Y1o" not in mass_only_parameters(mech)
    values = [0.0, 1350.0, 2700.0]
    result = sweep(mech, "P", "X1", grid={"rho": values}, progress=False)
    for k, rho in enumerate(values):
        f = modes(flexnet.load(SR4DOF, Y1o=0.06, dm23=0.03, rho=rho).linearize()).frequencies_hz
        np.testing.assert_allclose(result.data["frequencies_hz"][k], f, rtol=1e-9)
        expected = zeros(flexnet.load(SR4DOF, Y1o=0.06, dm23=0.03, rho=rho).linearize(), "P", "X1")
        assert result.data["cnmp"][k] == expected.classes["CNMP"]


def test_the_state_space_export_carries_the_beam_mass():
    from flexnet.analysis import frequency_response

    model = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05, rho=RHO).linearize()
    A, B, C, D = model.state_matrices("P", "X1")
    f = np.array([10.0, 100.0, 150.0, 300.0])
    direct = frequency_response(model, "P", "X1", f_hz=f).response
    s = 2j * np.pi * f
    exported = np.array([(C @ np.linalg.solve(si * np.eye(A.shape[0]) - A, B))[0, 0] for si in s])
    np.testing.assert_allclose(exported, direct, rtol=1e-9)
