"""Stages that rotate and beams at their real geometry (flexnet.model.fe_description, flexnet.checks.fe).

The reference case is recorded in docs/validation-fe.md ("A stage that
rotates"): an independent corotational beam FE, converged to 0.03 %, of a
0.1 kg stage (J = 5e-5 kg m²) held from ground by two beams along +x at
y = ±w/2, pushed across them by a force on s.y.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import flexnet
from flexnet.errors import ModelError
from flexnet.model.fe_description import FEBeam, FEChannel, FEParts, FEPrescription, FEStage, FETie

from .conftest import SR4DOF
from .test_fe_crosscheck import OPENSEES_PROBLEM, REGRESSION_TOLERANCE, needs_opensees

pytestmark = pytest.mark.fe

L, W, T, H, E = 0.0475, 0.020, 0.000625, 0.025, 69e9
AREA, INERTIA = H * T, H * T**3 / 12
MASS, J = 0.1, 5e-5

#: Independent FE (docs/validation-fe.md): s.y / L → (f1, f2, f3) [Hz], s.x [m], s.θ [rad].
#: f1 is the transverse (y) mode, f2 the rotation, f3 the axial (x) mode.
REFERENCE = {
    0.0: ((44.596, 1517.47, 3390.96), 0.0, 0.0),
    0.05: ((44.655, 1357.54, 3037.30), -71.04e-6, 122.05e-6),
    0.10: ((44.829, 1071.02, 2406.74), -284.9e-6, 393.6e-6),
}


def _stage_on_two_beams(push: float, inertia: float | None = J) -> FEParts:
    beams = tuple(
        FEBeam(f"b{k}", "ground", "s", start=(-L, y), end=(0.0, y), EA=E * AREA, EI=E * INERTIA)
        for k, y in enumerate((W / 2, -W / 2))
    )
    hold = FEPrescription("s.y", push * L, FEChannel("s.y", "s", (0.0, 1.0, 0.0)))
    return FEParts("stage-on-two-beams", (FEStage("s", MASS, inertia),), beams, prescriptions=(hold,))


def _solve(parts: FEParts, elements: int):
    from flexnet.checks.fe import build_fe_model, opensees, solve_operating_point
    from flexnet.checks.fe.modes import fe_frequencies

    fe = build_fe_model(parts, elements)
    try:
        state = solve_operating_point(fe)
        hz, shapes = fe_frequencies(fe)
    finally:
        opensees().wipe()
    return state, hz, shapes


@pytest.fixture(scope="module")
def rotating():
    """(push, elements per beam) → (state, Hz, shapes) for 16 and 32 elements (≈ 1 s)."""
    if OPENSEES_PROBLEM is not None:
        pytest.skip(f"OpenSeesPy cannot be imported: {OPENSEES_PROBLEM}")
    return {(p, n): _solve(_stage_on_two_beams(p), n) for p in REFERENCE for n in (16, 32)}


@needs_opensees
@pytest.mark.parametrize("push", sorted(REFERENCE))
def test_rotating_stage_reproduces_the_independent_fe_at_16_elements(rotating, push):
    # 16 elements per beam is the mesh the reference figures match: the
    # frequencies agree to 6.5e-5 at worst (f2 at 10 %), s.x and s.θ to the
    # table's last digit; tolerances: 1e-4 and half a unit of that digit
    # (0.05 µm, 0.05 µrad).
    state, hz, _ = rotating[(push, 16)]
    frequencies, x, theta = REFERENCE[push]
    np.testing.assert_allclose(hz, frequencies, rtol=1e-4)
    assert state.displacements["s.y"] == pytest.approx(push * L, abs=1e-12)
    assert state.displacements["s.x"] == pytest.approx(x, abs=0.05e-6)
    assert state.displacements["s.theta"] == pytest.approx(theta, abs=0.05e-6)


@needs_opensees
@pytest.mark.parametrize("push", sorted(REFERENCE))
def test_rotating_stage_at_the_default_mesh(rotating, push):
    # At 32 elements the frequencies stay within the reference's own 0.03 %
    # (measured 0.025 % at worst); s.x gains what the shortening's
    # discretization error -(1/1.2)/n² loses between 16 and 32 elements,
    # 1/1.2 · (1/16² - 1/32²) = 0.244 % (measured 0.244 %, 0.245 %).
    state, hz, _ = rotating[(push, 32)]
    coarse, _, _ = rotating[(push, 16)]
    np.testing.assert_allclose(hz, REFERENCE[push][0], rtol=3e-4)
    if push:
        gained = state.displacements["s.x"] / coarse.displacements["s.x"] - 1
        assert gained == pytest.approx((1 / 16**2 - 1 / 32**2) / 1.2, abs=1e-4)


@needs_opensees
def test_rotating_stage_modes_are_transverse_rotation_and_axial(rotating):
    # Mass-weighted share of each coordinate in each mode at rest: the modes
    # decouple but for the bending coupling of y and θ (measured 1 - 8.4e-7).
    _, _, shapes = rotating[(0.0, 32)]
    weights = np.array([MASS, MASS, J])  # s.x, s.y, s.theta
    share = weights[:, None] * shapes**2 / np.sum(weights[:, None] * shapes**2, axis=0)
    assert share[1, 0] > 0.999 and share[2, 1] > 0.999 and share[0, 2] > 0.999


@needs_opensees
def test_the_stage_rotates_counterclockwise_under_the_push(rotating):
    # The beams' end moments turn the stage; the upper beam (y = +w/2) is
    # stretched and the lower one compressed, so a +y push gives θ > 0.
    state, _, _ = rotating[(0.05, 32)]
    assert state.displacements["s.theta"] > 1e-4


@needs_opensees
def test_two_beams_act_as_one_equivalent_beam_on_a_stage_that_cannot_rotate():
    # The basis of the equivalent beam of flexnet.checks.fe.fe_parts: with the
    # rotation held, two beams at ±w/2 deform identically and equal one beam
    # with twice EA and EI.  Only roundoff may differ (measured 9e-12).
    pair = _stage_on_two_beams(0.05, inertia=None)
    one = dataclasses.replace(
        pair,
        beams=(
            FEBeam("b", "ground", "s", start=(-L, 0.0), end=(0.0, 0.0), EA=2 * E * AREA, EI=2 * E * INERTIA),
        ),
    )
    (state_pair, hz_pair, _), (state_one, hz_one, _) = _solve(pair, 32), _solve(one, 32)
    assert pair.coordinates == ("s.x", "s.y")
    np.testing.assert_allclose(hz_pair, hz_one, rtol=1e-9)
    assert state_pair.displacements["s.x"] == pytest.approx(state_one.displacements["s.x"], rel=1e-9)
    assert state_pair.holding_forces["s.y"] == pytest.approx(state_one.holding_forces["s.y"], rel=1e-9)


def _sr4dof_with_rotating_motion_stage(**params) -> flexnet.Mechanism:
    """The SR4DOF's data with a moment of inertia on stage 1, for the FE model
    only: ideal parallelograms hold its rotation through rotation ties.  (A
    mechanism file cannot say this: in the lumped model the parallelograms 12
    and 13 would both hold θ₁ = 0, a redundant constraint.)"""
    mech = flexnet.load(SR4DOF, **params)
    stages = dict(mech.data.stages)
    stages["1"] = dataclasses.replace(stages["1"], inertia=2e-4)
    return flexnet.Mechanism(dataclasses.replace(mech.data, stages=stages), mech.spec, mech.overrides)


@needs_opensees
@pytest.mark.parametrize("ratio", [1e5, 1e6, 1e7])
def test_rotation_ties_hold_a_rotating_stage_like_a_parallelogram(ratio):
    # Stage 1 of the SR4DOF given an inertia: the adapter ties its rotation
    # to stages 2 and 3 (TIE_STIFFNESS_RATIO × 12 EI/L).  From 10⁵ to 10⁷ the
    # four modes and the operating point stay those of the non-rotating
    # model within the regression tolerance (measured 5.2e-7, 5.2e-8, 5.2e-9:
    # the tie's compliance, falling as 1/ratio), and the extra rotation mode
    # lies far above (measured 24, 71 and 225 kHz).
    from flexnet.checks.fe import build_fe_model, fe_parts, opensees, solve_operating_point
    from flexnet.checks.fe.modes import fe_frequencies

    plain = flexnet.load(SR4DOF, Y1o=0.1, dm23=0.05)
    rotating = _sr4dof_with_rotating_motion_stage(Y1o=0.1, dm23=0.05)
    results = []
    for mech, tie in ((plain, 1e6), (rotating, ratio)):
        parts = fe_parts(mech, tie_stiffness_ratio=tie)
        fe = build_fe_model(parts)
        try:
            state = solve_operating_point(fe)
            hz, _ = fe_frequencies(fe)
        finally:
            opensees().wipe()
        results.append((parts, state, hz))
    (_, plain_state, plain_hz), (parts, state, hz) = results
    assert "1.theta" in parts.coordinates and [t.name for t in parts.ties] == ["12.tie", "13.tie"]
    np.testing.assert_allclose(hz[:4] / plain_hz[:4] - 1, 0.0, atol=REGRESSION_TOLERANCE)
    for c, value in plain_state.displacements.items():
        assert state.displacements[c] == pytest.approx(value, abs=1e-9)
    assert hz.max() > 100 * hz[3]


@needs_opensees
def test_a_single_element_between_two_rotating_stages_with_offsets_is_refused():
    from flexnet.checks.fe import FEUnsupportedError, build_fe_model

    stages = (FEStage("a", 0.1, J, (0.0, 0.0)), FEStage("b", 0.1, J, (L, 0.0)))
    beam = FEBeam("b1", "a", "b", start=(0.0, 0.01), end=(L, 0.01), EA=E * AREA, EI=E * INERTIA)
    tie = FETie("t", "ground", "a", 1e3)
    parts = FEParts("two", stages, (beam,), ties=(tie,))
    with pytest.raises(FEUnsupportedError, match="at least 2 elements"):
        build_fe_model(parts, 1)
    assert build_fe_model(parts, 2).elements_per_beam == 2


@pytest.mark.parametrize(
    "change, message",
    [
        ({"stages": (FEStage("s", -0.1, J),)}, "positive mass"),
        ({"stages": (FEStage("s", 0.1, J, fixed=("z",)),)}, "unknown coordinates"),
        ({"coordinates": ("s.x", "s.y")}, "not the free stage coordinates"),
        ({"beams": (FEBeam("b", "ground", "q", (0.0, 0.0), (L, 0.0), 1.0, 1.0),)}, "unknown stage `q`"),
        ({"beams": (FEBeam("b", "ground", "s", (0.0, 0.0), (0.0, 0.0), 1.0, 1.0),)}, "zero length"),
        ({"beams": (FEBeam("b", "ground", "s", (0.0, 0.0), (L, 0.0), 1.0, -1.0),)}, "positive EI"),
        ({"prescriptions": (FEPrescription("s.z", 0.0, FEChannel("h", "s", (0.0, 1.0, 0.0))),)}, "s.z"),
    ],
)
def test_impossible_fe_parts_are_model_errors(change, message):
    base = _stage_on_two_beams(0.0)
    fields = {f.name: getattr(base, f.name) for f in dataclasses.fields(base)}
    with pytest.raises(ModelError, match=message):
        FEParts(**{**fields, **change})
