"""Closed-form model (flexnet.checks.symbolic) and an independent Lagrange derivation (issue 6).

Three checks of the linearized model:

* the closed form flexnet derives from sr4dof.yaml is, symbol for symbol, the
  paper's eq. (5);
* the closed form with numbers substituted equals the numeric
  ``Mechanism.linearize()``;
* an independent derivation with sympy.physics.mechanics (positions written by
  hand from the 3/5 arc-length law, Lagrange's equations, sympy's own
  linearizer, a static equilibrium solved here) reproduces flexnet's numeric
  M, K and Q.  It uses no flexnet code except for the model it checks.
"""

from __future__ import annotations

import json
from functools import cache

import numpy as np
import pytest

import flexnet

sp = pytest.importorskip("sympy")
mechanics = pytest.importorskip("sympy.physics.mechanics")

from flexnet.checks.symbolic import AXIAL_FORCE_MODES, COUPLING_MODES, symbolic_model  # noqa: E402

from .conftest import MECHANISMS, SR4DOF  # noqa: E402

DPFM = MECHANISMS / "dpfm.yaml"

# Table 3 and docs/theory.md (section 2, the bending modulus), written out here so the Lagrange check does not read them from flexnet.
L = 0.0475
K_FLEXURE = 24 * 69e9 / (1 - 0.33**2) * 0.509e-12 / L**3  # plate modulus, ≈ 8826 N/m
M1, M_SEC, M_INT, K_SPRING = 0.284, 0.018, 0.177, 4.4e3

#: Operating points of the cross-checks (issue 6): Y1o [fraction of L] × dm23 [-].
OPERATING_POINTS = [(Y, dm) for Y in (0.0, 0.03, 0.07) for dm in (0.0, 0.05)]
#: The DPFM also with an axial preload Fx [N] on the primary stage (λ ≠ 0):
#: 25 N changes the transverse stiffness by 6/5·25/L ≈ 630 N/m, 7 % of k.
DPFM_POINTS = [(Y, dm, F) for Y, dm in OPERATING_POINTS for F in (0.0, 25.0, -25.0)]

#: Both sides of every numeric comparison are exact expressions of the same
#: model evaluated in double precision; the only iterative steps are static
#: solves converged to ~1e-13 relative.  1e-9 relative (to the largest entry)
#: leaves four orders of margin and still catches any wrong term: the
#: smallest terms that matter (4a²k4 ≈ 6 N/m at Y1o = 3 %) are ~3e-4 of |K|.
RTOL = 1e-9


def assert_matrix_close(actual, expected, rtol=RTOL):
    actual, expected = np.atleast_1d(actual), np.atleast_1d(expected)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=rtol * np.abs(expected).max())


# --- the paper's eq. (5), in symbols --------------------------------------------
m1, m2, m3, m4, m5 = sp.symbols("m1:6")
k12, k24, k13, k35, k4, k5, a = sp.symbols("k12 k24 k13 k35 k4 k5 a")

PAPER_M = sp.Matrix([
    [m1 + m2 + m3 + m4 + m5, a * (m2 + m4 - m3 - m5), -a * (m2 + 2 * m4), a * (m3 + 2 * m5)],
    [a * (m2 + m4 - m3 - m5), m1 + a**2 * (m2 + m3 + m4 + m5), -(a**2) * (m2 + 2 * m4), -(a**2) * (m3 + 2 * m5)],
    [-a * (m2 + 2 * m4), -(a**2) * (m2 + 2 * m4), m2 + a**2 * m2 + 4 * a**2 * m4, 0],
    [a * (m3 + 2 * m5), -(a**2) * (m3 + 2 * m5), 0, m3 + a**2 * m3 + 4 * a**2 * m5],
])  # fmt: skip
PAPER_K = sp.Matrix([
    [k4 + k5, a * (k4 - k5), -2 * a * k4, 2 * a * k5],
    [a * (k4 - k5), k12 + k13 + a**2 * (k4 + k5), -2 * a**2 * k4 - k12, -2 * a**2 * k5 - k13],
    [-2 * a * k4, -2 * a**2 * k4 - k12, 4 * a**2 * k4 + k24 + k12, 0],
    [2 * a * k5, -2 * a**2 * k5 - k13, 0, 4 * a**2 * k5 + k13 + k35],
])  # fmt: skip
PAPER_Q = sp.Matrix([1, a, -2 * a, 0])


@cache
def sr4dof_closed_form():
    return symbolic_model(flexnet.load(SR4DOF))


@cache
def dpfm_closed_form(general: bool):
    mech = flexnet.load(DPFM)
    if general:
        return symbolic_model(mech, couplings="per-flexure", axial_forces="symbols")
    return symbolic_model(mech)


def test_sr4dof_closed_form_is_the_papers_eq5():
    model = sr4dof_closed_form()
    assert model.independent == ["1.x", "1.y", "2.y", "3.y"]
    assert sp.simplify(model.M - PAPER_M) == sp.zeros(4, 4)
    assert sp.simplify(model.K - PAPER_K) == sp.zeros(4, 4)
    assert sp.simplify(model.inputs["P"] - PAPER_Q) == sp.zeros(4, 1)
    assert model.outputs["X1"] == sp.Matrix([[1, 0, 0, 0]])


def test_sr4dof_closed_form_uses_the_papers_symbols():
    model = sr4dof_closed_form()
    assert set(model.symbols) == {m1, m2, m3, m4, m5, k12, k24, k13, k35, k4, k5, a}
    # every flexure deflects |t| = Y1o/2 (eq. 6), with the signs of the directions in docs/theory.md, section 11
    assert model.couplings == {"12": a, "24": -a, "13": -a, "35": a}
    # pushed on stage 1, every constraint force is zero: no load term, as in eq. (5)
    assert all(v == 0 for v in model.axial_forces.values())
    assert any("λ = 0" in n for n in model.notes)
    assert model.values(flexnet.load(SR4DOF, Y1o=0.05))[a] == pytest.approx(0.6 * 0.05, rel=1e-12)


@pytest.mark.parametrize("Y1o, dm23", OPERATING_POINTS)
def test_sr4dof_closed_form_with_numbers_equals_linearize(Y1o, dm23):
    mech = flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23)
    closed, numeric = sr4dof_closed_form().evaluate(mech), mech.linearize()
    assert_matrix_close(closed.M, numeric.M)
    assert_matrix_close(closed.K, numeric.K)
    assert_matrix_close(closed.inputs["P"], numeric.inputs["P"])
    assert_matrix_close(closed.outputs["X1"], numeric.outputs["X1"])
    assert_matrix_close(closed.C, numeric.C)


@pytest.mark.parametrize("Yo, dms, Fx", DPFM_POINTS)
def test_dpfm_general_closed_form_with_numbers_equals_linearize(Yo, dms, Fx):
    mech = flexnet.load(DPFM, Yo=Yo, dms=dms, Fx=Fx)
    closed, numeric = dpfm_closed_form(general=True).evaluate(mech), mech.linearize()
    assert_matrix_close(closed.M, numeric.M)
    assert_matrix_close(closed.K, numeric.K)
    assert_matrix_close(closed.inputs["Fy"], numeric.inputs["Fy"])
    for name in ("Yp", "Xp"):
        assert_matrix_close(closed.outputs[name], numeric.outputs[name])


def test_dpfm_closed_form_at_rest_preload_is_a_shared_coupling():
    model = dpfm_closed_form(general=False)
    assert model.couplings == {"d.ps": -a, "d.sr": a}
    assert sp.simplify(model.outputs["Xp"] - sp.Matrix([[a, -2 * a]])) == sp.zeros(1, 2)
    for Yo, dms in OPERATING_POINTS:
        mech = flexnet.load(DPFM, Yo=Yo, dms=dms)
        closed, numeric = model.evaluate(mech), mech.linearize()
        assert_matrix_close(closed.M, numeric.M)
        assert_matrix_close(closed.K, numeric.K)


def test_closed_form_refuses_an_operating_point_it_cannot_represent():
    # built at Fx = 0 (λ = 0, equal deflections); under a preload λ ≠ 0 and the legs deflect differently
    with pytest.raises(flexnet.ModelError, match="constraint force of d.ps"):
        dpfm_closed_form(general=False).evaluate(flexnet.load(DPFM, Fx=25.0))


def test_closed_form_refuses_other_independent_coordinates():
    text = SR4DOF.read_text().replace(
        "independent: [1.x, 1.y, 2.y, 3.y]", "independent: [4.x, 1.y, 2.y, 3.y]"
    )
    with pytest.raises(flexnet.ModelError, match="independent coordinates"):
        sr4dof_closed_form().evaluate(flexnet.loads(text))


def test_load_term_can_be_left_out_like_the_papers_onset_model():
    mech = flexnet.load(DPFM, Yo=0.05, Fx=25.0)
    model = symbolic_model(mech, couplings="per-flexure", axial_forces="none")
    assert not model.geometric_stiffness
    assert not any(s.name.startswith("lambda") for s in model.symbols)
    without = model.evaluate(mech)
    assert_matrix_close(without.K, mech.linearize(geometric_stiffness=False).K)
    # the load term is not negligible here: 6/5·25 N/L ≈ 630 N/m on the secondary stage
    assert np.abs(without.K - mech.linearize().K).max() > 500


def test_deflection_symbols_give_the_couplings_6t_over_5L():
    mech = flexnet.load(DPFM, Yo=0.07, dms=0.05, Fx=-25.0)
    model = symbolic_model(mech, couplings="deflections", axial_forces="symbols")
    t_ps, length = sp.Symbol("t_d_ps"), sp.Symbol("L")
    assert sp.simplify(model.couplings["d.ps"] - sp.Rational(6, 5) * t_ps / length) == 0
    values = model.values(mech)
    assert values[t_ps] == pytest.approx(mech.operating_point().deflections["d.ps"], rel=1e-12)
    assert_matrix_close(model.evaluate(mech).K, mech.linearize().K)


ROTATED = """
# A DPFM at 30° from X with a skewed spring: no axis-aligned shortcut anywhere.
parameters: {L: 0.05, k: 9000, Yo: 0.04, Fx: 10}
stages:
  p: {mass: 0.3}
  s: {mass: 0.02}
elements:
  - {type: dpfm, name: d, primary: p, secondary: s, reference: ground, direction: [0.8660254037844386, 0.5], length: L, stiffness: k}
  - {type: spring, name: kp, from: p, axis: [1, 1], stiffness: 500}
inputs: {F: {stage: p, direction: [-0.5, 0.8660254037844386]}}
outputs: {Y: {stage: p, direction: [-0.5, 0.8660254037844386]}}
operating_point:
  prescribed: [{coordinate: p.y, value: "Yo*L"}]
  loads: [{stage: p, direction: [0.8660254037844386, 0.5], force: Fx}]
"""


def test_closed_form_of_a_rotated_dpfm_equals_linearize():
    base = flexnet.loads(ROTATED)
    model = symbolic_model(base, couplings="per-flexure", axial_forces="symbols")
    assert any(entry.has(sp.sqrt(3)) for entry in model.C)  # exact direction cosines of 30°
    for Yo, Fx in [(0.0, 0.0), (0.04, 10.0), (0.07, -10.0)]:
        mech = flexnet.loads(ROTATED, Yo=Yo, Fx=Fx)
        closed, numeric = model.evaluate(mech), mech.linearize()
        assert_matrix_close(closed.M, numeric.M)
        assert_matrix_close(closed.K, numeric.K)
        assert_matrix_close(closed.inputs["F"], numeric.inputs["F"])


def test_user_named_symbols():
    mech = flexnet.load(SR4DOF)
    m, mu, k = sp.symbols("m mu k")
    model = symbolic_model(
        mech,
        masses={"2": m * (1 + mu), "3": m},
        stiffnesses={n: k for n in ("12", "24", "13", "35")},
    )
    assert model.K[2, 2] == 4 * a**2 * k4 + 2 * k
    assert sp.expand(model.M[2, 2] - (m * (1 + mu) * (1 + a**2) + 4 * a**2 * m4)) == 0
    # mu is not one quantity: it must be given
    with pytest.raises(flexnet.ModelError, match="no value for mu"):
        model.values(flexnet.load(SR4DOF, dm23=0.05))
    mech5 = flexnet.load(SR4DOF, dm23=0.05)
    assert_matrix_close(model.evaluate(mech5, given={"mu": 0.05}).M, mech5.linearize().M)
    with pytest.raises(flexnet.ModelError, match="no stage or element named 9"):
        symbolic_model(mech, masses={"9": m})


# --- an independent derivation: sympy.physics.mechanics ------------------------------
def shortening(t, length):
    """Arc-length law (paper eqs. 1-2): the far end of a parallelogram moves toward the near end by 3t²/(5L)."""
    return sp.Rational(3, 5) * t**2 / length


class LagrangeModel:
    """A mechanism written by hand as particles in the plane, linearized by sympy.

    ``positions``: stage → (X, Y) in the generalized coordinates ``q``;
    ``V``: elastic energy; ``forces``: stage → constant force vector (may
    contain the input, a dynamic symbol, and the holding force, a symbol).
    """

    def __init__(self, q, positions, masses, V, forces, inputs, params):
        self.q, self.params, self.inputs = list(q), list(params), list(inputs)
        frame, origin = mechanics.ReferenceFrame("N"), mechanics.Point("O")
        origin.set_vel(frame, 0)
        points, particles = {}, []
        for name, (X, Y) in positions.items():
            point = origin.locatenew(f"P{name}", X * frame.x + Y * frame.y)
            point.set_vel(frame, point.pos_from(origin).dt(frame))
            points[name] = point
            particles.append(mechanics.Particle(f"stage{name}", point, masses[name]))
        T = sum(p.kinetic_energy(frame) for p in particles)
        forcelist = [(points[s], fx * frame.x + fy * frame.y) for s, (fx, fy) in forces.items()]
        method = mechanics.LagrangesMethod(T - V, self.q, forcelist=forcelist, frame=frame)
        method.form_lagranges_equations()
        qd = [c.diff() for c in self.q]
        at_rest = [
            dict.fromkeys(qd, 0),
            dict.fromkeys([c.diff() for c in qd], 0),
            dict.fromkeys(self.inputs, 0),
        ]
        M, A, B = method.to_linearizer(q_ind=self.q, qd_ind=qd).linearize(op_point=at_rest, A_and_B=False)
        n = len(self.q)
        plain = sp.symbols(f"z0:{n}")  # the linearizer's matrices as functions of plain symbols
        swap = dict(zip(self.q, plain))
        rest = {**at_rest[0], **at_rest[2]}
        self._matrices = sp.lambdify(
            [plain, self.params], [m.xreplace(rest).xreplace(swap) for m in (M[n:, n:], -A[n:, :n], B[n:, :])]
        )
        self._forcing = sp.lambdify([plain, self.params], method.forcing.xreplace(rest).xreplace(swap))
        self._positions = {
            name: sp.lambdify([plain, self.params], sp.Matrix([X, Y]).jacobian(self.q).xreplace(swap))
            for name, (X, Y) in positions.items()
        }

    def equilibrium(self, fixed: dict[int, float], unknown_guess, params_of):
        """Static equilibrium with q[i] = fixed[i]; unknowns the other q and the holding force."""
        from scipy.optimize import root

        free = [i for i in range(len(self.q)) if i not in fixed]

        def q_of(u):
            z = np.zeros(len(self.q))
            z[list(fixed)] = list(fixed.values())
            z[free] = u[: len(free)]
            return z

        def residual(u):
            return np.asarray(self._forcing(q_of(u), params_of(u[-1])), dtype=float).ravel()

        solution = root(residual, unknown_guess, method="hybr", options={"xtol": 1e-14})
        z = q_of(solution.x)
        force_scale = max(1.0, abs(solution.x[-1]))
        assert np.abs(residual(solution.x)).max() < 1e-10 * force_scale, solution.message
        return z, params_of(solution.x[-1])

    def linear(self, z, params):
        """(M [kg], K [N/m], Q) at the configuration z."""
        return [np.asarray(m, dtype=float) for m in self._matrices(z, params)]

    def position_jacobian(self, stage, z, params):
        return np.asarray(self._positions[stage](z, params), dtype=float)


@cache
def sr4dof_lagrange():
    # Paper Fig. 3 / docs/theory.md, section 11: 1→2 along -x, 2→4 along +x, 1→3 along +x, 3→5 along -x;
    # stages 4 and 5 on X bearings (Y = 0).  Generalized coordinates x1, y1, y2, y3.
    x1, y1, y2, y3 = q = mechanics.dynamicsymbols("x1 y1 y2 y3")
    P = mechanics.dynamicsymbols("P")  # input force on stage 4 along X [N]
    ms = sp.symbols("mass1:6")
    k, kx4, kx5, length, F = sp.symbols("k kx4 kx5 length F_hold")
    X2 = x1 + shortening(y2 - y1, length)  # 2 lies at -x of 1: it moves toward 1, +x
    X4 = X2 - shortening(0 - y2, length)  # 4 lies at +x of 2
    X3 = x1 - shortening(y3 - y1, length)
    X5 = X3 + shortening(0 - y3, length)
    positions = {"1": (x1, y1), "2": (X2, y2), "3": (X3, y3), "4": (X4, 0), "5": (X5, 0)}
    V = k / 2 * ((y2 - y1) ** 2 + y2**2 + (y3 - y1) ** 2 + y3**2) + kx4 / 2 * X4**2 + kx5 / 2 * X5**2
    forces = {"1": (0, F), "4": (P, 0)}
    masses = dict(zip("12345", ms))
    return LagrangeModel(q, positions, masses, V, forces, [P], [*ms, k, kx4, kx5, length, F])


@cache
def dpfm_lagrange():
    # A DPFM: primary p → secondary s along +x, s → ground along -x.  Coordinates y_p, y_s.
    yp, ys = q = mechanics.dynamicsymbols("y_p y_s")
    P = mechanics.dynamicsymbols("P")  # drive force on p along Y [N]
    mp, msec, k, length, Fx, F = sp.symbols("m_p m_s k length F_x F_hold")
    Xs = -shortening(0 - ys, length)  # ground lies at -x of s: s moves toward it
    Xp = Xs + shortening(ys - yp, length)  # s lies at +x of p: p moves toward s
    positions = {"p": (Xp, yp), "s": (Xs, ys)}
    V = k / 2 * ((ys - yp) ** 2 + ys**2)
    forces = {"p": (Fx, F + P)}
    return LagrangeModel(q, positions, {"p": mp, "s": msec}, V, forces, [P], [mp, msec, k, length, Fx, F])


@pytest.mark.parametrize("Y1o, dm23", OPERATING_POINTS)
def test_lagrange_derivation_of_sr4dof_agrees_with_flexnet(Y1o, dm23):
    lagrange = sr4dof_lagrange()

    def params(F):
        return [M1, M_SEC * (1 + dm23), M_SEC, M_INT, M_INT, K_FLEXURE, K_SPRING, K_SPRING, L, F]

    y1 = Y1o * L
    # unknowns x1, y2, y3 and the holding force, from a guess that is not the answer
    z, p = lagrange.equilibrium({1: y1}, [1e-4, 0.3 * y1, 0.6 * y1, 0.0], params)
    M, K, Q = lagrange.linear(z, p)
    numeric = flexnet.load(SR4DOF, Y1o=Y1o, dm23=dm23).linearize()
    assert_matrix_close(M, numeric.M)
    assert_matrix_close(K, numeric.K)
    assert_matrix_close(Q.ravel(), numeric.inputs["P"])


@pytest.mark.parametrize("Yo, dms, Fx", DPFM_POINTS)
def test_lagrange_derivation_of_dpfm_agrees_with_flexnet(Yo, dms, Fx):
    lagrange = dpfm_lagrange()

    def params(F):
        return [M1, M_SEC * (1 + dms), K_FLEXURE, L, Fx, F]

    yp = Yo * L
    z, p = lagrange.equilibrium({0: yp}, [0.3 * yp, 0.0], params)
    M, K, Q = lagrange.linear(z, p)
    mech = flexnet.load(DPFM, Yo=Yo, dms=dms, Fx=Fx)
    numeric = mech.linearize()
    assert mech.independent == ["p.y", "s.y"]
    assert_matrix_close(M, numeric.M)
    assert_matrix_close(K, numeric.K)
    assert_matrix_close(Q.ravel(), numeric.inputs["Fy"])
    # the parasitic X motion of the primary stage, from the hand-written position
    assert_matrix_close(lagrange.position_jacobian("p", z, p)[0], numeric.outputs["Xp"])


def test_lagrange_check_can_fail():
    """The Lagrange model is sensitive to the load term: leaving it out of
    flexnet's K under a 25 N preload breaks the agreement by far more than RTOL."""
    lagrange = dpfm_lagrange()
    z, p = lagrange.equilibrium({0: 0.05 * L}, [0.0, 0.0], lambda F: [M1, M_SEC, K_FLEXURE, L, 25.0, F])
    _, K, _ = lagrange.linear(z, p)
    without = flexnet.load(DPFM, Yo=0.05, Fx=25.0).linearize(geometric_stiffness=False).K
    assert np.abs(K - without).max() > 1e3 * RTOL * np.abs(K).max()


# --- the command line ---------------------------------------------------------------
def test_cli_symbolic_json_is_eq5(run_json):
    data = run_json("symbolic", SR4DOF)
    assert data["independent"] == ["1.x", "1.y", "2.y", "3.y"]
    M = sp.Matrix([[sp.sympify(v) for v in row] for row in data["M"]])
    K = sp.Matrix([[sp.sympify(v) for v in row] for row in data["K"]])
    assert sp.simplify(M - PAPER_M) == sp.zeros(4, 4)
    assert sp.simplify(K - PAPER_K) == sp.zeros(4, 4)
    assert [sp.sympify(v) for v in data["inputs"]["P"]] == list(PAPER_Q)
    assert data["symbols"]["a"]["value"] == pytest.approx(0.03, rel=1e-12)
    assert data["symbols"]["k12"]["unit"] == "N/m"
    assert data["latex"]["M"].startswith(r"\left[")


def test_cli_symbolic_latex(run_cli):
    code, out, err = run_cli("symbolic", SR4DOF, "--latex")
    assert code == 0, err
    assert r"M = \left[\begin{matrix}m_{1} + m_{2} + m_{3} + m_{4} + m_{5}" in out
    assert r"Q_{\mathrm{P}} = \left[\begin{matrix}1\\a\\- 2 a\\0\end{matrix}\right]" in out
    assert all(line.startswith("%") for line in out.split("\n\n")[0].splitlines())


def test_cli_symbolic_text_and_options(run_cli):
    code, out, _ = run_cli("symbolic", DPFM, "--set", "Fx=25", "--axial-forces", "symbols")
    assert code == 0
    assert "K =" in out and "λ_d_ps" in out
    assert "axial force λ (tension +) of parallelogram d.ps [N] = -25" in out


def test_cli_symbolic_json_round_trips_through_sympify(run_json):
    data = run_json("symbolic", DPFM, "--couplings", "per-flexure", "--axial-forces", "symbols")
    model = dpfm_closed_form(general=True)
    K = sp.Matrix([[sp.sympify(v) for v in row] for row in data["K"]])
    assert sp.simplify(K - model.K) == sp.zeros(2, 2)
    assert json.dumps(data)  # plain JSON


@pytest.mark.parametrize(
    "argv, message",
    [
        (["symbolic", "missing.yaml"], "cannot read the file"),
        (["symbolic", str(SR4DOF), "--set", "nope=1"], "nope"),
        (["symbolic", str(SR4DOF), "--set", "Y1o=0", "--couplings", "shared"], "per-flexure"),
    ],
)
def test_cli_symbolic_user_errors_exit_2(run_cli, argv, message):
    code, out, err = run_cli(*argv)
    assert code == 2
    assert message in err
    assert len(err.strip().splitlines()) == 1


def test_cli_choices_match_the_library():
    from flexnet.cli import symbolic as command

    assert command.COUPLINGS == COUPLING_MODES
    assert command.AXIAL_FORCES == AXIAL_FORCE_MODES


@pytest.mark.parametrize("y1o, dm23", [(0.0, 0.0), (0.05, 0.05), (0.10, -0.03)])
def test_closed_form_with_beam_mass_equals_linearize(y1o, dm23):
    # the beams' own mass as symbols mb12 … (docs/theory.md, "The beams' own mass"),
    # evaluated at aluminium beams: the numeric M to roundoff
    model = symbolic_model(flexnet.load(SR4DOF, rho=2700), beam_masses="symbols")
    assert {str(s) for s in model.beam_masses.values()} == {"mb12", "mb24", "mb13", "mb35"}
    mech = flexnet.load(SR4DOF, rho=2700, Y1o=y1o, dm23=dm23)
    closed, numeric = model.evaluate(mech), mech.linearize()
    assert_matrix_close(closed.M, numeric.M)
    assert_matrix_close(closed.K, numeric.K)


def test_closed_form_without_beam_mass_is_the_papers_eq_5():
    model = symbolic_model(flexnet.load(SR4DOF))  # rho = 0: massless beams, no mb symbols
    assert model.beam_masses == {} and not any(str(s).startswith("mb") for s in model.symbols)


def test_closed_form_refuses_rotating_stages_and_beams():
    with pytest.raises(flexnet.FlexnetError, match="closed form covers stages that translate"):
        symbolic_model(flexnet.load("sr4dof_beams"))
