"""The operating point (flexnet/model/statics.py): the static equilibrium of the
nonlinear model under loads and prescribed displacements (docs/theory.md, section 4).

Tolerances come from the solver's acceptance: the force residual below
RESIDUAL_TOLERANCE times the force scale (the largest load, at least 1 N), the
constraint and prescription residuals below RESIDUAL_TOLERANCE times the shortest
flexure length L."""

from __future__ import annotations

import pytest

import flexnet
from flexnet.errors import ConvergenceError
from flexnet.model.statics import RESIDUAL_TOLERANCE, solve_operating_point

L = 0.05  # beam length [m]
K = 1000.0  # transverse stiffness of a parallelogram [N/m]
T = 0.05 * L  # a transverse deflection within the ideal model's accurate range (10 % of L)

PARALLELOGRAM = f"""
stages:
  s: {{mass: 0.1}}
elements:
  - {{type: parallelogram, name: flex, from: ground, to: s, direction: +x, length: {L}, stiffness: {K}}}
"""


def solve(text: str):
    return solve_operating_point(flexnet.loads(text).assembly)


def prescribed_y(value: float, loads: str = "") -> str:
    return (
        PARALLELOGRAM
        + f"operating_point:\n  prescribed:\n    - {{coordinate: s.y, value: {value!r}}}\n"
        + (f"  loads:\n{loads}" if loads else "")
    )


def test_a_stage_on_a_spring_moves_by_the_load_over_the_stiffness():
    k, F = 250.0, 2.0
    op = solve(f"""
stages:
  s: {{mass: 0.1, fixed: [y]}}
elements:
  - {{type: spring, from: s, axis: +x, stiffness: {k}}}
operating_point:
  loads:
    - {{stage: s, direction: +x, force: {F}}}
""")
    # k x = F; the residual |k x - F| < 1e-9·max(1 N, F) bounds the error in x
    assert op.q[0] == pytest.approx(F / k, rel=0, abs=RESIDUAL_TOLERANCE * F / k)
    assert op.holding_forces == {} and len(op.multipliers) == 0


def test_a_moment_on_a_torsional_spring_turns_the_stage_by_m_over_k():
    k_theta, moment = 4.0, 0.02  # [N m/rad], [N m]
    op = solve(f"""
stages:
  r: {{mass: 0.1, inertia: 2.0e-5, position: [0, 0], fixed: [x, y]}}
elements:
  - {{type: spring, from: r, axis: theta, stiffness: {k_theta}}}
operating_point:
  loads:
    - {{stage: r, direction: theta, force: {moment}}}
""")
    assert op.coordinates == ["r.theta"]
    # k_θ θ = M; force scale 1 N m
    assert op.q[0] == pytest.approx(moment / k_theta, rel=0, abs=RESIDUAL_TOLERANCE / k_theta)


def test_a_parallelogram_shortens_by_three_fifths_t_squared_over_l():
    op = solve(prescribed_y(T))
    x, y = op.displacements["s.x"], op.displacements["s.y"]
    # the arc-length law g = x + (3/5) t²/L = 0 with t = y (docs/theory.md, section 2);
    # g and y - T are solved to 1e-9 L
    assert y == pytest.approx(T, rel=0, abs=RESIDUAL_TOLERANCE * L)
    assert x == pytest.approx(-0.6 * T**2 / L, rel=0, abs=RESIDUAL_TOLERANCE * L)
    assert op.deflections["flex"] == pytest.approx(T, rel=0, abs=RESIDUAL_TOLERANCE * L)


def test_the_force_holding_a_parallelogram_across_its_beams_is_k_t():
    op = solve(prescribed_y(T))
    # x: no load and no stiffness along the beams, so λ·∂g/∂x = λ = 0;
    # y: ∂V/∂y + λ ∂g/∂y - F = k t - F = 0.  Force residuals < 1e-9 N, y within
    # 1e-9 L: F within 1e-9 (1 N + k L)
    assert op.axial_forces["flex"] == pytest.approx(0.0, abs=RESIDUAL_TOLERANCE)
    assert op.holding_forces["s.y"] == pytest.approx(K * T, rel=0, abs=RESIDUAL_TOLERANCE * (1 + K * L))
    assert op.warnings == []


def test_an_axial_load_is_carried_as_tension_and_stiffens_the_parallelogram():
    P = 3.0  # [N] along +x, pulling the far end away from ground
    op = solve(prescribed_y(T, loads=f"    - {{stage: s, direction: +x, force: {P}}}\n"))
    # the arc-length law still sets x = -(3/5) t²/L
    assert op.displacements["s.x"] == pytest.approx(-0.6 * T**2 / L, rel=0, abs=RESIDUAL_TOLERANCE * L)
    # x: -P + λ = 0, so λ = P, tension positive (docs/theory.md, section 4);
    # y: k t + λ (6/5) t/L - F = 0, so F = (k + 6P/(5L)) t: the load stiffening of section 5.
    # Force scale max(1 N, P) = P.
    tolerance = RESIDUAL_TOLERANCE * (P + K * L + 1.2 * P)
    assert op.axial_forces["flex"] == pytest.approx(P, rel=0, abs=RESIDUAL_TOLERANCE * P)
    assert op.holding_forces["s.y"] == pytest.approx((K + 1.2 * P / L) * T, rel=0, abs=tolerance)


def test_a_dpfm_halves_the_stiffness_and_cancels_the_primarys_parasitic_motion():
    op = solve(f"""
stages:
  p: {{mass: 0.3}}
  s: {{mass: 0.02}}
elements:
  - {{type: dpfm, name: D, primary: p, secondary: s, reference: ground, direction: +x, length: {L},
      stiffness: {K}}}
operating_point:
  prescribed:
    - {{coordinate: p.y, value: {T!r}}}
""")
    q = op.displacements
    # No force along the beams, so λ = 0 in both halves, and the secondary settles where
    # ½k(y_s - T)² + ½k y_s² is least: y_s = T/2.  Each half deflects by T/2, so
    # D.sr (s → ground along -x) gives x_s = -(3/5)(T/2)²/L and D.ps (p → s along +x)
    # x_s - x_p = -(3/5)(T/2)²/L: x_p = 0.  The holding force is k (T - y_s) = k T/2.
    tolerance = RESIDUAL_TOLERANCE * L
    assert q["s.y"] == pytest.approx(T / 2, rel=0, abs=tolerance)
    assert q["s.x"] == pytest.approx(-0.15 * T**2 / L, rel=0, abs=tolerance)
    assert q["p.x"] == pytest.approx(0.0, abs=2 * tolerance)
    assert op.holding_forces["p.y"] == pytest.approx(K * T / 2, rel=0, abs=RESIDUAL_TOLERANCE * (1 + K * L))


def test_a_deflection_beyond_the_accurate_range_is_warned():
    op = solve(prescribed_y(0.15 * L))  # 15 %: above 10 % (accurate), below 25 % (valid)
    assert len(op.warnings) == 1
    assert op.warnings[0].startswith("parallelogram flex deflects 15.0% of its length")
    assert "accurate up to 10%" in op.warnings[0]


def test_a_deflection_beyond_the_models_validity_is_refused():
    with pytest.raises(ConvergenceError) as error:
        solve(prescribed_y(0.5 * L))  # 50 % of L, beyond the 25 % the ideal model allows
    message = str(error.value)
    assert error.value.path == "operating_point"
    assert message.startswith("parallelogram flex (elements.0, line 5)")
    assert "would deflect 50% of its length, beyond 25%" in message


def test_pushing_a_parallelogram_away_along_its_beams_is_unreachable():
    # x = -(3/5) t²/L ≤ 0 for every t: no configuration has s.x = +1 mm
    text = PARALLELOGRAM + "operating_point:\n  prescribed:\n    - {coordinate: s.x, value: 1.0e-3}\n"
    with pytest.raises(ConvergenceError) as error:
        solve(text)
    message = str(error.value)
    assert message.startswith("no static equilibrium found")
    assert "the prescribed displacement may be unreachable" in message


def test_a_load_on_a_coordinate_without_stiffness_has_no_equilibrium():
    text = """
stages:
  s: {mass: 0.1}
elements:
  - {type: spring, from: s, axis: +x, stiffness: 250}
operating_point:
  loads:
    - {stage: s, direction: +y, force: 1.0}
"""
    # nothing resists s.y: the force balance 0 = 1 N has no solution
    with pytest.raises(ConvergenceError, match="a coordinate is not held by any stiffness"):
        solve(text)


def test_a_convergence_error_is_a_model_error_naming_the_file():
    with pytest.raises(flexnet.ModelError) as error:
        solve_operating_point(flexnet.loads(prescribed_y(0.5 * L), name="one.yaml").assembly)
    assert isinstance(error.value, ConvergenceError)
    assert error.value.describe().startswith("one.yaml: field `operating_point`:")
