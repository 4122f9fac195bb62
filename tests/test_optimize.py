"""Gradient-based design (flexnet.studies.optimize, ``flexnet optimize``): an active
frequency constraint is met exactly, the importance-sampling estimate of P(CNMP)
and its gradient are what they claim, and user errors exit 2."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

import flexnet
from flexnet.analysis import modes
from flexnet.studies.optimize import (
    CnmpProbability,
    Goal,
    _Designs,
    check_cnmp,
    first_order_residual,
    fixed_sample_optimum,
    optimize,
    settle,
)


def _f(mech, mode, **values):
    return modes(mech.with_parameters(**values).linearize()).frequencies_hz[mode - 1]


def test_an_active_frequency_constraint_is_met():
    """SR4DOF at Y1o = 3 %: a lighter secondary stage 2 (dm23 < 0) raises mode 3 and
    mode 4 alike; capping mode 4 at 166 Hz makes the cap the optimum's binding
    constraint, found independently by Brent's method on f₄(dm23) = 166 Hz."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.03)
    design = optimize(mech, {"dm23": (-0.3, 0.3)}, "frequency:3", [Goal("frequency:4", "<=", 166.0)])
    assert design.feasible and design.sense == "max"
    edge = brentq(lambda d: _f(mech, 4, dm23=d) - 166.0, -0.3, 0.0, xtol=1e-12)
    assert design.variables["dm23"] == pytest.approx(edge, abs=1e-6)
    assert design.objective_value == pytest.approx(_f(mech, 3, dm23=edge), rel=1e-7)


@pytest.fixture(scope="module")
def cnmp():
    mech = flexnet.load("mechanisms/sr4dof.yaml")
    p = CnmpProbability.of(mech, ["dm23"], [("P", "X1")], {"Y1o": np.array([0.03, 0.05])}, 0.02, 400, 5)
    p.resample(np.array([0.0]))
    return mech, p


def test_at_the_reference_it_is_the_plain_monte_carlo(cnmp):
    mech, p = cnmp
    values = p.estimate(np.array([0.0]))[0]
    plain = check_cnmp(mech, [("P", "X1")], {"Y1o": np.array([0.03, 0.05])}, 0.02, 400, 5)
    np.testing.assert_allclose(values, plain.ravel(), atol=1e-15)


@pytest.mark.parametrize("which", ["estimate", "upper bound"])
def test_the_gradient_is_that_of_the_estimate(cnmp, which):
    """The weights are analytic in the design: central differences (h = 1e-6) of the
    estimate and of its upper confidence bound agree with their exact gradients to
    the differences' own truncation."""
    _, p = cnmp

    def f(x):
        return p.estimate(x)[:2] if which == "estimate" else p.evaluate(x)

    x = np.array([0.01])
    g = f(x)[1]
    h = 1e-6
    fd = (f(x + h)[0] - f(x - h)[0]) / (2 * h)
    np.testing.assert_allclose(g[:, 0], fd, rtol=1e-5, atol=1e-8)
    assert np.abs(g).max() > 0


def test_reweighting_tracks_a_fresh_monte_carlo(cnmp):
    """At dm23 = 0.01 (half a σ of stage 2) the reweighted estimate and a fresh plain
    Monte Carlo of 4000 samples agree within their sampling errors (4σ of the sum)."""
    mech, p = cnmp
    values = p.estimate(np.array([0.01]))[0]
    fresh = check_cnmp(
        mech.with_parameters(dm23=0.01), [("P", "X1")], {"Y1o": np.array([0.03, 0.05])}, 0.02, 4000, 9
    )
    n_eff = p.effective_samples(np.array([0.01]))
    sd = np.sqrt(fresh.ravel() * (1 - fresh.ravel()) * (1 / n_eff + 1 / 4000))
    assert np.all(np.abs(values - fresh.ravel()) <= 4 * sd + 1e-3)


def test_the_bound_is_an_upper_confidence_limit(cnmp):
    _, p = cnmp
    x = np.array([0.01])
    P, _, v, _ = p.estimate(x)
    upper = p.evaluate(x)[0]
    np.testing.assert_allclose(
        upper, P + 1.959963984540054 * np.sqrt(v) + 1.959963984540054**2 / 400, rtol=1e-12
    )
    assert np.all(upper > P)


def test_an_intentional_offset_keeps_the_sr4dof_clear():
    """The SR4DOF over Y1o = 0..5 % under σ = 2 %: an added mass on stage 2 (dm23 ≥ 0)
    keeps P(CNMP) ≤ 1 %; a fresh plain Monte Carlo of 4000 samples confirms it
    (design-asymmetry finds dm23 = 0.15 on the same problem with 1000 samples)."""
    mech = flexnet.load("mechanisms/sr4dof.yaml")
    design = optimize(
        mech, {"dm23": (0.0, 0.3)}, "added-mass", [Goal("p-cnmp", "<=", 0.01)], [("P", "X1")],
        {"Y1o": np.linspace(0, 0.05, 6)}, 0.02, samples=400, starts=4, check_samples=4000,
    )  # fmt: skip
    assert design.feasible
    assert 0.1 < design.variables["dm23"] < 0.25
    assert design.check["worst_upper"] <= 0.01


def test_the_first_order_residual_vanishes_at_a_kkt_point_alone():
    # min x + y on the disc x² + y² ≤ 2: the KKT point (-1, -1), where the
    # gradient (1, 1) is -λ∇c with ∇c = (-2, -2), λ = 1/2; at (1, -1) on the circle
    # ∇c = (2, -2) is orthogonal to it: the residual is the whole gradient
    gradient, bounds = np.array([1.0, 1.0]), [(-5.0, 5.0)] * 2
    assert first_order_residual(gradient, np.array([[-2.0, -2.0]]), np.array([-1.0, -1.0]), bounds) < 1e-14
    assert first_order_residual(gradient, np.array([[2.0, -2.0]]), np.array([1.0, -1.0]), bounds) == 1.0
    # a variable at its lower bound takes the place of a constraint
    at_lower = first_order_residual(gradient, np.zeros((0, 2)), np.array([-5.0, -5.0]), bounds)
    assert at_lower < 1e-14


def test_one_fixed_sample_problem_has_one_first_order_optimum():
    """The SR4DOF's dm23 on 1000 samples kept at dm23 = 0.16 (near the design of the
    test above): the optimum lies inside the trust region, meets its bound with
    equality (SLSQP's tolerance, 1e-8), is a first-order point of its problem
    (residual below 1e-8: one variable, one active entry), and the same samples give
    the same design again: no dithering."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", dm23=0.16)
    args = (
        mech, {"dm23": (0.0, 0.3)}, "added-mass", [Goal("p-cnmp", "<=", 0.01)], [("P", "X1")],
        {"Y1o": np.linspace(0, 0.05, 6)}, 0.02, 1000, 5,
    )  # fmt: skip
    design = fixed_sample_optimum(*args)
    assert design.feasible and not design.notes
    assert 0.14 < design.variables["dm23"] < 0.16
    assert abs(max(design.constraints[0]["values"]) - 0.01) < 1e-8
    assert design.first_order < 1e-8
    assert fixed_sample_optimum(*args).variables == design.variables


def test_settle_keeps_each_mean_whose_check_meets_the_bound_and_returns_the_lightest():
    """Two rounds of two fixed-sample problems on the SR4DOF's dm23 from 0.16: a round
    is kept exactly where its mean's fresh check bounds P(CNMP) below 1 % (95 %), the
    next starts from it, and the result is the round with the lightest kept mean
    (None where none is)."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", dm23=0.16)
    problem = ({"dm23": (0.0, 0.3)}, "added-mass", [Goal("p-cnmp", "<=", 0.01)], [("P", "X1")])
    workspace = {"Y1o": np.linspace(0, 0.05, 6)}
    best, rounds = settle(mech, *problem, workspace, 0.02, 1000, 5, sets=2, check_samples=2000, rounds=2)
    assert 1 <= len(rounds) <= 2 and all(len(r.optima) == 2 for r in rounds)
    for r in rounds:
        assert r.kept == (r.check["worst_upper"] <= 0.01)
        assert r.mean["dm23"] == pytest.approx(np.mean([d.variables["dm23"] for d in r.optima]), rel=1e-12)
    if len(rounds) == 2:
        assert rounds[0].kept and rounds[1].start == rounds[0].mean
    kept = [r for r in rounds if r.kept]
    assert best is (min(kept, key=lambda r: r.objective_value) if kept else None)


def test_p_cnmp_needs_mass_only_variables():
    mech = flexnet.load("mechanisms/sr4dof.yaml")
    with pytest.raises(flexnet.ModelError, match="mass-only"):
        optimize(
            mech,
            {"L": (0.04, 0.05)},
            "added-mass",
            [Goal("p-cnmp", "<=", 0.01)],
            [("P", "X1")],
            {"Y1o": [0.05]},
            0.02,
        )


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flexnet", *args], capture_output=True, text=True)


def test_cli_json():
    run = _cli(
        "optimize", "mechanisms/sr4dof.yaml", "--set", "Y1o=0.03", "--vary", "dm23=-0.3:0.3",
        "--objective", "frequency:3", "--constraint", "frequency:4<=166Hz", "--json",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["feasible"] and data["objective"]["sense"] == "max"
    assert data["constraints"][0]["values"][0] == pytest.approx(166.0, abs=1e-4)


def test_cli_settle_json():
    # rounds of one fixed-sample problem each after the search (until one is not
    # kept): their records, and the settled pattern is the lightest kept mean
    run = _cli(
        "optimize", "mechanisms/sr4dof.yaml", "--set", "dm23=0.16", "--vary", "dm23=0:0.3",
        "--objective", "added-mass", "--constraint", "p-cnmp<=0.01", "--channel", "P:X1",
        "--workspace", "Y1o=0:0.05:6", "--samples", "500", "--check-samples", "1000", "--settle", "1", "--json",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    settled = json.loads(run.stdout)["settled"]
    for r in settled["rounds"]:
        assert len(r["optima"]) == 1 and r["kept"] == (r["check"]["worst_upper"] <= 0.01)
    assert all(r["kept"] for r in settled["rounds"][:-1])
    kept = [r for r in settled["rounds"] if r["kept"]]
    expected = (
        min(kept, key=lambda r: r["objective_value"])["mean"] if kept else json.loads(run.stdout)["variables"]
    )
    assert settled["variables"] == expected


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--vary", "dm23", "--objective", "added-mass"], ["--vary", "bounds"]),
        (["--vary", "dm23=-0.1:0.1", "--objective", "speed"], ["objective", "speed"]),
        (
            ["--vary", "dm23=-0.1:0.1", "--objective", "added-mass", "--constraint", "p-cnmp=0.01"],
            ["--constraint"],
        ),
        (["--vary", "nope=0:1", "--objective", "added-mass"], ["--vary", "`nope`"]),
        (["--vary", "dm23=0:0.3", "--objective", "added-mass", "--settle", "2"], ["--settle", "p-cnmp"]),
    ],
)
def test_cli_user_errors(flags, words):
    run = _cli("optimize", "mechanisms/sr4dof.yaml", *flags)
    assert run.returncode == 2, run.stderr
    assert "Traceback" not in run.stderr
    for w in words:
        assert w in run.stderr


def test_the_stress_gradient_goes_through_the_operating_point():
    """The leaf guide's largest stress grows with the stroke (prescribed) and with the
    leaves' thickness: its exact gradient, through the equilibrium's tangent, against
    central differences of the whole solve (h = 1e-4 relative, Richardson)."""
    from flexnet.studies.optimize import quantity

    mech = flexnet.load("mechanisms/leaf_guide.yaml", stroke=0.05)
    names = ["stroke", "T"]
    designs = _Designs(mech, names)
    x = np.array([0.05, 0.5e-3])
    value, grad = quantity("stress", designs).evaluate(x)

    def stress(v):
        m = mech.with_parameters(**dict(zip(names, v)))
        op = m.operating_point()
        return max(s for s in m.assembly.element_stresses(op.q, op.multipliers).values() if np.isfinite(s))

    assert value[0] == pytest.approx(stress(x), rel=1e-12)
    for i in range(2):
        h = 1e-4 * x[i]
        e = np.zeros(2)
        e[i] = h
        wide = (stress(x + e) - stress(x - e)) / (2 * h)
        narrow = (stress(x + e / 2) - stress(x - e / 2)) / h
        assert grad[0, i] == pytest.approx((4 * narrow - wide) / 3, rel=1e-6)
        assert grad[0, i] > 0


def test_the_shipped_xy_design_and_its_page_agree():
    """docs/beyond-the-paper.md, section 7 quotes benchmarks/optimize_xy_asymmetry.py's
    cache; the cached pattern's worst point is recomputed on 3000 fresh samples
    (the cache: 0.74 % on 10⁴; 3000 samples put 2.5 % far above its 99.9 % range)."""
    import json

    from .conftest import ROOT

    cache = json.loads((ROOT / "flexnet" / "paper" / "cached" / "optimized_asymmetry.json").read_text())
    page = (ROOT / "docs" / "beyond-the-paper.md").read_text()
    design = cache["optimized"]
    assert f"{1000 * design['added_mass_kg']:.1f} g" in page
    assert f"{100 * design['check']['worst']:.2f} %" in page
    at = design["check"]["worst_at"]
    mech = flexnet.load("mechanisms/xy_stage.yaml")
    P = check_cnmp(
        mech.with_parameters(**design["variables"]), [tuple(at["channel"])],
        {"Xmso": [at["Xmso"]], "Ymso": [at["Ymso"]]}, 0.02, 3000, 99,
    )  # fmt: skip
    assert P.max() < 0.025
