"""Modal residues, the residue-sign rule for CNMP quartets, the generating
mode pair and the two-mode-plus-residual model (flexnet.analysis.cnmp_physics,
``flexnet zeros``).  docs/cnmp-physics.md records the measured figures."""

from __future__ import annotations

import numpy as np
import pytest

import flexnet
from flexnet.analysis import zeros
from flexnet.analysis.cnmp_physics import modal_residues, quartets, retained_modes, sign_rule, two_mode_zeros
from flexnet.checks.random_mechanisms import random_channels, random_mechanism

from .conftest import SR4DOF

#: The CNMP band of SR4DOF at dm23 = 5 % is Y1o = 4.15–9.70 % (docs/paper-comparison.md).
BAND = np.linspace(0.043, 0.096, 12)


def test_residues_sum_to_the_transfer_function():
    """G(u) = Σ rᵢ/(u + ωᵢ²) equals c (K + uM)⁻¹ Q (roundoff: 1e-10 relative)."""
    model = flexnet.load(SR4DOF, Y1o=0.05, dm23=0.05).linearize()
    rows = modal_residues(model, "P", "X1")
    r = np.array([row["residue"] for row in rows])
    w2 = (2 * np.pi * np.array([row["frequency_hz"] for row in rows])) ** 2
    for u in (-5e3, -9.3e5, 2e4 + 1e5j):
        direct = model.output_row("X1") @ np.linalg.solve(model.K + u * model.M, model.input_vector("P"))
        assert np.sum(r / (u + w2)) == pytest.approx(direct, rel=1e-10)
    assert [row["mode"] for row in rows] == [1, 2, 3, 4]


def _channels(seeds):
    for model, i, o, z in random_channels(seeds):
        w2, r, _, _ = retained_modes(model, i, o)
        if r.size >= 2:
            yield model, z, sign_rule(r)


def test_the_sign_rule_holds_wherever_random_mechanisms_have_quartets():
    """Necessary: every channel with q quartets has q ≤ ⌊(c − δ₁ − δ_k)/2⌋.
    Not sufficient: many channels that allow a quartet have none."""
    with_quartets = allowed_without = without = 0
    for _, z, rule in _channels(range(250)):
        q = z.classes["CNMP"] // 2
        assert q <= rule.max_quartets, (z.input, z.output, rule)
        if q:
            with_quartets += 1
        else:
            without += 1
            allowed_without += rule.allows_quartet
    assert with_quartets >= 10  # the random set has quartets, so the rule is exercised
    assert 0 < allowed_without < without


def test_collocated_channels_have_all_residues_positive_and_no_quartet():
    checked = 0
    for seed in range(40):
        generated = random_mechanism(seed)
        if not generated.free:
            continue
        model = generated.with_collocated(generated.free[0]).load().linearize()
        w2, r, _, _ = retained_modes(model, "Fc", "Yc")
        rule = sign_rule(r)
        assert np.all(r > 0) and rule.changes == 0 and not rule.allows_quartet
        assert zeros(model, "Fc", "Yc").classes["CNMP"] == 0
        checked += 1
    assert checked >= 20


def test_sr4dof_quartet_comes_from_modes_3_and_4_across_the_band():
    """The two-mode-plus-residual model (modes 3 and 4 exact, modes 1 and 2 as mass
    residual) gives the quartet within 1e-3 in u (measured ≤ 6.1e-4 on these
    points, docs/cnmp-physics.md) and its distance from the imaginary axis
    within 15 % (measured ≤ 8.4 %, largest at the band edges, where Re s → 0)."""
    base = flexnet.load(SR4DOF, dm23=0.05)
    for y1o in BAND:
        model = base.with_parameters(Y1o=float(y1o)).linearize()
        z = zeros(model, "P", "X1")
        (q,) = quartets(model, z)
        assert q.modes == (3, 4)
        assert np.sign(q.residues[0]) != np.sign(q.residues[1])
        assert q.frequencies_hz[0] <= q.zero_hz.imag <= q.frequencies_hz[1] * 1.001
        assert q.relative_error < 1e-3 and q.real_part_error < 0.15


def test_two_mode_model_is_exact_without_other_modes():
    """With only the pair (no residual) the model is the channel itself."""
    w2, r = np.array([4.0e4, 5.0e4]), np.array([-2.0, 3.0])
    exact = -(r[0] * w2[1] + r[1] * w2[0]) / (r[0] + r[1])  # r₀(u + ω₁²) + r₁(u + ω₀²) = 0
    np.testing.assert_allclose(two_mode_zeros(w2, r, 0, 1), [exact], rtol=1e-12)
    # and with a static residual only, the zeros solve r_a/(u+w_a) + r_b/(u+w_b) + d = 0
    w2, r = np.array([4.0e4, 5.0e4, 9.0e6]), np.array([-2.0, 3.0, 5.0])
    u = two_mode_zeros(w2, r, 0, 1)
    d = r[2] / w2[2]
    residual = r[0] / (u + w2[0]) + r[1] / (u + w2[1]) + d
    np.testing.assert_allclose(residual, 0.0, atol=1e-12 * np.abs(r[:2] / w2[:2]).max())


def test_cli_zeros_reports_residues_and_the_quartet_pair(run_json, run_cli):
    data = run_json("zeros", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=0.05")
    model = flexnet.load(SR4DOF, dm23=0.05).linearize()
    z = zeros(model, "P", "X1")
    assert [row["residue"] for row in data["modal_residues"]] == pytest.approx(z.residues.tolist(), rel=1e-12)
    assert set(data["modal_residues"][0]) == {"mode", "frequency_hz", "residue"}
    (quartet,) = data["quartets"]
    assert quartet["modes"] == [3, 4] and quartet["relative_error"] < 1e-3
    code, out, _ = run_cli("zeros", SR4DOF, "--input", "P", "--output", "X1", "--set", "dm23=0.05")
    table, block = out.split("modal residues", 1)
    assert "classes (number of zeros)" in table and "generated by modes 3 and 4" in block
