"""Exact sensitivities (flexnet.analysis.sensitivity) against central differences
of the whole solve: rebuild the file at p ± h, solve the operating point again,
linearize, and difference the results (Richardson-extrapolated, h = 1e-4·|p|).

Tolerance: 1e-6 of the largest derivative of the same quantity for that
parameter (the issue's figure).  The reference differences carry the Newton
solve's residual tolerance (1e-9 scaled) over the step (1e-4): about 1e-8 of
the derivatives; the exact ones carry ~1e-10 (docs/theory.md, section 17).
"""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import flexnet
from flexnet.analysis import modes, zeros
from flexnet.analysis.limits import max_band_hz
from flexnet.analysis.sensitivity import channel_sensitivity
from flexnet.model.derivatives import model_derivative

RELATIVE = 1e-6
PEAK = 2.0


def _quantities(mech, ref_zeros, inp, out):
    """Frequencies, the zeros matched to ``ref_zeros`` by nearest, D and the band (peak 2)."""
    model = mech.linearize()
    z = zeros(model, inp, out)
    matched = np.array([z.zeros_hz[np.argmin(np.abs(z.zeros_hz - r))] for r in ref_zeros])
    s = z.zeros
    rhp = s[(s.real > 1e-9 * np.abs(s).max()) & (s.imag >= 0)]
    band = max_band_hz(rhp, PEAK)
    return modes(model).frequencies_hz, matched, z.discriminant, band


def _central(mech, name, ref_zeros, inp, out, rel=1e-4):
    value = mech.parameters[name]
    h = rel * abs(value) if value else 1e-6

    def diff(step):
        plus = _quantities(mech.with_parameters(**{name: value + step}), ref_zeros, inp, out)
        minus = _quantities(mech.with_parameters(**{name: value - step}), ref_zeros, inp, out)
        return [
            None if a is None else (np.asarray(a, complex) - np.asarray(b, complex)) / (2 * step)
            for a, b in zip(plus, minus)
        ]

    wide, narrow = diff(h), diff(h / 2)
    return [None if w is None else (4 * n - w) / 3 for w, n in zip(wide, narrow)]


def _close(exact, reference, what):
    exact, reference = np.asarray(exact, complex), np.asarray(reference, complex)
    scale = np.abs(reference).max()
    assert scale > 0, what
    assert np.abs(exact - reference).max() <= RELATIVE * scale, (what, exact, reference)


CASES = [
    # the paper's SR4DOF at a CNMP point (eq. 8's D < 0): through the operating
    # point (Y1o), a mass (dm23), the geometry and stiffness (L enters k = 24EI/L³)
    ("mechanisms/sr4dof.yaml", {"Y1o": 0.05, "dm23": 0.05}, "P", "X1", ["Y1o", "dm23", "L"]),
    # real beams: stiffening with the operating point, the leaves' thickness
    ("mechanisms/sr4dof_beams.yaml", {"Y1o": 0.05, "dm23": 0.05}, "P", "X1", ["Y1o", "T"]),
]


@pytest.mark.parametrize("path, values, inp, out, wrt", CASES)
def test_sensitivities_match_central_differences(path, values, inp, out, wrt):
    mech = flexnet.load(path, **values)
    s = channel_sensitivity(mech, inp, out, wrt, peak=PEAK)
    assert s.band_hz is not None  # a CNMP point: the band is limited
    for k, name in enumerate(wrt):
        f, z, D, band = _central(mech, name, s.zeros_hz, inp, out)
        _close(s.d_frequencies_hz[:, k], f.real, f"frequencies/{name}")
        _close(s.d_zeros_hz[:, k], z, f"zeros/{name}")
        _close(s.d_band_hz[k], band.real, f"band/{name}")
        if D is not None:
            _close(s.d_discriminant[k], D.real, f"D/{name}")


def test_residue_derivatives_match_central_differences():
    mech = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.03)
    s = channel_sensitivity(mech, "P", "X1", ["Y1o"])
    h = 1e-4 * 0.03

    def residues(v):
        model = mech.with_parameters(Y1o=v).linearize()
        m = modes(model)
        return (model.output_row("X1") @ m.shapes) * (m.shapes.T @ model.input_vector("P"))

    wide = (residues(0.03 + h) - residues(0.03 - h)) / (2 * h)
    narrow = (residues(0.03 + h / 2) - residues(0.03 - h / 2)) / h
    _close(s.d_residues[:, 0], (4 * narrow - wide) / 3, "residues/Y1o")


def test_a_mechanism_in_space():
    """The 3-D leaf guide at 5 % stroke: its six frequencies to the stroke and the thickness."""
    mech = flexnet.load("mechanisms/leaf_guide_3d.yaml", stroke=0.05)
    s = channel_sensitivity(mech, "Fy", "Y", ["stroke", "T"])
    for k, name in enumerate(["stroke", "T"]):
        f = _central(mech, name, s.zeros_hz, "Fy", "Y")[0]
        _close(s.d_frequencies_hz[:, k], f.real, f"frequencies/{name}")
    # the out-of-plane modes fall with stroke (the support stiffness collapses)
    assert (s.d_frequencies_hz[1:, 0] < 0).all()


def test_repeated_modes_give_the_branch_derivatives():
    """The symmetric XY stage at rest has three repeated eigenvalues; a secondary mass
    splits them.  The cluster's derivatives are the one-sided ones: a forward
    difference of 1e-7 agrees to its own truncation (h·f'' ≈ 1e-6 of the slope)."""
    mech = flexnet.load("mechanisms/xy_stage.yaml")
    s = channel_sensitivity(mech, "Fx", "Xms", ["dma"])
    assert s.repeated == [[1, 2], [3, 4, 5, 6, 7, 8], [9, 10]]
    assert s.d_residues is None and s.d_discriminant is None
    assert any("repeated eigenvalues" in n for n in s.notes)
    h = 1e-7
    forward = (modes(mech.with_parameters(dma=h).linearize()).frequencies_hz - s.frequencies_hz) / h
    assert np.abs(forward - s.d_frequencies_hz[:, 0]).max() <= 1e-5 * np.abs(forward).max()


def test_model_derivative_of_a_mass_is_linear_and_exact():
    """M is linear in a stage's mass and K does not depend on it: dK = 0 exactly,
    dM equal to the mass matrix's own slope (one difference of a linear function)."""
    mech = flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.02)
    d = model_derivative(mech, "m_secondary")
    assert np.abs(d.K).max() == 0.0
    slope = (
        mech.with_parameters(m_secondary=0.019).linearize().M
        - mech.with_parameters(m_secondary=0.017).linearize().M
    )
    np.testing.assert_allclose(d.M, slope / 0.002, rtol=1e-9, atol=1e-12)
    assert d.condition < 1e10 and d.notes == []


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "flexnet", *args], capture_output=True, text=True)


def test_cli_json_keys_and_shapes():
    run = _cli(
        "sensitivity", "mechanisms/sr4dof.yaml", "--input", "P", "--output", "X1",
        "--wrt", "dm23,Y1o", "--set", "Y1o=0.05", "--set", "dm23=0.05", "--peak", "2", "--json",
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    data = json.loads(run.stdout)
    assert data["parameters"] == ["dm23", "Y1o"]
    assert np.array(data["frequencies_hz"]).shape == (4, 2)
    assert np.array(data["zeros_hz"]).shape == (len(data["at"]["zeros_hz"]), 2, 2)
    assert len(data["discriminant"]) == 2 and len(data["band_hz"]) == 2
    s = channel_sensitivity(
        flexnet.load("mechanisms/sr4dof.yaml", Y1o=0.05, dm23=0.05), "P", "X1", ["dm23", "Y1o"]
    )
    np.testing.assert_allclose(data["frequencies_hz"], s.d_frequencies_hz, rtol=1e-12)


@pytest.mark.parametrize(
    "flags, words",
    [
        (["--wrt", "Y1o,nope"], ["--wrt", "`nope`"]),
        (["--wrt", "Y1o,Y1o"], ["--wrt", "twice"]),
        (["--wrt", ""], ["--wrt"]),
    ],
)
def test_cli_user_errors(flags, words):
    run = _cli("sensitivity", "mechanisms/sr4dof.yaml", "--input", "P", "--output", "X1", *flags)
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    for w in words:
        assert w in run.stderr


def test_cli_refuses_a_channel_set():
    run = _cli(
        "sensitivity", "mechanisms/xy_stage.yaml", "--input", "Fx,Fy", "--output", "Xms,Yms", "--wrt", "dma"
    )
    assert run.returncode == 2 and "--input" in run.stderr and "Traceback" not in run.stderr
